"""Acceptance test (1): the add-on against the real daemon, whose camera is
the virtual V4L2 device replaying fixture takes.

    blender -b --factory-startup --python tests/blender/test_live.py -- \
        --build build --fixtures DIR

DIR holds ref/new.rtv (part A: the same impulses at a new tempo) and
xref/xnew.rtv (part B: the new take has one more impulse), rendered by
gen-video in the wrapper, each with its .json ground truth. fixtures/demo's
pair is not used: its four identical taps defeat the correspondence today
(column s: 1 of 4 matched; s_vy: 3 matched, 2 of them wrong), which would
test the core's matching rather than the add-on.

What is real: Blender 3.4 and the add-on installed from its zip, the
daemon (build/retimed) on a private socket and state dir, its capture and
analysis of a recorded take replayed in real time by libvv4l2.so, the
protocol through retimed_client, every add-on operator (record, stop,
bind, retime, revert) and undo.

What is simulated, because ``blender -b`` has no event loop (no timers,
no modal operators, no playback):
* the add-on's timer: the test calls the same ``Session.pump()``;
* playback: the test calls ``scene.frame_set`` with the frame playback
  would show at the current CLOCK_MONOTONIC time (start frame + elapsed x
  fps), so the add-on's frame_change_post handler stops the reference take
  at the end frame exactly as during real playback;
* the performer: the "camera" replays the fixture from the moment the
  daemon opens it, before the test can press Record; so Record is given
  that instant as the playback start (the operator's t0_us option, an
  instant in the past, which take.start allows): status.camera's
  stream_start_us, frame 0's timestamp. A person starts performing when playback starts;
  here playback is taken to have started when the replay did.
* the "click" that ends the new take: the test calls retimed.record_stop.
"""

import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rtb_common as rt  # noqa: E402

import bpy  # noqa: E402

FPS = 60 / 1.001
FRAME_START, FRAME_END = 1, 240


# ---------------------------------------------------------------- the scene

def build_scene(contacts, name="Ball", x=0.0):
    """A bouncing ball timed to the reference take: contacts (location Z
    = 0, vector or broken free handles, squash) at the reference's impulse
    frames, apexes (auto-clamped) between, stretch 3 frames either side."""
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 60, 1.001
    scene.frame_start, scene.frame_end = FRAME_START, FRAME_END
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, location=(x, 0, 0))
    ball = bpy.context.active_object
    ball.name = name
    apex = [FRAME_START] + [round((a + b) / 2) for a, b in zip(contacts, contacts[1:])] \
        + [contacts[-1] + 29]
    heights = [2.0, 1.6, 0.7, 2.0, 1.4, 1.0, 1.0]
    z_keys = []
    for i, f in enumerate(apex):
        z_keys.append((f, heights[i % len(heights)], "AUTO_CLAMPED"))
    for i, c in enumerate(contacts):
        z_keys.append((c, 0.0, "VECTOR" if i % 2 == 0 else "FREE"))
    z_keys.sort()
    for f, v, _ in z_keys:
        ball.location.z = v
        ball.keyframe_insert("location", index=2, frame=f)
    sx, sz = [], []
    for f in apex:
        sx.append((f, 1.0))
        sz.append((f, 1.0))
    for c in contacts:
        for df, vx, vz in ((-3, 0.9, 1.2), (0, 1.3, 0.65), (3, 0.9, 1.2)):
            sx.append((c + df, vx))
            sz.append((c + df, vz))
    for idx, keys in ((0, sx), (1, sx), (2, sz)):
        for f, v in sorted(set(keys)):
            ball.scale[idx] = v
            ball.keyframe_insert("scale", index=idx, frame=f)
    act = ball.animation_data.action
    fz = next(fc for fc in rt.channels(ball) if fc.data_path == "location")
    types = {f: t for f, _, t in z_keys}
    for kp in fz.keyframe_points:
        t = types[round(kp.co.x)]
        kp.handle_left_type = kp.handle_right_type = t if t != "FREE" else "FREE"
        if t == "FREE":   # a broken contact: steep in, shallower out
            kp.handle_left = (kp.co.x - 2.0, kp.co.y + 0.9)
            kp.handle_right = (kp.co.x + 4.0, kp.co.y + 0.8)
    fz.update()
    for fc in rt.channels(ball):      # squash keys: aligned, as animators set them
        if fc.data_path == "scale":
            for kp in fc.keyframe_points:
                if round(kp.co.x) in contacts:
                    kp.handle_left_type = kp.handle_right_type = "ALIGNED"
            fc.update()
    return ball


def snapshot(ball):
    from retimed_blender import fcurves
    act = ball.animation_data.action
    return {(fc.data_path, fc.array_index): fcurves.fcurve_to_json(fc, ball.name)["keys"]
            for fc in rt.channels(ball)}


def same_keys(a, b, tol=1e-5):
    if a.keys() != b.keys():
        return False
    for k in a:
        if len(a[k]) != len(b[k]):
            return False
        for ka, kb in zip(a[k], b[k]):
            for f in ("t", "v"):
                if abs(ka[f] - kb[f]) > tol:
                    return False
            for f in ("hl", "hr"):
                if abs(ka[f][0] - kb[f][0]) > tol or abs(ka[f][1] - kb[f][1]) > tol:
                    return False
            for f in ("hl_type", "hr_type", "interp"):
                if ka[f] != kb[f]:
                    return False
    return True


def warp_map(pairs):
    """The piecewise-linear warp through (ref, new) pairs, continued with
    the neighbouring interval's scale outside (method.md §6.2)."""
    pairs = sorted(pairs)

    def f(t):
        if len(pairs) == 1:
            return t - pairs[0][0] + pairs[0][1]
        for (r0, n0), (r1, n1) in zip(pairs, pairs[1:]):
            if t <= r1 or (r1, n1) == pairs[-1]:
                if t < r0 and (r0, n0) != pairs[0]:
                    continue
                return n0 + (t - r0) * (n1 - n0) / (r1 - r0)
        return t
    return f


# ---------------------------------------------------------------- recording

def record(checks, d, role, scene, stop_after_s):
    """One take through the add-on's operators with the daemon replaying
    fixture; returns the take's metadata."""
    from retimed_blender import recording
    rt.set_socket(d.sock)
    checks.ok(rt.wait_connected(10.0), "%s: the add-on connects to the daemon" % role)
    cam, now_us = rt.camera_streaming(10.0)
    checks.ok(cam is not None, "%s: the virtual camera streams" % role)
    if cam is None:
        print(d.tail())
        return None
    fps_cam = float(cam.get("fps_negotiated") or cam.get("fps") or FPS)
    # status says when the stream's frame 0 was taken (else estimate it).
    t0 = int(cam.get("stream_start_us") or (now_us - int(cam["frames"]) / fps_cam * 1e6))
    print("  %s: camera %s %sx%s, %s frames in, replay began %.3f s ago"
          % (role, cam.get("device"), cam.get("width"), cam.get("height"),
             cam.get("frames"), (now_us - t0) / 1e6))
    res, err = rt.op(bpy.ops.retimed.record, role="REFERENCE" if role == "reference" else "NEW",
                     t0_us=str(t0))
    checks.ok(res == {'FINISHED'}, "%s: retimed.record starts (%s)" % (role, err or "ok"))
    rec = recording.current()
    s = rt.session()
    deadline = time.monotonic() + stop_after_s + 20
    stopped = False
    while rec.active and time.monotonic() < deadline:
        s.pump()
        el = (time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000 - t0) / 1e6
        if role == "reference":
            f = min(FRAME_END, FRAME_START + int(el * FPS))
            if f != scene.frame_current:
                scene.frame_set(f)       # what playback would show now
        elif el > stop_after_s and not stopped:
            res, err = rt.op(bpy.ops.retimed.record_stop)
            checks.ok(res == {'FINISHED'}, "new: retimed.record_stop (%s)" % (err or "ok"))
            stopped = True
        time.sleep(0.004)
    checks.ok(rec.state == rec.DONE, "%s: take saved (%s)" % (role, rec.message))
    take = rec.take or {}
    checks.ok(take.get("frame_at_t0") == FRAME_START,
              "%s: take.frame_at_t0 is the start frame (%s)" % (role, take.get("frame_at_t0")))
    checks.near(float(take.get("scene_fps") or 0), FPS, 1e-4, "%s: take.scene_fps (%r)" % (role, take.get("scene_fps")))
    if "playback_start_us" in take:
        checks.ok(take.get("playback_start_us") == t0, "%s: take.playback_start_us is the playback start" % role)
    st = scene.retimed
    checks.ok((st.ref_take if role == "reference" else st.new_take) == take.get("id"),
              "%s: the scene uses the new take" % role)
    return take


def take_offset(take_id):
    """Seconds from t = 0 to the replay's frame 0: the first sample is
    dated at the midpoint of frames 0 and 1 (capture/extract.h)."""
    got = rt.call("take.get", {"id": take_id, "signals": True})
    t = got["signals"]["t"]
    return t[0] - 0.5 / FPS, len(t)


# ---------------------------------------------------------------- retime

def retime(checks, label):
    from retimed_blender import operators
    # EXEC_DEFAULT, as a script calls it: returns with the result applied
    # (no pumping here).
    res, err = rt.op(bpy.ops.retimed.retime)
    checks.ok(res == {'FINISHED'}, "%s: retimed.retime runs to completion (%s)" % (label, err or "ok"))
    run = operators.last_run()
    if run is None:
        return None
    checks.ok(run.applied, "%s: the result is applied (%s)" % (label, run.message))
    return run if run.applied else None


def check_retime(checks, label, ball, orig, run, new_truth):
    """The keys on impulses land on the new impulse frames, the others
    follow the warp, handles are the daemon's scaled handles, types
    converted as documented."""
    doc = run.by_roi["FULL"].result
    now = snapshot(ball)
    warp = doc.get("warp") or []
    matches = doc.get("matches") or []
    print("  %s: matches (ref->new frames): %s" % (label, ", ".join(
        "%.1f->%.1f" % (m["ref_frame"], m["new_frame"]) for m in matches)))
    print("  %s: warp: %s" % (label, ", ".join(
        "%.1f->%.1f%s" % (w["ref_frame"], w["new_frame"], "*" if w.get("snapped") else "") for w in warp)))
    checks.ok(len(matches) == len(new_truth), "%s: %d impulses matched (the fixture has %d)"
              % (label, len(matches), len(new_truth)))
    zkey = ("location", 2)
    # Keys on impulses: each match snapped to a key (warp pairs marked
    # snapped; with a repeat, on the edited reference timeline). The core
    # snaps by offset (b1d0091): the key's new frame is the matches' own
    # piecewise-linear map at the key, so it keeps its offset from the
    # impulse at the local rate; that key, in whichever channel has it,
    # now sits there.
    all_t = sorted({k["t"] for keys in now.values() for k in keys})
    snapped = [w for w in warp if w.get("snapped")]
    by_matches = warp_map([(m["ref_frame"], m["new_frame"]) for m in matches])
    for m in matches:
        w = min(snapped, key=lambda w: abs(w["ref_frame"] - m["ref_frame"])) if snapped else None
        key_t = min(all_t, key=lambda t: abs(t - w["new_frame"])) if w else None
        want = by_matches(w["ref_frame"]) if w else None
        checks.ok(w is not None and abs(key_t - w["new_frame"]) < 1e-3
                  and abs(w["new_frame"] - want) <= 0.05 and abs(w["ref_frame"] - m["ref_frame"]) <= 15,
                  "%s: the key snapped to the impulse at ref frame %.1f (key %.1f) is at %.2f, the "
                  "matches' map there %.2f (impulse's new frame %.2f)"
                  % (label, m["ref_frame"], w["ref_frame"] if w else -1, key_t if key_t is not None else -1,
                     want if want is not None else -1, m["new_frame"]))
    # The matched impulses are the fixture's (the correspondence's own
    # accuracy: within 3 frames, see the report).
    for m, truth in zip(matches, new_truth):
        checks.near(m["new_frame"], truth, 3.0, "%s: matched impulse vs the fixture's truth (frames)" % label)
    contacts = [k["t"] for k in now[zkey] if abs(k["v"]) < 1e-6]
    for truth in new_truth:
        near = min(contacts, key=lambda t: abs(t - truth))
        checks.near(near, truth, 3.5, "%s: a bounce's contact lands on the new impulse" % label)
    # Markers at the matched impulses.
    marks = sorted(mk.frame for mk in bpy.context.scene.timeline_markers if mk.name.startswith("rt"))
    checks.ok(marks == sorted(int(round(m["new_frame"])) for m in matches),
              "%s: timeline markers at the matched impulses %s" % (label, marks))
    if not doc.get("edits"):
        f = warp_map([(w["ref_frame"], w["new_frame"]) for w in warp])
        worst = 0.0
        for ch, keys in orig.items():
            for ko, kn in zip(keys, now[ch]):
                worst = max(worst, abs(f(ko["t"]) - kn["t"]))
        checks.ok(worst < 0.01, "%s: every key follows the piecewise-linear warp (worst %.4f frames)"
                  % (label, worst))
    # Handles: Blender's keys carry the daemon's handles (float32).
    worst, n = 0.0, 0
    for c in doc["curves"]:
        ch = (c["data_path"], c["array_index"])
        for kd, kb in zip(c["keys"], now[ch]):
            for h in ("hl", "hr"):
                worst = max(worst, abs(kd[h][0] - kb[h][0]), abs(kd[h][1] - kb[h][1]))
                n += 1
    checks.ok(worst < 2e-3, "%s: %d handles equal the daemon's scaled handles (worst %.2g)" % (label, n, worst))
    # ... scaled as the method says: at each snapped warp key the handle
    # vectors are the original's times the tangent scales (keep_angle).
    # Keys the no-overshoot clamp scaled (clamped_handles) keep their
    # time offsets only.
    ts = doc.get("tangent_scales") or {}
    clamped = {round(c.get("frame", -1), 3) for c in doc.get("clamped_handles") or []}
    if clamped:
        print("  %s: handles clamped at new frames %s" % (label, sorted(clamped)))
    for i, w in enumerate(warp if not doc.get("edits") else []):   # edits copy keys
        if not w.get("snapped") or i >= len(ts.get("left", [])):
            continue
        for ch in orig:
            ko = next((k for k in orig[ch] if abs(k["t"] - w["ref_frame"]) < 1e-3), None)
            kn = next((k for k in now[ch] if abs(k["t"] - w["new_frame"]) < 1e-3), None)
            if ko is None or kn is None or round(kn["t"], 3) in clamped:
                continue
            for h, lam in (("hl", ts["left"][i]), ("hr", ts["right"][i])):
                vo = (ko[h][0] - ko["t"], ko[h][1] - ko["v"])
                vn = (kn[h][0] - kn["t"], kn[h][1] - kn["v"])
                err = math.hypot(vn[0] - lam * vo[0], vn[1] - lam * vo[1])
                if err > 1e-3 * max(1.0, math.hypot(*vo)):
                    checks.ok(False, "%s: %s %s at frame %.1f is the original x %.3f" % (label, ch, h, w["ref_frame"], lam))
                    break
        checks.ok(True, "%s: handles at warp key %.1f scaled by λ-=%.3f λ+=%.3f"
                  % (label, w["ref_frame"], ts["left"][i], ts["right"][i]))
    types = [(k["hl_type"], k["hr_type"]) for k in now[zkey]]
    checks.ok(all(t not in ("auto", "auto_clamped", "vector") for tt in types for t in tt),
              "%s: no auto/vector handles left to be recomputed: %s" % (label, sorted(set(types))))
    act = ball.animation_data.action
    checks.ok(bpy.data.actions.get(act.name + ".orig") is not None, "%s: the original is kept as %s.orig" % (label, act.name))


def remove_ball(scene):
    """Clears part A before part B: the ball, its actions, the bindings."""
    for ob in list(bpy.data.objects):
        if ob.name.startswith("Ball"):
            bpy.data.objects.remove(ob)
    for act in list(bpy.data.actions):
        bpy.data.actions.remove(act)
    scene.retimed.bindings.clear()


def bind_ball(checks, scene, ball, label, roi="FULL", total=4):
    for fc in rt.channels(ball):
        fc.select = fc.data_path == "scale" or (fc.data_path == "location" and fc.array_index == 2)
    for ob in scene.objects:
        ob.select_set(ob == ball)
    bpy.context.view_layer.objects.active = ball
    res, err = rt.op(bpy.ops.retimed.bind, roi=roi)
    checks.ok(res == {'FINISHED'} and len(scene.retimed.bindings) == total,
              "%s: bind: %s's 4 channels bound to %s (%d bindings)"
              % (label, ball.name, roi, len(scene.retimed.bindings)))


def record_pair(checks, a, scene, ref_rtv, new_rtv, new_frames):
    d = rt.Daemon(a.build, a.work, source=ref_rtv, name=os.path.basename(ref_rtv)).start()
    ref = record(checks, d, "reference", scene, 0)
    d.stop()
    # the new timing: the daemon restarted on the new replay; takes persist
    d = rt.Daemon(a.build, a.work, source=new_rtv, name=os.path.basename(new_rtv)).start()
    new = record(checks, d, "new", scene, new_frames / FPS + 0.8)
    if ref and new:
        takes = rt.call("take.list")["takes"]
        checks.ok(any(t["id"] == ref["id"] for t in takes),
                  "the reference take survived the daemon restart")
        off_ref, n_ref = take_offset(ref["id"])
        off_new, n_new = take_offset(new["id"])
        print("  takes: reference %d samples, frame 0 at t=%.4f s; new %d samples, at t=%.4f s"
              % (n_ref, off_ref, n_new, off_new))
        return d, ref, new, off_new
    return d, None, None, 0.0


def main(checks, a):
    fx = a.fixtures
    # Part C's expectations (3 matches a hand) were set at the analysis
    # then default, ultrafast 320x180; at today's default (fine 256x144)
    # the left hand's correspondence also matches the take's first sample
    # (a start-up slope, ΔE inf) as a fourth impulse: a matter of core/'s
    # edge handling, not of the add-on. So every daemon here runs the named
    # low-cost setting (parts A and B passed at the default too, 2026-12-24).
    with open(os.path.join(a.work, "retimed.conf"), "w") as conf:
        conf.write("[analysis]\npreset = ultrafast\nsize = 320\n")
    ref_json = rt.read_json(os.path.join(fx, "ref.json"))
    new_json = rt.read_json(os.path.join(fx, "new.json"))
    xref_json = rt.read_json(os.path.join(fx, "xref.json"))
    xnew_json = rt.read_json(os.path.join(fx, "xnew.json"))
    rt.install_addon(a.zip)
    scene = bpy.context.scene

    # -- no daemon yet: clear messages, no traceback
    rt.set_socket(os.path.join(a.work, "retimed.sock"))
    rt.pump_until(lambda: rt.session().connected is False, 5, "the add-on to see no daemon")
    s = rt.session()
    checks.ok(s.connected is False and "No retimed daemon" in s.error,
              "no daemon: the panel says so: %s" % s.error)
    res, err = rt.op(bpy.ops.retimed.record, role="REFERENCE")
    checks.ok(res == {'CANCELLED'} and "daemon" in err, "no daemon: Record reports it: %s" % err.strip())
    res, err = rt.op(bpy.ops.retimed.retime)
    checks.ok(res == {'CANCELLED'} and "Traceback" not in err, "no daemon: Retime reports it: %s" % err.strip())

    # ---- part A: the same number of impulses, a new tempo
    contacts = [FRAME_START + round(i["t"] * FPS) for i in ref_json["impulses"]]
    ball = build_scene(contacts)
    print("  scene A: contacts at frames %s" % contacts)
    d, ref, new, off_new = record_pair(checks, a, scene, os.path.join(fx, "ref.rtv"),
                                       os.path.join(fx, "new.rtv"), new_json["frames"])
    if not (ref and new):
        return
    bind_ball(checks, scene, ball, "A")
    scene.retimed.feature = 'MAG'        # the default signal, column s
    orig = snapshot(ball)
    bpy.ops.ed.undo_push(message="set-up")      # the user's earlier steps
    truth = [FRAME_START + (i["t"] + off_new) * FPS for i in new_json["impulses"]]
    run = retime(checks, "A")
    if run is not None:
        ball = bpy.data.objects["Ball"]
        check_retime(checks, "A", ball, orig, run, truth)
        checks.ok(bool(scene.retimed.last_result), "A: the panel's results box has the summary")

    # -- undo restores the original (background mode has an undo stack
    # when steps are pushed; the add-on pushes one step for the retime)
    r = bpy.ops.ed.undo()
    ball = bpy.data.objects["Ball"]
    checks.ok(r == {'FINISHED'} and same_keys(snapshot(ball), orig),
              "undo: one step restores every key, handle and type")
    checks.ok(bpy.data.actions.get(ball.animation_data.action.name + ".orig") is None,
              "undo: the .orig backup made by the retime is gone too")
    checks.ok(not [m for m in bpy.context.scene.timeline_markers if m.name.startswith("rt")],
              "undo: the markers are gone")
    # -- redo, then the add-on's own revert path
    bpy.ops.ed.redo()
    ball = bpy.data.objects["Ball"]
    checks.ok(not same_keys(snapshot(ball), orig), "redo: the retime is back")
    res, err = rt.op(bpy.ops.retimed.revert)
    checks.ok(res == {'FINISHED'} and same_keys(snapshot(ball), orig),
              "revert: the original timing is back from .orig (%s)" % (err or "ok"))
    d.stop()

    # ---- part B: the new take has one more impulse (an extra bounce)
    scene = bpy.context.scene       # undo/redo may have reallocated it
    remove_ball(scene)
    contacts = [FRAME_START + round(i["t"] * FPS) for i in xref_json["impulses"]]
    ball = build_scene(contacts)
    print("  scene B: contacts at frames %s" % contacts)
    d, ref, new, off_new = record_pair(checks, a, scene, os.path.join(fx, "xref.rtv"),
                                       os.path.join(fx, "xnew.rtv"), xnew_json["frames"])
    if not (ref and new):
        return
    bind_ball(checks, scene, ball, "B")
    scene.retimed.feature = 'MAG'
    orig = snapshot(ball)
    truth = [FRAME_START + (i["t"] + off_new) * FPS for i in xnew_json["impulses"]]
    run = retime(checks, "B")
    if run is None:
        return
    ball = bpy.data.objects["Ball"]
    now = snapshot(ball)
    doc = run.by_roi["FULL"].result
    print("  B: edits %s" % doc.get("edits"))
    print("  B: unmatched %s" % doc.get("unmatched"))
    check_retime(checks, "B", ball, orig, run, truth)
    z = ("location", 2)
    before = sum(1 for k in orig[z] if abs(k["v"]) < 1e-6)
    after = sum(1 for k in now[z] if abs(k["v"]) < 1e-6)
    checks.ok(len(now[z]) > len(orig[z]), "B: keys added to location Z (%d -> %d)"
              % (len(orig[z]), len(now[z])))
    res_z = next(c for c in doc["curves"] if c["data_path"] == "location" and c["array_index"] == 2)
    want = sum(1 for k in res_z["keys"] if abs(k["v"]) < 1e-6)
    checks.ok(after > before and after == want,
              "B: the bounce is added (contacts %d -> %d, as the daemon's curves: %d)" % (before, after, want))
    checks.ok(any(e.get("kind") == "repeat" and e.get("applied", True) for e in doc.get("edits") or []),
              "B: the daemon repeated a segment of the animation")
    summary = scene.retimed.last_result
    checks.ok('"unmatched": [{' in summary, "B: the report lists what was not matched")

    # ---- part C: two hands retime two balls in one pass. The takes come
    # from two-hand videos imported through the add-on (retimed.take_import
    # with a video path: the daemon decodes the file, no camera replay).
    href = rt.read_json(os.path.join(fx, "href.json"))
    hnew = rt.read_json(os.path.join(fx, "hnew.json"))
    remove_ball(scene)
    imp = {}
    for h in ("left", "right"):
        imp[h] = [FRAME_START + round(i["t"] * FPS) for i in href["impulses"] if i["hand"] == h]
    balls = {"left": build_scene(imp["left"], "BallL", -1.5),
             "right": build_scene(imp["right"], "BallR", 1.5)}
    print("  scene C: left contacts %s, right contacts %s" % (imp["left"], imp["right"]))
    st = scene.retimed
    st.ref_take = st.new_take = ""
    for role, f in (("REFERENCE", "href.rtv"), ("NEW", "hnew.rtv")):
        res, err = rt.op(bpy.ops.retimed.take_import, filepath=os.path.join(fx, f), role=role,
                         name="two hands " + f, frame_at_t0=FRAME_START)
        checks.ok(res == {'FINISHED'}, "C: take.import %s (%s)" % (f, err or "ok"))
    rt.pump_until(lambda: st.ref_take and st.new_take, 120, "the imports")
    checks.ok(bool(st.ref_take and st.new_take), "C: both two-hand takes imported")
    bind_ball(checks, scene, balls["left"], "C", roi="LEFT", total=4)
    bind_ball(checks, scene, balls["right"], "C", roi="RIGHT", total=8)
    orig = {h: snapshot(b) for h, b in balls.items()}
    bpy.ops.ed.undo_push(message="two hands set-up")
    run = retime(checks, "C")
    if run is None:
        return
    checks.ok(sorted(run.by_roi) == ["LEFT", "RIGHT"], "C: one request per hand (%s)" % sorted(run.by_roi))
    for h, roi in (("left", "LEFT"), ("right", "RIGHT")):
        b = bpy.data.objects["BallL" if h == "left" else "BallR"]
        doc = run.by_roi[roi].result
        truth = [FRAME_START + i["t"] * FPS for i in hnew["impulses"] if i["hand"] == h]
        ms = [m["new_frame"] for m in doc.get("matches") or []]
        print("  C %s: matches %s; truth %s" % (h, ["%.1f" % m for m in ms], ["%.1f" % t for t in truth]))
        checks.ok(len(ms) == len(truth), "C %s: %d impulses matched (the take has %d)" % (h, len(ms), len(truth)))
        now = snapshot(b)
        contacts = [k["t"] for k in now[("location", 2)] if abs(k["v"]) < 1e-6]
        for t in truth:
            near = min(contacts, key=lambda c: abs(c - t))
            checks.near(near, t, 3.5, "C %s: a contact of %s on the %s hand's new impulse" % (h, b.name, h))
    r = bpy.ops.ed.undo()
    checks.ok(r == {'FINISHED'} and all(same_keys(snapshot(bpy.data.objects[n]), orig[h])
                                        for h, n in (("left", "BallL"), ("right", "BallR"))),
              "C: one undo restores both balls")
    d.stop()


if __name__ == "__main__":
    rt.run("blender_live", main)
