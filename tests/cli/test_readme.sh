#!/bin/sh
# test_readme.sh: every fenced sh block of README.md runs as written and
# exits 0 (sh -e: any failing command fails it).
# - The first block ("make demo", "make check"): make demo runs; make check
#   is the command running this test, so it is not run again from here.
# - The others run in a scratch directory holding build/ and fixtures/ (as
#   links to the repository's), with XDG_RUNTIME_DIR a private directory
#   and the virtual V4L2 camera preloaded (tests/vv4l2: /dev/video0 replays
#   fixtures/demo/ref.rtv), so "a camera at /dev/video0" is there.
. "$(dirname "$0")/lib.sh"
ROOT=$(pwd)
BUILD_ABS=$(cd "$RT_BUILD" && pwd)
[ -f "$BUILD_ABS/libvv4l2.so" ] || fail "no $BUILD_ABS/libvv4l2.so: build it (make)"
awk -v dir="$TMP" '
	/^```sh[ \t]*$/ { n++; f = sprintf("%s/block%d.sh", dir, n); inb = 1; next }
	/^```/ { inb = 0; next }
	inb { print > f }
' README.md
n=$(ls "$TMP"/block*.sh 2>/dev/null | wc -l)
[ "$n" -ge 2 ] || fail "README.md has $n sh blocks, expected the two commands and the examples"
grep -q '^make demo' "$TMP/block1.sh" && grep -q '^make check' "$TMP/block1.sh" ||
	fail "README.md's first sh block is not 'make demo' then 'make check'"

grep -v '^make check' "$TMP/block1.sh" >"$TMP/block1-run.sh"
if ! RT_BUILD=$RT_BUILD sh -e "$TMP/block1-run.sh" >"$TMP/out1" 2>&1; then
	tail -n 30 "$TMP/out1" >&2
	fail "README block 1 (make demo) failed"
fi
echo "block 1: make demo ok ($(grep -c 'matched impulses\|ΔE' "$TMP/out1") result lines); make check is this run"

# A block that fails halfway leaves its background daemon behind: end
# whatever still runs from a scratch directory.
reap() {
	pkill -f "$TMP/work" 2>/dev/null
	rm -rf "$TMP"
}
trap reap EXIT

i=2
while [ -f "$TMP/block$i.sh" ]; do
	work=$TMP/work$i
	mkdir -p "$work/run"
	chmod 700 "$work/run"
	ln -s "$BUILD_ABS" "$work/build"
	ln -s "$ROOT/fixtures" "$work/fixtures"
	if ! (cd "$work" && XDG_RUNTIME_DIR=$work/run \
		LD_PRELOAD=$BUILD_ABS/libvv4l2.so \
		RT_VV4L2_SOURCE=$ROOT/fixtures/demo/ref.rtv RT_VV4L2_LOOP=1 \
		ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}verify_asan_link_order=0 \
		timeout 300 sh -e "$TMP/block$i.sh") >"$TMP/out$i" 2>&1; then
		tail -n 40 "$TMP/out$i" >&2
		fail "README block $i failed (run in $work as written)"
	fi
	echo "block $i: ok ($(wc -l <"$TMP/block$i.sh") lines)"
	i=$((i + 1))
done
exit 0
