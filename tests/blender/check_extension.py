"""Static check of the 4.2+ extension zip (plain Python 3.11+, tomllib):

    python3 tests/blender/check_extension.py build/retimed_blender-ext.zip

* blender_manifest.toml sits at the zip's root and has every field schema
  1.0.0 requires (developer.blender.org/docs/features/extensions/schema/
  1.0.0/), each in its form: schema_version "1.0.0"; id lowercase with
  underscores, the package's name; version semantic (and the bl_info
  version of __init__.py); name; tagline without a trailing punctuation
  mark, at most 64 characters; maintainer; type "add-on";
  blender_version_min at least 4.2.0; license a list of "SPDX:" ids;
  permissions, when present, a table of known names with one-line
  reasons (no trailing punctuation);
* __init__.py is at the root next to it, with the vendored client in
  vendor/retimed_client/;
* no Python file of the package touches sys.path (extensions must not;
  the client is imported relatively).
Prints one FAIL line per problem, exits 1 on any.
"""

import ast
import re
import sys
import tomllib
import zipfile

REQUIRED = ("schema_version", "id", "version", "name", "tagline", "maintainer",
            "type", "blender_version_min", "license")
PERMISSIONS = {"files", "network", "clipboard", "camera", "microphone"}
SEMVER = re.compile(r"^\d+\.\d+\.\d+(?:-[0-9A-Za-z.-]+)?(?:\+[0-9A-Za-z.-]+)?$")


def version_tuple(v):
    return tuple(int(x) for x in v.split("-")[0].split("+")[0].split("."))


def check_manifest(m, problems):
    for k in REQUIRED:
        if k not in m:
            problems.append("manifest lacks '%s'" % k)
    if m.get("schema_version") != "1.0.0":
        problems.append("schema_version %r is not \"1.0.0\"" % m.get("schema_version"))
    if not re.match(r"^[a-z][a-z0-9_]*$", str(m.get("id", ""))):
        problems.append("id %r: lowercase letters, digits and underscores" % m.get("id"))
    for k in ("version", "blender_version_min"):
        if not SEMVER.match(str(m.get(k, ""))):
            problems.append("%s %r is not a semantic version" % (k, m.get(k)))
    if SEMVER.match(str(m.get("blender_version_min", ""))) \
            and version_tuple(m["blender_version_min"]) < (4, 2, 0):
        problems.append("blender_version_min %s: extensions start at 4.2.0" % m["blender_version_min"])
    tag = str(m.get("tagline", ""))
    if not tag or len(tag) > 64 or not tag[-1].isalnum():
        problems.append("tagline %r: one line, at most 64 characters, no end punctuation" % tag)
    if m.get("type") != "add-on":
        problems.append("type %r is not \"add-on\"" % m.get("type"))
    for k in ("name", "maintainer"):
        if not str(m.get(k, "")).strip():
            problems.append("%s is empty" % k)
    lic = m.get("license")
    if not isinstance(lic, list) or not lic or not all(
            isinstance(x, str) and x.startswith("SPDX:") and len(x) > 5 for x in lic):
        problems.append("license %r: a list of \"SPDX:<id>\"" % lic)
    perms = m.get("permissions", {})
    if not isinstance(perms, dict):
        problems.append("permissions: a table of name = \"reason\"")
        perms = {}
    for name, why in perms.items():
        if name not in PERMISSIONS:
            problems.append("permission %r is not one of %s" % (name, sorted(PERMISSIONS)))
        if not isinstance(why, str) or not why or len(why) > 64 or not why[-1].isalnum():
            problems.append("permission %s: reason %r, one line, no end punctuation" % (name, why))


def touches_sys_path(src, name):
    for node in ast.walk(ast.parse(src, name)):
        if isinstance(node, ast.Attribute) and node.attr == "path" \
                and isinstance(node.value, ast.Name) and node.value.id == "sys":
            return node.lineno
    return 0


def bl_info_version(src):
    for node in ast.parse(src).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "bl_info" for t in node.targets):
            return ".".join(str(x) for x in ast.literal_eval(node.value)["version"])
    return None


def main(path):
    problems = []
    z = zipfile.ZipFile(path)
    names = set(z.namelist())
    if "blender_manifest.toml" not in names:
        print("FAIL: %s: no blender_manifest.toml at the root" % path)
        return 1
    m = tomllib.loads(z.read("blender_manifest.toml").decode("utf-8"))
    check_manifest(m, problems)
    for need in ("__init__.py", "animdata.py", "vendor/retimed_client/__init__.py",
                 "vendor/retimed_client/client.py", "vendor/retimed_client/errors.py"):
        if need not in names:
            problems.append("the zip lacks %s" % need)
    if "__init__.py" in names:
        v = bl_info_version(z.read("__init__.py").decode("utf-8"))
        if v != m.get("version"):
            problems.append("manifest version %s differs from bl_info's %s" % (m.get("version"), v))
    for n in sorted(names):
        if n.endswith(".py"):
            line = touches_sys_path(z.read(n).decode("utf-8"), n)
            if line:
                problems.append("%s:%d touches sys.path" % (n, line))
    for p in problems:
        print("FAIL: %s: %s" % (path, p))
    print("%s: id %s %s, Blender >= %s, %s, permissions %s; %d files; %d problems"
          % (path, m.get("id"), m.get("version"), m.get("blender_version_min"),
             m.get("license"), sorted(m.get("permissions", {})), len(names), len(problems)))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "build/retimed_blender-ext.zip"))
