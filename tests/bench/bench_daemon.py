"""bench_daemon.py: the daemon-side figures of `make bench` (issue 5),
appended to docs/benchmarks.md after the core benchmark has written it.

1. Frame-to-sample latency: the live pipeline (capture thread -> ring ->
   analysis) over a real-time replay of 720p MJPEG through the virtual
   V4L2 device: build/tests/bench-capture-latency, its p50/p99/max, drops
   and CPU per frame.
2. End-to-end retime requests: the real daemon (no camera) on a Unix
   socket, the authors' signal pairs of $RT_SHARED/data/pairs imported as
   takes; each request timed at the client from the request line sent to
   the reply parsed, cold (fresh takes, so no cached correspondence) and
   cached (the same request again), beside the authors' Python time for
   the correspondence (`authors_seconds_for_correspondence` in
   expected.json). A scene without curves.json times `correspond` instead.
3. Big replies: a 1-hour take (216 000 samples, 10 columns) imported, its
   take.get with signals and take.export timed at the client, while another
   process sends status every 5 ms and times each round trip: the main loop
   keeps serving while the storage thread builds the reply
   (daemon/methods_read.c).
4. The live match preview (take.start's preview_ref): fixtures/demo's
   ref.rtv replayed in a loop and recorded as a long reference take, then
   new.rtv in a loop recorded against it with the preview on: the latency
   from each matched new-take impulse (its frame's time on the virtual
   camera's clock: playback_start_us, the stream's first frame, plus
   new_t) to its event.match arriving at the client; the take's drops
   (ring, capture, loop, frames) and samples per frame pair; how many of
   the matches are pairs of the final correspondence.

Usage: python3 tests/bench/bench_daemon.py [--out FILE.md] [--seconds S]
[--only preview [--preview-seconds S]] (run from the repo root; RT_BUILD,
RT_SHARED as for the tests; --preview-seconds: the previewed take's
length, the reference's staying 60 s)."""

import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.getcwd(), "tests", "integration"))
import harness as h  # noqa: E402

SHARED = os.environ.get("RT_SHARED", os.path.join("..", "shared"))
PAIRS = os.path.join(SHARED, "data", "pairs")
REPEATS = 5


def machine():
    model = "unknown CPU"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return "%s, %d cores online, Linux %s" % (model, os.cpu_count(),
                                                platform.release())


def latency_section(seconds):
    exe = os.path.join(h.BUILD, "tests", "bench-capture-latency")
    cmd = [exe, "--vv4l2", h.VV4L2, "--seconds", str(seconds)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    line = next((ln for ln in p.stdout.splitlines() + p.stderr.splitlines()
                 if ln.startswith("latency:")), None)
    if line is None:
        raise SystemExit("bench_daemon: %s gave no figures:\n%s%s" %
                         (exe, p.stdout, p.stderr))
    num = lambda k: re.search(k + r" ([\d.]+)", line).group(1)  # noqa: E731
    rows = [("frames", num("real time:")), ("latency p50, ms", num("p50")),
            ("latency p99, ms", num("p99")), ("latency max, ms", num("max")),
            ("ring drops", num("ring drops")),
            ("capture drops", num("capture drops")),
            ("analysis CPU per frame, ms", num("analysis thread")),
            ("process CPU per frame, ms", num("process"))]
    out = ["## Frame to sample latency (live pipeline)", "",
           "`%s --vv4l2 %s --seconds %s`: 1280x720 MJPEG at 60 fps "
           "replayed in real time through the virtual V4L2 device, default "
           "analysis (%s). Latency: from the frame's driver timestamp to its "
           "sample leaving the analysis thread." %
           (os.path.relpath(exe), os.path.relpath(h.VV4L2), seconds,
            "DIS fine, 256x144, three ROIs"), "",
           "| figure | value |", "|---|---|"]
    out += ["| %s | %s |" % r for r in rows]
    out += ["", "Raw: `%s`" % line.strip(), ""]
    return out


def frame_at_t0(path):
    with open(path) as f:
        m = re.search(r"t = \(frame - (\d+)\)", f.readline())
    return int(m.group(1)) if m else None


def timed(fn, *args, **kw):
    t0 = time.perf_counter()
    fn(*args, **kw)
    return (time.perf_counter() - t0) * 1e3


def import_pair(c, scene):
    ids = []
    for role, name in (("reference", "ref.csv"), ("new", "new.csv")):
        path = os.path.join(PAIRS, scene, name)
        with open(path) as f:
            ids.append(c.take_import(scene + "/" + name, role, csv=f.read(),
                                     frame_at_t0=frame_at_t0(path))["id"])
    return ids


def bench_scene(c, scene):
    with open(os.path.join(PAIRS, scene, "expected.json")) as f:
        authors = json.load(f)["runs"][0].get(
            "authors_seconds_for_correspondence")
    curves_path = os.path.join(PAIRS, scene, "curves.json")
    curves = None
    if os.path.exists(curves_path):
        with open(curves_path) as f:
            curves = json.load(f)
    call = (lambda a, b: c.retime(a, b, curves)) if curves else \
        (lambda a, b: c.correspond(a, b))
    cold, cached = [], []
    for _ in range(REPEATS):
        ids = import_pair(c, scene)
        cold.append(timed(call, *ids))
        cached.append(timed(call, *ids))
        for i in ids:
            c.take_delete(i)
    n = sum(1 for _ in open(os.path.join(PAIRS, scene, "ref.csv")))
    return (scene, "retime" if curves else "correspond", n,
            statistics.median(cold), max(cold), statistics.median(cached),
            authors)


def e2e_section(tmp):
    d = h.Daemon(tmp).start()
    c = d.client(timeout=120)
    rows = [bench_scene(c, s) for s in sorted(os.listdir(PAIRS))
            if os.path.exists(os.path.join(PAIRS, s, "ref.csv"))]
    c.close()
    d.stop()
    out = ["## Retime requests on the daemon, the real pairs", "",
           "`python3 tests/bench/bench_daemon.py`: `build/retimed -d none` on "
           "a Unix socket, the Python client; the pair's ref.csv/new.csv "
           "imported as takes (`take.import`, inline CSV), then the request "
           "(`retime` with the scene's curves.json, or `correspond` where "
           "the scene has none) timed at the client, %d times on fresh "
           "takes (cold: no cached correspondence) and once more on the same "
           "takes each time (cached). The authors' time is their Python "
           "correspondence alone, from expected.json (their machine)." %
           REPEATS, "",
           "| scene | request | ref rows | cold median ms | cold max ms | "
           "cached median ms | authors' s | authors / cold |",
           "|---|---|---|---|---|---|---|---|"]
    for s, kind, n, med, mx, cac, auth in rows:
        ratio = "%.0fx" % (auth * 1e3 / med) if auth else "-"
        out.append("| %s | %s | %d | %.1f | %.1f | %.2f | %s | %s |" %
                   (s, kind, n - 2, med, mx, cac,
                    "%.1f" % auth if auth else "-", ratio))
    return out + [""]


PINGER = """
import json, signal, sys, time
sys.path.insert(0, 'client/python')
import retimed_client as rc
stop = []
signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
c = rc.Client(path=sys.argv[1])
lat = []
while not stop:
    t0 = time.monotonic()
    c.status()
    lat.append(time.monotonic() - t0)
    time.sleep(0.005)
print(json.dumps(lat))
"""


def big_take_csv(path, n, cols):
    """A take of n samples at 60 Hz: deterministic noise in every column."""
    x = 12345
    with open(path, "w") as f:
        f.write("t," + ",".join(cols) + "\n")
        for i in range(n):
            vals = []
            for _ in cols:
                x = (x * 1103515245 + 12345) % 2147483648
                vals.append("%.5f" % (x / 1073741824.0 - 1.0))
            f.write("%.6f,%s\n" % (i / 60.0, ",".join(vals)))


def big_reply_section(tmp):
    n = 216000
    cols = ["s"] + ["s_%s%s" % (c, r) for r in ("", "_left", "_right")
                    for c in ("mag", "vy", "vx")]
    path = os.path.join(tmp, "hour.csv")
    big_take_csv(path, n, cols)
    d = h.Daemon(os.path.join(tmp, "big"))
    os.makedirs(d.tmp)
    d.start()
    c = d.client(timeout=600)
    tid = c.take_import("hour", "reference", path=path, timeout=600)["id"]
    rounds = 3
    ping = subprocess.Popen([sys.executable, "-c", PINGER, d.sock],
                            stdout=subprocess.PIPE, text=True)
    time.sleep(0.5)
    get_s, exp_s, size = [], [], [0, 0]
    for _ in range(rounds):
        t0 = time.perf_counter()
        r = c.call("take.get", {"id": tid, "signals": True}, timeout=600)
        get_s.append(time.perf_counter() - t0)
        size[0] = len(json.dumps(r))
        t0 = time.perf_counter()
        r = c.call("take.export", {"id": tid}, timeout=600)
        exp_s.append(time.perf_counter() - t0)
        size[1] = len(r["csv"])
    ping.terminate()
    lat = ping.communicate()[0]
    c.close()
    d.stop()
    lat = sorted(json.loads(lat) if lat.strip() else [])
    pct = lambda q: 1e3 * lat[min(len(lat) - 1, int(q * len(lat)))]  # noqa
    return ["## Big replies off the main loop", "",
            "`python3 tests/bench/bench_daemon.py`: `build/retimed -d none`, "
            "a 1-hour take (%d samples x %d columns, imported from CSV); %d "
            "rounds of take.get with signals (%.1f MB of JSON) and take.export "
            "(%.1f MB of CSV) on one connection, timed at the client "
            "(request sent to reply parsed), while a second process calls "
            "status every 5 ms on its own connection." %
            (n, len(cols), rounds, size[0] / 1e6, size[1] / 1e6), "",
            "| figure | value |", "|---|---|",
            "| take.get with signals, median s | %.2f |" %
            statistics.median(get_s),
            "| take.export, median s | %.2f |" % statistics.median(exp_s),
            "| status round trips during them | %d |" % len(lat),
            "| status p50 / p99 / max, ms | %.1f / %.1f / %.1f |" %
            (pct(0.5), pct(0.99), 1e3 * lat[-1]), ""]


def cpu_s(pid):
    """User + system CPU seconds of a process (/proc/PID/stat)."""
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def loop_take(tmp, name, rtv, seconds, **kw):
    """A take of seconds of rtv replayed in a loop, t = 0 at the stream's
    first frame; returns (daemon, client, t0_us, the take, the events
    received as (arrival us, event)); the take also gets "cpu_s", the
    daemon's CPU seconds while it recorded."""
    # One directory: the new take's daemon lists the reference.
    d = h.Daemon(os.path.join(tmp, "preview"), source=rtv, loop=1, name=name)
    os.makedirs(d.tmp, exist_ok=True)
    d.start()
    c = d.client(timeout=120)
    w = d.client(timeout=120)
    w.subscribe(["match"])
    s = d.wait_stream(c)
    cpu0 = cpu_s(d.proc.pid)
    c.take_start(kw.pop("role"), name, playback_start_us=s, **kw)
    log = []
    end = s + int(seconds * 1e6)
    while h.now_us() < end:
        for e in w.poll_events(0.02):
            log.append((h.now_us(), e))
    take = dict(c.take_stop(), cpu_s=cpu_s(d.proc.pid) - cpu0)
    for e in w.poll_events(0.5):
        log.append((h.now_us(), e))
    w.close()
    return d, c, s, take, log


def preview_section(tmp, seconds=60, new_seconds=None):
    ref_d, c, _, ref, _ = loop_take(tmp, "pref", os.path.join(h.DEMO, "ref.rtv"),
                                    seconds, role="reference")
    c.close()
    ref_d.stop()
    d, c, s, new, log = loop_take(tmp, "pnew", os.path.join(h.DEMO, "new.rtv"),
                                  new_seconds or seconds, role="new",
                                  preview_ref=ref["id"])
    matches = [(t, e.params) for t, e in log if e.method == "event.match"]
    unmatched = sum(1 for _, e in log if e.method == "event.match_unmatched")
    ambiguous = sum(1 for _, e in log if e.method == "event.match_ambiguous")
    resolved = sum(1 for _, m in matches if m.get("resolved"))
    lat = sorted((t - s) / 1e6 - m["new_t"] for t, m in matches)
    corr = c.correspond(ref["id"], new["id"], timeout=600)
    # New-take indices only: with edits (a segment repeated or removed)
    # the correspondence's reference side is on the edited timeline.
    pairs = [p["new_index"] for p in corr["pairs"]]
    agree = sum(1 for _, m in matches if any(abs(m["new_index"] - b) <= 2 for b in pairs))
    edits = sum(1 for u in corr.get("unmatched") or [] if u.get("action"))
    c.close()
    d.stop()
    drops = new["drops"]
    nan = float("nan")
    pct = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))] if lat else nan  # noqa
    return ["## Live match preview through the daemon", "",
            "`python3 tests/bench/bench_daemon.py --only preview%s`: fixtures/demo's "
            "ref.rtv replayed in a loop by the virtual V4L2 device and recorded "
            "as a %.0f s reference take, then new.rtv in a loop recorded for "
            "%.0f s with `preview_ref` (column `s`, default params). Latency: "
            "from a matched impulse of the new take (its frame on the camera's "
            "clock: `playback_start_us` = the stream's first frame, plus "
            "`new_t`) to its `event.match` read by a subscribed Python client; "
            "the suppression window (`suppress_s`, 0.25 s) is most of it. "
            "*agree*: matched new-take impulses that the final correspondence "
            "pairs too (within 2 samples; new-take side only, since its "
            "edits move the reference side)."
            % (" --preview-seconds %.0f" % new_seconds if new_seconds else "",
               ref["duration_s"], new["duration_s"]), "",
            "| figure | value |", "|---|---|",
            "| event.match | %d (%d unmatched, %d ambiguous, %d of them resolved as matches) |"
            % (len(matches), unmatched, ambiguous, resolved),
            "| latency median, s (target <= 0.35) | **%.3f** |"
            % (statistics.median(lat) if lat else nan),
            "| latency p90 / max, s | %.3f / %.3f |" % (pct(0.9), lat[-1] if lat else nan),
            "| agree with the correspondence | %d of %d (it has %d pairs, %d edits) |"
            % (agree, len(matches), len(pairs), edits),
            "| new take: samples / frame pairs | %d / %.0f |"
            % (new["n_samples"], new["duration_s"] * h.FPS),
            "| drops: ring, capture, loop, frames | %d, %d, %d, %d |"
            % (drops["ring"], drops["capture"], drops["loop"], drops["frames"]),
            "| daemon CPU per sample, ms: the reference take / the previewed take "
            "(whole process: capture and analysis threads too) | %.3f / %.3f |"
            % (1e3 * ref["cpu_s"] / ref["n_samples"], 1e3 * new["cpu_s"] / new["n_samples"]), ""] + (
        ["The previewed take outlasts its reference: past the reference's end "
         "its gestures have no counterpart (the unmatched events, the "
         "correspondence's edits). This run is for the load: drops, latency, "
         "CPU per sample.", ""] if new["duration_s"] > ref["duration_s"] + 1 else [])


def main():
    out_path, seconds, only, new_seconds = None, 20, None, None
    args = sys.argv[1:]
    while args:
        a = args.pop(0)
        if a == "--out" and args:
            out_path = args.pop(0)
        elif a == "--seconds" and args:
            seconds = float(args.pop(0))
        elif a == "--only" and args and args[0] == "preview":
            only = args.pop(0)
        elif a == "--preview-seconds" and args:
            new_seconds = float(args.pop(0))
        else:
            raise SystemExit(__doc__)
    tmp = tempfile.mkdtemp(prefix="rt-bench-")
    made_by = ("`make bench-preview-long`" if only == "preview" and new_seconds
               else "`make bench`")
    lines = ["", "# Daemon benchmarks", "",
             "Written by `python3 tests/bench/bench_daemon.py` (%s) "
             "on %s. Machine: %s. The machine is shared: read ratios within "
             "one run." % (made_by,
                           time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                           machine()), ""]
    if only == "preview":
        lines = lines[1:] + preview_section(tmp, new_seconds=new_seconds)
    else:
        lines += latency_section(seconds)
        lines += e2e_section(tmp)
        lines += big_reply_section(tmp)
        lines += preview_section(tmp)
    subprocess.run(["rm", "-rf", tmp])
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if out_path:
        with open(out_path, "a") as f:
            f.write(text)


if __name__ == "__main__":
    main()
