#!/bin/sh
# check-systemd.sh: `make check-systemd`, tests/systemd/boot_test.py (the
# units under a real PID 1 in a container) with an overall timeout. Where
# the container cannot start the test says SKIP and why and this exits 0,
# counted as skipped, never as passed; RT_REQUIRE_SYSTEMD=1 (CI on machines
# known to boot it) turns a skip into a failure.
# Env: RT_BUILD (build dir), RT_SYSTEMD_TIMEOUT (s, 300).
set -u
RT_BUILD=${RT_BUILD:-build}
command -v python3 >/dev/null || { echo "FAIL: check-systemd: python3 missing" >&2; exit 1; }
# -k: time to save the journal and stop the container after the TERM.
timeout -k 60 "${RT_SYSTEMD_TIMEOUT:-300}" python3 tests/systemd/boot_test.py --build "$RT_BUILD"
rc=$?
case $rc in
0) exit 0 ;;
77)
	if [ "${RT_REQUIRE_SYSTEMD:-0}" = 1 ]; then
		echo "FAIL: check-systemd: skipped, and RT_REQUIRE_SYSTEMD=1" >&2
		exit 1
	fi
	exit 0 ;;
124|137) echo "FAIL: check-systemd: timed out after ${RT_SYSTEMD_TIMEOUT:-300} s" >&2; exit 1 ;;
*) echo "FAIL: check-systemd: exit $rc (logs: $RT_BUILD/check-systemd/)" >&2; exit 1 ;;
esac
