#!/bin/sh
# test_v4l2_compliance.sh: runs Debian's v4l2-compliance -s (streaming
# included: no poll, select, epoll) against the virtual V4L2 device
# (LD_PRELOAD=$RT_BUILD/libvv4l2.so), once on an MJPEG fixture and once on
# a YUYV one, both written by test_vv4l2 --write-fixture. Passes when the
# summary line says "Failed: 0", at least 50 tests ran, the three MMAP
# streaming tests passed, and the only warning is the deliberate one:
#   VIDIOC_CREATE_BUFS not supported: the device implements REQBUFS
#   only (uvcvideo has CREATE_BUFS; retimed's client does not use it).
# Missing tools or build outputs are failures, never skips.
# Env: RT_BUILD (build dir, default build).
set -u
RT_BUILD=${RT_BUILD:-build}
SO=$RT_BUILD/libvv4l2.so
GEN=$RT_BUILD/tests/test_vv4l2

fail() {
	echo "FAIL: $(basename "$0"): $*" >&2
	exit 1
}

[ -r "$SO" ] || fail "no $SO: build it first (make $SO)"
[ -x "$GEN" ] || fail "no $GEN: build it first (make $GEN)"
command -v v4l2-compliance >/dev/null ||
	fail "v4l2-compliance not found (apt-get install v4l-utils)"

TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
preload=$(cd "$(dirname "$SO")" && pwd)/$(basename "$SO")

# A sanitized build of the preload needs the ASan runtime loaded first in
# a program that is not itself sanitized; v4l2-compliance's own leaks are
# not ours to report.
asan=$(ldd "$SO" 2>/dev/null | awk '/libasan/ { print $3 }')
if [ -n "$asan" ]; then
	preload="$asan:$preload"
	ASAN_OPTIONS="detect_leaks=0:verify_asan_link_order=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
	export ASAN_OPTIONS
fi

# field NAME LINE: the number after "NAME: " in the summary line.
field() {
	printf '%s\n' "$2" | sed -n "s/.*$1: \([0-9][0-9]*\).*/\1/p"
}

for fmt in mjpeg yuyv; do
	fx=$TMP/$fmt.rtv
	out=$TMP/$fmt.out
	"$GEN" --write-fixture "$fx" "$fmt" || fail "$fmt: cannot write the fixture"
	LD_PRELOAD=$preload RT_VV4L2_SOURCE=$fx \
		timeout 300 v4l2-compliance -d /dev/video0 -s >"$out" 2>&1
	rc=$?
	summary=$(grep '^Total for ' "$out" | tail -n 1)
	[ -n "$summary" ] || { cat "$out" >&2; fail "$fmt: no summary line (exit $rc)"; }
	echo "$fmt: $summary"
	total=$(printf '%s\n' "$summary" |
		sed -n 's/.*: \([0-9][0-9]*\), Succeeded.*/\1/p')
	ok=$(field Succeeded "$summary")
	bad=$(field Failed "$summary")
	warn=$(field Warnings "$summary")
	[ -n "$total" ] && [ -n "$ok" ] && [ -n "$bad" ] && [ -n "$warn" ] ||
		fail "$fmt: cannot parse '$summary'"
	if [ "$bad" -ne 0 ] || [ "$ok" -ne "$total" ]; then
		grep -E 'fail:|FAIL' "$out" >&2
		fail "$fmt: $bad of $total failed"
	fi
	[ "$total" -ge 50 ] || fail "$fmt: only $total tests ran"
	for mode in "no poll" select epoll; do
		grep -q "test MMAP ($mode): OK" "$out" ||
			fail "$fmt: streaming with $mode did not pass"
	done
	others=$(grep 'warn:' "$out" | grep -v 'VIDIOC_CREATE_BUFS not supported')
	[ -z "$others" ] || { printf '%s\n' "$others" >&2; fail "$fmt: unexpected warnings"; }
	[ "$rc" -eq 0 ] || fail "$fmt: v4l2-compliance exited $rc"
done
echo "v4l2-compliance: ok"
