#!/bin/sh
# test_blender_headless.sh: the add-on as a batch tool uses it: blender -b,
# a script calling Import Take, Bind, Retime and Revert with EXEC_DEFAULT
# and never pumping the add-on; the retimed keys are checked against
# retimectl retime on the same files, the automatic signal choice on the
# demo's takes, and the message for a signal a take lacks
# (tests/blender/test_headless.py).
. "$(dirname "$0")/../blender/lib.sh"
for f in "$RT_BUILD/retimed" "$RT_BUILD/retimectl"; do
	[ -x "$f" ] || fail "no $f (make)"
done
run_blender blender_headless tests/blender/test_headless.py
