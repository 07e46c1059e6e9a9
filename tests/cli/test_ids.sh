#!/bin/sh
# test_ids.sh: take ids wherever a signal goes. Against a daemon with no
# camera, two imported takes (the fixture's, frame 3 at t = 0): plot,
# correspond and retime take their ids and agree with the same commands on
# the CSVs; plot and retime use the takes' own frame at t = 0.
. "$(dirname "$0")/lib.sh"
RETIMED="$RT_BUILD/retimed"
[ -x "$RETIMED" ] || fail "no $RETIMED: build it first (make)"
FX=fixtures/bouncing_ball_retiming
pid=""
trap '[ -n "$pid" ] && kill "$pid" 2>/dev/null; rm -rf "$TMP"' EXIT
"$RETIMED" -s "$TMP/state" -S "$TMP/sock" --config /dev/null -d none >"$TMP/log" 2>&1 &
pid=$!
RETIMED_SOCKET=$TMP/sock
export RETIMED_SOCKET
i=0
until "$CTL" status >/dev/null 2>&1; do
	i=$((i + 1))
	[ $i -lt 100 ] || { cat "$TMP/log" >&2; fail "retimed did not start"; }
	sleep 0.1
done

id_of() {
	python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d.get("take", d)["id"])' "$TMP/out"
}
expect 0 "$CTL" import "$FX/ref.csv" --name ref --role reference --frame-at-t0 3 --json
ref=$(id_of)
expect 0 "$CTL" import "$FX/new.csv" --name new --role new --frame-at-t0 3 --json
new=$(id_of)

# --json prints the method's result: take.list's {"takes": [...]}.
expect 0 "$CTL" takes --json
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert len(d["takes"]) == 2, d' \
	"$TMP/out" || fail "takes --json is not take.list's result"

expect 0 "$CTL" plot "$ref" "$new" --curves "$FX/curves.json" -o "$TMP/ids.png"
[ "$(head -c 4 "$TMP/ids.png" | od -An -c | tr -d ' \n')" = '211PNG' ] ||
	fail "plot of take ids wrote no PNG"
expect 2 "$CTL" plot "$ref" --curves "$FX/curves.json" -o "$TMP/x.png"

# The same correspondence from ids and from the files.
expect 0 "$CTL" correspond "$ref" "$new" --json
cp "$TMP/out" "$TMP/by_id.json"
expect 0 "$CTL" correspond "$FX/ref.csv" "$FX/new.csv" --json
python3 - "$TMP/by_id.json" "$TMP/out" <<'PY' || fail "correspond by id and by file disagree"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
pa = [(round(p["ref_t"], 6), round(p["new_t"], 6)) for p in a["pairs"]]
pb = [(round(p["ref_t"], 6), round(p["new_t"], 6)) for p in b["pairs"]]
assert pa and pa == pb, (pa, pb)
PY

# retime by id: the takes' frame at t = 0 (3) without being told.
expect 0 "$CTL" retime --ref "$ref" --new "$new" --curves "$FX/curves.json" -o "$TMP/r_id.json" -q
expect 0 "$CTL" retime --ref "$FX/ref.csv" --new "$FX/new.csv" --curves "$FX/curves.json" \
	--ref-frame-at-t0 3 --new-frame-at-t0 3 -o "$TMP/r_file.json" -q
python3 - "$TMP/r_id.json" "$TMP/r_file.json" <<'PY' || fail "retime by id and by file disagree"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
ka = [k["t"] for c in a["curves"] for k in c["keys"]]
kb = [k["t"] for c in b["curves"] for k in c["keys"]]
assert len(ka) == len(kb) and all(abs(x - y) < 1e-6 for x, y in zip(ka, kb)), (ka, kb)
PY
# export keeps what the take says of itself; import and the offline
# commands read it back.
expect 0 "$CTL" export "$ref" -o "$TMP/ref_export.csv"
expect 0 "$CTL" export "$new" -o "$TMP/new_export.csv"
for line in "# name = ref" "# role = reference" "# frame_at_t0 = 3"; do
	grep -qx -- "$line" "$TMP/ref_export.csv" || fail "the exported CSV lacks '$line'"
done
expect 0 "$CTL" import "$TMP/ref_export.csv" --json
python3 -c 'import json,sys; t=json.load(open(sys.argv[1])); t=t.get("take", t)
assert (t["name"], t["role"], t["frame_at_t0"]) == ("ref", "reference", 3), t' "$TMP/out" ||
	fail "import of an exported CSV did not take its name, role and frame at t0"
expect 0 "$CTL" retime --ref "$TMP/ref_export.csv" --new "$TMP/new_export.csv" \
	--curves "$FX/curves.json" -o "$TMP/r_export.json" -q
python3 - "$TMP/r_export.json" "$TMP/r_file.json" <<'PY' || fail "retime of exported CSVs did not use their frame at t0"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
ka = [k["t"] for c in a["curves"] for k in c["keys"]]
kb = [k["t"] for c in b["curves"] for k in c["keys"]]
assert all(abs(x - y) < 1e-6 for x, y in zip(ka, kb)), (ka[:4], kb[:4])
PY
# A metadata key with a bad value is an error naming its line.
printf '# frame_at_t0 = three\nt,s\n0,0\n0.1,1\n' >"$TMP/bad_meta.csv"
expect 1 "$CTL" correspond "$TMP/bad_meta.csv" "$FX/new.csv"
expect_err "bad_meta.csv:1: frame_at_t0 = 'three': expected a number"
kill "$pid"
wait "$pid" 2>/dev/null
pid=""
exit 0
