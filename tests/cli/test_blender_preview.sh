#!/bin/sh
# test_blender_preview.sh: the add-on's live match preview against the real
# daemon replaying fixtures/demo's new take: matches arrive as timeline
# markers and a "N of 4 gestures" count before the Stop, the
# correspondence replaces them after it (tests/blender/test_preview.py).
. "$(dirname "$0")/../blender/lib.sh"
for f in "$RT_BUILD/retimed" "$RT_BUILD/libvv4l2.so"; do
	[ -e "$f" ] || fail "no $f (make)"
done
run_blender blender_preview tests/blender/test_preview.py --fixtures "$(pwd)/fixtures/demo"
