#!/usr/bin/env python3
"""gen-docs.py: the documentation lists that come from tables in the code,
written from the code so they cannot drift:

* retimectl(1) PARAMETERS: every analysis parameter with its default and
  help text, from `retimectl help params` (formats/params_text.c's table);
* docs/formats.md's parameter table, from the same;
* retimed.conf(5) ALL KEYS: every key with its default, from
  `retimed --check-config` on an empty file (daemon/config.c's table).

Usage: scripts/gen-docs.py [--check] RETIMECTL  (retimed: beside it)
  --check: change nothing; exit 1 (printing the first difference) when a
  generated part differs from what the files hold (tests/cli/test_docs.sh).
Each generated part sits between marker lines that say so."""

import difflib
import os
import re
import subprocess
import sys

MAN = "docs/man/retimectl.1"
FORMATS = "docs/formats.md"
MAN_BEGIN = '.\\" BEGIN GENERATED PARAMETERS: scripts/gen-docs.py, do not edit'
MAN_END = '.\\" END GENERATED PARAMETERS'
MD_BEGIN = "<!-- BEGIN GENERATED PARAMETERS: scripts/gen-docs.py, do not edit -->"
MD_END = "<!-- END GENERATED PARAMETERS -->"
CONF = "docs/man/retimed.conf.5"
CONF_BEGIN = '.\\" BEGIN GENERATED KEYS: scripts/gen-docs.py, do not edit'
CONF_END = '.\\" END GENERATED KEYS'

ROW = re.compile(r"^  (\w+)\s+(real|count|switch|mode)\s+default (\S+)\s+(.*)$")


def params(retimectl):
    out = subprocess.run([retimectl, "help", "params"], check=True,
                         stdout=subprocess.PIPE, text=True).stdout
    rows = []
    for line in out.splitlines():
        m = ROW.match(line)
        if m:
            name, kind, default, text = m.groups()
            # The help text ends with the default in parentheses.
            text = re.sub(r"\s*\([^()]*\)$", "", text)
            rows.append((name, kind, default, text))
    if len(rows) < 10:
        sys.exit("gen-docs: 'retimectl help params' listed %d parameters" % len(rows))
    return rows


def roff(text):
    return text.replace("\\", "\\e").replace("-", "\\-").replace("ΔE", "\\(*DE")


def man_part(rows):
    lines = []
    for name, kind, default, text in rows:
        lines += [".TP", ".B %s \\fR(%s, default %s)" % (name, kind, roff(default)),
                  roff(text[0].upper() + text[1:]) + "."]
    return lines


def md_part(rows):
    lines = ["| name | kind | default | meaning |", "|---|---|---|---|"]
    for name, kind, default, text in rows:
        lines.append("| `%s` | %s | %s | %s |" % (name, kind, default,
                                                 text.replace("|", "\\|")))
    return lines


def conf_part(retimed):
    # The system daemon's defaults: no XDG_* or systemd directories.
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin")}
    out = subprocess.run([retimed, "--check-config", "--config", os.devnull],
                         check=True, stdout=subprocess.PIPE, text=True,
                         env=env).stdout
    lines = [".EX"]
    for line in out.splitlines():
        if line.startswith("[") or re.match(r"^\w+ = ?", line) or \
                re.match(r"^# \w+: ", line):
            if line.startswith("[") and len(lines) > 1:
                lines.append("")
            lines.append(roff(line.rstrip()))
    return lines + [".EE"]


def splice(path, begin, end, part, check):
    with open(path, encoding="utf-8") as f:
        old = f.read().split("\n")
    try:
        a, b = old.index(begin), old.index(end)
    except ValueError:
        sys.exit("gen-docs: %s has no '%s' ... '%s' markers" % (path, begin, end))
    new = old[:a + 1] + part + old[b:]
    if new == old:
        return True
    if check:
        diff = difflib.unified_diff(old[a:b + 1], new[a:a + len(part) + 2],
                                    path, "generated", lineterm="", n=1)
        print("\n".join(list(diff)[:20]))
        return False
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(new))
    print("gen-docs: wrote %s" % path)
    return True


def main():
    args = sys.argv[1:]
    check = "--check" in args
    args = [a for a in args if a != "--check"]
    if len(args) != 1:
        sys.exit(__doc__)
    rows = params(args[0])
    ok = splice(MAN, MAN_BEGIN, MAN_END, man_part(rows), check)
    ok = splice(FORMATS, MD_BEGIN, MD_END, md_part(rows), check) and ok
    retimed = os.path.join(os.path.dirname(args[0]) or ".", "retimed")
    ok = splice(CONF, CONF_BEGIN, CONF_END, conf_part(retimed), check) and ok
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
