#!/usr/bin/env python3
"""docs_check.py: the documentation against the tables in the code.

* error codes: protocol/rpc.h's RT_RPC_* = docs/protocol.md's error table
  = the Python client's classes (client/python/retimed_client/errors.py);
* methods: daemon/dispatch.c's method table = docs/protocol.md's method
  sections (### name, "a / b" for two) = a method of the Python client
  (dots as underscores) = a function of the C client (rt_client_<name>),
  except hello, which both clients send on connect;
* retimed.conf keys: `retimed --check-config` (daemon/config.c's table,
  with its defaults) = the keys retimed.conf(5) documents, defaults
  agreeing (64M = 67108864, yes = 1);
* every param each method accepts (asked of the running daemon: an unknown
  param's error lists them) is in its docs/protocol.md section (in
  backquotes or as a key of its examples);
* retimectl's long options (client/retimectl's tables) are in retimectl(1);
* the analysis parameters in retimectl(1) and docs/formats.md, and
  retimed.conf(5)'s ALL KEYS, are what scripts/gen-docs.py makes from
  `retimectl help params` and `retimed --check-config`.
Usage (from the repository's root): tests/docs_check.py BUILD_DIR
Prints one line per check and exits 1 on the first list that differs."""

import os
import re
import subprocess
import sys

FAILED = []


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def same(what, code, docs, code_name, docs_name):
    code, docs = set(code), set(docs)
    if code == docs:
        print("ok   %s: %d, %s = %s" % (what, len(code), code_name, docs_name))
        return
    FAILED.append(what)
    print("FAIL %s: only in %s: %s; only in %s: %s" % (
        what, code_name, sorted(code - docs) or "-", docs_name,
        sorted(docs - code) or "-"))


def error_codes():
    rpc = [int(v) for v in re.findall(r"RT_RPC_\w+\s*=\s*(-\d+),", read("protocol/rpc.h"))]
    table = [int(v) for v in re.findall(r"^\| (-32\d{3}) \|", read("docs/protocol.md"), re.M)]
    py = [int(v) for v in re.findall(r'_code_class\("\w+", (-\d+)',
                                     read("client/python/retimed_client/errors.py"))]
    same("error codes", rpc, table, "protocol/rpc.h", "docs/protocol.md")
    same("error codes", rpc, py, "protocol/rpc.h", "errors.py")


def methods():
    table = re.findall(r'^\s*\{ "([a-z.]+)", rtd_m_', read("daemon/dispatch.c"), re.M)
    docs = []
    for head in re.findall(r"^### (.+)$", read("docs/protocol.md"), re.M):
        head = head.replace("(*long*)", "").strip()
        if re.fullmatch(r"[a-z.]+( / [a-z.]+)*", head):
            docs += head.split(" / ")
    same("methods", table, docs, "daemon/dispatch.c", "docs/protocol.md")
    py = read("client/python/retimed_client/client.py")
    c = read("client/lib/retime.h")
    missing_py = [m for m in table if "def %s(" % m.replace(".", "_") not in py]
    missing_c = [m for m in table if m != "hello" and
                 "rt_client_%s(" % m.replace(".", "_") not in c]
    same("methods with a Python client method", [m for m in table if m not in missing_py],
         table, "client.py", "the table")
    same("methods with a C client function",
         [m for m in table if m != "hello" and m not in missing_c],
         [m for m in table if m != "hello"], "client/lib/retime.h", "the table")


UNITS = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}


def norm(v):
    v = v.strip()
    if v in ("yes", "true", "on"):
        return "1"
    if v in ("no", "false", "off", "", "(none)"):
        return "0" if v in ("no", "false", "off") else ""
    m = re.fullmatch(r"(\d+)([KMG])", v)
    if m:
        return str(int(m.group(1)) * UNITS[m.group(2)])
    return v


def config_keys(build):
    # The system daemon's defaults: no XDG_* or systemd directories.
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin")}
    out = subprocess.run([os.path.join(build, "retimed"), "--check-config",
                          "--config", os.devnull], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, timeout=30,
                         env=env).stdout
    code = {}
    for line in out.splitlines():
        m = re.match(r"^(\w+) = ?(.*)$", line)
        if m:
            code[m.group(1)] = m.group(2)
        m = re.match(r"^# (\w+): none given", line)
        if m:
            code[m.group(1)] = None
    man = read("docs/man/retimed.conf.5")
    docs = {}
    for line in man.splitlines():
        if line.startswith(".BR "):
            # .BR key " = value, " key2 " = value2"
            for k, v in re.findall(r'(\w+) " = ([^,"]*)', line):
                docs[k] = v
    same("retimed.conf keys", code, docs, "retimed --check-config", "retimed.conf(5)")
    bad = [(k, code[k], docs[k]) for k in code if k in docs and code[k] is not None
           and norm(code[k]) != norm(docs[k]) and not docs[k].startswith("\\fI")]
    if bad:
        FAILED.append("retimed.conf defaults")
        print("FAIL retimed.conf defaults: %s" % "; ".join(
            "%s is %r in the code, %r in retimed.conf(5)" % b for b in bad))
    else:
        print("ok   retimed.conf defaults agree")


def options():
    """Every long option of retimectl's tables is in retimectl(1)."""
    found = set()
    for name in os.listdir("client/retimectl"):
        if name.endswith(".c"):
            found |= set(re.findall(r'\{ CTL_[OD]_\w+, "([a-z0-9-]+)",',
                                    read(os.path.join("client/retimectl", name))))
    man = read("docs/man/retimectl.1")
    documented = [o for o in found if "\\-\\-" + o.replace("-", "\\-") in man]
    same("retimectl options", found, documented, "client/retimectl", "retimectl(1)")


def method_params(build):
    """Every param a method accepts (the daemon names them all when one is
    unknown: -32602, expected "one of: ...") appears in its section of
    docs/protocol.md, in backquotes or as a key of its examples."""
    import json
    import socket
    import tempfile
    import time
    tmp = tempfile.mkdtemp(prefix="rt-docs.")
    sock = os.path.join(tmp, "s")
    d = subprocess.Popen([os.path.join(build, "retimed"), "-s", os.path.join(tmp, "st"),
                          "-S", sock, "--config", os.devnull, "-d", "none"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(200):
            try:
                s = socket.socket(socket.AF_UNIX)
                s.connect(sock)
                break
            except OSError:
                s.close()
                time.sleep(0.05)
        else:
            raise SystemExit("docs_check: retimed did not start")
        s.settimeout(30)
        f = s.makefile("rwb")
        docs = read("docs/protocol.md")
        sections = dict(re.findall(r"^### ([^\n]+)\n(.*?)(?=^### |^## |\Z)", docs, re.M | re.S))
        sig = {"t": [0, 1, 2], "s": [0, 1, 0]}
        table = re.findall(r'^\s*\{ "([a-z.]+)", rtd_m_', read("daemon/dispatch.c"), re.M)
        missing = []
        for i, m in enumerate(table):
            # The analysis methods check their takes before their keys.
            p = {"ref": sig, "new": sig} if m in ("correspond", "retime") else {}
            if m == "retime":
                p["curves"] = {"fps": 24, "curves": []}
            p["zz_not_a_param"] = 1
            f.write((json.dumps({"jsonrpc": "2.0", "id": i, "method": m,
                                 "params": p}) + "\n").encode())
            f.flush()
            e = json.loads(f.readline()).get("error") or {}
            exp = (e.get("data") or {}).get("expected", "")
            known = [] if exp == "no params" else exp.replace("one of: ", "").split(", ")
            text = "".join(v for k, v in sections.items() if m in k.replace("(*long*)", "").split(" / ") or k.split(" ")[0] == m)
            for k in known:
                e_k = re.escape(k)
                if not re.search(r"`%s[?:`\s]|\"%s\":|[{,]\s*%s\??:" % (e_k, e_k, e_k), text):
                    missing.append("%s.%s" % (m, k))
        if missing:
            FAILED.append("method params")
            print("FAIL method params: accepted but not in docs/protocol.md: %s" % missing)
        else:
            print("ok   method params: every param of %d methods is in its section" % len(table))
    finally:
        d.terminate()
        d.wait(10)
        subprocess.run(["rm", "-rf", tmp])


def params(build):
    r = subprocess.run([sys.executable, "scripts/gen-docs.py", "--check",
                        os.path.join(build, "retimectl")], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=60)
    if r.returncode:
        FAILED.append("parameters")
        print("FAIL parameters: retimectl(1) or docs/formats.md is not what "
              "scripts/gen-docs.py makes (run it):\n" + r.stdout)
    else:
        print("ok   parameters: retimectl(1) and docs/formats.md as generated")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    error_codes()
    methods()
    config_keys(sys.argv[1])
    options()
    method_params(sys.argv[1])
    params(sys.argv[1])
    sys.exit(1 if FAILED else 0)


if __name__ == "__main__":
    main()
