#!/bin/sh
# run.sh: runs the libFuzzer targets `make fuzz-build` made (tests/fuzz/).
# Usage: tests/fuzz/run.sh fuzz|check SECONDS BUILD TARGET...
#   fuzz   each target for SECONDS on BUILD/corpus/TARGET, a corpus kept
#          between runs and seeded from tests/fuzz/corpus/TARGET; one line
#          per target: executions, corpus size, crashes (with the input
#          libFuzzer saved under BUILD/artifacts/TARGET/). Exit 1 on any.
#   check  each target for SECONDS from the seeds only (a scratch corpus,
#          so a run does not depend on earlier ones; inputs it saves go to
#          BUILD/check-artifacts/TARGET/), printed as one cmocka test per
#          target so tests/run.sh counts it; fails on any crash, sanitizer
#          report, leak, timeout or out-of-memory.
# libFuzzer stops a target at its first crash: a crash count is 0 or 1 per
# run. Env: FUZZ_ARGS, extra libFuzzer flags (e.g. -jobs=2).
set -u
[ $# -ge 4 ] || { echo "usage: $0 fuzz|check SECONDS BUILD TARGET..." >&2; exit 2; }
mode=$1 seconds=$2 build=$3
shift 3
cd "$(dirname "$0")/../.." || exit 2

# Longest input per target: a little above the largest realistic one, so
# time goes to structure rather than to size.
max_len() {
	case $1 in
	jpeg|rtv) echo 65536 ;;
	curves_json|signal_csv) echo 32768 ;;
	protocol|daemon) echo 16384 ;;
	*) echo 8192 ;;
	esac
}

# "N" from libFuzzer's final stats and status lines; 0 when absent.
stat() {
	v=$(sed -n "s/^stat::$1: *\([0-9]*\).*/\1/p" "$2" | tail -n 1)
	echo "${v:-0}"
}

corpus_size() {
	v=$(grep -o 'corp: [0-9]*' "$1" | tail -n 1 | sed 's/corp: //')
	echo "${v:-0}"
}

run_one() {
	t=$1
	bin=$build/fuzz/fuzz_$t
	seeds=tests/fuzz/corpus/$t
	log=$build/logs/$t.$mode.log
	if [ "$mode" = check ]; then
		work=$build/check-corpus/$t
		art=$build/check-artifacts/$t
		rm -rf "$work"
	else
		work=$build/corpus/$t
		art=$build/artifacts/$t
	fi
	mkdir -p "$work" "$art" "$build/logs"
	if [ ! -x "$bin" ]; then
		echo "fuzz_$t: $bin missing (make fuzz-build)" | tee "$log"
		return 1
	fi
	dict=""
	[ -f "tests/fuzz/$t.dict" ] && dict="-dict=tests/fuzz/$t.dict"
	stamp=$art/../.stamp-$t
	touch "$stamp"
	start=$(date +%s)
	# shellcheck disable=SC2086
	"$bin" -max_total_time="$seconds" -print_final_stats=1 -timeout=25 \
		-rss_limit_mb=2048 -max_len="$(max_len "$t")" \
		-artifact_prefix="$art/" $dict ${FUZZ_ARGS:-} \
		"$work" "$seeds" >"$log" 2>&1
	rc=$?
	took=$(($(date +%s) - start))
	execs=$(stat number_of_executed_units "$log")
	crashes=$(find "$art" -type f -newer "$stamp" | wc -l)
	[ "$rc" -ne 0 ] && [ "$crashes" -eq 0 ] && crashes=1
	rate=$((execs / (took > 0 ? took : 1)))
	echo "fuzz_$t: $execs executions in $took s (~$rate/s), corpus $(corpus_size "$log") inputs, $crashes crashes"
	if [ "$crashes" -ne 0 ]; then
		find "$art" -type f -newer "$stamp" | sed 's/^/  input: /'
		grep -E '^(==[0-9]+==ERROR|SUMMARY|.*invariant broken|.*runtime error)' "$log" | head -n 5 | sed 's/^/  /'
		echo "  log: $log"
		return 1
	fi
	return 0
}

failed=0
for t in "$@"; do
	if [ "$mode" = check ]; then
		echo "[ RUN      ] fuzz_$t"
		if run_one "$t"; then
			echo "[       OK ] fuzz_$t"
		else
			failed=1
			echo "[  FAILED  ] fuzz_$t"
		fi
	else
		run_one "$t" || failed=1
	fi
done
[ "$mode" = check ] && echo "[==========] $# test(s) run."
exit "$failed"
