#!/bin/sh
# test_integration_service_limits.sh: tests/integration/test_service_limits.py against the real
# daemon (what it checks: the script's docstring). Run from the repo root
# by tests/run.sh. Env: RT_BUILD (build dir). Exit status: the test's.
set -u
command -v python3 >/dev/null || { echo "FAIL: python3 missing" >&2; exit 1; }
[ -f tests/integration/harness.py ] || { echo "FAIL: run from the repo root" >&2; exit 1; }
RT_BUILD=$(cd "${RT_BUILD:-build}" && pwd) || exit 1
export RT_BUILD
exec python3 tests/integration/test_service_limits.py
