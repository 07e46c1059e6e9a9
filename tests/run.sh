#!/bin/sh
# run.sh: runs the unit binaries (cmocka), the command-line tests
# (tests/cli/test_*.sh) and the integration tests (tests/integration/
# test_*.py), each in its own process with a timeout, and ends with the plain summary line
# "N passed, N failed". Exit status 1 when anything failed.
# Env: RT_SHARED (../shared), RT_BUILD (build dir), RT_TEST_TIMEOUT (s, 600).
set -u
timeout_s=${RT_TEST_TIMEOUT:-600}
unit_only=0
[ "${1:-}" = "--unit-only" ] && { unit_only=1; shift; }
pass=0
fail=0
failed_names=""
log=$(mktemp)
trap 'rm -f "$log"' EXIT

for bin in "$@"; do
	name=$(basename "$bin")
	timeout "$timeout_s" "$bin" >"$log" 2>&1
	rc=$?
	cat "$log"
	ok=$(grep -c '^\[       OK \]' "$log")
	run=$(sed -n 's/^\[==========\] \([0-9]*\) test(s) run\./\1/p' "$log" | tail -n 1)
	[ -n "$run" ] || run=$((ok + 1))
	bad=$((run - ok))
	if [ "$rc" -ne 0 ] && [ "$bad" -eq 0 ]; then
		bad=1	# crashed or timed out outside a test
	fi
	pass=$((pass + ok))
	fail=$((fail + bad))
	[ "$bad" -gt 0 ] && failed_names="$failed_names $name"
done

if [ "$unit_only" -eq 0 ]; then
	# The shell tests, then each integration script through the one
	# wrapper (tests/integration/run.sh).
	for t in tests/cli/test_*.sh tests/integration/test_*.py; do
		[ -e "$t" ] || continue
		case "$t" in
		*.py)	name=integration/$(basename "$t" .py)
			set -- sh tests/integration/run.sh "$t" ;;
		*)	name=$(basename "$t" .sh)
			set -- sh "$t" ;;
		esac
		if timeout "$timeout_s" "$@" >"$log" 2>&1; then
			echo "[       OK ] $name"
			pass=$((pass + 1))
		else
			cat "$log"
			echo "[  FAILED  ] $name"
			fail=$((fail + 1))
			failed_names="$failed_names $name"
		fi
	done
fi

[ -n "$failed_names" ] && echo "failed:$failed_names"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
