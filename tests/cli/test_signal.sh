#!/bin/sh
# test_signal.sh: "retimectl signal" on the real clips ($RT_SHARED/data/
# videos), its CSV (header, rows, values), ROIs, sizes, presets, frame
# ranges, and videos given to correspond, retime and plot in place of
# signal files (by name and by content); usage and input errors. Run from
# the repository root with RT_BUILD and RT_SHARED set; missing data fails.
. "$(dirname "$0")/lib.sh"

VIDEOS="$RT_SHARED/data/videos"
for c in plat poing; do
	[ -r "$VIDEOS/$c.mp4" ] || fail "missing test data $VIDEOS/$c.mp4 (set RT_SHARED)"
done
FAST="--preset ultrafast --size 160"

# check_csv FILE ROWS HEADER: the header line and row count, every value a
# finite number, t increasing, s equal to s_mag, gap 0 or 1.
check_csv() {
	python3 - "$@" <<'EOF' || fail "bad signal CSV $1"
import math, sys
path, rows, header = sys.argv[1], int(sys.argv[2]), sys.argv[3]
lines = [l.rstrip("\n") for l in open(path) if not l.startswith("#")]
assert lines[0] == header, "header %r" % lines[0]
cols = header.split(",")
data = [[float(x) for x in l.split(",")] for l in lines[1:]]
assert len(data) == rows, "%d rows" % len(data)
t = [r[0] for r in data]
assert all(b > a for a, b in zip(t, t[1:])), "t not increasing"
for r in data:
    assert len(r) == len(cols) and all(math.isfinite(x) for x in r)
    assert r[cols.index("s")] == r[cols.index("s_mag")]
    assert r[-1] in (0.0, 1.0)
assert max(abs(r[1]) for r in data) > 0, "all zero"
EOF
}

# The default setting, the default ROIs: 109 frames, 108 pairs.
expect 0 "$CTL" signal "$VIDEOS/plat.mp4" -o "$TMP/plat.csv"
expect_out "wrote $TMP/plat.csv: 108 samples of 10 signals from 109 frames"
check_csv "$TMP/plat.csv" 108 \
	t,s,s_mag,s_vy,s_vx,s_mag_left,s_vy_left,s_vx_left,s_mag_right,s_vy_right,s_vx_right,gap
grep -q '^# flow: DIS fine at 256x144, from 1280x720' "$TMP/plat.csv" ||
	fail "plat.csv lacks the setting comment"
ls "$TMP" | grep -q 'tmp' && fail "a temporary file was left behind"

# Named ROIs replace the halves; size, preset, frame range; standard output.
expect 0 "$CTL" signal "$VIDEOS/poing.mp4" --roi hand=0.2,0.1,0.5,0.6 \
	--roi top=0,0,1,0.5 --size 160x90 --preset ultrafast --frames 10:40 -o -
cp "$TMP/out" "$TMP/poing.csv"
check_csv "$TMP/poing.csv" 30 \
	t,s,s_mag,s_vy,s_vx,s_mag_hand,s_vy_hand,s_vx_hand,s_mag_top,s_vy_top,s_vx_top,gap
grep -q '^# flow: DIS ultrafast at 160x90.*(--frames 10:40)' "$TMP/poing.csv" ||
	fail "poing.csv lacks the setting comment"
grep -q '^# rois: full=0,0,1,1 hand=0.2,0.1,0.5,0.6 top=0,0,1,0.5$' "$TMP/poing.csv" ||
	fail "poing.csv lacks the ROI comment"

# A video where a signal file goes: the same signal as its CSV, sample for
# sample (DTW cost 0), for the default column and a chosen one.
expect 0 "$CTL" correspond "$TMP/plat.csv" "$VIDEOS/plat.mp4" --json
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["dtw_cost"] == 0 and d["n_ref"] == d["n_new"] == 108, d' \
	"$TMP/out" || fail "the CSV and the video disagree"
# A 30-frame stretch may hold no impulse (correspond then refuses, as it
# must): this checks the signals, so any detour counts as a peak here.
expect 0 "$CTL" correspond "$VIDEOS/poing.mp4" "$TMP/poing.csv" $FAST \
	--roi hand=0.2,0.1,0.5,0.6 --roi top=0,0,1,0.5 --frames 10:40 \
	--column s_vy_hand --param delta_e_min=0 --param area_max_pct=100 --json
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["dtw_cost"] == 0, d' \
	"$TMP/out" || fail "s_vy_hand of the CSV and the video disagree"

# Two videos, told apart from CSVs by content when the name says nothing.
cp "$VIDEOS/poing.mp4" "$TMP/poing_clip"
cp "$TMP/plat.csv" "$TMP/plat_signal"
expect 0 "$CTL" correspond "$VIDEOS/plat.mp4" "$TMP/poing_clip" $FAST
expect_out "matched impulse"
expect 0 "$CTL" correspond "$TMP/plat_signal" "$VIDEOS/plat.mp4" --json
python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["dtw_cost"] == 0' \
	"$TMP/out" || fail "a CSV without .csv was not read as one"

# retime and plot take videos too.
s=bouncing_ball_retiming
# (plat_signal is plat.csv: the default setting, so the video's too.)
expect 0 "$CTL" retime --ref "$VIDEOS/plat.mp4" --new "$TMP/plat_signal" \
	--curves "$PAIRS/$s/curves.json" -o "$TMP/retimed.json" -q
python3 - "$PAIRS/$s/curves.json" "$TMP/retimed.json" <<'PY' || fail "retime of a video against itself moved keys"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert b["matches"], "no match"
for ca, cb in zip(a["curves"], b["curves"]):
    for ka, kb in zip(ca["keys"], cb["keys"]):
        assert abs(ka["t"] - kb["t"]) < 1e-9, (ka["t"], kb["t"])
PY
# Two takes with no gesture (a still room): no impulse matched, so nothing
# is retimed and nothing written (a silent warp squeezed whole shots).
python3 -c 'import math
print("t,s")
for i in range(240): print("%.6f,%.6f" % (i / 60, 0.01 * math.sin(0.3 * i)))' >"$TMP/still.csv"
expect 1 "$CTL" retime --ref "$TMP/still.csv" --new "$TMP/still.csv" \
	--curves "$PAIRS/$s/curves.json" -o "$TMP/none.json" -q
expect_err "no impulse of"
[ ! -e "$TMP/none.json" ] || fail "a refused retime wrote its output"
expect 0 "$CTL" plot "$VIDEOS/plat.mp4" "$TMP/plat.csv" $FAST --column s_mag_right \
	-o "$TMP/p.png"
[ "$(head -c 4 "$TMP/p.png" | od -An -c | tr -d ' \n')" = '211PNG' ] ||
	fail "p.png is not a PNG"

# Usage errors: exit 2, before any work.
expect 2 "$CTL" signal "$VIDEOS/plat.mp4" --roi hand=0.6,0,0.5,1 -o "$TMP/x.csv"
expect_err "--roi: 'hand=0.6,0,0.5,1' is not valid"
expect 2 "$CTL" signal "$VIDEOS/plat.mp4" --roi full=0,0,1,1 -o "$TMP/x.csv"
expect 2 "$CTL" signal "$VIDEOS/plat.mp4" --roi a=0,0,1,1 --roi a=0,0,0.5,1 -o "$TMP/x.csv"
expect_err "'a' is given twice"
expect 2 "$CTL" signal "$VIDEOS/plat.mp4" --size 320y180 -o "$TMP/x.csv"
expect_err "--size: '320y180' is not valid"
expect 2 "$CTL" signal "$VIDEOS/plat.mp4" --preset slow -o "$TMP/x.csv"
expect_err "--preset: 'slow' is not a preset"
expect 2 "$CTL" signal "$VIDEOS/plat.mp4" --frames 9:3 -o "$TMP/x.csv"
expect_err "--frames: '9:3' is not valid"
expect 2 "$CTL" signal "$VIDEOS/plat.mp4"
expect_err "expected an output file"
expect 2 "$CTL" signal -o "$TMP/x.csv"
expect_err "expected a video file"
expect 2 "$CTL" signal "$VIDEOS/plat.mp4" "$VIDEOS/poing.mp4" -o "$TMP/x.csv"
expect 2 "$CTL" signal "$VIDEOS/plat.mp4" --column s -o "$TMP/x.csv"
expect_err "unknown option '--column'"

# Input errors: exit 1, no output file.
expect 1 "$CTL" signal "$TMP/nonexistent.mp4" -o "$TMP/x.csv"
expect_err "nonexistent.mp4: No such file or directory"
expect 1 "$CTL" signal "$VIDEOS/plat.signals.csv" -o "$TMP/x.csv"
expect_err "not a video OpenCV can read"
expect 1 "$CTL" signal "$VIDEOS/plat.mp4" --size 2000 -o "$TMP/x.csv"
expect_err "cannot analyse it with these options"
expect 1 "$CTL" signal "$VIDEOS/plat.mp4" $FAST --frames 0:1 -o "$TMP/x.csv"
expect_err "too few frames in --frames"
expect 1 "$CTL" signal "$VIDEOS/plat.mp4" $FAST --frames 0:5 -o "$TMP/no/such/dir.csv"
expect_err "cannot write"
[ -e "$TMP/x.csv" ] && fail "an output file was written on error"
expect 1 "$CTL" correspond "$VIDEOS/plat.mp4" "$TMP/plat.csv" $FAST --frames 0:20 \
	--column nope
expect_err "plat.mp4: no signal 'nope' (choose one with --column NAME); the video gives 's', 's_mag'"
exit 0
