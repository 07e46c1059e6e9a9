#!/bin/sh
# test_blender_extension.sh: the 4.2+ extension zip (make blender-addon):
# its blender_manifest.toml has the fields schema 1.0.0 requires, read
# with tomllib (tests/blender/check_extension.py), and its package imports
# and registers as bl_ext.user_default.retimed_blender in Blender without
# editing sys.path (tests/blender/test_extension.py; Debian's 3.4 has no
# extension system, so the test loads it by that name itself).
. "$(dirname "$0")/../blender/lib.sh"
ext="$RT_BUILD/retimed_blender-ext.zip"
[ -r "$ext" ] || fail "no $ext (make blender-addon)"
python3 -c 'import tomllib' 2>/dev/null || fail "python3 has no tomllib (3.11+ needed)"
python3 tests/blender/check_extension.py "$ext" || fail "the extension zip does not validate (above)"
run_blender blender_extension tests/blender/test_extension.py
