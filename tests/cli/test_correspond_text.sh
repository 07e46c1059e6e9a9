#!/bin/sh
# test_correspond_text.sh: retimectl correspond's table on a messy pair (a
# generated one with one impulse missing and one extra, where the
# reference is edited several times): reference times are the original
# reference's (none past its end; the edited times in their own column),
# each unmatched impulse is printed once with a plain action, and the JSON
# gives unmatched times on their take's own timeline.
. "$(dirname "$0")/lib.sh"
SYNTH="$RT_BUILD/tests/synth"
[ -x "$SYNTH" ] || fail "no $SYNTH: build it (make check builds it)"
"$SYNTH" --dump miss_plus_extra 3 "$TMP/pair" >/dev/null || fail "synth --dump failed"
expect 0 "$CTL" correspond "$TMP/pair/ref.csv" "$TMP/pair/new.csv"
cat "$TMP/out"
python3 - "$TMP/out" "$TMP/pair/ref.csv" <<'PY' || fail "the correspondence table misleads"
import sys
out = open(sys.argv[1]).read().splitlines()
ref_end = float([l for l in open(sys.argv[2]) if l[0].isdigit()][-1].split(",")[0])
pairs = [l.split() for l in out if l[:4].strip().isdigit()]
assert pairs and "ref t (edited)" in "\n".join(out), "no pairs or no edited column"
for p in pairs:
    assert float(p[1]) <= ref_end + 0.02, "ref t %s past the take's end %.3f" % (p[1], ref_end)
i = out.index([l for l in out if l.startswith("unmatched impulses")][0])
rows = []
for l in out[i + 2:]:
    if not l.startswith("  "):
        break
    rows.append(l.split()[:2])
assert len(rows) == len(set(map(tuple, rows))), "an unmatched impulse twice: %r" % rows
assert not any(l.rstrip().endswith(" none") for l in out), "a bare 'none' action"
for take, t in rows:
    assert take != "ref" or float(t) <= ref_end + 0.02, "unmatched ref %s past the end" % t
PY
expect 0 "$CTL" correspond "$TMP/pair/ref.csv" "$TMP/pair/new.csv" --json
python3 - "$TMP/out" "$TMP/pair/ref.csv" <<'PY' || fail "the JSON's unmatched times are not on their takes' timelines"
import json, sys
d = json.load(open(sys.argv[1]))
ref_end = float([l for l in open(sys.argv[2]) if l[0].isdigit()][-1].split(",")[0])
assert d["unmatched"], d
for u in d["unmatched"]:
    assert u["take"] != "ref" or u["t"] <= ref_end + 0.02, u
PY
exit 0
