#!/bin/sh
# test_blender_live.sh: the Blender add-on against the real daemon, whose
# camera is the virtual V4L2 device replaying fixture takes: record a
# reference and a new take through the add-on's operators, retime a
# bouncing ball, check keys, handles, undo, revert and the extra-bounce
# case (tests/blender/test_live.py says what background mode simulates).
. "$(dirname "$0")/../blender/lib.sh"
for f in "$RT_BUILD/retimed" "$RT_BUILD/libvv4l2.so"; do
	[ -e "$f" ] || fail "no $f (make)"
done
fx="$TMP/fixtures"
gen_pairs "$fx"
run_blender blender_live tests/blender/test_live.py --fixtures "$fx"
