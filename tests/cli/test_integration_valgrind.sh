#!/bin/sh
# test_integration_valgrind.sh: tests/integration/test_valgrind.py, the
# daemon's session under valgrind memcheck (what it checks: the script's
# docstring). Run from the repo root by tests/run.sh. Env: RT_BUILD. An
# ASan build cannot run under valgrind: there the sanitizers do this job,
# and this test says so and passes.
set -u
command -v python3 >/dev/null || { echo "FAIL: python3 missing" >&2; exit 1; }
command -v valgrind >/dev/null || { echo "FAIL: valgrind missing (scripts/install-deps.sh installs it)" >&2; exit 1; }
[ -f tests/integration/harness.py ] || { echo "FAIL: run from the repo root" >&2; exit 1; }
RT_BUILD=$(cd "${RT_BUILD:-build}" && pwd) || exit 1
export RT_BUILD
if nm -D "$RT_BUILD/retimed" 2>/dev/null | grep -q __asan_init; then
	echo "test_integration_valgrind: $RT_BUILD/retimed is an ASan build; memcheck runs on the plain build"
	exit 0
fi
exec python3 tests/integration/test_valgrind.py
