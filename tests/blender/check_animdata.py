"""Static check (plain Python 3, no Blender): no add-on file but
retimed_blender/animdata.py touches where Blender keeps F-curves, so the
version switch (legacy < 4.4, slots and channelbags on 4.4+, no
Action.fcurves on 5.x) lives in one place.

    python3 tests/blender/check_animdata.py client/blender/retimed_blender

Flags, by parsing each file (comments and docstrings do not count): an
attribute named fcurves, groups, id_root, action_slot, slots, layers,
strips or any *channelbag*; the same names as strings given to getattr,
setattr or hasattr; any name or import containing "channelbag".
Prints one FAIL line per hit and exits 1 on any.
"""

import ast
import os
import sys

ATTRS = {"fcurves", "groups", "id_root", "action_slot", "slots", "layers",
         "strips"}
ALLOWED = {"animdata.py"}


def forbidden(name):
    return name in ATTRS or "channelbag" in name.lower()


def hits(path):
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and forbidden(node.attr):
            yield node.lineno, "." + node.attr
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                and node.func.id in ("getattr", "setattr", "hasattr") \
                and len(node.args) > 1 and isinstance(node.args[1], ast.Constant) \
                and isinstance(node.args[1].value, str) and forbidden(node.args[1].value):
            yield node.lineno, "%s(..., %r)" % (node.func.id, node.args[1].value)
        elif isinstance(node, ast.Name) and "channelbag" in node.id.lower():
            yield node.lineno, node.id
        elif isinstance(node, ast.alias) and "channelbag" in node.name.lower():
            yield getattr(node, "lineno", 0), "import " + node.name


def main(root):
    files = sorted(f for f in os.listdir(root) if f.endswith(".py"))
    if "animdata.py" not in files:
        print("FAIL: %s has no animdata.py" % root)
        return 1
    bad = 0
    for f in files:
        if f in ALLOWED:
            continue
        for line, what in hits(os.path.join(root, f)):
            print("FAIL: %s:%d touches %s (only animdata.py may)" % (f, line, what))
            bad += 1
    print("checked %d add-on files: %d hits" % (len(files) - len(ALLOWED), bad))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "client/blender/retimed_blender"))
