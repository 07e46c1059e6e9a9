#!/bin/sh
# test_correspond_json.sh: "retimectl correspond --json" on every real pair
# prints exactly the documented shape: the six top-level keys, seven per
# pair, three per unmatched impulse, sample counts as in the files, pairs
# in increasing time; the one-more-bounce scene reports its extra impulse.
. "$(dirname "$0")/lib.sh"

for s in $SCENES; do
	expect 0 "$CTL" correspond "$PAIRS/$s/ref.csv" "$PAIRS/$s/new.csv" --json
	cp "$TMP/out" "$TMP/$s.json"
	python3 - "$TMP/$s.json" "$PAIRS/$s" "$s" <<'PY' || fail "$s: bad JSON result"
import json, sys
doc = json.load(open(sys.argv[1]))
scene = sys.argv[3]
def rows(path):
    n = 0
    for line in open(path):
        line = line.strip()
        if line and not line.startswith("#"):
            n += 1
    return n - 1  # the header
assert set(doc) == {"pairs", "unmatched", "dtw_cost", "n_ref", "n_new",
                    "warnings"}, set(doc)
assert all(isinstance(w, str) for w in doc["warnings"]), doc["warnings"]
assert doc["n_ref"] == rows(sys.argv[2] + "/ref.csv"), doc["n_ref"]
assert doc["n_new"] == rows(sys.argv[2] + "/new.csv"), doc["n_new"]
assert isinstance(doc["dtw_cost"], float) and doc["dtw_cost"] > 0
assert len(doc["pairs"]) >= 2, "too few impulses matched"
prev = None
for p in doc["pairs"]:
    assert set(p) == {"ref_t", "new_t", "ref_index", "new_index",
                      "delta_e", "area_pct", "de_margin", "rescued"}, set(p)
    assert abs(p["de_margin"] - (p["delta_e"] - 2)) < 1e-9, p
    assert isinstance(p["ref_index"], int) and isinstance(p["new_index"], int)
    assert isinstance(p["rescued"], bool), p
    # A rescued pair passes under the threshold, never above it.
    assert (p["delta_e"] > 2) != p["rescued"] and 0 <= p["area_pct"] < 0.1, p
    assert not p["rescued"] or any("rescued" in w for w in doc["warnings"])
    if prev:
        assert p["ref_t"] > prev["ref_t"] and p["new_t"] > prev["new_t"]
    prev = p
for u in doc["unmatched"]:
    assert set(u) == {"take", "t", "action", "height", "margin"}, set(u)
    assert u["margin"] is None or u["margin"] == "inf" or u["margin"] >= 0, u
    assert u["take"] in ("ref", "new")
    assert u["action"] in ("segment repeated", "segment removed",
                           "cropped", "none"), u["action"]
if scene == "bouncing_ball_plus1_pretty":
    assert any(u["take"] == "new" and u["action"] == "segment repeated"
               for u in doc["unmatched"]), doc["unmatched"]
PY
done

# The human table shows one row per matched impulse.
s=bouncing_ball_retiming
expect 0 "$CTL" correspond "$PAIRS/$s/ref.csv" "$PAIRS/$s/new.csv"
expect_out "ref t"
expect_out "ΔE"
n_json=$(python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["pairs"]))' "$TMP/$s.json")
n_rows=$(grep -cE '^ +[0-9]+ +[0-9.]+ +[0-9.]+ +[0-9]+ +[0-9]+ ' "$TMP/out")
[ "$n_json" -eq "$n_rows" ] || fail "table has $n_rows rows, JSON $n_json pairs"
s=bouncing_ball_plus1_pretty
expect 0 "$CTL" correspond "$PAIRS/$s/ref.csv" "$PAIRS/$s/new.csv"
expect_out "unmatched impulses ("
expect_out "segment repeated"

# A file with only frame numbers works with --rate.
sed 's/^\([0-9]*\),[^,]*,/\1,/; s/^frame,t,s/frame,s/' \
	"$PAIRS/bouncing_ball_retiming/ref.csv" >"$TMP/ref_frames.csv"
expect 1 "$CTL" correspond "$TMP/ref_frames.csv" "$PAIRS/bouncing_ball_retiming/new.csv"
expect_err "ref_frames.csv:2: no time column 't'"
expect 0 "$CTL" correspond "$TMP/ref_frames.csv" \
	"$PAIRS/bouncing_ball_retiming/new.csv" --rate 59.94005994 --json
exit 0
