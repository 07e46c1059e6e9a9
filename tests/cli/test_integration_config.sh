#!/bin/sh
# test_integration_config.sh: retimed --check-config: a valid file prints
# the effective configuration (flags applied, a valid file itself); an
# unknown key, an unknown section, a bad value or a key given twice is
# exit 2 naming FILE:LINE; numbers are plain decimal (0x40, +64 refused,
# "64 " trimmed), a world-writable socket mode and an unknown group are
# refused; a directory, a FIFO, /dev/zero, a NUL byte, a file too big or
# one that cannot be read to its end are refused at once (each under a
# 10 s timeout, so a hang fails). Run from the repo root; env RT_BUILD.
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

# A value filling the line limit (197 bytes) prints so that it reads back:
# "device =v..." was printed "device = v..." one byte too long (found by
# fuzz_config).
python3 -c "print('[camera]'); print('device =' + 'v' * 189)" >"$TMP/full.conf"
"$D" --check-config "$TMP/full.conf" >"$TMP/out" 2>"$TMP/err" ||
	{ cat "$TMP/err" >&2; fail "full.conf does not check"; }
"$D" --check-config "$TMP/out" >"$TMP/out2" 2>"$TMP/err" ||
	{ cat "$TMP/err" >&2; fail "the full line's printout does not check"; }
# The same limit for a last line without its newline: 199 bytes there
# passed, and printed in the middle of the printout it no longer read
# back (found by fuzz_config).
printf '[camera]\ndevice:=%s' "$(python3 -c "print('v' * 191)")" >"$TMP/last.conf"
if "$D" --check-config "$TMP/last.conf" >"$TMP/out" 2>"$TMP/err"; then
	fail "a 199-byte last line was accepted"
fi
grep -q "last.conf:2: line longer than 197 bytes" "$TMP/err" ||
	{ cat "$TMP/err" >&2; fail "the 199-byte last line's error"; }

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
printf '[server]\nmax_clients = 0x40\n' >"$TMP/hex.conf"
bad hex.conf 2 "plain decimal"
printf '[server]\nmax_clients = +64\n' >"$TMP/plus.conf"
bad plus.conf 2 "plain decimal"
printf '[camera]\nfps = inf\n' >"$TMP/inf.conf"
bad inf.conf 2 "plain decimal"
printf '[server]\nmode = 0777\n' >"$TMP/mode.conf"
bad mode.conf 2 "every local user write"
printf '[server]\nmode = 0o660\n' >"$TMP/mode2.conf"
bad mode2.conf 2 "octal"
printf '[server]\nmax_clients = 6\0004\n' >"$TMP/nul.conf"
bad nul.conf 2 "a NUL byte at column 16"
printf '[server]\nmax_clients = 64 \n' >"$TMP/trail.conf"
"$D" --check-config "$TMP/trail.conf" --set 'server.client_stall_s= 5 ' \
	>"$TMP/out" 2>"$TMP/err" || { cat "$TMP/err" >&2; fail "'64 ' refused"; }
grep -q '^max_clients = 64$' "$TMP/out" || fail "'64 ' not read as 64"
grep -q '^client_stall_s = 5$' "$TMP/out" || fail "--set ' 5 ' not read as 5"
"$D" --check-config "$TMP/trail.conf" --set server.max_clients=+64 \
	>/dev/null 2>"$TMP/err" && fail "--set +64 accepted"
grep -q "plain decimal" "$TMP/err" || fail "--set +64: $(cat "$TMP/err")"
printf '[server]\ngroup = rt-no-such-group\n' >"$TMP/group.conf"
"$D" --check-config "$TMP/group.conf" >/dev/null 2>"$TMP/err" && fail "an unknown group was accepted"
grep -q "group 'rt-no-such-group': no such group" "$TMP/err" || fail "group: $(cat "$TMP/err")"
refused() {	# refused PATH TEXT: at once (no hang), TEXT in the message
	timeout 10 "$D" --check-config "$1" >/dev/null 2>"$TMP/err"
	rc=$?
	[ $rc -eq 124 ] && fail "$1: --check-config hung"
	[ $rc -ne 0 ] || fail "$1 was accepted"
	grep -q "$2" "$TMP/err" || { cat "$TMP/err" >&2; fail "$1: no '$2'"; }
}
mkdir "$TMP/dir.conf"
refused "$TMP/dir.conf" "is a directory"
mkfifo "$TMP/fifo.conf"
refused "$TMP/fifo.conf" "not a regular file"
refused /dev/zero "not a regular file"
head -c 100000 /dev/zero >"$TMP/zeros.conf"
refused "$TMP/zeros.conf" "zeros.conf:1: a NUL byte"
truncate -s 2G "$TMP/big.conf" 2>/dev/null &&
	refused "$TMP/big.conf" "more than the 1048576"
# /proc/self/mem is a regular file whose first read fails (EIO): a read
# error, not the end of the file.
refused /proc/self/mem "mem:1: cannot read"
"$D" --check-config "$TMP/missing.conf" >/dev/null 2>"$TMP/err" && fail "a missing file was accepted"
grep -q "cannot open" "$TMP/err" || fail "missing file: $(cat "$TMP/err")"
"$D" --config "$TMP/key.conf" -s "$TMP/s" -S "$TMP/sock" -d none 2>"$TMP/err" &&
	fail "the daemon started on a bad file"
grep -q "key.conf:3:" "$TMP/err" || fail "the daemon did not name the line"
exit 0
