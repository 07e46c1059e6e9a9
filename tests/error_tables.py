#!/usr/bin/env python3
"""error_tables.py: one list of error codes. protocol/rpc.h's enum
rt_rpc_code is the table. Each RT_RPC_NAME must be a class Name (camel
case) of the Python client's errors module with the same code, found by
rpc_error() for that code. The client must have no class the C table
lacks. The Blender add-on must write no code of its own: its constants
are the client's classes' codes.
Usage (from the repository's root): tests/error_tables.py
Prints one line per check and exits 1 when a table differs."""

import importlib.util
import os
import re
import sys

ROOT = os.getcwd()
FAILED = []


def check(ok, what):
    print("%s %s" % ("ok  " if ok else "FAIL", what))
    if not ok:
        FAILED.append(what)


def camel(name):
    return "".join(w.capitalize() for w in name.split("_"))


def c_table():
    with open(os.path.join(ROOT, "protocol/rpc.h"), encoding="utf-8") as f:
        text = f.read()
    enum = re.search(r"enum rt_rpc_code \{(.*?)\};", text, re.S).group(1)
    return {camel(n): int(v) for n, v in
            re.findall(r"RT_RPC_(\w+)\s*=\s*(-\d+)", enum)}


def main():
    sys.path.insert(0, os.path.join(ROOT, "client/python"))
    from retimed_client import errors
    c = c_table()
    check(len(c) >= 17, "protocol/rpc.h: %d codes read" % len(c))
    for name, code in sorted(c.items(), key=lambda kv: -kv[1]):
        cls = getattr(errors, name, None)
        check(cls is not None and cls.code == code and
              type(errors.rpc_error(code, "m")) is cls,
              "RT_RPC_%s = %d: errors.%s%s" % (
                  re.sub(r"(?<!^)([A-Z])", r"_\1", name).upper(), code, name,
                  "" if cls is None else " = %s" % cls.code))
    py = {cls.__name__: cls.code for cls in errors._BY_CODE.values()}
    check(set(py) == set(c), "errors.py has no code protocol/rpc.h lacks (%s)"
          % (", ".join(sorted(set(py) - set(c))) or "none"))

    # The add-on, outside Blender: client_adapter.py needs no bpy, and
    # finds the client on sys.path as the source tree's add-on does.
    path = os.path.join(ROOT, "client/blender/retimed_blender/client_adapter.py")
    with open(path, encoding="utf-8") as f:
        src = f.read()
    own = re.findall(r"^\s*[A-Z_]+\s*=\s*-32\d{3}", src, re.M)
    check(not own, "client_adapter.py writes no code of its own %s" % (own or ""))
    spec = importlib.util.spec_from_file_location("rt_client_adapter", path)
    adapter = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(adapter)
    consts = re.findall(r'^([A-Z_]+) = _code\("(\w+)"\)', src, re.M)
    check(len(consts) >= 16, "client_adapter.py: %d codes from the client" % len(consts))
    for const, name in consts:
        got = getattr(adapter, const, None)
        check(name in c and got == c[name], "client_adapter.%s = %s = RT_RPC code %s"
              % (const, got, c.get(name)))
    if FAILED:
        print("%d check(s) failed" % len(FAILED))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
