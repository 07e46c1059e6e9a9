"""The add-on's operators (``retimed.*``).

Each one is thin: it checks what the user can fix (nothing bound, no take
chosen, not connected) and reports it with ``self.report``, then hands the
work to recording.py, retiming.py or the session, which do their socket
I/O off the main thread. Interactive invocations (a click) run modal and
report the outcome when the daemon answers. ``execute`` of Retime and
Import Take (scripts, ``blender -b``, render farms: no timers and no
modal operators run there) waits for the answer, pumping the session on
the main thread, and returns FINISHED or CANCELLED with the result
applied; the other operators' work is short or is a click's anyway.
"""

import os
import time

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty

from . import animdata, fcurves, preferences, props, recording, retiming, session
from .fcurves import CurvesError

ROLE_ITEMS = [("REFERENCE", "Reference", "Performed over the animation as it is"),
              ("NEW", "New timing", "Performed with the timing you want")]


def _session(op):
    s = session.get()
    if s is None:
        op.report({'ERROR'}, "The retimed add-on is not running (re-enable it).")
    return s


def _report_connection(op, s):
    """False (and a report) when the daemon is known to be unreachable."""
    if s.connected is False:
        op.report({'ERROR'}, s.error or "Not connected to the retimed daemon.")
        return False
    return True


def _auto_name(scene, role):
    s = session.get()
    n = 1 + sum(1 for t in (s.takes if s else []) if t.get("role") == role)
    return "%s %s %d" % (scene.name, "ref" if role == "reference" else "new", n)


# ---------------------------------------------------------------- connection

class RETIMED_OT_reconnect(bpy.types.Operator):
    """Connect to the daemon again and refresh status and takes"""
    bl_idname = "retimed.reconnect"
    bl_label = "Reconnect"

    def execute(self, context):
        path = preferences.socket_path(context)
        s = session.get()
        if s is not None and s.socket_path == path:
            s.refresh()
        else:
            session.start(path)
        return {'FINISHED'}


# ---------------------------------------------------------------- recording

class RETIMED_OT_record(bpy.types.Operator):
    """Record a take: the reference plays the animation from the start frame and stops at the end frame; the new timing needs no playback"""
    bl_idname = "retimed.record"
    bl_label = "Record"

    role: EnumProperty(items=ROLE_ITEMS, name="Role", default="REFERENCE")
    t0_us: StringProperty(
        name="Playback start (µs)", default="", options={'HIDDEN', 'SKIP_SAVE'},
        description="For scripts: the CLOCK_MONOTONIC instant (µs) at which "
                    "playback started, when it was started elsewhere")

    _timer = None

    def _begin(self, context):
        s = _session(self)
        if s is None or not _report_connection(self, s):
            return None
        scene = context.scene
        st = scene.retimed
        role = "reference" if self.role == "REFERENCE" else "new"
        play = role == "reference" or st.new_plays_animation
        if play and scene.frame_end <= scene.frame_start:
            self.report({'ERROR'}, "The scene's frame range is empty.")
            return None
        try:
            t0 = int(self.t0_us) if self.t0_us else None
        except ValueError:
            self.report({'ERROR'}, "t0_us must be an integer (µs)")
            return None
        name = st.take_name.strip() or _auto_name(scene, role)
        rec, err = recording.begin(
            s, scene, role, name, play,
            count_in_s=st.count_in if role == "new" else 0.0,
            max_s=st.new_max_s if role == "new" else 0.0, t0_us=t0)
        if rec is None:
            self.report({'ERROR'}, err)
        return rec

    def execute(self, context):
        rec = self._begin(context)
        if rec is None:
            return {'CANCELLED'}
        self.report({'INFO'}, "Recording %s take '%s'" % (rec.role, rec.name))
        return {'FINISHED'}

    def invoke(self, context, event):
        rec = self._begin(context)
        if rec is None:
            return {'CANCELLED'}
        self._rec = rec
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        rec = self._rec
        if event.type == 'ESC' and event.value == 'PRESS':
            rec.request_stop("Esc")
        if rec.active:
            return {'PASS_THROUGH'}
        context.window_manager.event_timer_remove(self._timer)
        self.report({rec.level}, rec.message)
        return {'FINISHED'} if rec.state == rec.DONE else {'CANCELLED'}


class RETIMED_OT_record_stop(bpy.types.Operator):
    """Stop the take being recorded"""
    bl_idname = "retimed.record_stop"
    bl_label = "Stop"

    def execute(self, context):
        rec = recording.current()
        if rec is None or not rec.active:
            self.report({'WARNING'}, "No take is recording.")
            return {'CANCELLED'}
        rec.request_stop("Stop pressed")
        return {'FINISHED'}


# ---------------------------------------------------------------- takes

class RETIMED_OT_take_use(bpy.types.Operator):
    """Use this take as the reference or as the new timing"""
    bl_idname = "retimed.take_use"
    bl_label = "Use Take"

    take_id: StringProperty()
    role: EnumProperty(items=ROLE_ITEMS, default="REFERENCE")

    def execute(self, context):
        tid = self.take_id or _active_take_id(context)
        if not tid:
            self.report({'ERROR'}, "No take selected.")
            return {'CANCELLED'}
        st = context.scene.retimed
        if self.role == "REFERENCE":
            st.ref_take = tid
        else:
            st.new_take = tid
        return {'FINISHED'}


def _active_take_id(context):
    wm = context.window_manager
    if 0 <= wm.retimed_takes_index < len(wm.retimed_takes):
        return wm.retimed_takes[wm.retimed_takes_index].take_id
    return ""


class RETIMED_OT_take_delete(bpy.types.Operator):
    """Delete the selected take from the daemon (cannot be undone)"""
    bl_idname = "retimed.take_delete"
    bl_label = "Delete Take"

    take_id: StringProperty()

    def invoke(self, context, event):
        return context.window_manager.invoke_confirm(self, event)

    def execute(self, context):
        s = _session(self)
        tid = self.take_id or _active_take_id(context)
        if s is None or not tid:
            if s is not None:
                self.report({'ERROR'}, "No take selected.")
            return {'CANCELLED'}

        def done(res):
            s.note("INFO", "Take %s deleted" % tid)
            s.refresh()
        s.request("take.delete", {"id": tid}, on_done=done)
        st = context.scene.retimed
        if st.ref_take == tid:
            st.ref_take = ""
        if st.new_take == tid:
            st.new_take = ""
        return {'FINISHED'}


class RETIMED_OT_take_import(bpy.types.Operator):
    """Import a take: a signal CSV (sent inline) or a video file the daemon can read"""
    bl_idname = "retimed.take_import"
    bl_label = "Import Take"

    filepath: StringProperty(subtype='FILE_PATH')
    filter_glob: StringProperty(default="*.csv;*.rtv;*.mp4;*.mov;*.mkv;*.avi", options={'HIDDEN'})
    role: EnumProperty(items=ROLE_ITEMS, name="Role", default="REFERENCE")
    name: StringProperty(name="Name", default="")
    frame_at_t0: FloatProperty(name="Frame at t = 0", default=1.0,
                               description="Animation frame at the take's t = 0")
    wait: BoolProperty(
        default=True, options={'HIDDEN', 'SKIP_SAVE'},
        description="Return once the daemon has imported the take (scripts); "
                    "the file browser's import does not wait")
    timeout: FloatProperty(name="Timeout (s)", default=600.0, min=0.0,
                           options={'HIDDEN', 'SKIP_SAVE'})

    def invoke(self, context, event):
        self.frame_at_t0 = context.scene.frame_start
        self.wait = False
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        s = _session(self)
        if s is None or not _report_connection(self, s):
            return {'CANCELLED'}
        path = bpy.path.abspath(self.filepath)
        role = "reference" if self.role == "REFERENCE" else "new"
        scene = context.scene
        params = {"name": self.name or os.path.basename(path) or role, "role": role,
                  "frame_at_t0": float(self.frame_at_t0),
                  "scene_fps": fcurves.scene_fps(scene)}
        if path.lower().endswith(".csv"):
            try:
                with open(path, "r", encoding="utf-8-sig") as f:
                    params["csv"] = f.read()
            except OSError as e:
                self.report({'ERROR'}, "Cannot read %s: %s" % (path, e.strerror))
                return {'CANCELLED'}
        else:
            params["path"] = os.path.abspath(path)
            # The panel's progress line; only where the daemon knows the
            # param (unknown params are refused).
            if "progress" in (s.server.get("capabilities") or []):
                params["progress"] = True
        scene_name = scene.name

        def done(res):
            take = res.get("take") or {}
            sc = bpy.data.scenes.get(scene_name)
            if sc is not None and take.get("id"):
                setattr(sc.retimed, "ref_take" if role == "reference" else "new_take", take["id"])
            s.note("INFO", "Imported %s take '%s' (%d samples)"
                   % (role, take.get("name"), int(take.get("n_samples") or 0)))
            s.refresh()

        def failed(err):
            s.note("ERROR", "Import failed: " + err.user_message())
        job = s.request("take.import", params, on_done=done, on_error=failed, long=True)
        if not self.wait:
            return {'FINISHED'}
        if not _wait(lambda: job.finished, self.timeout):
            self.report({'ERROR'}, "The daemon did not import %s within %.0f s."
                        % (os.path.basename(path), self.timeout))
            return {'CANCELLED'}
        if job.error is not None:
            self.report({'ERROR'}, "Import failed: " + job.error.user_message())
            return {'CANCELLED'}
        return {'FINISHED'}


# ---------------------------------------------------------------- bindings

def selected_channels(context):
    """(object, fcurve) for every selected F-curve of the selected objects
    (or the active one), in the action slot each object plays: the
    channels the Graph Editor or Dope Sheet shows selected."""
    obs = list(getattr(context, "selected_objects", None) or [])
    act_ob = getattr(context, "active_object", None)
    if act_ob is not None and act_ob not in obs:
        obs.append(act_ob)
    return [(ob, fc) for ob in obs for fc in animdata.selected_fcurves(ob)]


class RETIMED_OT_bind(bpy.types.Operator):
    """Bind the selected channels to a region of the camera picture"""
    bl_idname = "retimed.bind"
    bl_label = "Bind Selected Channels"
    bl_options = {'REGISTER', 'UNDO'}

    roi: EnumProperty(items=props.ROI_ITEMS, name="ROI", default="FULL")

    def execute(self, context):
        chans = selected_channels(context)
        if not chans:
            self.report({'ERROR'}, "Select the channels (F-curves) to bind in the "
                        "Graph Editor or Dope Sheet, with their objects selected.")
            return {'CANCELLED'}
        st = context.scene.retimed
        n_new = 0
        for ob, fc in chans:
            slot = animdata.slot_key(ob)
            b = next((b for b in st.bindings if b.object == ob and b.data_path == fc.data_path
                      and b.array_index == fc.array_index and b.slot == slot), None)
            if b is None:
                b = st.bindings.add()
                b.object, b.data_path, b.array_index = ob, fc.data_path, fc.array_index
                b.slot = slot
                n_new += 1
            b.roi = self.roi
        self.report({'INFO'}, "%d channel%s bound to %s (%d new)" % (
            len(chans), "" if len(chans) == 1 else "s", props.roi_name(self.roi), n_new))
        return {'FINISHED'}


class RETIMED_OT_unbind(bpy.types.Operator):
    """Remove the active binding"""
    bl_idname = "retimed.unbind"
    bl_label = "Remove Binding"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        st = context.scene.retimed
        if not 0 <= st.bindings_index < len(st.bindings):
            return {'CANCELLED'}
        st.bindings.remove(st.bindings_index)
        st.bindings_index = min(st.bindings_index, len(st.bindings) - 1)
        return {'FINISHED'}


class RETIMED_OT_bind_clear(bpy.types.Operator):
    """Remove every binding"""
    bl_idname = "retimed.bind_clear"
    bl_label = "Clear Bindings"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        context.scene.retimed.bindings.clear()
        return {'FINISHED'}


# ---------------------------------------------------------------- retime

_active = None      # the RetimeRun a modal Retime waits for
_last = None        # the last RetimeRun that ended (scripts, tests)


def pending():
    """The retime a click started and whose answer is awaited, or None."""
    return _active if _active is not None and not _active.done else None


def last_run():
    """The last retime that ended (applied or not), for scripts."""
    return _last


def _wait(pred, timeout_s):
    """Pumps the session on this (the main) thread until pred() or the
    timeout (0: none). Only execute() does this: a script or ``blender
    -b`` asked for the result, and no timer pumps in background mode."""
    s = session.get()
    end = time.monotonic() + timeout_s if timeout_s > 0 else None
    while not pred():
        if end is not None and time.monotonic() > end:
            return False
        s.pump()
        time.sleep(0.005)
    return True


def finish(run, push_undo):
    """Applies a finished run (or reports its failure). Returns
    (level, message)."""
    s = session.get()
    scene = bpy.data.scenes.get(run.scene_name)
    if scene is None:
        run.level, run.message = "ERROR", "The scene was deleted before the result came."
    elif run.failed:
        run.level = "ERROR"
        run.message = "Retime failed, nothing changed: " + "; ".join(run.errors())
    else:
        try:
            run.apply(scene)
            if push_undo:
                retiming.undo_push("Retime")
            for line in retiming.summary_lines(run.summary):
                print("retimed: " + line)
        except CurvesError as e:
            run.level, run.message = "ERROR", "Could not apply the result: %s" % e
    if s is not None:
        s.note(run.level, run.message)
    return run.level, run.message


class RETIMED_OT_retime(bpy.types.Operator):
    """Retime the bound channels from the reference take to the new take (one undo step; the original action is kept as <action>.orig)"""
    bl_idname = "retimed.retime"
    bl_label = "Retime"
    bl_options = {'REGISTER', 'UNDO'}

    timeout: FloatProperty(
        name="Timeout (s)", default=600.0, min=0.0, options={'SKIP_SAVE'},
        description="Scripts only (EXEC_DEFAULT): how long to wait for the daemon's "
                    "answer; 0 waits for ever")

    _timer = None

    def _start(self, context):
        s = _session(self)
        if s is None or not _report_connection(self, s):
            return None
        if pending() is not None:
            self.report({'ERROR'}, "A retime is already waiting for the daemon.")
            return None
        rec = recording.current()
        if rec is not None and rec.active:
            self.report({'ERROR'}, "A take is recording: stop it first.")
            return None
        run = retiming.RetimeRun(context.scene, keep_auto=preferences.keep_auto(context))
        try:
            for b in context.scene.retimed.bindings:
                act = animdata.action_of(b.object) if b.object else None
                if act is not None and act.get(fcurves.PROP_BACKUP_OF):
                    raise CurvesError("%s shows its original action (Compare): press "
                                      "Compare again before retiming." % b.object.name)
            run.gather(context.scene)
            run.send(s, context.scene)
        except CurvesError as e:
            self.report({'ERROR'}, str(e))
            return None
        return run

    def execute(self, context):
        """Scripts and ``blender -b``: waits for the daemon's answer and
        applies it before returning, so the keys are retimed when
        ``bpy.ops.retimed.retime('EXEC_DEFAULT')`` returns. Blocks the
        caller meanwhile (a click runs invoke(), which does not)."""
        global _last
        _last = None
        s = session.get()
        if s is not None and s.connected is None:
            _wait(lambda: s.connected is not None, 10.0)
        run = self._start(context)
        if run is None:
            return {'CANCELLED'}
        if not _wait(lambda: run.done, self.timeout):
            self.report({'ERROR'}, "The daemon did not answer within %.0f s; nothing "
                        "changed." % self.timeout)
            return {'CANCELLED'}
        # The UNDO flag pushes a step only with a UI; background mode
        # gets one from finish().
        level, msg = finish(run, push_undo=bpy.app.background)
        _last = run
        self.report({level}, msg)
        return {'FINISHED'} if run.applied else {'CANCELLED'}

    def invoke(self, context, event):
        run = self._start(context)
        if run is None:
            return {'CANCELLED'}
        global _active
        self._run = _active = run
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        context.workspace.status_text_set("Retiming: waiting for the daemon (Esc to ignore the answer)")
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        if event.type == 'ESC' and event.value == 'PRESS':
            self._end(context)
            self.report({'WARNING'}, "Retime cancelled: the answer will be ignored.")
            return {'CANCELLED'}
        if not self._run.done:
            return {'PASS_THROUGH'}
        global _last
        self._end(context)
        level, msg = finish(self._run, push_undo=False)   # the UNDO flag pushes
        _last = self._run
        self.report({level}, msg)
        return {'FINISHED'} if self._run.applied else {'CANCELLED'}

    def _end(self, context):
        global _active
        _active = None
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)


def _bound_actions(scene):
    """(object, action, slots) for each bound object: the slots its
    bindings recorded ("" before Blender 4.4)."""
    out = {}
    for b in scene.retimed.bindings:
        act = animdata.action_of(b.object) if b.object else None
        if act is not None:
            ob, _, slots = out.setdefault(b.object.name, (b.object, act, []))
            if b.slot not in slots:
                slots.append(b.slot)
    return list(out.values())


class RETIMED_OT_revert(bpy.types.Operator):
    """Put the bound actions back to their original timing (from <action>.orig)"""
    bl_idname = "retimed.revert"
    bl_label = "Revert to Original"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        scene = context.scene
        n = 0
        for ob, act, slots in _bound_actions(scene):
            if act.get(fcurves.PROP_BACKUP_OF):
                self.report({'ERROR'}, "%s shows its original (Compare): press Compare again first." % ob.name)
                return {'CANCELLED'}
            n += fcurves.revert_action(act, slots)
        if n == 0:
            self.report({'WARNING'}, "Nothing to revert: no bound action has been retimed.")
            return {'CANCELLED'}
        fcurves.clear_markers(scene)
        scene.retimed.last_result = ""
        if bpy.app.background:   # the UNDO flag only pushes with a UI
            retiming.undo_push("Revert to Original")
        self.report({'INFO'}, "Reverted %d channel%s to the original timing" % (n, "" if n == 1 else "s"))
        return {'FINISHED'}


class RETIMED_OT_compare(bpy.types.Operator):
    """Switch the bound objects between the retimed action and the original, to compare"""
    bl_idname = "retimed.compare"
    bl_label = "Compare with Original"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        n = 0
        for ob, act, slots in _bound_actions(context.scene):
            of = act.get(fcurves.PROP_BACKUP_OF)
            other = bpy.data.actions.get(of) if of else fcurves.backup_of(act)
            if other is not None:
                # The copy has the same slot identifiers: keep the slot.
                animdata.assign(ob, other, slots[0])
                n += 1
        if n == 0:
            self.report({'WARNING'}, "Nothing to compare: no bound action has been retimed.")
            return {'CANCELLED'}
        return {'FINISHED'}


CLASSES = (RETIMED_OT_reconnect, RETIMED_OT_record, RETIMED_OT_record_stop,
           RETIMED_OT_take_use, RETIMED_OT_take_delete, RETIMED_OT_take_import,
           RETIMED_OT_bind, RETIMED_OT_unbind, RETIMED_OT_bind_clear,
           RETIMED_OT_retime, RETIMED_OT_revert, RETIMED_OT_compare)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)


def unregister():
    global _active, _last
    _active = _last = None
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
