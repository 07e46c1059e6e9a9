# lib.sh: sourced by tests/cli/test_blender_*.sh. Runs one
# tests/blender/test_*.py inside real Blender, headless, and decides on the
# verdict line the script prints (Blender's exit status alone is not
# reliable: an exception in a --python script still exits 0).
# Env: RT_BUILD (build dir, default build), RT_SHARED (default ../shared),
# BLENDER (default blender). Missing Blender or the add-on zip is a failure.
set -u
RT_BUILD=${RT_BUILD:-build}
RT_SHARED=${RT_SHARED:-../shared}
BLENDER=${BLENDER:-blender}

fail() {
	echo "FAIL: $(basename "$0"): $*" >&2
	exit 1
}

command -v "$BLENDER" >/dev/null 2>&1 || fail "no '$BLENDER' (apt-get install blender)"
[ -r "$RT_BUILD/retimed_blender.zip" ] || fail "no $RT_BUILD/retimed_blender.zip (make blender-addon)"

TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
# Add-ons install into these, never into $HOME.
BLENDER_USER_SCRIPTS="$TMP/scripts"
BLENDER_USER_CONFIG="$TMP/config"
export BLENDER_USER_SCRIPTS BLENDER_USER_CONFIG
unset RETIMED_SOCKET

# gen_pairs DIR: the takes the virtual camera replays, rendered by the
# synthetic generator (ground truth in each .json) in the room of
# fixtures/demo (scene seed 5): ref/new, the same impulses at a new tempo,
# of mixed kinds (tap, snap, open); xref/xnew, the new take repeats the
# reference's snap (one more impulse); href/hnew, two hands, each at its
# own new tempo. Why not fixtures/demo's pair: its
# four identical taps are matched wrongly by the correspondence today.
gen_pairs() {
	dir=$1
	[ -x "$RT_BUILD/tests/gen-video" ] || fail "no $RT_BUILD/tests/gen-video (make)"
	mkdir -p "$dir"
	gen1 "$dir/ref.rtv" --seed 5 --seconds 2.9 --impulses "0.3:tap,1.0:snap,1.6:open,2.4:tap"
	gen1 "$dir/new.rtv" --seed 7 --seconds 2.8 --impulses "0.3:tap,0.8:snap,1.8:open,2.3:tap"
	gen1 "$dir/xref.rtv" --seed 5 --seconds 2.9 --impulses "0.3:tap,0.9:tap,1.5:snap,2.4:tap"
	gen1 "$dir/xnew.rtv" --seed 7 --seconds 3.5 --impulses "0.3:tap,0.9:tap,1.5:snap,2.1:snap,3.0:tap"
	gen1 "$dir/href.rtv" --seed 5 --seconds 2.9 --hands 2 \
		--impulses "0.3:tap,1.1:snap,2.2:tap" --impulses-right "0.6:snap,1.5:tap,2.5:open"
	gen1 "$dir/hnew.rtv" --seed 7 --seconds 2.9 --hands 2 \
		--impulses "0.3:tap,0.8:snap,2.0:tap" --impulses-right "0.6:snap,1.8:tap,2.6:open"
}

gen1() {
	out=$1
	shift
	"$RT_BUILD/tests/gen-video" --scene-seed 5 --fps 59.94 "$@" -o "$out" \
		>"$TMP/gen.log" 2>&1 || { cat "$TMP/gen.log"; fail "gen-video $*"; }
}

# run_blender NAME SCRIPT [ARGS...]: runs SCRIPT in Blender with ARGS after
# "--", output in $TMP/NAME.log (printed), and fails unless it ends with
# "RTB-VERDICT NAME PASS" and exit status 0. Background mode (-b) unless
# BLENDER_XVFB=WxHxD: then a window on a virtual X server of that size;
# BLENDER_ARGS go before --python.
run_blender() {
	name=$1
	script=$2
	shift 2
	if [ -n "${BLENDER_XVFB:-}" ]; then
		# A windowed Blender 3.4 under Xvfb (software GL) has died by
		# SIGSEGV inside its own drawing, with no Python frame and no
		# verdict: such a death (and only it) is retried once, saying so.
		for attempt in 1 2; do
			# shellcheck disable=SC2086
			xvfb-run -a -s "-screen 0 $BLENDER_XVFB" "$BLENDER" --factory-startup \
				-noaudio ${BLENDER_ARGS:-} --python-exit-code 1 --python "$script" -- \
				--build "$RT_BUILD" --shared "$RT_SHARED" --work "$TMP" "$@" \
				>"$TMP/$name.log" 2>&1
			rc=$?
			[ "$rc" -ge 128 ] && [ "$attempt" -eq 1 ] &&
				! grep -q "^RTB-VERDICT\|Traceback" "$TMP/$name.log" || break
			echo "$name: Blender died by signal $((rc - 128)) with no Python error (a crash in Blender itself); retrying once"
			sed -n '1,20p' /tmp/blender.crash.txt 2>/dev/null
		done
		(exit "$rc")
	else
		# shellcheck disable=SC2086
		"$BLENDER" -b --factory-startup -noaudio ${BLENDER_ARGS:-} \
			--python-exit-code 1 --python "$script" -- \
			--build "$RT_BUILD" --shared "$RT_SHARED" --work "$TMP" "$@" \
			>"$TMP/$name.log" 2>&1
	fi
	rc=$?
	cat "$TMP/$name.log"
	grep -q "^RTB-VERDICT $name PASS" "$TMP/$name.log" ||
		fail "no PASS verdict from $script (exit $rc)"
	[ "$rc" -eq 0 ] || fail "$script: Blender exited $rc"
}
