#!/bin/sh
# test_correspond_extra.sh: issue 12's new user's case. Two synthetic
# gesture videos (tests/gen), four taps shared at similar heights and the
# new take one tap more at the end: `retimectl correspond` with the
# default column pairs every shared tap (within 2 frames of the truth on
# both takes) and reports the extra tap on the new take, with a warning.
# Then: two flat takes are refused (exit 1, a reason), never an empty
# result. Cost: two 5 s clips at 320x180, ~1 s each.
. "$(dirname "$0")/lib.sh"

GEN=$RT_BUILD/tests/gen-video
[ -x "$GEN" ] || fail "no $GEN: build it first (make $GEN)"

"$GEN" --seed 3 --size 320x180 --fps 60 --seconds 5 --hands 1 \
	--format mjpeg --impulses "0.8:tap,1.9:tap,2.9:tap,3.8:tap" \
	-o "$TMP/ref.rtv" >/dev/null || fail "cannot render ref.rtv"
"$GEN" --seed 4 --size 320x180 --fps 60 --seconds 5.6 --hands 1 \
	--format mjpeg --impulses "0.7:tap,1.7:tap,2.9:tap,3.7:tap,4.7:tap" \
	-o "$TMP/new.rtv" >/dev/null || fail "cannot render new.rtv"

expect 0 "$CTL" correspond "$TMP/ref.rtv" "$TMP/new.rtv" --json
python3 - "$TMP/out" "$TMP/ref.json" "$TMP/new.json" <<'PY' ||
import json, sys
doc = json.load(open(sys.argv[1]))
ref = [i["t"] for i in json.load(open(sys.argv[2]))["impulses"]]
new = [i["t"] for i in json.load(open(sys.argv[3]))["impulses"]]
frame = 1 / 60
# the shared taps: ref[k] with new[k]; new[4] is the extra
for r, n in zip(ref, new[:4]):
    assert any(abs(p["ref_t"] - r) <= 2 * frame and
               abs(p["new_t"] - n) <= 2 * frame for p in doc["pairs"]), \
        ("shared tap (%.3f, %.3f) not matched" % (r, n), doc["pairs"])
um = doc["unmatched"]
assert len(um) == 1, um
assert um[0]["take"] == "new" and abs(um[0]["t"] - new[4]) <= 0.1, um
assert um[0]["action"] == "segment repeated", um
assert any("1 only in the new take" in w for w in doc["warnings"]), doc
PY
	fail "the extra tap: $(cat "$TMP/out")"

# The table says the same.
expect 0 "$CTL" correspond "$TMP/ref.rtv" "$TMP/new.rtv"
grep -q "^  new  *4\.7" "$TMP/out" || fail "the table lacks the extra tap"

# Nothing to match: exit 1 with a reason, not "0 matched impulses".
awk 'BEGIN { print "t,s"; for (i = 0; i < 120; i++) printf "%.6f,0\n", i / 60 }' \
	>"$TMP/flat.csv"
expect 1 "$CTL" correspond "$TMP/flat.csv" "$TMP/flat.csv"
grep -q "no impulse of one take matches one of the other" "$TMP/err" ||
	fail "no reason given: $(cat "$TMP/err")"
echo "ok: test_correspond_extra.sh"
