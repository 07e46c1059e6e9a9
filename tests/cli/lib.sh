# lib.sh: shared by the tests/cli/test_*.sh scripts (sourced, not run).
# Env: RT_BUILD (build dir, default build), RT_SHARED (default ../shared).
# Missing data or binary is a failure, never a skip.
set -u
RT_BUILD=${RT_BUILD:-build}
RT_SHARED=${RT_SHARED:-../shared}
CTL="$RT_BUILD/retimectl"
PAIRS="$RT_SHARED/data/pairs"
CLI_DIR=$(cd "$(dirname "$0")" && pwd)
SCENES="bouncing_ball_retiming bouncing_ball_samenumber semantic_ball bouncing_ball_x2 bouncing_ball_plus1_pretty"
CURVE_SCENES="bouncing_ball_retiming bouncing_ball_samenumber semantic_ball bouncing_ball_plus1_pretty"

fail() {
	echo "FAIL: $(basename "$0"): $*" >&2
	exit 1
}

[ -x "$CTL" ] || fail "no $CTL: build it first (make)"
[ -d "$PAIRS" ] || fail "missing test data $PAIRS (set RT_SHARED)"
for s in $SCENES; do
	[ -r "$PAIRS/$s/ref.csv" ] && [ -r "$PAIRS/$s/new.csv" ] ||
		fail "missing test data $PAIRS/$s/{ref,new}.csv"
done
command -v python3 >/dev/null || fail "python3 is needed to check JSON"

TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# fontconfig (under cairo) keeps caches to exit; not our leaks.
LSAN_OPTIONS="suppressions=$CLI_DIR/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export LSAN_OPTIONS

# expect CODE CMD...: runs CMD, stdout in $TMP/out, stderr in $TMP/err,
# and fails unless it exits with CODE.
expect() {
	want=$1
	shift
	"$@" >"$TMP/out" 2>"$TMP/err"
	rc=$?
	if [ "$rc" -ne "$want" ]; then
		cat "$TMP/err" >&2
		fail "exit $rc, expected $want: $*"
	fi
}

# expect_err TEXT: the last command's stderr holds TEXT.
expect_err() {
	grep -F -- "$1" "$TMP/err" >/dev/null || {
		cat "$TMP/err" >&2
		fail "stderr lacks '$1'"
	}
}

# expect_out TEXT: the last command's stdout holds TEXT.
expect_out() {
	grep -F -- "$1" "$TMP/out" >/dev/null || {
		cat "$TMP/out" >&2
		fail "stdout lacks '$1'"
	}
}

# at0 SCENE TAKE: the scene's animation frame at take time 0.
at0() {
	python3 -c 'import json, sys
print(json.load(open(sys.argv[1]))["animation_frame_at_t0"][sys.argv[2]])' \
		"$PAIRS/$1/scene.json" "$2"
}
