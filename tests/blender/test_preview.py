"""Acceptance test: the live match preview in the add-on, against the real
daemon whose camera (the virtual V4L2 device) replays a generated new take.

    blender -b --factory-startup --python tests/blender/test_preview.py -- \
        --build build --fixtures fixtures/demo

The takes are fixtures/demo's ref/new.rtv (four taps, the new take at
another tempo) with their .json truth: the pair on which the preview
matches the 4 gestures live, the third ambiguous (a 2.4x pace change)
until the fourth settles it (tests/integration/test_preview.py).
gen_pairs' tap/snap/open pair of test_live.py is not used: on it the
preview settles 1 wrong match today (ref 0.21 s to new 0.84 s, column s;
none on s_vy), which would test core/preview.c, not the add-on. The
reference is imported (take.import of ref.rtv: the offline analysis), the
new take recorded through the add-on's Record New Timing with "Live match
preview" on (the default). Checked before the Stop: event.match arrived,
each one a timeline marker rtpN at its new impulse's frame (frame_at_t0 +
new_t * fps), within 3 frames of the fixture's truth; the Record panel's
preview box says "N of 4 gestures matched". After the Stop: the preview's
markers are gone and the whole takes' correspondence replaces the count,
its pairs including every previewed one. An event.match_ambiguous (fed
to the add-on's Preview as the daemon sends it) is a marker rtp~N and a
panel line with both readings, and an event.match resolving it turns both
into a match's. Then the preview off: take.start goes
without preview_ref and no marker appears.

Simulated as in test_live.py (``blender -b`` has no event loop): the
add-on's timer (the test calls Session.pump()), the playback start (the
replay's first frame, status.camera.stream_start_us, as the operator's
t0_us) and the click that ends the take (retimed.record_stop). The panel
is drawn into a stand-in layout that records its labels (no window in
background mode); the real drawing runs in test_blender_panel.sh's
windowed Blender.
"""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rtb_common as rt  # noqa: E402

import bpy  # noqa: E402

FPS = 60 / 1.001
FRAME_START = 1


class Layout:
    """Enough of bpy.types.UILayout for _preview_box: keeps the labels."""

    def __init__(self, out=None):
        self.out = [] if out is None else out

    def label(self, text="", icon='NONE'):
        self.out.append(text)

    def box(self):
        return Layout(self.out)

    def column(self, align=False):
        return Layout(self.out)

    def row(self, align=False):
        return Layout(self.out)


def preview_markers(scene):
    return sorted((mk.name, mk.frame) for mk in scene.timeline_markers
                  if mk.name.startswith("rtp"))


def record_new(checks, scene, stop_after_s, label):
    """Record New Timing, pumped until stop_after_s past t = 0; returns the
    recorder and what was seen before the Stop."""
    from retimed_blender import recording
    cam, now_us = rt.camera_streaming(10.0)
    checks.ok(cam is not None, "%s: the virtual camera streams" % label)
    # status says when the stream's frame 0 was taken (else estimate it).
    t0 = int(cam.get("stream_start_us") or (now_us - int(cam["frames"]) / FPS * 1e6))
    res, err = rt.op(bpy.ops.retimed.record, role="NEW", t0_us=str(t0))
    checks.ok(res == {'FINISHED'}, "%s: retimed.record starts (%s)" % (label, err or "ok"))
    rec = recording.current()
    s = rt.session()
    first_marker_s = None
    while rec.active:
        s.pump()
        el = (time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000 - t0) / 1e6
        if first_marker_s is None and preview_markers(scene):
            first_marker_s = el
        if el > stop_after_s:
            break
        time.sleep(0.004)
    before = {"markers": preview_markers(scene),
              "matches": list(rec.preview.matches) if rec.preview else [],
              "first_marker_s": first_marker_s}
    if rec.preview is not None:
        from retimed_blender import panels
        lay = Layout()
        panels._preview_box(lay, rec)
        before["panel"] = lay.out
    res, err = rt.op(bpy.ops.retimed.record_stop)
    checks.ok(res == {'FINISHED'}, "%s: retimed.record_stop (%s)" % (label, err or "ok"))
    rt.pump_until(lambda: not rec.active, 20, "the take to be saved")
    checks.ok(rec.state == rec.DONE, "%s: take saved (%s)" % (label, rec.message))
    return rec, before


def ambiguous(checks, scene):
    """An event.match_ambiguous as the daemon sends it (docs/protocol.md):
    a marker rtp~1 on its frame and a panel line with both readings; the
    fixture's takes change pace too little to make one live."""
    from retimed_blender import recording
    pv = recording.Preview("r", "s", FPS, FRAME_START)
    pv.on_event(scene, "event.match_ambiguous", {
        "take": "t", "ref": "r", "ref_t": 2.2525, "new_t": 2.5025, "ref_index": 135,
        "new_index": 150, "confidence": 0.97, "ahead_s": -0.25, "delta_e": 9.1,
        "area_pct": 0.0, "tempo_change": 2.4, "settled_t": 2.753, "matches": 2,
        "unmatched": 1, "ambiguous": 1, "ref_impulses": 4})
    f = int(round(FRAME_START + 2.5025 * FPS))
    checks.ok([(mk.name, mk.frame) for mk in scene.timeline_markers
               if mk.name.startswith("rtp")] == [("rtp~1", f)],
              "ambiguous: a marker rtp~1 at frame %d" % f)
    checks.ok(pv.lines() == ["Frame %d: an extra, or ref 2.25 s at pace x2.4" % f],
              "ambiguous: the panel says both readings: %s" % pv.lines())
    checks.ok(not pv.matches and not pv.unmatched, "ambiguous: neither a match nor unmatched")
    # The next gesture settles it as a pace change: an event.match marked
    # resolved, for the same new impulse, then the next gesture's match.
    pv.on_event(scene, "event.match", {
        "take": "t", "ref": "r", "ref_t": 2.2525, "new_t": 2.5025, "ref_index": 135,
        "new_index": 150, "confidence": 0.97, "ahead_s": -0.25, "delta_e": 9.1,
        "area_pct": 0.0, "settled_t": 3.5, "matches": 3, "unmatched": 1,
        "ambiguous": 0, "ref_impulses": 4, "resolved": True})
    checks.ok(preview_markers(scene) == [("rtp1", f)],
              "resolved: the marker rtp~1 became rtp1 at frame %d: %s"
              % (f, preview_markers(scene)))
    checks.ok(pv.lines() == ["Frame %d: matched, ahead -0.25 s" % f] and
              not pv.ambiguous and pv.count_text() == "1 of 4 gestures matched",
              "resolved: the panel says matched: %s, %s" % (pv.lines(), pv.count_text()))
    pv.replace(None, scene, {})
    checks.ok(not any(mk.name.startswith("rtp") for mk in scene.timeline_markers),
              "ambiguous: its marker goes with the preview's")


def main(checks, a):
    fx = a.fixtures
    # fixtures/demo's four taps were made and checked at the low-cost
    # analysis (ultrafast 320x180, the default then; make demo runs it):
    # at today's default (fine 256x144) their correspondence is fragile
    # (fixtures/demo/README.md), so these daemons run the low-cost setting.
    with open(os.path.join(a.work, "retimed.conf"), "w") as conf:
        conf.write("[analysis]\npreset = ultrafast\nsize = 320\n")
    new_json = rt.read_json(os.path.join(fx, "new.json"))
    rt.install_addon(a.zip)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 60, 1.001
    scene.frame_start, scene.frame_end = FRAME_START, 240
    d = rt.Daemon(a.build, a.work, source=os.path.join(fx, "new.rtv")).start()
    rt.set_socket(d.sock)
    checks.ok(rt.wait_connected(10.0), "the add-on connects to the daemon")
    s = rt.session()
    checks.ok(s.has_capability("take.preview"), "the daemon announces take.preview")
    ref = rt.call("take.import", {"name": "ref", "role": "reference",
                                  "path": os.path.join(fx, "ref.rtv")}, long=True)["take"]
    st = scene.retimed
    st.ref_take = ref["id"]
    checks.ok(st.live_preview, "Live match preview is on by default")
    truth = [FRAME_START + i["t"] * FPS for i in new_json["impulses"]]
    stop_s = new_json["frames"] / FPS + 0.8

    rec, before = record_new(checks, scene, stop_s, "preview")
    pv = rec.preview
    checks.ok(pv is not None and pv.ref == ref["id"] and pv.column == "s",
              "take.start carried preview_ref (column %s)" % (pv.column if pv else None))
    marks, matches = before["markers"], before["matches"]
    print("  before the Stop: markers %s; panel %s" % (marks, before.get("panel")))
    checks.ok(len(matches) >= 3, "before the Stop: %d of %d gestures matched live"
              % (len(matches), len(truth)))
    checks.ok(before["first_marker_s"] is not None and before["first_marker_s"] < truth[0] / FPS + 1.0,
              "the first marker appeared %.2f s into the take, before the Stop at %.2f s"
              % (before["first_marker_s"] or -1, stop_s))
    want = sorted(("rtp%d" % (i + 1), int(round(f))) for i, (f, _) in enumerate(matches))
    checks.ok([m for m in marks if m[0][3:].isdigit()] == want,
              "a marker rtpN at each match's new frame: %s" % want)
    for f, p in matches:
        # fps_base is a float32 property: 1e-3 frames.
        checks.near(f, FRAME_START + p["new_t"] * FPS, 1e-3, "marker frame = frame_at_t0 + new_t * fps")
        checks.near(min(truth, key=lambda t: abs(t - f)), f, 3.0, "a previewed match on the fixture's truth (frames)")
    panel = before.get("panel") or []
    checks.ok(panel and panel[0] == "Live: %d of 4 gestures matched" % len(matches),
              "the Record panel counts them: %s" % panel[:1])
    checks.ok(pv.ref_impulses == 4, "the reference's impulse count is known: %d" % pv.ref_impulses)
    checks.ok(all(not n.startswith("rtp") for n in (mk.name for mk in scene.timeline_markers)),
              "after the Stop: the preview's markers are gone")
    rt.pump_until(lambda: pv.final is not None or pv.final_error, 30, "the correspondence")
    checks.ok(pv.final is not None, "the correspondence replaced the preview (%s)"
              % (pv.final_error or str(pv.final)))
    if pv.final is not None:
        news = [FRAME_START + p["new_t"] * FPS for p in pv.final_pairs]
        checks.ok(all(any(abs(f - n) <= 2 for n in news) for f, _ in matches),
                  "every previewed match is a pair of the correspondence (%s vs %s)"
                  % (["%.1f" % f for f, _ in matches], ["%.1f" % n for n in news]))
        lay = Layout()
        from retimed_blender import panels
        panels._preview_box(lay, rec)
        checks.ok(lay.out and lay.out[0].startswith("Correspondence: %d pair" % pv.final[0]),
                  "the panel shows the correspondence now: %s" % lay.out[:1])
    d.stop()
    ambiguous(checks, scene)

    # The preview off: no preview_ref, no marker.
    st.live_preview = False
    d = rt.Daemon(a.build, a.work, source=os.path.join(fx, "new.rtv"), name="off").start()
    rt.set_socket(d.sock)
    checks.ok(rt.wait_connected(10.0), "off: the add-on connects again")
    rec, before = record_new(checks, scene, 1.5, "off")
    checks.ok(rec.preview is None and not before["markers"],
              "off: no preview, no marker (%s)" % before["markers"])
    d.stop()


if __name__ == "__main__":
    rt.run("blender_preview", main)
