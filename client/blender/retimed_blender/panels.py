"""The sidebar (N panel, tab "Retime") of the Graph Editor and the Dope
Sheet: connection and camera, the live signal meter, recording, takes,
bindings, retime and its results.

Panels only read state (the session's, the scene's) and call operators;
they never wait on the daemon. The session tells ``on_session_change``
when something changed, which tags these regions for redraw, so the meter
moves at the signal's event rate without polling from draw().
"""

import json
import textwrap

import bpy

from . import client_adapter, props, recording, retiming, session

SPACES = ("GRAPH_EDITOR", "DOPESHEET_EDITOR")
_ROLE_ICON = {"reference": 'PLAY', "new": 'TIME'}
_CAM_ICON = {"streaming": 'OUTLINER_OB_CAMERA', "idle": 'CAMERA_DATA',
             "absent": 'ERROR', "error": 'ERROR'}


_ICONS = None


def _load_icons():
    """This Blender's icon names, read once at register(): icon names come
    and go between versions, and an unknown one is an error in draw().
    Read from a struct property's enum, not a function parameter's, and
    never inside draw(): Blender 3.4 crashed once reading the latter
    there (a first draw right after an undo and redo)."""
    global _ICONS
    try:
        _ICONS = frozenset(
            bpy.types.Property.bl_rna.properties["icon"].enum_items.keys())
    except (AttributeError, KeyError, TypeError):
        _ICONS = None


def _i(name):
    """The icon if this Blender has it, else none (every name when the
    list could not be read)."""
    if _ICONS is None:
        return name
    return name if name in _ICONS else 'NONE'


def _wrap(layout, text, icon='NONE', context=None, width_px=None):
    """Labels do not wrap in Blender: split by the region's width."""
    w = width_px or (context.region.width if context and context.region else 300)
    chars = max(16, int((w - 40) / (7.2 * bpy.context.preferences.system.ui_scale)))
    lines = textwrap.wrap(text, chars) or [""]
    col = layout.column(align=True)
    for i, line in enumerate(lines):
        col.label(text=line, icon=_i(icon if i == 0 else 'BLANK1' if icon != 'NONE' else 'NONE'))


def _take_label(s, tid):
    if not tid:
        return "none chosen"
    t = s.take(tid) if s else None
    if t is None:
        return tid
    return t.get("name", tid)


def _meter(layout, factor, text):
    if hasattr(layout, "progress"):          # Blender 4.0+
        layout.progress(factor=factor, type='BAR', text=text)
    else:
        layout.prop(bpy.context.window_manager, "retimed_meter", text=text, slider=True)


class _Base:
    bl_region_type = 'UI'
    bl_category = "Retime"


class RETIMED_UL_takes(bpy.types.UIList):
    """The daemon's takes, newest first; double-click a name to rename
    it. The take chosen as reference shows R, the new one N."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        st = context.scene.retimed
        row = layout.row(align=True)
        row.label(text="", icon=_i(_ROLE_ICON.get(item.role, 'QUESTION')))
        row.prop(item, "name", text="", emboss=False)
        mark = "R" if item.take_id == st.ref_take else ("N" if item.take_id == st.new_take else "")
        if mark:
            sub = row.row(align=True)
            sub.alignment = 'RIGHT'
            sub.label(text=mark)


def _short_channel(b):
    """'Z Location' style, as Blender's channel list names them, with the
    bone for pose channels: short enough for the sidebar."""
    dp, idx = b.data_path, b.array_index
    bone = ""
    if dp.startswith("pose.bones["):
        bone = dp[len("pose.bones[") + 1:dp.index("]") - 1] + " "
        dp = dp[dp.index("]") + 2:]
    prop = dp.rsplit(".", 1)[-1]
    axes = "WXYZ" if "quaternion" in prop or "axis_angle" in prop else "XYZ"
    ax = axes[idx] if idx < len(axes) else str(idx)
    return "%s%s %s" % (bone, ax, prop.replace("_", " ").title())


class RETIMED_UL_bindings(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        # The ROI as text: a dropdown this narrow reads "F"; Bind to
        # changes it.
        ob = item.object
        act = context.active_object
        name = _short_channel(item) if ob is not None and ob == act else \
            "%s: %s" % (ob.name if ob else "(deleted)", _short_channel(item))
        layout.label(text="%s, %s" % (name, props.roi_name(item.roi)), icon=_i('FCURVE'))


def _preview_box(box, rec):
    """The live match preview while the new take records; after it, the
    whole takes' correspondence in its place (recording.Preview)."""
    pv = rec.preview
    if pv is None:
        return
    if rec.active or (pv.final is None and not pv.final_error):
        box.label(text="Live: " + pv.count_text(), icon=_i('VIEWZOOM'))
        for line in pv.lines():
            box.label(text=line, icon=_i('MARKER_HLT') if "matched" in line else _i('ERROR'))
        if pv.stopped:
            _wrap(box, "Preview stopped (%s); the take records on." % pv.stopped, icon=_i('INFO'))
    elif pv.final is not None:
        box.label(text="Correspondence: %d pair%s, %d unmatched (the preview had %d)"
                  % (pv.final[0], "" if pv.final[0] == 1 else "s", pv.final[1], len(pv.matches)),
                  icon=_i('CHECKMARK'))
    else:
        _wrap(box, "Correspondence: " + pv.final_error, icon=_i('ERROR'))


def _make(space):
    """The panel set for one editor (Blender wants one class per space)."""
    tag = space.split("_")[0].lower()
    main_id = "RETIMED_PT_%s_main" % tag

    class Main(_Base, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Retime"
        bl_idname = main_id

        def draw(self, context):
            lay = self.layout
            s = session.get()
            ok, why = client_adapter.available()
            if not ok:
                _wrap(lay, why, 'ERROR', context)
                return
            if s is None:
                lay.label(text="Add-on not running", icon=_i('ERROR'))
                return
            # One line when all is well: the camera's state (the daemon
            # answers, or it could not say); details only when not.
            box = lay.box()
            col = box.column(align=True)
            row = col.row()
            cam = s.camera or {}
            state = cam.get("state")
            if s.connected and state:
                row.label(text="Camera %s" % state, icon=_i(_CAM_ICON.get(state, 'QUESTION')))
            elif s.connected:
                row.label(text="Daemon connected", icon=_i('LINKED'))
            elif s.connected is None:
                row.label(text="Connecting...", icon=_i('SORTTIME'))
            else:
                row.label(text="Not connected", icon=_i('UNLINKED'))
            row.operator("retimed.reconnect", text="", icon=_i('FILE_REFRESH'), emboss=False)
            if s.connected is False and s.error:
                _wrap(col, s.error, context=context)
            if s.connected and cam.get("width"):
                col.label(text="%dx%d, %.0f fps" % (cam.get("width", 0), cam.get("height", 0),
                                                    float(cam.get("fps") or 0.0)), icon=_i('BLANK1'))
            drops = cam.get("drops") or {}
            nd = int(drops.get("ring") or 0) + int(drops.get("capture") or 0)
            if nd:
                col.label(text="%d frames dropped" % nd, icon=_i('ERROR'))
            sc = context.scene.retimed
            col = lay.column(align=True)
            row = col.row(align=True)
            row.label(text="Live signal", icon=_i('RNDCURVE'))
            row.prop(sc, "meter_roi", text="")
            feat = "MAG" if sc.feature == "AUTO" else sc.feature
            c = props.signal_column(sc.meter_roi, feat)
            v = s.signal.get(c)
            peak = max(s.peaks.get(c, 0.0), 1e-9)
            f = min(1.0, abs(v) / peak) if isinstance(v, (int, float)) else 0.0
            what = props.column_label(c)
            _meter(col, f, what if isinstance(v, (int, float)) else "%s: no signal" % what)
            for line in s.progress_lines():
                col.label(text=line, icon=_i('TIME'))
            # Only what needs attention: outcomes show in Last Retime and
            # in the status bar.
            for level, text in list(s.messages)[-1:]:
                if level in ('ERROR', 'WARNING'):
                    _wrap(lay, text, 'ERROR', context)

    class Record(_Base, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Record"
        bl_idname = "RETIMED_PT_%s_record" % tag
        bl_parent_id = main_id

        def draw(self, context):
            lay = self.layout
            st = context.scene.retimed
            rec = recording.current()
            if rec is not None and rec.active:
                box = lay.box()
                cd = rec.countdown_s()
                txt = ("Count-in %.1f s" % cd) if cd > 0 else \
                    "Recording %s" % rec.role
                box.label(text=txt, icon=_i('REC'))
                box.label(text=rec.name, icon=_i('BLANK1'))
                _preview_box(box, rec)
                row = box.row()
                row.scale_y = 1.4
                row.operator("retimed.record_stop", text="Stop", icon=_i('SNAP_FACE'))
                return
            if rec is not None and rec.preview is not None and rec.state == rec.DONE:
                _preview_box(lay.box(), rec)
            col = lay.column(align=True)
            col.scale_y = 1.2
            op = col.operator("retimed.record", text="Record Reference", icon=_i('REC'))
            op.role = 'REFERENCE'
            op = col.operator("retimed.record", text="Record New Timing", icon=_i('TIME'))
            op.role = 'NEW'

    class RecordOptions(_Base, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Take Options"
        bl_idname = "RETIMED_PT_%s_record_options" % tag
        bl_parent_id = "RETIMED_PT_%s_record" % tag
        bl_options = {'DEFAULT_CLOSED'}

        def draw(self, context):
            st = context.scene.retimed
            split = self.layout.split(factor=0.3, align=True)
            split.label(text="Name")
            split.prop(st, "take_name", text="")
            col = self.layout.column(align=True)
            col.label(text="New timing:")
            col.prop(st, "count_in")
            col.prop(st, "new_max_s")
            if st.new_max_s == 0:
                col.label(text="0 = unlimited: stops on Stop or Esc", icon=_i('INFO'))
            col.prop(st, "new_plays_animation")
            col.prop(st, "live_preview")

    class Takes(_Base, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Takes"
        bl_idname = "RETIMED_PT_%s_takes" % tag
        bl_parent_id = main_id

        def draw(self, context):
            lay = self.layout
            wm = context.window_manager
            st = context.scene.retimed
            s = session.get()
            row = lay.row()
            row.template_list("RETIMED_UL_takes", "", wm, "retimed_takes", wm,
                              "retimed_takes_index", rows=3)
            col = row.column(align=True)
            col.operator("retimed.take_delete", text="", icon=_i('X'))
            col.operator("retimed.reconnect", text="", icon=_i('FILE_REFRESH'))
            lay.operator("retimed.take_import", text="Import Take...", icon=_i('IMPORT'))
            split = lay.split(factor=0.18, align=True)
            split.label(text="Use")
            row = split.row(align=True)
            row.operator("retimed.take_use", text="Reference").role = 'REFERENCE'
            row.operator("retimed.take_use", text="New").role = 'NEW'
            # The list marks the chosen takes R and N; names show in full
            # only when a take is not in the list (another user's, gone).
            for what, tid in (("Reference", st.ref_take), ("New", st.new_take)):
                if not tid or (s is not None and s.take(tid) is None):
                    lay.label(text="%s: %s" % (what, _take_label(s, tid)), icon=_i('ERROR') if tid else 'NONE')

    class Bindings(_Base, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Bindings"
        bl_idname = "RETIMED_PT_%s_bindings" % tag
        bl_parent_id = main_id

        def draw(self, context):
            lay = self.layout
            st = context.scene.retimed
            row = lay.row(align=True)
            row.operator("retimed.bind", text="Bind to", icon=_i('LINKED')).roi = st.bind_roi
            row.prop(st, "bind_roi", text="")
            row = lay.row()
            row.template_list("RETIMED_UL_bindings", "", st, "bindings", st,
                              "bindings_index", rows=2, maxrows=3)
            col = row.column(align=True)
            col.operator("retimed.unbind", text="", icon=_i('REMOVE'))
            col.operator("retimed.bind_clear", text="", icon=_i('TRASH'))

    class Retime(_Base, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Retime"
        bl_idname = "RETIMED_PT_%s_retime" % tag
        bl_parent_id = main_id

        def draw(self, context):
            lay = self.layout
            st = context.scene.retimed
            col = lay.column(align=True)
            split = col.split(factor=0.3, align=True)
            split.label(text="Signal")
            split.prop(st, "feature", text="")
            col.prop(st, "regularization")
            col.prop(st, "amplitude")
            col.prop(st, "markers")
            row = lay.row()
            row.scale_y = 1.4
            row.operator("retimed.retime", icon=_i('MOD_TIME'))

    class Result(_Base, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Last Retime"
        bl_idname = "RETIMED_PT_%s_result" % tag
        bl_parent_id = main_id

        @classmethod
        def poll(cls, context):
            return bool(context.scene.retimed.last_result)

        def draw(self, context):
            try:
                summary = json.loads(context.scene.retimed.last_result)
            except ValueError:
                return
            lay = self.layout
            row = lay.row(align=True)
            row.operator("retimed.compare", icon=_i('UV_SYNC_SELECT'), text="Compare")
            row.operator("retimed.revert", icon=_i('LOOP_BACK'), text="Revert")
            col = lay.column(align=True)
            col.label(text="At %s" % summary.get("time", ""), icon=_i('INFO'))
            for line in retiming.summary_lines(summary):
                _wrap(col, line.strip(), context=context)

    class Advanced(_Base, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Advanced"
        bl_idname = "RETIMED_PT_%s_advanced" % tag
        bl_parent_id = main_id
        bl_options = {'DEFAULT_CLOSED'}

        def draw(self, context):
            lay = self.layout
            st = context.scene.retimed
            lay.prop(st, "time_only_handles")
            lay.label(text="Daemon parameters (NAME=VALUE):")
            lay.prop(st, "daemon_params", text="")

    return (Main, Record, RecordOptions, Takes, Bindings, Retime, Result, Advanced)


CLASSES = (RETIMED_UL_takes, RETIMED_UL_bindings) + _make(SPACES[0]) + _make(SPACES[1])


def on_session_change(kind):
    """Session listener (main thread): mirrors the take list and redraws."""
    wm = bpy.context.window_manager
    if wm is None:
        return
    s = session.get()
    if kind == "takes" and s is not None:
        props.sync_takes(wm, s.takes)
    for win in wm.windows:
        scr = win.screen
        if scr is None:
            continue
        for area in scr.areas:
            if area.type in SPACES:
                for region in area.regions:
                    if region.type == 'UI':
                        region.tag_redraw()


def register():
    _load_icons()
    for c in CLASSES:
        bpy.utils.register_class(c)


def unregister():
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
