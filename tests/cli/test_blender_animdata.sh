#!/bin/sh
# test_blender_animdata.sh: no Blender add-on file but animdata.py touches
# Action.fcurves, action groups, id_root, slots or channelbags (the API
# that changed in Blender 4.4 and 5.0); a static check, no Blender needed;
# then animdata.py's slotted branch against a stand-in of the 4.4 and 5.0 API.
set -u
fail() {
	echo "FAIL: $(basename "$0"): $*" >&2
	exit 1
}
root=client/blender/retimed_blender
[ -d "$root" ] || fail "no $root (run from the repository root)"
python3 tests/blender/check_animdata.py "$root" || fail "F-curve access outside animdata.py (above)"
# The slotted branch (4.4+, 5.x) against a stand-in of that API: no
# Blender here has slots (tests/blender/check_animdata_slotted.py says
# what that proves and what not).
out=$(mktemp)
trap 'rm -f "$out"' EXIT
python3 tests/blender/check_animdata_slotted.py "$root" >"$out" 2>&1 ||
	{ cat "$out"; fail "the slotted branch (above)"; }
echo "slotted stand-in (4.4, 5.0): $(grep -c '^  ok' "$out") checks, $(tail -n 1 "$out")"
