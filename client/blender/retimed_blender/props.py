"""Blender properties of the add-on.

* ``Scene.retimed`` (saved with the .blend, part of undo): the bindings
  (which ROI drives which F-curves), the takes chosen as reference and
  new, the retime settings, and the last result's summary. Stored as the
  scene's custom (ID) properties, so a file keeps its set-up.
* ``WindowManager.retimed_takes``: the daemon's take list as the UI shows
  it. On the window manager because it mirrors the daemon: it is not
  saved and not undone (an undo must not resurrect a deleted take).
"""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty,
                       FloatProperty, IntProperty, PointerProperty,
                       StringProperty)

from . import session

ROI_ITEMS = [
    ("FULL", "Full", "The whole camera picture"),
    ("LEFT", "Left", "The left half of the picture: one hand (the performer's right hand "
                     "when the camera faces them)"),
    ("RIGHT", "Right", "The right half of the picture: the other hand"),
]
# Numbered: .blend files store an enum's number, and files saved before
# "From the takes" existed hold 0, 1, 2 for speed, vertical, horizontal.
FEATURE_ITEMS = [
    ("AUTO", "From the takes", "Vertical when the gestures move mostly up and down (taps, "
                               "bounces), horizontal when mostly sideways, else speed", 3),
    ("MAG", "Speed", "Rate of change of the flow's magnitude: any sharp stop (the daemon's default signal)", 0),
    ("VY", "Vertical", "Rate of change of vertical velocity: suits up/down bounces", 1),
    ("VX", "Horizontal", "Rate of change of horizontal velocity", 2),
]
_ROI_SUFFIX = {"FULL": "", "LEFT": "_left", "RIGHT": "_right"}
_ROI_NAME = {"FULL": "full", "LEFT": "left", "RIGHT": "right"}


def signal_column(roi, feature):
    """The take column (capture/extract.h) for a ROI and a feature: ``s``
    is the whole frame's magnitude signal, the others are s_<f><suffix>.
    AUTO reads as speed until the takes have chosen (choose_feature)."""
    if roi == "FULL" and feature in ("MAG", "AUTO"):
        return "s"
    return "s_%s%s" % ("mag" if feature == "AUTO" else feature.lower(), _ROI_SUFFIX[roi])


# How much of the motion must be along one axis for that axis' signal to
# be chosen. Measured (RMS of each column over the take, gen-video takes of
# tests/blender/lib.sh and fixtures/demo): the demo's vertical taps give
# vy/mag 1.01, vy/vx 3.3 (vertical: what the bundled ball needs, s_vy finds
# its 4 impulses where s finds 5); the tap/snap/open mix 0.64 and the
# open/close-only take 0.65 (speed: vy cancels on symmetric gestures).
AXIS_SHARE = 0.85       # axis RMS / speed RMS
AXIS_OVER_OTHER = 2.0   # axis RMS / the other axis' RMS


def choose_feature(rms, roi):
    """The feature for a ROI from the takes' per-column RMS (``rms``:
    column -> RMS, summed over the takes): an axis that carries the
    motion, else speed; speed when the takes lack the axis columns (a CSV
    import with only ``s``)."""
    suf = _ROI_SUFFIX[roi]
    mag, vy, vx = (rms.get("s_%s%s" % (f, suf)) for f in ("mag", "vy", "vx"))
    if not mag or vy is None or vx is None:
        return "MAG"
    for axis, a, other in (("VY", vy, vx), ("VX", vx, vy)):
        if a >= AXIS_SHARE * mag and a >= AXIS_OVER_OTHER * other:
            return axis
    return "MAG"


def column_label(column):
    """'s_vy_left' -> 'Vertical (left half)', for messages."""
    if column == "s":
        return feature_label("MAG")
    parts = column.split("_")
    feat = {"mag": "MAG", "vy": "VY", "vx": "VX"}.get(parts[1] if len(parts) > 1 else "")
    if feat is None:
        return column
    where = "_".join(parts[2:])
    return feature_label(feat) + (" (%s half)" % where if where else "")


def parse_params(text):
    """"a=1, b=inf c=time_only" -> {"a": 1.0, "b": "inf", "c": "time_only"}.
    Numbers go as JSON numbers, anything else as the string retimectl
    would take; the daemon checks names and values (-32602 names a bad
    one). Raises ValueError on an item without '='."""
    out = {}
    for item in text.replace(",", " ").split():
        name, sep, value = item.partition("=")
        if not sep or not name or not value:
            raise ValueError("'%s' is not NAME=VALUE" % item)
        try:
            v = float(value)
            out[name] = v if value.lower() not in ("inf", "nan") else value
        except ValueError:
            out[name] = value
    return out


def feature_label(feature):
    return next(item[1] for item in FEATURE_ITEMS if item[0] == feature)


def roi_name(roi):
    return _ROI_NAME[roi]


class RetimedBinding(bpy.types.PropertyGroup):
    """One F-curve driven by one ROI."""
    object: PointerProperty(type=bpy.types.Object, name="Object")
    data_path: StringProperty(name="Data path")
    array_index: IntProperty(name="Index", min=0)
    slot: StringProperty(
        name="Slot", default="",
        description="The action slot the channel was bound in (Blender 4.4+; empty before)")
    roi: EnumProperty(items=ROI_ITEMS, name="ROI", default="FULL")


class RetimedSettings(bpy.types.PropertyGroup):
    bindings: CollectionProperty(type=RetimedBinding)
    bindings_index: IntProperty(default=0)
    bind_roi: EnumProperty(items=ROI_ITEMS, name="ROI", default="FULL",
                           description="The region of the picture that new bindings use")
    feature: EnumProperty(items=FEATURE_ITEMS, name="Signal", default="AUTO",
                          description="Which motion of the gestures marks the impulses")
    ref_take: StringProperty(name="Reference take", description="Id of the reference take (performed over the original animation)")
    new_take: StringProperty(name="New take", description="Id of the take with the new timing")
    regularization: FloatProperty(
        name="Smoothness", default=1.0, min=0.0, soft_max=10.0,
        description="Weight of the tangent smoothness terms: 0 scales each interval on its own, higher values even out the handle scales across keys")
    amplitude: BoolProperty(
        name="Amplitude from gestures", default=False,
        description="Also scale values by the impulses' strength: a harder tap makes a higher bounce (contact keys stay put; stepped channels never scale)")
    time_only_handles: BoolProperty(
        name="Scale handle time only", default=False,
        description="Scale only the time part of handles (values and slopes keep their height) instead of keeping each handle's angle")
    count_in: FloatProperty(name="Count-in", default=0.0, min=0.0, max=10.0,
                            unit='TIME_ABSOLUTE', subtype='TIME',
                            description="Seconds between pressing Record new and the take's t = 0")
    new_plays_animation: BoolProperty(
        name="Play animation", default=False,
        description="Play the animation while recording the new timing (stops at the end frame)")
    new_max_s: FloatProperty(name="Maximum length", default=0.0, min=0.0, soft_max=600.0,
                             unit='TIME_ABSOLUTE', subtype='TIME',
                             description="Stop the new take after this many seconds (0: when Stop is pressed)")
    take_name: StringProperty(name="Name", description="Name of the next take (empty: automatic)")
    meter_roi: EnumProperty(items=ROI_ITEMS, name="Live signal", default="FULL",
                            description="The part of the picture the live meter shows")
    live_preview: BoolProperty(
        name="Live match preview", default=True,
        description="While a new take records, match its gestures to the reference take as they "
                    "come (timeline markers rtp1, rtp2, ...; the full correspondence replaces "
                    "them after the stop). Needs a daemon with the take.preview capability")
    markers: BoolProperty(name="Markers at impulses", default=True,
                          description="Put timeline markers at the matched impulses' new frames")
    daemon_params: StringProperty(
        name="Parameters", default="",
        description="Extra analysis parameters for the daemon, as retimectl --param takes "
                    "them: NAME=VALUE separated by commas or spaces (e.g. "
                    "delta_e_min=2.5, ends_unit_scale=1); 'retimectl help params' lists them")
    last_result: StringProperty(default="", options={'HIDDEN'})


def _rename(self, context):
    """UIList rename: sends take.rename; the list is refreshed from the
    daemon's answer (or put back when it refuses)."""
    if _syncing or self.name == self.server_name:
        return
    s = session.get()
    if s is None:
        return
    tid, new = self.take_id, self.name

    def done(res):
        s.note("INFO", "Take renamed to '%s'" % new)
        s.refresh()

    def failed(err):
        s.note("ERROR", "Rename failed: " + err.user_message())
        s.refresh()
    s.request("take.rename", {"id": tid, "name": new}, on_done=done, on_error=failed)


class RetimedTakeItem(bpy.types.PropertyGroup):
    take_id: StringProperty()
    name: StringProperty(update=_rename)
    server_name: StringProperty()
    role: StringProperty()
    duration_s: FloatProperty()
    n_samples: IntProperty()
    state: StringProperty()


def _meter_get(self):
    s = session.get()
    if s is None:
        return 0.0
    st = bpy.context.scene.retimed
    col = signal_column(st.meter_roi, st.feature)
    v = s.signal.get(col)
    peak = max(s.peaks.get(col, 0.0), 1e-9)
    return min(1.0, abs(v) / peak) if isinstance(v, (int, float)) else 0.0


def _meter_set(self, value):
    """Read-only in effect: the meter shows the daemon's signal."""


_syncing = False


def sync_takes(wm, takes):
    """Mirrors the daemon's take list into ``wm.retimed_takes`` (newest
    first) without firing rename updates."""
    global _syncing
    coll = wm.retimed_takes
    sel = coll[wm.retimed_takes_index].take_id if 0 <= wm.retimed_takes_index < len(coll) else ""
    _syncing = True
    try:
        coll.clear()
        for t in reversed(takes):
            it = coll.add()
            it.take_id = t.get("id", "")
            it.server_name = t.get("name", "")
            it.name = it.server_name
            it.role = t.get("role", "")
            it.duration_s = float(t.get("duration_s") or 0.0)
            it.n_samples = int(t.get("n_samples") or 0)
            it.state = t.get("state", "")
    finally:
        _syncing = False
    idx = next((i for i, it in enumerate(coll) if it.take_id == sel), 0)
    wm.retimed_takes_index = min(idx, max(0, len(coll) - 1))


CLASSES = (RetimedBinding, RetimedSettings, RetimedTakeItem)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.retimed = PointerProperty(type=RetimedSettings)
    bpy.types.WindowManager.retimed_takes = CollectionProperty(type=RetimedTakeItem)
    bpy.types.WindowManager.retimed_takes_index = IntProperty(default=0)
    bpy.types.WindowManager.retimed_meter = FloatProperty(
        name="Live signal", subtype='FACTOR', min=0.0, max=1.0, precision=2,
        get=_meter_get, set=_meter_set,
        description="Live signal of the selected ROI, relative to its recent peak")


def unregister():
    del bpy.types.WindowManager.retimed_meter
    del bpy.types.WindowManager.retimed_takes_index
    del bpy.types.WindowManager.retimed_takes
    del bpy.types.Scene.retimed
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
