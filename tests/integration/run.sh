#!/bin/sh
# run.sh: runs one tests/integration/test_*.py against the real daemon
# (what it checks: the script's docstring). tests/run.sh calls it for every
# script there; by hand: sh tests/integration/run.sh tests/integration/test_session.py
# Run from the repo root. Env: RT_BUILD (build dir). Exit status: the test's.
# Two tests need what not every machine has and say so: test_trust (root:
# a second user, chown), test_valgrind (valgrind; an ASan build cannot run
# under it, and there the sanitizers do its job).
set -u
t=${1:?usage: run.sh tests/integration/test_NAME.py}
name=$(basename "$t" .py)
command -v python3 >/dev/null || { echo "FAIL: python3 missing" >&2; exit 1; }
[ -f tests/integration/harness.py ] || { echo "FAIL: run from the repo root" >&2; exit 1; }
RT_BUILD=$(cd "${RT_BUILD:-build}" && pwd) || exit 1
export RT_BUILD
case "$name" in
test_trust)
	[ "$(id -u)" -eq 0 ] || { echo "SKIP: test_trust.py needs root (a second user, chown)"; exit 0; }
	;;
test_valgrind)
	command -v valgrind >/dev/null || { echo "FAIL: valgrind missing (scripts/install-deps.sh installs it)" >&2; exit 1; }
	if nm -D "$RT_BUILD/retimed" 2>/dev/null | grep -q __asan_init; then
		echo "test_valgrind: $RT_BUILD/retimed is an ASan build; memcheck runs on the plain build"
		exit 0
	fi
	;;
esac
exec python3 "$t"
