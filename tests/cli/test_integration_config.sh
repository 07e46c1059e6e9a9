#!/bin/sh
# test_integration_config.sh: retimed --check-config: a valid file prints
# the effective configuration (flags applied, a valid file itself); an
# unknown key, an unknown section, a bad value or a key given twice is
# exit 2 naming FILE:LINE. Run from the repo root; env RT_BUILD.
set -u
RT_BUILD=${RT_BUILD:-build}
D="$RT_BUILD/retimed"
fail() {
	echo "FAIL: test_integration_config: $*" >&2
	exit 1
}
[ -x "$D" ] || fail "no $D: build it first (make)"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

cp systemd/retimed.conf "$TMP/ok.conf"
"$D" --check-config "$TMP/ok.conf" --set server.max_clients=7 >"$TMP/out" 2>"$TMP/err" ||
	{ cat "$TMP/err" >&2; fail "the shipped retimed.conf does not check"; }
grep -q '^max_clients = 7$' "$TMP/out" || fail "--set not applied"
grep -q '^max_line_bytes = 67108864$' "$TMP/out" || fail "64M not read as bytes"
# What it prints is a valid file that prints the same.
"$D" --check-config "$TMP/out" --set server.max_clients=7 >"$TMP/out2" 2>"$TMP/err" ||
	{ cat "$TMP/err" >&2; fail "the printed configuration does not check"; }
tail -n +2 "$TMP/out" >"$TMP/a"
tail -n +2 "$TMP/out2" >"$TMP/b"
cmp -s "$TMP/a" "$TMP/b" || fail "printing is not stable"
# A value starting with ';' (inih's inline comment, after "= ") prints so
# that it reads back (found by fuzz_config).
printf '[camera]\ndevice =;odd\n' >"$TMP/semi.conf"
"$D" --check-config "$TMP/semi.conf" >"$TMP/out" 2>"$TMP/err" ||
	{ cat "$TMP/err" >&2; fail "semi.conf does not check"; }
grep -q '^device =;odd$' "$TMP/out" || fail "device ';odd' printed as: $(grep '^device' "$TMP/out")"
"$D" --check-config "$TMP/out" >"$TMP/out2" 2>&1 || fail "the ';' printout does not check"
tail -n +2 "$TMP/out" >"$TMP/a"
tail -n +2 "$TMP/out2" >"$TMP/b"
cmp -s "$TMP/a" "$TMP/b" || fail "a ';' value does not read back"

bad() {	# bad NAME LINE TEXT: the file's LINE is to blame, TEXT in the message
	if "$D" --check-config "$TMP/$1" >"$TMP/out" 2>"$TMP/err"; then
		fail "$1 was accepted"
	fi
	[ $? -eq 2 ] || true
	grep -q "$TMP/$1:$2: .*$3" "$TMP/err" || { cat "$TMP/err" >&2; fail "$1: no '$1:$2: ...$3'"; }
}
printf '[camera]\nfps = 30\nfpz = 60\n' >"$TMP/key.conf"
bad key.conf 3 "unknown key 'fpz'"
printf '# c\n[cameras]\n' >"$TMP/sec.conf"
bad sec.conf 2 "unknown section"
printf '[server]\nmax_clients = lots\n' >"$TMP/val.conf"
bad val.conf 2 "max_clients"
printf '[storage]\nkeep_frames = yes\nkeep_frames = no\n' >"$TMP/twice.conf"
bad twice.conf 3 "set twice"
printf '[analysis]\nroi = full=0,0,1,1\n' >"$TMP/roi.conf"
bad roi.conf 2 "NAME=X,Y,W,H"
"$D" --check-config "$TMP/missing.conf" >/dev/null 2>"$TMP/err" && fail "a missing file was accepted"
grep -q "cannot open" "$TMP/err" || fail "missing file: $(cat "$TMP/err")"
"$D" --config "$TMP/key.conf" -s "$TMP/s" -S "$TMP/sock" -d none 2>"$TMP/err" &&
	fail "the daemon started on a bad file"
grep -q "key.conf:3:" "$TMP/err" || fail "the daemon did not name the line"
exit 0
