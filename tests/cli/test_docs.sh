#!/bin/sh
# test_docs.sh: the documentation against the code's tables
# (tests/docs_check.py: error codes, methods, clients, retimed.conf keys and
# defaults, the generated parameter lists of retimectl(1) and formats.md).
. "$(dirname "$0")/lib.sh"
[ -x "$RT_BUILD/retimed" ] || fail "no $RT_BUILD/retimed: build it first (make)"
python3 tests/docs_check.py "$RT_BUILD" || fail "the docs and the code's tables disagree"
