"""test_preview.py: the live match preview (take.start's preview_ref,
subscription "match") through the real daemon. The reference is
fixtures/demo/ref.rtv imported (the offline analysis); the virtual camera
replays new.rtv and the Python client records the new take with
preview_ref, t = 0 at the replay's first frame, once per column ("s",
"s_vy"). While it records, event.match must arrive before take.stop is
sent, each one a pair of the final correspondence (correspond on the same
column, within 2 samples), ahead_s = ref_t - new_t (both takes start at
the first frame), event.match_stopped "ended" last, before event.take
"stopped". Latency: from the new take's impulse (its frame's time on the
camera's clock, playback_start_us + new_t) to the event's arrival; the
median is printed and must stay under 0.6 s (the target, 0.35 s, is
docs/benchmarks.md's figure: a loaded test machine must not fail here).
retimectl record --preview-ref prints the matches as they come. Errors:
an unknown preview_ref is -32001; a column the reference or the new take
lacks, or preview_column without preview_ref, -32602 naming the field.
A looped replay of 20 s with the preview on loses no frame (drops 0, one
sample per frame pair). A preview that fails does not hurt the take: the
camera stalls 3 s at frame 30 (a hole the preview
refuses), event.match_stopped "error" comes while the take records on, and
take.stop saves it whole."""

import os
import statistics
import time

import harness as h
from retimed_client import InvalidParams, NoSuchTake

NEW_FRAMES = 186
TOL = 2
# fixtures/demo's four taps were made and checked at the low-cost analysis
# (ultrafast 320x180, the default then; make demo runs it): at today's
# default (fine 256x144) their correspondence is fragile
# (fixtures/demo/README.md), so these daemons run the low-cost setting.
LOWCOST = ["--set", "analysis.preset=ultrafast", "--set", "analysis.size=320"]


def wait_stop(d, c, w, s, frames, log):
    """Polls the events until the replay's end; returns take.stop's time
    (us) and the take."""
    end_us = s + int(frames / h.FPS * 1e6) + 250000
    while h.now_us() < end_us:
        for e in w.poll_events(0.02):
            log.append((h.now_us(), e))
    stop_us = h.now_us()
    take = c.take_stop()
    for e in w.poll_events(0.5):
        log.append((h.now_us(), e))
    return stop_us, take


def live_take(d, ref, column):
    c = d.client()
    w = d.client()
    w.subscribe(["match", "take"])
    s = d.wait_stream(c)
    started = c.take_start("new", "new " + column, playback_start_us=s,
                           preview_ref=ref["id"], preview_column=column)
    pv = started.get("preview")
    h.check(pv and pv["ref"] == ref["id"] and pv["column"] == column and
            pv["ref_impulses"] == 4, "take.start's preview: %r" % pv)
    log = []
    stop_us, new = wait_stop(d, c, w, s, NEW_FRAMES, log)
    corr = c.correspond(ref["id"], new["id"], column=column)
    pairs = [(p["ref_index"], p["new_index"]) for p in corr["pairs"]]
    methods = [e.method for _, e in log]
    matches = [(t, e.params) for t, e in log if e.method == "event.match"]
    h.check(len(matches) >= 3, "%s: %d event.match (%r)" % (column, len(matches), methods))
    lat = []
    for t, m in matches:
        h.check(t < stop_us, "%s: event.match at %+.3f s after take.stop"
                % (column, (t - stop_us) / 1e6))
        h.check(m["take"] == new["id"] and m["ref"] == ref["id"],
                "event.match names %r" % m)
        h.check(any(abs(m["ref_index"] - a) <= TOL and
                    abs(m["new_index"] - b) <= TOL for a, b in pairs),
                "%s: match %d/%d not in the correspondence's pairs %r"
                % (column, m["ref_index"], m["new_index"], pairs))
        h.check(abs(m["ahead_s"] - (m["ref_t"] - m["new_t"])) < 0.02,
                "ahead_s %r for %r" % (m["ahead_s"], m))
        h.check(0 <= m["confidence"] < 1, "confidence %r" % m)
        lat.append((t - s) / 1e6 - m["new_t"])
    ambiguous = [e.params for _, e in log if e.method == "event.match_ambiguous"]
    resolved = [m for _, m in matches if m.get("resolved")]
    for m in resolved:
        h.check(any((a["new_index"], a["ref_index"]) == (m["new_index"], m["ref_index"]) and
                    a["settled_t"] < m["settled_t"] for a in ambiguous),
                "%s: resolved match %r follows no ambiguous event %r" % (column, m, ambiguous))
    for _, e in log:
        if e.method in ("event.match_unmatched", "event.match_ambiguous"):
            u = e.params
            h.check(u["take"] == new["id"] and
                    not any(u["new_index"] == m["new_index"] and
                            not (e.method == "event.match_ambiguous" and m.get("resolved"))
                            for _, m in matches),
                    "%s %r is also a match" % (e.method, u))
        if e.method == "event.match_ambiguous":
            a = e.params
            h.check(0.25 <= a["tempo_change"] <= 4 and a["delta_e"] > 0,
                    "ambiguous %r" % a)
            print("%s: ambiguous new %d offers ref %d at pace x%.2f; the correspondence: %s"
                  % (column, a["new_index"], a["ref_index"], a["tempo_change"],
                     [p for p in pairs if abs(p[1] - a["new_index"]) <= TOL] or "unpaired"))
    h.check("event.match_stopped" in methods, "no event.match_stopped: %r" % methods)
    i_stop = methods.index("event.match_stopped")
    i_take = [i for i, (_, e) in enumerate(log) if e.method == "event.take" and
              e.params["state"] == "stopped"]
    h.check(i_take and i_stop < i_take[0] and
            all(not m.startswith("event.match") for m in methods[i_stop + 1:]),
            "event order %r" % methods)
    st = log[i_stop][1].params
    h.check(st["reason"] == "ended" and st["matches"] == len(matches) and
            st["unmatched"] == methods.count("event.match_unmatched") and
            st["ambiguous"] == len(ambiguous) - len(resolved),
            "event.match_stopped %r" % st)
    print("%s: %d of %d pairs previewed, %d unmatched, %d ambiguous (%d resolved), "
          "latency median %.3f s, max %.3f s"
          % (column, len(matches), len(pairs), methods.count("event.match_unmatched"),
             len(ambiguous), len(resolved), statistics.median(lat), max(lat)))
    h.check(statistics.median(lat) < 0.6, "latency median %.3f s" % statistics.median(lat))
    c.close()
    w.close()
    return lat


def errors(d, c, ref):
    s = d.wait_stream(c)
    e = h.expect_error(NoSuchTake, c.take_start, "new", "x", playback_start_us=s,
                       preview_ref="20990101-000000-0000")
    h.check(e.data.get("id") == "20990101-000000-0000", "no such take %r" % e.data)
    e = h.expect_error(InvalidParams, c.take_start, "new", "x",
                       preview_ref=ref["id"], preview_column="nope")
    h.check(e.data.get("field") == "preview_column" and
            "s_vy" in e.data.get("expected", ""), "column %r" % e.data)
    e = h.expect_error(InvalidParams, c.take_start, "new", "x",
                       rois=["right"], preview_ref=ref["id"],
                       preview_column="s_vy_left")
    h.check(e.data.get("field") == "preview_column" and
            "new take" in e.data.get("expected", ""), "new take's column %r" % e.data)
    e = h.expect_error(InvalidParams, c.take_start, "new", "x",
                       preview_column="s")
    h.check(e.data.get("field") == "preview_ref", "without ref %r" % e.data)
    e = h.expect_error(InvalidParams, c.take_start, "new", "x",
                       preview_ref=ref["id"], preview_params={"nope": 1})
    h.check(e.data.get("field") == "params.nope", "params %r" % e.data)
    h.check(c.status()["recording"] is None, "a refused take.start recorded")


def with_retimectl(d, ref):
    c = d.client()
    s = d.wait_stream(c)
    dur = NEW_FRAMES / h.FPS + 0.25 - (h.now_us() - s) / 1e6
    out = h.ctl("record", "--role", "new", "--name", "ctl",
                "--playback-start-us", str(s), "--duration", "%.3f" % dur,
                "--preview-ref", ref["id"], sock=d.sock)
    lines = [ln for ln in out.splitlines() if ln.startswith("match ")]
    h.check(len(lines) >= 3, "retimectl record --preview-ref printed %r" % out)
    c.close()


def long_replay(tmp, ref_rtv):
    d = h.Daemon(os.path.join(tmp, "long"), source=os.path.join(h.DEMO, "new.rtv"),
                 loop=1, args=LOWCOST)
    os.makedirs(d.tmp, exist_ok=True)
    d.start()
    c = d.client()
    ref = c.take_import("ref", "reference", path=ref_rtv)
    w = d.client()
    w.subscribe(["match"])
    s = d.wait_stream(c)
    c.take_start("new", "long", preview_ref=ref["id"])
    t0 = time.monotonic()
    n_ev = 0
    while time.monotonic() - t0 < 20:
        n_ev += len(w.poll_events(0.1))
    new = c.take_stop()
    drops = new["drops"]
    frames = new["duration_s"] * h.FPS
    print("long replay: %.1f s, %d samples, %d preview events, drops %r"
          % (new["duration_s"], new["n_samples"], n_ev, drops))
    h.check(all(v == 0 for v in drops.values()), "drops %r" % drops)
    h.check(abs(new["n_samples"] - frames) <= 3, "%d samples for %.1f frames"
            % (new["n_samples"], frames))
    h.check(n_ev >= 1, "no preview event in 20 s")
    del s


def preview_fails(tmp, ref_rtv):
    d = h.Daemon(os.path.join(tmp, "fault"), source=os.path.join(h.DEMO, "new.rtv"),
                 loop=1, env={"RT_VV4L2_SLOW": "30", "RT_VV4L2_SLOW_MS": "3000"},
                 args=LOWCOST)
    os.makedirs(d.tmp, exist_ok=True)
    d.start()
    c = d.client()
    ref = c.take_import("ref", "reference", path=ref_rtv)
    w = d.client()
    w.subscribe(["match", "take"])
    s = d.wait_stream(c)
    c.take_start("new", "fault", playback_start_us=s, preview_ref=ref["id"])
    log = []
    # The replay loops: the take goes on for 2 s after the stall.
    stop_us, new = wait_stop(d, c, w, s, int(5.5 * h.FPS), log)
    stopped = [(t, e.params) for t, e in log if e.method == "event.match_stopped"]
    h.check(len(stopped) == 1 and stopped[0][1]["reason"] == "error" and
            stopped[0][1].get("message") and stopped[0][0] < stop_us,
            "event.match_stopped %r" % stopped)
    methods = [e.method for _, e in log if e.method.startswith("event.match")]
    h.check(methods[-1] == "event.match_stopped" and
            stopped[0][1]["matches"] == methods.count("event.match") and
            stopped[0][1]["ambiguous"] == methods.count("event.match_ambiguous") -
            sum(1 for _, e in log if e.method == "event.match" and e.params.get("resolved")),
            "what the preview had seen comes before its stop: %r %r" % (methods, stopped))
    at = stopped[0][1]["t"]
    h.check(new["state"] == "saved" and not new["interrupted"] and
            new["duration_s"] > at + 1, "the take after the preview failed at %.3f s: %r"
            % (at, new))
    with open(d.log) as f:
        lines = [ln for ln in f if "match preview refused" in ln]
    h.check(len(lines) == 1, "logged %d times" % len(lines))
    print("preview failure at %.3f s: %s; the take went on to %.2f s, %d samples"
          % (at, stopped[0][1]["message"], new["duration_s"], new["n_samples"]))
    d.stop()


def main(tmp):
    ref_rtv = os.path.join(h.DEMO, "ref.rtv")
    d = h.Daemon(tmp, source=os.path.join(h.DEMO, "new.rtv"),
                 args=LOWCOST).start()
    c = d.client()
    h.check(c.has_capability("take.preview") and
            c.has_capability("events.match"), "capabilities %r" % c.capabilities)
    ref = c.take_import("ref", "reference", path=ref_rtv)
    errors(d, c, ref)
    lat = []
    for column in ("s", "s_vy"):
        lat += live_take(d, ref, column)
        d.stop()
        d.start()
        c = d.client()
    with_retimectl(d, ref)
    print("latency over both takes: median %.3f s (%d matches)"
          % (statistics.median(lat), len(lat)))
    d.stop()
    preview_fails(tmp, ref_rtv)
    long_replay(tmp, ref_rtv)


if __name__ == "__main__":
    h.run(main)
