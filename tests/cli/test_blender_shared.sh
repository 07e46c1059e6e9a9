#!/bin/sh
# test_blender_shared.sh: the Blender add-on on the authors' scene
# bouncing_ball_plus1_pretty (curves.json as F-curves of an armature, the
# pair's signals imported as takes), retimed through the real daemon with
# regularization 0, 1, 5 and compared with expected.json
# (tests/blender/test_shared.py says what is compared and why).
. "$(dirname "$0")/../blender/lib.sh"
[ -x "$RT_BUILD/retimed" ] || fail "no $RT_BUILD/retimed (make)"
pair="$RT_SHARED/data/pairs/bouncing_ball_plus1_pretty"
for f in curves.json expected.json scene.json ref.csv new.csv; do
	[ -r "$pair/$f" ] || fail "missing test data $pair/$f (set RT_SHARED)"
done
run_blender blender_shared tests/blender/test_shared.py
