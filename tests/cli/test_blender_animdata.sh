#!/bin/sh
# test_blender_animdata.sh: no Blender add-on file but animdata.py touches
# Action.fcurves, action groups, id_root, slots or channelbags (the API
# that changed in Blender 4.4 and 5.0); a static check, no Blender needed.
set -u
fail() {
	echo "FAIL: $(basename "$0"): $*" >&2
	exit 1
}
root=client/blender/retimed_blender
[ -d "$root" ] || fail "no $root (run from the repository root)"
python3 tests/blender/check_animdata.py "$root" || fail "F-curve access outside animdata.py (above)"
