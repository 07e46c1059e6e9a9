#!/bin/sh
# test_error_tables.sh: one list of error codes (tests/error_tables.py):
# the Python client's classes and the Blender add-on's codes are
# protocol/rpc.h's, name for name.
. "$(dirname "$0")/lib.sh"
python3 tests/error_tables.py || fail "the C and Python error tables disagree"
