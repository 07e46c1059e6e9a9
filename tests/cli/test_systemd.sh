#!/bin/sh
# test_systemd.sh: the systemd units (system and user) pass `systemd-analyze
# verify` (syntax, the ExecStart binary, the man pages they cite) and the
# service rates 2.0 or lower in `systemd-analyze security --offline=true`;
# sysusers.d and tmpfiles.d entries apply to an empty root. Run from the
# repo root. Under a real PID 1: tests/systemd/boot_test.py.
# Env: RT_BUILD (build dir). Missing tools or binary: a failure.
set -u
RT_BUILD=${RT_BUILD:-build}
fail() {
	echo "FAIL: test_systemd: $*" >&2
	exit 1
}
command -v systemd-analyze >/dev/null || fail "systemd-analyze missing (scripts/install-deps.sh installs systemd)"
[ -x "$RT_BUILD/retimed" ] || fail "no $RT_BUILD/retimed: build it first (make)"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
bin=$(cd "$RT_BUILD" && pwd)/retimed

# verify: the installed layout, with ExecStart at the built binary and the
# man pages where man(1) finds them.
sed "s|/usr/local/sbin/retimed|$bin|" systemd/retimed.service >"$TMP/retimed.service"
cp systemd/retimed.socket "$TMP/"
mkdir -p "$TMP/man/man8" "$TMP/man/man5"
cp docs/man/retimed.8 "$TMP/man/man8/"
cp docs/man/retimed.conf.5 "$TMP/man/man5/"
if command -v man >/dev/null; then
	man_opt=""
else
	man_opt="--man=no"
	echo "test_systemd: man(1) missing: not checking the Documentation= pages" >&2
fi
MANPATH="$TMP/man:" systemd-analyze verify $man_opt "$TMP/retimed.service" \
	"$TMP/retimed.socket" >"$TMP/verify" 2>&1 || {
	cat "$TMP/verify" >&2
	fail "systemd-analyze verify"
}
# verify exits 0 on some warnings: none is acceptable.
[ -s "$TMP/verify" ] && {
	cat "$TMP/verify" >&2
	fail "systemd-analyze verify printed warnings"
}

# The user units (installed as retimed.service and retimed.socket in the
# user unit directory), as a user manager loads them; verify --user needs
# a runtime directory of its own.
mkdir -p "$TMP/user" "$TMP/xdg"
chmod 700 "$TMP/xdg"
sed "s|/usr/local/sbin/retimed|$bin|" systemd/retimed-user.service >"$TMP/user/retimed.service"
cp systemd/retimed-user.socket "$TMP/user/retimed.socket"
XDG_RUNTIME_DIR="$TMP/xdg" MANPATH="$TMP/man:" systemd-analyze verify --user $man_opt \
	"$TMP/user/retimed.service" "$TMP/user/retimed.socket" >"$TMP/verify-user" 2>&1 || {
	cat "$TMP/verify-user" >&2
	fail "systemd-analyze verify --user"
}
[ -s "$TMP/verify-user" ] && {
	cat "$TMP/verify-user" >&2
	fail "systemd-analyze verify --user printed warnings"
}

# A unit without its man page must fail the check above (the test can fail).
sed 's|man:retimed.conf(5)|man:retimed-missing(5)|' "$TMP/retimed.service" >"$TMP/bad.service"
if command -v man >/dev/null &&
	MANPATH="$TMP/man:" systemd-analyze verify "$TMP/bad.service" >/dev/null 2>&1; then
	fail "verify accepted a unit citing a missing man page"
fi

# security: the overall exposure, 2.0 or lower.
systemd-analyze security --offline=true systemd/retimed.service >"$TMP/sec" 2>&1 ||
	{ cat "$TMP/sec" >&2; fail "systemd-analyze security"; }
score=$(sed -n 's/.*Overall exposure level for retimed.service: \([0-9.]*\).*/\1/p' "$TMP/sec")
[ -n "$score" ] || { cat "$TMP/sec" >&2; fail "no exposure level in the output"; }
awk -v s="$score" 'BEGIN { exit !(s <= 2.0) }' ||
	fail "exposure $score, above 2.0"
echo "test_systemd: exposure level $score"

# sysusers.d then tmpfiles.d on an empty root (group video exists there,
# as on Debian).
mkdir -p "$TMP/root/etc"
printf 'video:x:44:\n' >"$TMP/root/etc/group"
: >"$TMP/root/etc/passwd"
systemd-sysusers --root="$TMP/root" "$PWD/systemd/retimed.sysusers" >/dev/null 2>&1 ||
	fail "systemd-sysusers"
grep -q '^retimed:' "$TMP/root/etc/passwd" || fail "sysusers made no user retimed"
grep -q '^video:x:44:retimed' "$TMP/root/etc/group" || fail "retimed is not in group video"
systemd-tmpfiles --root="$TMP/root" --create "$PWD/systemd/retimed.tmpfiles" >/dev/null 2>&1 ||
	fail "systemd-tmpfiles"
[ -d "$TMP/root/var/lib/retimed" ] && [ -d "$TMP/root/run/retimed" ] ||
	fail "tmpfiles made no state or runtime directory"
exit 0
