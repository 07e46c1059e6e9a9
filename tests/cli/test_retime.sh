#!/bin/sh
# test_retime.sh: "retimectl retime" on every real pair with curves writes a
# curves document whose keys strictly increase, with the matches, edits,
# warp, tangent scales and unmatched impulses, keeping the fields it does
# not interpret; the output reads back as input; the one-more-bounce scene
# gets the repeated bounce's keys; the options change what they should.
. "$(dirname "$0")/lib.sh"

check_doc() {
	python3 - "$1" "$2" <<'PY' || fail "$3: bad retime document"
import json, sys
out = json.load(open(sys.argv[1]))
src = json.load(open(sys.argv[2]))
for k in ("fps", "curves", "matches", "edits", "warp", "tangent_scales",
          "unmatched", "params"):
    assert k in out, k
assert out["fps"] == src["fps"] and out.get("time_unit") == src.get("time_unit")
assert len(out["curves"]) == len(src["curves"])
for c, sc in zip(out["curves"], src["curves"]):
    assert c["name"] == sc["name"] and c.get("object") == sc.get("object")
    t = [k["t"] for k in c["keys"]]
    assert all(a < b for a, b in zip(t, t[1:])), (c["name"], t)
    for k in c["keys"]:
        for f in ("t", "v", "interp", "hl", "hr", "hl_type", "hr_type",
                  "easing", "type"):
            assert f in k, (c["name"], f)
        assert k["hl"][0] <= k["t"] + 1e-9 and k["hr"][0] >= k["t"] - 1e-9
ts = out["tangent_scales"]
assert len(ts["left"]) == len(ts["right"]) == len(out["warp"]) >= 2
w = out["warp"]
assert all(a["ref_frame"] < b["ref_frame"] and a["new_frame"] < b["new_frame"]
           for a, b in zip(w, w[1:])), w
for m in out["matches"]:
    assert set(m) == {"ref_t", "new_t", "ref_frame", "new_frame", "ref_index",
                      "new_index", "delta_e", "area_pct"}, set(m)
for u in out["unmatched"]:
    assert set(u) == {"take", "t", "frame", "action", "height", "margin"}, set(u)
PY
}

for s in $CURVE_SCENES; do
	r0=$(at0 "$s" ref)
	n0=$(at0 "$s" new)
	expect 0 "$CTL" retime --ref "$PAIRS/$s/ref.csv" --new "$PAIRS/$s/new.csv" \
		--curves "$PAIRS/$s/curves.json" --ref-frame-at-t0 "$r0" \
		--new-frame-at-t0 "$n0" -o "$TMP/$s.out.json"
	expect_out "matched impulse"
	expect_out "wrote $TMP/$s.out.json"
	check_doc "$TMP/$s.out.json" "$PAIRS/$s/curves.json" "$s"
	# The output is a curves document: it can be retimed again.
	expect 0 "$CTL" retime --ref "$PAIRS/$s/ref.csv" --new "$PAIRS/$s/new.csv" \
		--curves "$TMP/$s.out.json" -o "$TMP/$s.again.json" --quiet
	[ ! -s "$TMP/out" ] || fail "--quiet printed: $(cat "$TMP/out")"
	check_doc "$TMP/$s.again.json" "$PAIRS/$s/curves.json" "$s (again)"
done

# One more bounce: the reference's last segment is repeated, so the
# channels it drives get more keys and the edit is reported.
s=bouncing_ball_plus1_pretty
python3 - "$TMP/$s.out.json" "$PAIRS/$s/curves.json" <<'PY' || fail "$s: repeat not applied"
import json, sys
out = json.load(open(sys.argv[1]))
src = json.load(open(sys.argv[2]))
assert any(e["kind"] == "repeat" and e["applied"] for e in out["edits"]), out["edits"]
assert any(u["action"] == "segment repeated" for u in out["unmatched"])
grew = [c["name"] for c, sc in zip(out["curves"], src["curves"])
        if len(c["keys"]) > len(sc["keys"])]
assert "pose.bones['Ball'].location Y" in grew, grew
PY

# --channels retimes only the named curve: the other keeps its keys.
s=semantic_ball
expect 0 "$CTL" retime --ref "$PAIRS/$s/ref.csv" --new "$PAIRS/$s/new.csv" \
	--curves "$PAIRS/$s/curves.json" -o "$TMP/ch.json" -q \
	--channels "RIG-Ball: pose.bones['Ball'].location X"
python3 - "$TMP/ch.json" "$PAIRS/$s/curves.json" <<'PY' || fail "--channels"
import json, sys
out = json.load(open(sys.argv[1]))
src = json.load(open(sys.argv[2]))
by = {c["name"]: c for c in out["curves"]}
rot = "pose.bones['Ball'].rotation_euler Z"
assert by[rot] == [c for c in src["curves"] if c["name"] == rot][0]
assert by["pose.bones['Ball'].location X"]["keys"] != \
    [c for c in src["curves"] if c["name"] != rot][0]["keys"]
PY

# --regularization 0 gives plain piecewise ratios: λ- of a pair equals λ+
# of the one before; --time-only-handles keeps handle values.
s=bouncing_ball_retiming
expect 0 "$CTL" retime --ref "$PAIRS/$s/ref.csv" --new "$PAIRS/$s/new.csv" \
	--curves "$PAIRS/$s/curves.json" -o "$TMP/w0.json" -q \
	--regularization 0 --time-only-handles --param ends_unit_scale=1
python3 - "$TMP/w0.json" "$PAIRS/$s/curves.json" <<'PY' || fail "--regularization 0"
import json, sys
out = json.load(open(sys.argv[1]))
src = json.load(open(sys.argv[2]))
l, r = out["tangent_scales"]["left"], out["tangent_scales"]["right"]
assert all(abs(r[i] - l[i + 1]) < 1e-9 for i in range(len(l) - 1)), (l, r)
assert abs(l[0] - 1) < 1e-12 and abs(r[-1] - 1) < 1e-12, (l, r)
assert out["params"]["regularization"] == 0
assert out["params"]["handle_mode"] == "time_only"
for k, sk in zip(out["curves"][0]["keys"], src["curves"][0]["keys"]):
    assert k["hl"][1] == sk["hl"][1] and k["hr"][1] == sk["hr"][1]
PY

# -o - writes the document on stdout, the summary on stderr.
expect 0 "$CTL" retime --ref "$PAIRS/$s/ref.csv" --new "$PAIRS/$s/new.csv" \
	--curves "$PAIRS/$s/curves.json" -o -
python3 -c 'import json,sys; json.load(open(sys.argv[1]))["warp"]' "$TMP/out" ||
	fail "-o - did not print the document"
expect_err "matched impulse"
exit 0
