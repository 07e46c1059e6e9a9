#!/bin/sh
# test_python_client.sh: the Python client (client/python): its unit tests
# (python3 -m unittest, against a fake server inside the tests), its syntax
# against Python 3.7's grammar (Blender's and Maya's Pythons may be that
# old), and "pip install ./client/python" into a fresh virtual environment
# with no package index (no network needed), then an import from there.
# Needs python3 with venv; a missing one is a failure, never a skip.
set -u
fail() {
	echo "FAIL: $(basename "$0"): $*" >&2
	exit 1
}
command -v python3 >/dev/null || fail "python3 is needed"
PY=client/python
[ -d "$PY/retimed_client" ] || fail "run from the repository's root"
export PYTHONDONTWRITEBYTECODE=1
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

python3 -m unittest discover -s "$PY/tests" -t "$PY/tests" ||
	fail "unit tests failed"

python3 - "$PY" <<'PYEOF' || fail "not Python 3.7 syntax"
import ast, pathlib, sys
for p in sorted(pathlib.Path(sys.argv[1]).rglob("*.py")):
    ast.parse(p.read_text(encoding="utf-8"), str(p), feature_version=(3, 7))
PYEOF

python3 -m venv "$TMP/venv" || fail "python3 -m venv failed"
"$TMP/venv/bin/python" -m pip install --no-index --disable-pip-version-check \
	-q "./$PY" >"$TMP/pip.log" 2>&1 || { cat "$TMP/pip.log" >&2; fail "pip install ./$PY failed"; }
(cd "$TMP" && ./venv/bin/python -c '
import retimed_client, sys
assert "site-packages" in retimed_client.__file__, retimed_client.__file__
assert retimed_client.Client and retimed_client.NoSuchTake.code == -32001
print("installed retimed_client", retimed_client.__version__)
') || fail "the installed package does not import"
[ -z "$(find "$PY" -name __pycache__ -o -name '*.egg-info' -o -name build -type d)" ] ||
	fail "the build left files in $PY"
