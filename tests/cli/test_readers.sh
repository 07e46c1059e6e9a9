#!/bin/sh
# test_readers.sh: every reader retimectl uses makes progress or fails
# (issue 14): a .rtv with a flipped byte (CRC mismatch), a zeroed frame
# size, a take cut in half (header count above what is there) each end in
# bounded time with the damage said and counted; a FIFO as CSV, video or
# .rtv and a directory as CSV are refused at once; RETIMED_SOCKET at a
# regular file says it is not a socket. Every run is under `timeout`, so
# a regression (a hang) fails instead of stalling the suite.
. "$(dirname "$0")/lib.sh"

REF=fixtures/demo/ref.rtv
[ -r "$REF" ] || fail "missing $REF"
T=20	# seconds: each run below takes ~0.2 s

# bounded CODE CMD...: expect CODE, and fail on a timeout (124).
bounded() {
	want=$1
	shift
	timeout "$T" "$@" >"$TMP/out" 2>"$TMP/err"
	rc=$?
	[ "$rc" -eq 124 ] && fail "hung (killed after ${T} s): $*"
	[ "$rc" -eq "$want" ] || { cat "$TMP/err" >&2; fail "exit $rc, expected $want: $*"; }
}

# The demo take: 174 MJPEG frames of 320x180; records start at 32.
python3 - "$REF" "$TMP" <<'PY' || fail "cannot make the damaged takes"
import struct, sys
b = bytearray(open(sys.argv[1], 'rb').read())
d = sys.argv[2]
recs, pos = [], 32
while pos + 24 <= len(b):
    recs.append(pos)
    pos += 24 + struct.unpack_from('<I', b, pos + 16)[0]
flip = bytearray(b); flip[recs[10] + 24 + 100] ^= 0xff
open(d + '/flip.rtv', 'wb').write(flip)
zero = bytearray(b); struct.pack_into('<I', zero, recs[20] + 16, 0)
open(d + '/size0.rtv', 'wb').write(zero)
open(d + '/cut.rtv', 'wb').write(b[:recs[87]])
PY

bounded 0 "$CTL" signal "$TMP/flip.rtv" -o "$TMP/flip.csv"
expect_err "damaged record (CRC or size), skipping such records (counted)"
expect_err "1 undecodable"
expect_out "from 173 frames"
bounded 0 "$CTL" signal "$TMP/size0.rtv" -o "$TMP/size0.csv"
expect_err "damaged record"
expect_out "from 173 frames"	# the next JPEG found again
bounded 0 "$CTL" signal "$TMP/cut.rtv" -o "$TMP/cut.csv"
expect_err "truncated: the header counts 174 frames, the file ends 87 short"
expect_out "from 87 frames"

# Not regular files: refused before anything reads them.
mkfifo "$TMP/fifo.csv" "$TMP/fifo.rtv" "$TMP/fifo"
mkdir "$TMP/dir.csv"
NEW="$PAIRS/bouncing_ball_retiming/new.csv"
bounded 1 "$CTL" correspond "$TMP/fifo.csv" "$NEW"
expect_err "retimectl: $TMP/fifo.csv: cannot open: not a regular file"
bounded 1 "$CTL" correspond "$TMP/dir.csv" "$NEW"
expect_err "retimectl: $TMP/dir.csv: cannot open: is a directory"
bounded 1 "$CTL" signal "$TMP/fifo.rtv" -o "$TMP/o.csv"
expect_err "$TMP/fifo.rtv: not a regular file"
bounded 1 "$CTL" signal "$TMP/fifo" -o "$TMP/o.csv"
expect_err "$TMP/fifo: not a regular file"
bounded 1 "$CTL" correspond "$TMP/fifo" "$NEW"
expect_err "not a regular file"

# The daemon's socket that is none.
: >"$TMP/notasocket"
bounded 1 env RETIMED_SOCKET="$TMP/notasocket" "$CTL" status
expect_err "not a socket but a regular file"
exit 0
