"""The add-on's operators (``retimed.*``).

Each one is thin: it checks what the user can fix (nothing bound, no take
chosen, not connected) and reports it with ``self.report``, then hands the
work to recording.py, retiming.py or the session, which do their socket
I/O off the main thread. Interactive invocations (a click) run modal and
report the outcome when the daemon answers; ``execute`` (scripts, tests in
background mode where modal operators and timers do not run) starts the
same work and returns at once, the session pump finishing it.
"""

import os

import bpy
from bpy.props import EnumProperty, FloatProperty, StringProperty

from . import fcurves, preferences, props, recording, retiming, session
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

    def invoke(self, context, event):
        self.frame_at_t0 = context.scene.frame_start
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
        s.request("take.import", params, on_done=done, on_error=failed, long=True)
        return {'FINISHED'}


# ---------------------------------------------------------------- bindings

def selected_channels(context):
    """(object, fcurve) for every selected F-curve of the selected objects
    (or the active one): the channels the Graph Editor or Dope Sheet shows
    selected."""
    obs = list(getattr(context, "selected_objects", None) or [])
    act_ob = getattr(context, "active_object", None)
    if act_ob is not None and act_ob not in obs:
        obs.append(act_ob)
    out = []
    for ob in obs:
        ad = ob.animation_data
        if ad is None or ad.action is None:
            continue
        for fc in ad.action.fcurves:
            if fc.select:
                out.append((ob, fc))
    return out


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
            b = next((b for b in st.bindings if b.object == ob and b.data_path == fc.data_path
                      and b.array_index == fc.array_index), None)
            if b is None:
                b = st.bindings.add()
                b.object, b.data_path, b.array_index = ob, fc.data_path, fc.array_index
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

_pending = None     # the RetimeRun an execute() started, applied by _tick


def pending():
    return _pending


def _tick():
    """Session ticker: applies a retime started by execute() once every
    group has its answer, as one undo step."""
    global _pending
    run = _pending
    if run is None or not run.done:
        return
    _pending = None
    finish(run, push_undo=True)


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

    _timer = None

    def _start(self, context):
        s = _session(self)
        if s is None or not _report_connection(self, s):
            return None
        if _pending is not None and not _pending.done:
            self.report({'ERROR'}, "A retime is already waiting for the daemon.")
            return None
        rec = recording.current()
        if rec is not None and rec.active:
            self.report({'ERROR'}, "A take is recording: stop it first.")
            return None
        run = retiming.RetimeRun(context.scene, keep_auto=preferences.keep_auto(context))
        try:
            for b in context.scene.retimed.bindings:
                ad = b.object.animation_data if b.object else None
                if ad and ad.action and ad.action.get(fcurves.PROP_BACKUP_OF):
                    raise CurvesError("%s shows its original action (Compare): press "
                                      "Compare again before retiming." % b.object.name)
            run.gather(context.scene)
            run.send(s, context.scene)
        except CurvesError as e:
            self.report({'ERROR'}, str(e))
            return None
        return run

    def execute(self, context):
        global _pending
        run = self._start(context)
        if run is None:
            return {'CANCELLED'}
        _pending = run
        self.report({'INFO'}, "Retiming %d channel group(s)..." % len(run.groups))
        return {'FINISHED'}

    def invoke(self, context, event):
        run = self._start(context)
        if run is None:
            return {'CANCELLED'}
        self._run = run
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
        self._end(context)
        level, msg = finish(self._run, push_undo=False)   # the UNDO flag pushes
        self.report({level}, msg)
        return {'FINISHED'} if self._run.applied else {'CANCELLED'}

    def _end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)


def _bound_actions(scene):
    out = {}
    for b in scene.retimed.bindings:
        ad = b.object.animation_data if b.object else None
        if ad and ad.action:
            out[b.object.name] = (b.object, ad.action)
    return list(out.values())


class RETIMED_OT_revert(bpy.types.Operator):
    """Put the bound actions back to their original timing (from <action>.orig)"""
    bl_idname = "retimed.revert"
    bl_label = "Revert to Original"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        scene = context.scene
        n = 0
        for ob, act in _bound_actions(scene):
            if act.get(fcurves.PROP_BACKUP_OF):
                self.report({'ERROR'}, "%s shows its original (Compare): press Compare again first." % ob.name)
                return {'CANCELLED'}
            n += fcurves.revert_action(act)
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
        for ob, act in _bound_actions(context.scene):
            of = act.get(fcurves.PROP_BACKUP_OF)
            if of and of in bpy.data.actions:
                ob.animation_data.action = bpy.data.actions[of]
                n += 1
            else:
                orig = fcurves.backup_of(act)
                if orig is not None:
                    ob.animation_data.action = orig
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
    global _pending
    _pending = None
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
