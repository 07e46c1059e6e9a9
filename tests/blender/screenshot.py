"""The add-on's panel in a real Blender UI (not background mode), saved as
a PNG: tests/cli/test_blender_panel.sh runs it under Xvfb to check that
every panel draws without an error, and it makes docs/blender-panel.png:

    RTB_SCREENSHOT=$PWD/docs/blender-panel.png sh tests/cli/test_blender_panel.sh

With a window, Blender runs its event loop: the add-on's own timer pumps
the session, and this script sequences its steps with bpy.app.timers. The
daemon is real, its camera the virtual V4L2 device replaying a fixture
in a loop (so the meter moves); two takes are imported from the fixture
videos, a bouncing ball is bound and retimed, so every part of the panel
has something to show. Then the Graph Editor's sidebar is opened on the
Retime tab and the area is saved with screen.screenshot_area.

Being a real UI, it also checks what background mode cannot: Record
Reference as a click (modal) with Blender's own playback, stopped by the
add-on at the end frame; Retime as a click (modal, the operator's UNDO
flag makes the undo step), undone and redone with ed.undo/ed.redo.
"""

import os
import sys
import time
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rtb_common as rt  # noqa: E402

import bpy  # noqa: E402

A = rt.parse_args()
FX = A.fixtures        # gen_pairs' (tests/blender/lib.sh): ref, new
STATE = {"step": 0, "t": time.monotonic(), "errors": []}
checks = rt.Checks("blender_panel")


def log(msg):
    print("screenshot: " + msg)
    sys.stdout.flush()


def setup_ui():
    """The biggest area as a Graph Editor (curves, markers) with its
    sidebar open, the view fitted to the curves."""
    win = bpy.context.window_manager.windows[0]
    scr = win.screen
    big = max(scr.areas, key=lambda a: a.width * a.height)
    big.type = 'GRAPH_EDITOR'
    space = big.spaces.active
    space.show_region_ui = True
    space.use_normalization = False
    ui = next(r for r in big.regions if r.type == 'UI')
    win_region = next(r for r in big.regions if r.type == 'WINDOW')
    with bpy.context.temp_override(window=win, screen=scr, area=big, region=win_region):
        bpy.ops.graph.view_all()
    return win, big, ui


def pick_tab(win, ui, steps):
    """Blender 3.4 has no API to choose a sidebar tab: Ctrl+wheel over the
    region cycles them, so simulate that (Blender runs with
    --enable-event-simulate); 4.1+ sets region.active_panel_category."""
    if hasattr(ui, "active_panel_category"):
        try:
            ui.active_panel_category = "Retime"
            return
        except Exception:
            pass
    x, y = ui.x + ui.width // 2, ui.y + ui.height // 2
    win.event_simulate(type='MOUSEMOVE', value='NOTHING', x=x, y=y)
    for _ in range(steps):
        win.event_simulate(type='WHEELDOWNMOUSE', value='PRESS', x=x, y=y, ctrl=True)
    # Away from the buttons, so no tooltip shows in the picture.
    win.event_simulate(type='MOUSEMOVE', value='NOTHING', x=ui.x - 300, y=ui.y + 40)


def build():
    scene = bpy.context.scene
    import test_live
    ref = rt.read_json(os.path.join(FX, "ref.json"))
    contacts = [1 + round(i["t"] * test_live.FPS) for i in ref["impulses"]]
    ball = test_live.build_scene(contacts)
    for ob in list(scene.objects):
        if ob.name in ("Cube",):
            bpy.data.objects.remove(ob)
    for fc in rt.channels(ball):
        fc.select = fc.data_path == "scale" or (fc.data_path == "location" and fc.array_index == 2)
    for ob in scene.objects:
        ob.select_set(ob == ball)
    bpy.context.view_layer.objects.active = ball
    bpy.ops.retimed.bind(roi="FULL")
    return ball


def tick():
    """The script's steps, one per timer call, never blocking."""
    try:
        return step()
    except Exception:
        traceback.print_exc()
        checks.ok(False, "the screenshot script ran without an exception")
        finish()
        return None


def step():
    st = STATE
    n = st["step"]
    if n == 0:
        # Reloading the start-up file without the splash closes the splash
        # screen (a file given on the command line would too).
        bpy.ops.wm.read_homefile(use_splash=False)
        st["step"] = 0.5
        return 0.3
    if n == 0.5:
        rt.install_addon(A.zip)
        # The big 3D viewport goes first: software GL under Xvfb redraws it
        # at about a frame a second, which would starve the event loop.
        st["win"], st["area"], st["ui"] = setup_ui()
        d = rt.Daemon(A.build, A.work, source=os.path.join(FX, "new.rtv"), name="panel",
                      loop=True)
        d.start()
        st["daemon"] = d
        rt.set_socket(d.sock)
        st["step"], st["t"] = 1, time.monotonic()
        return 0.2
    s = rt.session()
    if n == 1:
        # A reference take with real playback: the operator as a click runs
        # it (modal), Blender plays from the start frame, the add-on's
        # frame handler stops the take at the end frame.
        if not s.connected:
            if time.monotonic() - st["t"] > 15:
                checks.ok(False, "the add-on connects: %s" % s.error)
                return finish()
            return 0.2
        scene = bpy.context.scene
        scene.frame_start, scene.frame_end = 1, 60
        scene.render.fps, scene.render.fps_base = 60, 1.001
        win = bpy.context.window_manager.windows[0]
        area = max(win.screen.areas, key=lambda a: a.width * a.height)
        with bpy.context.temp_override(window=win, screen=win.screen, area=area):
            r = bpy.ops.retimed.record('INVOKE_DEFAULT', role='REFERENCE')
        checks.ok(r == {'RUNNING_MODAL'}, "Record Reference runs modal (%s)" % r)
        st["step"], st["t"] = 1.5, time.monotonic()
        return 0.1
    if n == 1.5:
        from retimed_blender import recording
        rec = recording.current()
        win = bpy.context.window_manager.windows[0]
        if rec is not None and rec.active:
            st["saw_playing"] = st.get("saw_playing") or win.screen.is_animation_playing
            if os.environ.get("RTB_DEBUG") and int((time.monotonic() - st["t"]) * 2) != st.get("dbg"):
                st["dbg"] = int((time.monotonic() - st["t"]) * 2)
                log("t=%.1f frame %d sync %s playing %s" % (time.monotonic() - st["t"], bpy.context.scene.frame_current,
                    bpy.context.scene.sync_mode, win.screen.is_animation_playing))
            if time.monotonic() - st["t"] > 20:
                log("recorder %s playing=%s frame=%d screen playing=%s messages=%s" % (
                    rec.state, rec.playing, bpy.context.scene.frame_current,
                    win.screen.is_animation_playing, list(s.messages)))
                checks.ok(False, "the reference take ends at the end frame")
                return finish()
            return 0.05
        take = rec.take or {}
        dur = float(take.get("duration_s") or 0)
        checks.ok(rec.state == rec.DONE, "real playback: take saved (%s)" % rec.message)
        checks.ok(st.get("saw_playing"), "real playback: Blender played the animation")
        checks.ok(not win.screen.is_animation_playing, "real playback: stopped at the end frame")
        # Playback kept real time (frames dropped when drawing is slow, as
        # under Xvfb): the end frame came 59 frames / 59.94 fps after t = 0.
        # The take itself runs on until take.stop reaches the daemon.
        el = (rec.end_us - rec.t0_us) / 1e6 if rec.end_us else -1
        checks.ok(0.95 <= el < 1.6, "real playback: the end frame came %.2f s after t = 0 (59 frames: 0.98 s)" % el)
        checks.ok(dur >= el - 0.05, "real playback: the take covers the playback (%.2f s)" % dur)
        checks.ok(take.get("frame_at_t0") == 1.0, "real playback: t = 0 is frame 1 (%s)" % take.get("frame_at_t0"))
        st["step"] = 1.8
        return 0.2
    if n == 1.8:
        # The takes the picture shows: the two fixture videos, imported.
        for role, f, name in (("reference", "ref.rtv", "bounce reference"),
                              ("new", "new.rtv", "bounce, faster")):
            s.request("take.import", {"name": name, "role": role,
                                      "path": os.path.join(FX, f),
                                      "frame_at_t0": 1.0, "scene_fps": 60 / 1.001},
                      long=True, on_done=lambda r, role=role: STATE.setdefault("takes", {}).update({role: r["take"]["id"]}),
                      on_error=lambda e: STATE["errors"].append(e.user_message()))
        st["step"], st["t"] = 2, time.monotonic()
        return 0.2
    if n == 2:
        if len(st.get("takes", {})) == 2:
            build()
            sc = bpy.context.scene.retimed
            sc.ref_take, sc.new_take = st["takes"]["reference"], st["takes"]["new"]
            bpy.ops.ed.undo_push(message="set-up")
            win = bpy.context.window_manager.windows[0]
            with bpy.context.temp_override(window=win, screen=win.screen):
                r = bpy.ops.retimed.retime('INVOKE_DEFAULT')     # modal, as a click
            checks.ok(r == {'RUNNING_MODAL'}, "Retime runs modal (%s)" % r)
            s.refresh()
            st["step"], st["t"] = 3, time.monotonic()
        elif st["errors"] or time.monotonic() - st["t"] > 60:
            checks.ok(False, "imports: %s" % st["errors"])
            return finish()
        return 0.2
    if n == 3:
        if bpy.context.scene.retimed.last_result:
            checks.ok(True, "the retime is applied")
            win = bpy.context.window_manager.windows[0]
            with bpy.context.temp_override(window=win, screen=win.screen):
                bpy.ops.ed.undo()
            checks.ok(not bpy.context.scene.retimed.last_result and
                      bpy.data.actions.get("BallAction.orig") is None,
                      "UI undo: one step takes the retime back (the operator's UNDO flag)")
            with bpy.context.temp_override(window=win, screen=win.screen):
                bpy.ops.ed.redo()
            checks.ok(bool(bpy.context.scene.retimed.last_result), "UI redo: the retime is back")
            st["win"], st["area"], st["ui"] = setup_ui()    # fits the view to the curves
            pick_tab(st["win"], st["ui"], 3)
            bpy.context.scene.frame_set(100)
            st["step"], st["t"] = 4, time.monotonic()
        elif time.monotonic() - st["t"] > 60:
            checks.ok(False, "the retime finishes")
            return finish()
        return 0.2
    if n == 4:
        # Let the meter move and the UI redraw a few times.
        if time.monotonic() - st["t"] < 2.5:
            return 0.1
        out = os.path.abspath(A.out or os.path.join(A.work, "blender-panel.png"))
        win, area = st["win"], st["area"]
        with bpy.context.temp_override(window=win, screen=win.screen, area=area):
            bpy.ops.screen.screenshot_area(filepath=out)
        checks.ok(os.path.getsize(out) > 10000, "screenshot written: %s (%d bytes)" % (out, os.path.getsize(out)))
        log("wrote " + out)
        return finish()
    return None


def finish():
    rt.stop_all_daemons()
    checks.ok(True, "done")
    print("RTB-VERDICT %s %s checks=%d failed=%d" % (
        checks.name, "PASS" if not checks.failed else "FAIL", checks.n, len(checks.failed)))
    sys.stdout.flush()
    os._exit(1 if checks.failed else 0)


bpy.app.timers.register(tick, first_interval=0.5, persistent=True)
