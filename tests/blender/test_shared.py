"""Acceptance test (2): the authors' bouncing_ball_plus1_pretty scene.

    blender -b --factory-startup --python tests/blender/test_shared.py -- \
        --build build --shared ../shared

Builds the scene's curves.json into F-curves of a real armature (RIG-Ball,
pose bone Ball: the data paths are pose.bones['Ball']...), imports the
pair's signals as takes through the add-on (retimed.take_import sends the
CSV inline to take.import), binds the four channels scene.json says the
feature drives, retimes with regularization 0, 1 and 5 through the real
daemon (no camera: -d none), and compares the F-curves with the authors'
retimed curves in expected.json.

What is compared, and what is not (the authors' known slips, method.md §6):
* key times and values of every key between the first and the last
  match: times within 2 frames (data/README.md: "a match within 2 frames
  on both axes agrees"; keys between matches are placed by the warp
  through the matches, so they inherit the matches' tolerance), values
  exactly (float32: 1e-5): retiming never changes values;
* right handles of those keys, and left handles at matched keys: each
  handle vector within 2 frames + 15 % of its length in time and 15 % +
  1e-3 in value. Why 15 %: a handle is scaled by the tangent scale, the
  ratio of new to reference interval lengths; a 2-frame difference in a
  match moves that ratio by up to 2/15 on the scene's shortest intervals
  (15 frames);
* excluded: keys outside the first..last match (the authors clamp them
  onto the first/last match frame - two keys on one frame - we continue
  the warp with the neighbouring interval's scale), and left handles of
  keys between matches (the authors interpolate the left scale
  backwards; we do not).
* also excluded, one more difference of method (not a slip): a key that
  one pipeline's match snapped to and the other's did not. Here the
  match at reference frame 69: the core snaps to the nearest key of all
  the retimed channels (the scale channels' 60, 9 frames away), the
  authors to location Y's keys only (56, 13 frames); so key 60 of the
  scales lands on the match in ours and is interpolated in theirs (9.7
  frames apart), and key 56 of location Y the other way round, with
  handles scaled by a different tangent scale (tests/unit/test_retime.c
  documents the same case).
The daemon is asked for the authors' retiming (authors_compat=1: their
snapping onto the new impulses, end points in the warp, unit end scales,
their smooth-key test, no clamp), as the core's own comparison does.
Then invariant 1 of the default retiming: the reference take retimed
against itself leaves every key, value and handle of the bound channels as
it was (float32: 1e-4).
The test prints every figure it compares.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rtb_common as rt  # noqa: E402

import bpy  # noqa: E402

SCENE = "bouncing_ball_plus1_pretty"
T_TOL = 2.0
V_TOL = 1e-5
H_REL = 0.15


def blender_path(name_path):
    """curves.json spells pose.bones['Ball']; Blender's F-curves use
    double quotes (what it writes when keying)."""
    return name_path.replace("['", '["').replace("']", '"]')


def build_rig(curves_doc):
    from retimed_blender import fcurves
    arm = bpy.data.armatures.new("RIG-Ball")
    rig = bpy.data.objects.new("RIG-Ball", arm)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    b = arm.edit_bones.new("Ball")
    b.head, b.tail = (0, 0, 0), (0, 0, 1)
    bpy.ops.object.mode_set(mode='OBJECT')
    from retimed_blender import animdata
    act = animdata.new_action(rig, "RIG-BallAction")
    slot = animdata.slot_key(rig)
    for c in curves_doc["curves"]:
        dp, idx = fcurves.parse_channel_name(c["name"])
        fc = animdata.new_fcurve(act, blender_path(dp), idx, "Ball", slot)
        fcurves.apply_curve(fc, c, keep_auto=True)
    return rig


def keys_of(rig, name):
    from retimed_blender import fcurves
    dp, idx = fcurves.parse_channel_name(name)
    fc = rt.find_channel(rig, blender_path(dp), idx)
    return fcurves.fcurve_to_json(fc, rig.name)["keys"]


def snap_differences(warp, theirs):
    """New-frame ranges placed by different warps: around each match that
    our daemon snapped to another key than the authors did, the open
    interval between the neighbouring pairs. Returns [(lo, hi, why)]."""
    ours = [(w["ref_frame"], w["new_frame"]) for w in warp if w.get("snapped")]
    out = []
    for i, (tr, tn) in enumerate(theirs):
        o = min(ours, key=lambda p: abs(p[1] - tn))
        if abs(o[1] - tn) <= T_TOL and abs(o[0] - tr) > 1e-6:
            lo = theirs[i - 1][1] if i > 0 else tn
            hi = theirs[i + 1][1] if i + 1 < len(theirs) else tn
            out.append((lo, hi, "match %.0f->%.0f snapped to key %g (ours) / %g (theirs)"
                        % (tr, tn, o[0], tr)))
    return out


def compare(checks, label, ours, exp, lo, hi, matched_t, their_t, snapdiff, fig):
    """ours: our keys; exp: the authors' arrays; lo..hi: the matched range
    in new frames; matched_t / their_t: new frames of the keys our / their
    matches snapped to."""
    n_exp = len(exp["time"])
    checks.ok(len(ours) == n_exp, "%s: %d keys, the authors' %d" % (label, len(ours), n_exp))
    dt = dv = 0.0
    hr_t = hr_v = hl_t = hl_v = 0.0
    n_cmp = n_excl = n_hl = n_snap = 0
    snap_dt = 0.0
    bad = []
    for i, k in enumerate(ours[:n_exp]):
        te, ve = exp["time"][i], exp["value"][i]
        inside = lo - 1e-6 <= te <= hi + 1e-6 and lo - T_TOL <= k["t"] <= hi + T_TOL \
            and not (i > 0 and exp["time"][i - 1] == te) \
            and not (i + 1 < n_exp and exp["time"][i + 1] == te and te in (lo, hi))
        ours_m = any(abs(k["t"] - m) < 1e-3 for m in matched_t)
        theirs_m = any(abs(te - m) < 1e-3 for m in their_t)
        if not inside:
            n_excl += 1
            continue
        if any(a < te < b for a, b, _ in snapdiff) or ours_m != theirs_m:
            n_snap += 1
            snap_dt = max(snap_dt, abs(k["t"] - te))
            continue
        n_cmp += 1
        dt = max(dt, abs(k["t"] - te))
        dv = max(dv, abs(k["v"] - ve))
        if abs(k["t"] - te) > T_TOL or abs(k["v"] - ve) > V_TOL:
            bad.append("key %d: ours (%.2f, %.6f) theirs (%.2f, %.6f)" % (i, k["t"], k["v"], te, ve))
        sides = [("hr", exp["handle_right"][i])]
        if ours_m:
            sides.append(("hl", exp["handle_left"][i]))
            n_hl += 1
        for h, he in sides:
            vo = (k[h][0] - k["t"], k[h][1] - k["v"])
            ve_ = (he[0] - te, he[1] - ve)
            et, ev = abs(vo[0] - ve_[0]), abs(vo[1] - ve_[1])
            lim_t = T_TOL + H_REL * abs(ve_[0])
            lim_v = H_REL * abs(ve_[1]) + 1e-3
            if h == "hr":
                hr_t, hr_v = max(hr_t, et), max(hr_v, ev)
            else:
                hl_t, hl_v = max(hl_t, et), max(hl_v, ev)
            if et > lim_t or ev > lim_v:
                bad.append("key %d %s: ours (%.3f, %.5f) theirs (%.3f, %.5f)"
                           % (i, h, vo[0], vo[1], ve_[0], ve_[1]))
    for b in bad[:8]:
        print("    " + b)
    checks.ok(not bad and n_cmp >= len(ours) // 2,
              "%s: %d keys compared (%d outside the matches, %d placed by a differently snapped "
              "match: |dt| up to %.2f), worst |dt| %.2f frames, |dv| %.1e, right handles worst "
              "(%.2f frames, %.4f), left handles at %d matched keys worst (%.2f, %.4f)"
              % (label, n_cmp, n_excl, n_snap, snap_dt, dt, dv, hr_t, hr_v, n_hl, hl_t, hl_v))
    fig.append((label, n_cmp, n_excl, n_snap, snap_dt, dt, dv, hr_t, hr_v, hl_t, hl_v))


def identity(checks, rig, names, st, pair, frame_at_t0):
    """Invariant 1: the default retime of the reference against itself
    (its CSV imported again as the new take: the add-on refuses one take on
    both sides) changes nothing."""
    from retimed_blender import fcurves, operators
    st.daemon_params = ""
    st.regularization = 1.0
    new_take = st.new_take
    res, err = rt.op(bpy.ops.retimed.take_import, filepath=os.path.join(pair, "ref.csv"),
                     role="NEW", name="ref.csv again", frame_at_t0=frame_at_t0)
    checks.ok(res == {'FINISHED'}, "identity: ref.csv imported as the new take (%s)" % (err or "ok"))
    rt.pump_until(lambda: st.new_take != new_take, 60, "the import")
    res, err = rt.op(bpy.ops.retimed.retime)
    checks.ok(res == {'FINISHED'}, "identity: retime sent (%s)" % (err or "ok"))
    run = operators.last_run()
    checks.ok(run is not None and run.applied, "identity: applied (%s)" % (run.message if run else ""))
    rig = bpy.data.objects["RIG-Ball"]
    orig = fcurves.backup_of(rig.animation_data.action)
    checks.ok(orig is not None, "identity: the original action is kept")
    worst, n = 0.0, 0
    for name in names:
        dp, idx = fcurves.parse_channel_name(name)
        a = fcurves.fcurve_to_json(fcurves.find_fcurve(orig, blender_path(dp), idx, rt.slot(rig)), rig.name)["keys"]
        b = keys_of(rig, name)
        checks.ok(len(a) == len(b), "identity: %s keeps its %d keys" % (name, len(a)))
        for ka, kb in zip(a, b):
            worst = max(worst, abs(ka["t"] - kb["t"]), abs(ka["v"] - kb["v"]),
                        *(abs(ka[h][j] - kb[h][j]) for h in ("hl", "hr") for j in (0, 1)))
            n += 1
    checks.ok(worst < 1e-4, "identity: the reference against itself moves no key or handle "
              "(%d keys, worst %.1e)" % (n, worst))
    st.new_take = new_take


def failures(checks, rig, names, st):
    """What the user sees when things go wrong, and the takes list's
    rename and delete: clear messages, nothing changed, no traceback."""
    from retimed_blender import operators, recording
    s = rt.session()
    # No camera on this daemon: take.start is refused (-32002).
    res, err = rt.op(bpy.ops.retimed.record, role="NEW")
    rec = recording.current()
    rt.pump_until(lambda: not rec.active, 20, "the refused take")
    checks.ok(rec.state == rec.FAILED and "Camera unavailable" in rec.message,
              "no camera: Record says so: %s" % rec.message)
    # A 3-sample take: nothing to match (the daemon refuses, -32004 no
    # impulses found): the add-on says so and applies nothing.
    before = {n: keys_of(rig, n) for n in names}
    import tempfile
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        f.write("t,s\n0,0\n0.0167,1\n0.0334,0\n")
    old_new = st.new_take
    res, err = rt.op(bpy.ops.retimed.take_import, filepath=f.name, role="NEW", name="tiny", frame_at_t0=4.0)
    rt.pump_until(lambda: st.new_take != old_new, 30, "the tiny import")
    checks.ok(st.new_take != old_new, "a 3-sample take imports")
    res, err = rt.op(bpy.ops.retimed.retime)
    run = operators.last_run()
    msg = run.message if run else err
    checks.ok(run is not None and not run.applied and "Retime failed, nothing changed" in msg
              and "Traceback" not in msg, "a 3-sample take: the retime says why: %s" % msg)
    rig = bpy.data.objects["RIG-Ball"]
    checks.ok(all(keys_of(rig, n) == before[n] for n in names), "a 3-sample take: no key changed")
    # Rename from the takes list (its name field), then delete.
    wm = bpy.context.window_manager
    rt.pump_until(lambda: any(t.take_id == st.new_take for t in wm.retimed_takes), 10, "the list")
    item = next((t for t in wm.retimed_takes if t.take_id == st.new_take), None)
    checks.ok(item is not None, "the takes list mirrors the daemon's (%d takes)" % len(wm.retimed_takes))
    if item is not None:
        tid = item.take_id
        item.name = "tiny, renamed"
        rt.pump_until(lambda: (s.take(tid) or {}).get("name") == "tiny, renamed", 10, "the rename")
        checks.ok((s.take(tid) or {}).get("name") == "tiny, renamed", "rename in the list renames the take")
        res, err = rt.op(bpy.ops.retimed.take_delete, take_id=tid)
        rt.pump_until(lambda: s.take(tid) is None, 10, "the delete")
        checks.ok(s.take(tid) is None and st.new_take == "", "delete removes the take (%s)" % (err or "ok"))


def main(checks, a):
    pair = os.path.join(a.shared, "data", "pairs", SCENE)
    for f in ("curves.json", "expected.json", "scene.json", "ref.csv", "new.csv"):
        if not os.path.exists(os.path.join(pair, f)):
            raise RuntimeError("missing test data %s (set RT_SHARED)" % os.path.join(pair, f))
    curves_doc = rt.read_json(os.path.join(pair, "curves.json"))
    expected = rt.read_json(os.path.join(pair, "expected.json"))["runs"][0]
    scene_json = rt.read_json(os.path.join(pair, "scene.json"))
    rt.install_addon(a.zip)
    d = rt.Daemon(a.build, a.work, source=None, name="shared").start()
    rt.set_socket(d.sock)
    checks.ok(rt.wait_connected(10), "the add-on connects to the daemon")

    scene = bpy.context.scene
    fps = scene_json["fps"]
    scene.render.fps, scene.render.fps_base = 60, 1.001
    # fps_base is a float32 in Blender: 1.001 is 1.00100005 there.
    checks.near(scene.render.fps / scene.render.fps_base, fps, 1e-4, "scene fps is the pair's")
    rig = build_rig(curves_doc)
    # Round trip: curves.json -> F-curves -> curves JSON keeps every key.
    # Blender recomputes auto, auto-clamped and vector handles itself (3.4
    # differs from the authors' Blender there by up to 0.75 frames): those
    # keys' handles are Blender's, so only their times, values and types
    # are compared. None of them is in a retimed channel's matched range.
    worst = 0.0
    for c in curves_doc["curves"]:
        for k0, k1 in zip(c["keys"], keys_of(rig, c["name"])):
            if {k0["hl_type"], k0["hr_type"]} & {"auto", "auto_clamped", "vector"}:
                k1 = dict(k1, hl=k0["hl"], hr=k0["hr"])
            worst = max(worst, abs(k0["t"] - k1["t"]), abs(k0["v"] - k1["v"]),
                        *(abs(k0[h][j] - k1[h][j]) for h in ("hl", "hr") for j in (0, 1)))
            if k0["hl_type"] != k1["hl_type"] or k0["hr_type"] != k1["hr_type"]:
                worst = float("inf")
    checks.ok(worst < 1e-3, "curves.json round-trips through Blender F-curves (worst %.1e)" % worst)

    # The takes: the pair's signals, imported through the add-on.
    f0 = scene_json["animation_frame_at_t0"]
    for role, csv, t0 in (("REFERENCE", "ref.csv", f0["ref"]), ("NEW", "new.csv", f0["new"])):
        res, err = rt.op(bpy.ops.retimed.take_import, filepath=os.path.join(pair, csv),
                         role=role, name="%s %s" % (SCENE, csv), frame_at_t0=t0)
        checks.ok(res == {'FINISHED'}, "take.import %s (%s)" % (csv, err or "ok"))
    st = scene.retimed
    rt.pump_until(lambda: st.ref_take and st.new_take, 60, "the imports")
    checks.ok(bool(st.ref_take and st.new_take), "both takes imported and chosen")

    # Bind what scene.json says the feature drives.
    drives = list(scene_json["features"].values())[0]["drives"]
    names = [x.split(": ", 1)[1] for x in drives]
    from retimed_blender import fcurves
    want = set()
    for n in names:
        dp, idx = fcurves.parse_channel_name(n)
        want.add((blender_path(dp), idx))
    for fc in rt.channels(rig):
        fc.select = (fc.data_path, fc.array_index) in want
    rig.select_set(True)
    res, err = rt.op(bpy.ops.retimed.bind, roi="FULL")
    checks.ok(res == {'FINISHED'} and len(st.bindings) == len(names),
              "bind: the %d driven channels (%d bound)" % (len(names), len(st.bindings)))
    st.feature = 'MAG'     # column s: the pair's feature as the CSVs hold it
    # The authors' retiming, for their expected.json (as the core's own
    # comparison, tests/unit/test_retime.c).
    st.daemon_params = "authors_compat=1"

    exp_matches = expected["matches_animation_frames_[ref,new]"]
    print("  authors' matches (frames): %s" % exp_matches)
    fig = []
    from retimed_blender import operators
    for reg in ("0", "1", "5"):
        st.regularization = float(reg)
        res, err = rt.op(bpy.ops.retimed.retime)
        checks.ok(res == {'FINISHED'}, "reg %s: retime sent (%s)" % (reg, err or "ok"))
        run = operators.last_run()
        checks.ok(run is not None and run.applied, "reg %s: applied (%s)" % (reg, run.message if run else ""))
        if run is None or not run.applied:
            continue
        doc = run.by_roi["FULL"].result
        ms = [(m["ref_frame"], m["new_frame"]) for m in doc["matches"]]
        print("  reg %s: our matches (frames): %s" % (reg, ", ".join("%.1f->%.1f" % m for m in ms)))
        print("  reg %s: edits %s; unmatched %s" % (reg, doc.get("edits"), doc.get("unmatched")))
        print("  reg %s: our warp: %s" % (reg, ", ".join("%.1f->%.1f%s" % (w["ref_frame"], w["new_frame"], "*" if w.get("snapped") else "") for w in doc.get("warp") or [])))
        print("  reg %s: their snapped: %s" % (reg, expected["snapped_matches_animation_frames_[ref_key,new]"]))
        if os.environ.get("RTB_DEBUG"):
            rig_ = bpy.data.objects["RIG-Ball"]
            for name in names:
                e = expected["retimed_curves_by_regularization_weight"][reg][name]
                for i, k in enumerate(keys_of(rig_, name)):
                    if i < len(e["time"]):
                        print("   %s %2d t %.2f/%.2f hr (%.2f,%.4f)/(%.2f,%.4f) hl (%.2f,%.4f)/(%.2f,%.4f)" % (
                            name[-7:], i, k["t"], e["time"][i], k["hr"][0]-k["t"], k["hr"][1]-k["v"],
                            e["handle_right"][i][0]-e["time"][i], e["handle_right"][i][1]-e["value"][i],
                            k["hl"][0]-k["t"], k["hl"][1]-k["v"],
                            e["handle_left"][i][0]-e["time"][i], e["handle_left"][i][1]-e["value"][i]))
        # Matches agree with the authors' interior ones within 2 frames.
        interior = exp_matches[1:-1]
        for (er, en) in interior:
            best = min(ms, key=lambda m: abs(m[1] - en)) if ms else (None, None)
            checks.near(best[1], en, T_TOL, "reg %s: the authors' match at new frame %.0f" % (reg, en))
        warp = doc.get("warp") or []
        lo = min(w["new_frame"] for w in warp)
        hi = max(w["new_frame"] for w in warp)
        lo, hi = max(lo, exp_matches[0][1]), min(hi, exp_matches[-1][1])
        exp_curves = expected["retimed_curves_by_regularization_weight"][reg]
        matched_t = [w["new_frame"] for w in warp if w.get("snapped")]
        theirs = expected["snapped_matches_animation_frames_[ref_key,new]"]
        their_t = [m[1] for m in theirs]
        snapdiff = snap_differences(warp, theirs)
        for a_, b_, why in snapdiff:
            print("  reg %s: new frames %g..%g placed by different warps: %s" % (reg, a_, b_, why))
        rig = bpy.data.objects["RIG-Ball"]
        for name in names:
            compare(checks, "reg %s %s" % (reg, name.split(".")[-1]), keys_of(rig, name),
                    exp_curves[name], lo, hi, matched_t, their_t, snapdiff, fig)
        ts = doc.get("tangent_scales") or {}
        ets = expected["tangent_scales_by_regularization_weight"][reg]
        print("  reg %s: tangent scales ours  L %s R %s" % (reg, [round(x, 3) for x in ts.get("left", [])],
                                                          [round(x, 3) for x in ts.get("right", [])]))
        print("  reg %s: tangent scales theirs L %s R %s" % (reg, [round(x, 3) for x in ets["left"]],
                                                           [round(x, 3) for x in ets["right"]]))
    identity(checks, rig, names, st, pair, f0["ref"])
    failures(checks, rig, names, st)
    print("FIGURES scene=%s (label, keys compared, outside, snap-affected, their max|dt|, "
          "max|dt| frames, max|dv|, right handle max |dt|,|dv|, left handle (matched keys) "
          "max |dt|,|dv|)" % SCENE)
    for f in fig:
        print("FIGURE %-22s %3d %3d %3d %6.2f %6.2f %8.1e %6.2f %8.4f %6.2f %8.4f" % f)
    d.stop()


if __name__ == "__main__":
    rt.run("blender_shared", main)
