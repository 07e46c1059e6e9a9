#!/bin/sh
# demo.sh: the embedded default (`make demo`, the README's first command).
# Starts retimed on a private socket and state directory with the virtual
# V4L2 camera (build/libvv4l2.so) replaying a recorded reference gesture
# take, records it through the protocol as a DCC client would (retimectl
# record, t = 0 at the replay's first frame), restarts the daemon replaying
# the new take and records that, then asks the daemon to match the two and
# retime the bundled bouncing-ball animation: prints the matched impulses
# and where the keys moved, writes the retimed curves and the plot, and
# stops the daemon. About 15 s after the build.
# Env: RT_BUILD (build dir), RT_DEMO_OUT (output dir, default $RT_BUILD/demo).
set -eu
build=${RT_BUILD:-build}
out=${RT_DEMO_OUT:-$build/demo}
fx=fixtures/bouncing_ball_retiming
make=${MAKE:-make}
fps=59.94005994005994

say() { printf '\n== %s\n' "$*"; }
die() { echo "demo: $*" >&2; exit 1; }

# `make demo` installed the packages and built everything; run alone, the
# script builds what is missing.
for f in retimed retimectl libvv4l2.so; do
	[ -e "$build/$f" ] || $make --no-print-directory all || die "build failed"
done
command -v python3 >/dev/null || die "python3 is needed (scripts/install-deps.sh)"

# The recorded gesture takes: bundled, or rendered again by gen-video with
# the parameters their .json files record.
demo=fixtures/demo
if [ ! -f "$demo/ref.rtv" ] || [ ! -f "$demo/new.rtv" ]; then
	echo "demo: fixtures/demo/*.rtv missing: rendering them with gen-video"
	$make --no-print-directory "$build/tests/gen-video" || die "no gen-video"
	demo=$build/demo-fixtures
	mkdir -p "$demo"
	"$build/tests/gen-video" --seed 5 --scene-seed 5 --fps 59.94 \
		--seconds 2.903 -o "$demo/ref.rtv" \
		--impulses "0.250250:tap,1.084417:tap,2.102100:tap,2.519183:tap"
	"$build/tests/gen-video" --seed 6 --scene-seed 5 --fps 59.94 \
		--seconds 3.103 -o "$demo/new.rtv" \
		--impulses "0.250250:tap,1.034367:tap,1.434767:tap,2.669333:tap"
fi
frames() {
	python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["frames"])' "$1"
}

mkdir -p "$out"
run=$(mktemp -d "${TMPDIR:-/tmp}/retimed-demo.XXXXXX")
sock=$run/retimed.sock
state=$run/state
pid=""
cleanup() {
	[ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null
	rm -rf "$run"
}
trap cleanup EXIT INT TERM
ctl() { RETIMED_SOCKET=$sock "$build/retimectl" "$@"; }

# start_daemon TAKE.rtv: retimed with the virtual camera replaying it once.
# The demo's takes (four identical taps, fragile for the correspondence:
# fixtures/demo/README.md) were made and checked at the analysis then
# default, ultrafast 320x180; at today's default (fine 256x144) the first
# reference tap is matched to the wrong new one in 4 runs of 5
# (2026-12-24), so the demo runs the named low-cost setting.
start_daemon() {
	LD_PRELOAD=$(cd "$build" && pwd)/libvv4l2.so RT_VV4L2_SOURCE=$1 \
	RT_VV4L2_LOOP=0 RT_LOG_LEVEL=warning \
		"$build/retimed" --config /dev/null -s "$state" -S "$sock" \
		--set analysis.preset=ultrafast --set analysis.size=320 \
		2>>"$run/retimed.log" &
	pid=$!
	i=0
	until ctl status >/dev/null 2>&1; do
		i=$((i + 1))
		[ $i -lt 100 ] || { cat "$run/retimed.log" >&2; die "retimed did not start"; }
		kill -0 "$pid" 2>/dev/null || { cat "$run/retimed.log" >&2; die "retimed exited"; }
		sleep 0.1
	done
}

stop_daemon() {
	kill "$pid"
	wait "$pid" || die "retimed did not stop cleanly"
	pid=""
}

# record ROLE TAKE.rtv: one pass of the replay, t = 0 at its first frame
# (the camera's stream start), animation frame 3 at t = 0 as in the scene.
record() {
	start_daemon "$2"
	start=""
	for _ in $(seq 50); do
		start=$(ctl status --json | python3 -c 'import json,sys
v = json.load(sys.stdin)["camera"].get("stream_start_us"); print(v or "")')
		[ -n "$start" ] && break
		sleep 0.05
	done
	[ -n "$start" ] || die "the virtual camera did not stream"
	n=$(frames "${2%.rtv}.json")
	# Until the replay's last frame; samples since t = 0 that came
	# before the take started are in the daemon's recent history.
	dur=$(python3 -c 'import sys, time
s, n, fps = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
now = time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000
print("%.3f" % max(0.1, n / fps + 0.25 - (now - s) / 1e6))' "$start" "$n" "$fps")
	ctl record --role "$1" --name "demo $1" --playback-start-us "$start" \
		--duration "$dur" --frame-at-t0 3 --scene-fps "$fps" --json \
		>"$run/$1.json" || die "recording the $1 take failed"
	python3 -c 'import json,sys; t = json.load(open(sys.argv[1]))
t = t.get("take", t)
print("recorded %s take %s: %d samples, %.2f s" % (t["role"], t["id"], t["n_samples"], t["duration_s"]))' "$run/$1.json"
	id=$(python3 -c 'import json,sys; t = json.load(open(sys.argv[1])); print(t.get("take", t)["id"])' "$run/$1.json")
	eval "${1}_id=\$id"
}

say "recording the reference take (virtual camera replaying $demo/ref.rtv)"
record reference "$demo/ref.rtv"
stop_daemon
say "recording the new take (the daemon restarted: the reference take is kept)"
record new "$demo/new.rtv"

# The gesture's vertical motion drives the ball (as the authors' feature,
# the derivative of velocity Y): column s_vy.
say "matched impulses (retimectl correspond, computed by the daemon)"
ctl correspond "$reference_id" "$new_id" --column s_vy
say "retimed animation (retimectl retime $fx/curves.json, by the daemon)"
ctl retime --ref "$reference_id" --new "$new_id" --column s_vy \
	--curves "$fx/curves.json" -o "$out/retimed.json"
say "where the keys moved (frame before -> after)"
python3 -c 'import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for ca, cb in zip(a["curves"], b["curves"]):
    ka, kb = [k["t"] for k in ca["keys"]], [k["t"] for k in cb["keys"]]
    if len(ka) == len(kb):
        moves = " ".join("%g->%.4g" % (x, y) for x, y in zip(ka, kb))
    else:
        moves = "%d keys -> %d (edited): %s" % (len(ka), len(kb),
                                               " ".join("%.4g" % y for y in kb))
    print("%s: %s" % (ca.get("name"), moves))' "$fx/curves.json" "$out/retimed.json"
# Keys before the first match and after the last follow the neighbouring
# interval's rate (method.md 6.2), never the path's end points: checked.
python3 -c 'import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
w = [(p["ref_frame"], p["new_frame"]) for p in b["warp"]]
if len(w) < 2:
    sys.exit("demo: fewer than two matches")
def rate(i, j):
    return (w[j][1] - w[i][1]) / (w[j][0] - w[i][0])
outside = 0
for ca, cb in zip(a["curves"], b["curves"]):
    if len(ca["keys"]) != len(cb["keys"]):
        continue
    for ka, kb in zip(ca["keys"], cb["keys"]):
        t = ka["t"]
        if w[0][0] <= t <= w[-1][0]:
            continue
        i, j = (0, 1) if t < w[0][0] else (-2, -1)
        k = 0 if t < w[0][0] else -1
        want = w[k][1] + (t - w[k][0]) * rate(i, j)
        if abs(kb["t"] - want) > 1e-6:
            sys.exit("demo: key %g moved to %g, not %g (the rate of the "
                     "neighbouring interval)" % (t, kb["t"], want))
        outside += 1
print("%d keys outside the matches (frames %.4g-%.4g) moved at the "
      "neighbouring interval'"'"'s rate" % (outside, w[0][0], w[-1][0]))' \
	"$fx/curves.json" "$out/retimed.json" || die "keys outside the matches moved wrongly"
ctl export "$reference_id" -o "$out/ref.csv"
ctl export "$new_id" -o "$out/new.csv"
"$build/retimectl" plot "$out/ref.csv" "$out/new.csv" --column s_vy \
	--curves "$fx/curves.json" --ref-frame-at-t0 3 --new-frame-at-t0 3 \
	-o "$out/plot.png"
stop_daemon
echo
echo "wrote $out/retimed.json, $out/plot.png and the takes' signals $out/ref.csv, $out/new.csv"
