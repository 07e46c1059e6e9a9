#!/bin/sh
# test_status.sh: retimectl status against a daemon whose configured camera
# is absent, and one with no camera: what the daemon does not know is left
# out, never printed as "nan".
. "$(dirname "$0")/lib.sh"
RETIMED="$RT_BUILD/retimed"
[ -x "$RETIMED" ] || fail "no $RETIMED: build it first (make)"
pid=""
trap '[ -n "$pid" ] && kill "$pid" 2>/dev/null; rm -rf "$TMP"' EXIT

status_of() {
	"$RETIMED" -s "$TMP/state-$1" -S "$TMP/$1.sock" --config /dev/null -d "$2" \
		>"$TMP/$1.log" 2>&1 &
	pid=$!
	i=0
	until "$CTL" status --socket "$TMP/$1.sock" >/dev/null 2>&1; do
		i=$((i + 1))
		[ $i -lt 100 ] || { cat "$TMP/$1.log" >&2; fail "retimed did not start"; }
		sleep 0.1
	done
	expect 0 "$CTL" status --socket "$TMP/$1.sock"
	kill "$pid"
	wait "$pid" 2>/dev/null
	pid=""
	cat "$TMP/out"
	! grep -qi "nan" "$TMP/out" || fail "status prints nan: $(cat "$TMP/out")"
}

status_of absent "$TMP/no-such-video"
expect_out "camera     absent  $TMP/no-such-video"
expect_out "no frames"
status_of none none
expect_out "camera     absent"
exit 0
