"""Acceptance test (3): the add-on driven from a script as a batch tool
would, with no GUI and no pumping: every operator is called with
EXEC_DEFAULT and must have done its work when it returns.

    blender -b --factory-startup --python tests/blender/test_headless.py -- \
        --build build

The scene is the bundled ball (fixtures/bouncing_ball_retiming/curves.json:
Ball, location Z), built through the add-on's animdata module. Unlike
test_live/test_shared, this script never calls Session.pump(): Import Take
and Retime wait for the daemon themselves.

1. The pair's signal CSVs (column s only) imported, Ball's channel bound,
   retimed with the signal left at "From the takes" (speed: the takes
   have no other column); the keys must equal `retimectl retime` on the
   same files (the same core, run offline): times within 1e-3 frames,
   values 1e-5.
2. Asking for the vertical signal of those takes: CANCELLED, and the
   message names the take and what it has, without protocol wording;
   a CSV with a bad value: the import says which line.
3. The demo's camera takes (fixtures/demo/*.rtv, imported as videos, all
   columns): "From the takes" must choose vertical (s_vy) for these taps,
   and match their 4 impulses.
4. Revert with EXEC_DEFAULT puts the original keys back.
"""

import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rtb_common as rt  # noqa: E402

import bpy  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
BALL = os.path.normpath(os.path.join(HERE, "..", "..", "fixtures", "bouncing_ball_retiming"))
DEMO = os.path.normpath(os.path.join(HERE, "..", "..", "fixtures", "demo"))
FRAME_AT_T0 = 3.0      # scene.json: animation frame = 3 + t * fps


def build_ball(doc):
    from retimed_blender import animdata, fcurves
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5)
    ball = bpy.context.active_object
    ball.name = "Ball"
    act = animdata.new_action(ball, "BallAction")
    for c in doc["curves"]:
        dp, idx = fcurves.parse_channel_name(c["name"])
        fc = animdata.new_fcurve(act, dp, idx, "Object Transforms", animdata.slot_key(ball))
        fcurves.apply_curve(fc, c, keep_auto=True)
    return ball


def keys(ball):
    from retimed_blender import fcurves
    return {(fc.data_path, fc.array_index): fcurves.fcurve_to_json(fc, ball.name)["keys"]
            for fc in rt.channels(ball)}


def retimectl(a, out):
    """The same retime offline: retimectl on the CSVs and curves.json."""
    cmd = [os.path.join(a.build, "retimectl"), "retime",
           "--ref", os.path.join(BALL, "ref.csv"), "--new", os.path.join(BALL, "new.csv"),
           "--curves", os.path.join(BALL, "curves.json"), "-o", out,
           "--ref-frame-at-t0", str(FRAME_AT_T0), "--new-frame-at-t0", str(FRAME_AT_T0),
           "--regularization", "1"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return rt.read_json(out)


def import_take(checks, path, role, label):
    st = bpy.context.scene.retimed
    res, err = rt.op(bpy.ops.retimed.take_import, filepath=path, role=role,
                     name=label, frame_at_t0=FRAME_AT_T0)
    chosen = st.ref_take if role == "REFERENCE" else st.new_take
    checks.ok(res == {'FINISHED'} and chosen,
              "%s: take_import returns with the take imported and chosen (%s, %s)"
              % (label, chosen or "none", err or "ok"))


def import_progress(checks, a, session):
    """A 15 s take (900 frames, ~6 s to analyse at the default): the panel's progress
    lines (Session.progress_lines) show it moving before the reply, and
    are gone after."""
    path = os.path.join(a.work, "long.rtv")
    subprocess.run([os.path.join(a.build, "tests", "gen-video"), "--seconds",
                    "15", "--seed", "3", "-o", path], check=True,
                   stdout=subprocess.DEVNULL)
    s = session.get()
    lines = []
    real_handle = session.Session._handle

    def watching(self, item):
        kind = real_handle(self, item)
        if kind == "progress":
            lines.extend(self.progress_lines())
        return kind
    session.Session._handle = watching
    try:
        import_take(checks, path, "NEW", "long.rtv")
    finally:
        session.Session._handle = real_handle
    checks.ok(len(lines) >= 1 and all("/ 900 frames" in ln for ln in lines),
              "the panel showed the import's progress: %r" % lines[-2:])
    checks.ok(not s.progress_lines(), "the progress lines are gone after the import")


def main(checks, a):
    doc = rt.read_json(os.path.join(BALL, "curves.json"))
    rt.install_addon(a.zip)
    from retimed_blender import operators, session
    d = rt.Daemon(a.build, a.work, source=None, name="headless").start()
    rt.set_socket(d.sock)
    pumps = []
    real_pump = session.Session.pump

    def counting_pump(self):
        pumps.append(1)
        return real_pump(self)
    session.Session.pump = counting_pump     # only to count: the add-on pumps itself

    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 60, 1.001
    scene.frame_start, scene.frame_end = 1, 240
    ball = build_ball(doc)
    orig = keys(ball)
    st = scene.retimed
    checks.ok(st.feature == "AUTO", "the signal defaults to 'From the takes' (%s)" % st.feature)

    # 1. CSV takes, default signal, compared with retimectl
    import_take(checks, os.path.join(BALL, "ref.csv"), "REFERENCE", "ball ref.csv")
    import_take(checks, os.path.join(BALL, "new.csv"), "NEW", "ball new.csv")
    for fc in rt.channels(ball):
        fc.select = True
    ball.select_set(True)
    bpy.context.view_layer.objects.active = ball
    res, err = rt.op(bpy.ops.retimed.bind, roi="FULL")
    checks.ok(res == {'FINISHED'} and len(st.bindings) == 1, "bind: Ball's location Z (%s)" % (err or "ok"))
    res, err = rt.op(bpy.ops.retimed.retime)
    run = operators.last_run()
    checks.ok(res == {'FINISHED'} and run is not None and run.applied,
              "retime('EXEC_DEFAULT') returns FINISHED with the result applied (%s)"
              % (run.message if run else err))
    now = keys(ball)
    checks.ok(now != orig, "the keys moved before the script did anything else")
    g = run.by_roi["FULL"] if run else None
    checks.ok(g is not None and g.column == "s", "'From the takes' chose speed (column %s): "
              "the CSV takes have only s" % (g.column if g else None))
    want = retimectl(a, os.path.join(a.work, "retimectl.json"))
    wk = want["curves"][0]["keys"]
    hk = now[("location", 2)]
    dt = max((abs(x["t"] - y["t"]) for x, y in zip(wk, hk)), default=0.0)
    dv = max((abs(x["v"] - y["v"]) for x, y in zip(wk, hk)), default=0.0)
    checks.ok(len(wk) == len(hk) and dt < 1e-3 and dv < 1e-5,
              "the keys equal retimectl retime's: %d keys, worst |dt| %.1e frames, |dv| %.1e"
              % (len(hk), dt, dv))
    print("  matches (ref->new frames): %s" % ", ".join(
        "%.1f->%.1f" % (m["ref_frame"], m["new_frame"]) for m in g.result["matches"]))

    # 2. a signal the takes lack: an animator's message
    st.feature = "VY"
    res, err = rt.op(bpy.ops.retimed.retime)
    msg = err.strip()
    checks.ok(res == {'CANCELLED'} and "has no 'Vertical' signal; it has: Speed" in msg
              and "-32602" not in msg and "rotocol" not in msg and "params" not in msg,
              "a signal the take lacks: %s" % msg)
    checks.ok(keys(ball) == now, "... and nothing changed")
    st.feature = "AUTO"
    bad = os.path.join(a.work, "bad.csv")
    with open(bad, "w") as f:
        f.write("t,s\n0,0\n0.0167,abc\n0.0334,0\n")
    ref_before = st.ref_take
    res, err = rt.op(bpy.ops.retimed.take_import, filepath=bad, role="REFERENCE", name="bad")
    msg = err.strip()
    checks.ok(res == {'CANCELLED'} and "line 3 of the file" in msg and "params" not in msg
              and st.ref_take == ref_before,
              "a CSV the daemon cannot read: %s" % msg)

    # 3. the demo's camera takes: vertical taps, so vertical
    import_take(checks, os.path.join(DEMO, "ref.rtv"), "REFERENCE", "demo ref.rtv")
    import_take(checks, os.path.join(DEMO, "new.rtv"), "NEW", "demo new.rtv")
    res, err = rt.op(bpy.ops.retimed.retime)
    run = operators.last_run()
    g = run.by_roi["FULL"] if run else None
    checks.ok(g is not None and g.column == "s_vy",
              "'From the takes' chose vertical for the demo's taps (column %s)"
              % (g.column if g else None))
    ms = (g.result or {}).get("matches") or [] if g else []
    checks.ok(res == {'FINISHED'} and run.applied and len(ms) == 4,
              "demo takes: retimed, %d impulses matched (4 taps): %s (%s)"
              % (len(ms), ", ".join("%.1f->%.1f" % (m["ref_frame"], m["new_frame"]) for m in ms),
                 err or run.message))
    summary = json.loads(st.last_result or "{}")
    checks.ok(any(gr.get("signal") == "Vertical" for gr in summary.get("groups", [])),
              "the results box says which signal was used")

    # 4. revert
    res, err = rt.op(bpy.ops.retimed.revert)
    checks.ok(res == {'FINISHED'} and keys(ball) == orig, "revert('EXEC_DEFAULT'): the original keys are back (%s)"
              % (err or "ok"))
    # 5. a long video import reports its progress while it runs
    import_progress(checks, a, session)
    session.Session.pump = real_pump
    # Every pump was the add-on's own (inside the operators): the script
    # made none, so this is what a batch tool gets.
    print("  the operators pumped the session %d times on their own" % len(pumps))
    d.stop()


if __name__ == "__main__":
    rt.run("blender_headless", main)
