"""F-curves to and from the curves JSON the daemon takes and returns
(docs/formats.md, "Curves JSON"), the original-action backup, and markers.

Why this module exists on its own: it is the only place that knows how
Blender stores keys (``FCurve.keyframe_points``: co, absolute handles,
handle types, interpolation, easing) and how that maps onto the curves
document, so operators never touch key data directly and the tests can check
the round trip without a daemon.

Runs on Blender's main thread only (it touches ``bpy`` data).

Handle types after a retime (the decision the add-on documents):
Blender recomputes ``AUTO``, ``AUTO_CLAMPED`` and ``VECTOR`` handles whenever
a key moves (``FCurve.update()``), and turns an ``ALIGNED`` key's handles
back into one line, which would throw away the handles the daemon scaled
(method.md §6.4: each handle vector scaled by the tangent scale at its key,
so its angle is kept and its length follows the new tempo). So, by
default, each retimed key gets:

* ``ALIGNED`` on a side that was auto, auto-clamped or aligned, when the
  result's two handle vectors are collinear (always so in the default
  ``keep_angle`` mode, where scaling keeps directions): the key stays
  smooth when the animator edits it later;
* ``FREE`` when they are not (vector handles; ``time_only`` handle
  scaling with different left and right scales; the seam of a repeated
  segment, whose left handle ends the first pass and whose right handle
  starts the copy): Blender would otherwise bend one of them;
* ``FREE`` stays ``FREE``.

The add-on preference "Let Blender recompute auto handles" keeps every type
as it was instead: the keys then land on the retimed times and Blender
redraws auto and vector handles for the new spacing (what an animator gets
by moving keys by hand), at the cost of the method's handle scaling.
"""

import math
import re

from . import animdata

# Axis letters per property, as the authors' curves.json names channels
# ("pose.bones['Ball'].location Y").
_AXES_XYZ = "XYZ"
_AXES_WXYZ = "WXYZ"
_AXES_BY_PROP = {
    "location": _AXES_XYZ, "rotation_euler": _AXES_XYZ, "scale": _AXES_XYZ,
    "delta_location": _AXES_XYZ, "delta_rotation_euler": _AXES_XYZ,
    "delta_scale": _AXES_XYZ, "rotation_quaternion": _AXES_WXYZ,
    "delta_rotation_quaternion": _AXES_WXYZ, "rotation_axis_angle": _AXES_WXYZ,
}

HANDLE_TYPES = ("FREE", "ALIGNED", "VECTOR", "AUTO", "AUTO_CLAMPED")
_RECOMPUTED = ("AUTO", "AUTO_CLAMPED", "VECTOR")
INTERPOLATIONS = ("CONSTANT", "LINEAR", "BEZIER", "SINE", "QUAD", "CUBIC",
                  "QUART", "QUINT", "EXPO", "CIRC", "BACK", "BOUNCE",
                  "ELASTIC")
EASINGS = ("AUTO", "EASE_IN", "EASE_OUT", "EASE_IN_OUT")
KEY_TYPES = ("KEYFRAME", "BREAKDOWN", "MOVING_HOLD", "EXTREME", "JITTER",
             "GENERATED")

BACKUP_SUFFIX = ".orig"
PROP_BACKUP = "retimed_orig"          # on the action: its backup's name
PROP_BACKUP_OF = "retimed_backup_of"  # on the backup: the action's name
PROP_MARKERS = "retimed_markers"      # on the scene: names of our markers
PROP_PREVIEW_MARKERS = "retimed_preview_markers"   # the live preview's


class CurvesError(Exception):
    """A result that cannot be applied (missing curve, bad key list): the
    message names the channel, for the user."""


# ---------------------------------------------------------------- naming

def channel_name(data_path, array_index):
    """The channel's name as the shared curves.json spells it, so the
    daemon's channel selectors and the authors' files agree with ours."""
    prop = data_path.rsplit(".", 1)[-1]
    axes = _AXES_BY_PROP.get(prop)
    if axes is not None and 0 <= array_index < len(axes):
        return "%s %s" % (data_path, axes[array_index])
    return "%s[%d]" % (data_path, array_index)


_NAME_RE = re.compile(r"^(?P<path>.+?)(?: (?P<axis>[WXYZ])|\[(?P<idx>\d+)\])$")


def parse_channel_name(name):
    """(data_path, array_index) from a channel name of the form above;
    used for documents (such as the authors') that carry no data_path.
    Raises CurvesError on a name it cannot read."""
    m = _NAME_RE.match(name)
    if not m:
        raise CurvesError("cannot read channel name '%s': expected "
                          "'data_path X' or 'data_path[i]'" % name)
    path = m.group("path")
    if m.group("idx") is not None:
        return path, int(m.group("idx"))
    axes = _AXES_BY_PROP.get(path.rsplit(".", 1)[-1], _AXES_XYZ)
    axis = m.group("axis")
    if axis not in axes:
        raise CurvesError("channel '%s': axis %s does not fit %s"
                          % (name, axis, path))
    return path, axes.index(axis)


# ---------------------------------------------------------------- to JSON

def key_to_json(kp):
    """One keyframe point as a curves-JSON key (absolute handles)."""
    key = {
        "t": float(kp.co[0]), "v": float(kp.co[1]),
        "interp": kp.interpolation.lower(),
        "hl": [float(kp.handle_left[0]), float(kp.handle_left[1])],
        "hl_type": kp.handle_left_type.lower(),
        "hr": [float(kp.handle_right[0]), float(kp.handle_right[1])],
        "hr_type": kp.handle_right_type.lower(),
        "easing": kp.easing.lower(),
        "type": kp.type.lower(),
    }
    if kp.interpolation in ("BACK", "ELASTIC"):
        # Carried through untouched by the daemon (unknown fields are kept).
        key["back"] = float(kp.back)
        key["amplitude"] = float(kp.amplitude)
        key["period"] = float(kp.period)
    return key


def fcurve_to_json(fc, object_name):
    """One F-curve as a curves-JSON curve. ``data_path`` and
    ``array_index`` ride along as extra fields (the daemon keeps unknown
    fields), so the result maps back to the exact F-curve."""
    if len(fc.keyframe_points) == 0:
        raise CurvesError("%s: %s has no keys"
                          % (object_name, channel_name(fc.data_path,
                                                       fc.array_index)))
    return {
        "name": channel_name(fc.data_path, fc.array_index),
        "object": object_name,
        "data_path": fc.data_path,
        "array_index": fc.array_index,
        "keys": [key_to_json(kp) for kp in fc.keyframe_points],
    }


def curves_document(curves, fps):
    """The top-level curves document (times in frames)."""
    return {"fps": float(fps), "time_unit": "frame", "curves": list(curves)}


def scene_fps(scene):
    """Frames per second as Blender plays them (59.94 is 60 / 1.001)."""
    return scene.render.fps / scene.render.fps_base


# ---------------------------------------------------------------- from JSON

def _enum(value, allowed, default, what, where):
    v = (value or default).upper()
    if v not in allowed:
        raise CurvesError("%s: %s '%s' is not one Blender knows" % (where, what, value))
    return v


def _collinear(key, tol=1e-5):
    """True when the key's two handle vectors point in opposite directions
    within ``tol`` (sine of the angle between them, in Blender's own
    frame/value space, where ALIGNED is enforced); float32 storage leaves
    about 1e-7 on handles the daemon kept collinear."""
    lx, ly = key["hl"][0] - key["t"], key["hl"][1] - key["v"]
    rx, ry = key["hr"][0] - key["t"], key["hr"][1] - key["v"]
    nl, nr = math.hypot(lx, ly), math.hypot(rx, ry)
    if nl < 1e-9 or nr < 1e-9:
        return True
    cross = (lx * ry - ly * rx) / (nl * nr)
    dot = (lx * rx + ly * ry) / (nl * nr)
    return abs(cross) < tol and dot < 0


def result_handle_types(key, keep_auto):
    """The handle types to give a retimed key (see the module docstring)."""
    hl = (key.get("hl_type") or "free").upper()
    hr = (key.get("hr_type") or "free").upper()
    if keep_auto:
        return hl, hr
    smooth = "ALIGNED" if _collinear(key) else "FREE"

    def side(t):
        if t == "FREE" or t == "VECTOR":
            return "FREE"
        return smooth            # AUTO, AUTO_CLAMPED, ALIGNED
    return side(hl), side(hr)


def apply_curve(fc, curve, keep_auto=False):
    """Rebuilds ``fc``'s keys from a curves-JSON curve: same number of keys
    as the result (a repeated segment adds keys, a removed one drops
    them), each key's time, value, handles, interpolation, easing and type.

    Handle types are written FREE while points move, so Blender does not
    recompute a handle half-way (it would when a key passes its
    neighbour), and set to their final types at the end."""
    where = "%s" % curve.get("name", fc.data_path)
    keys = curve.get("keys")
    if not isinstance(keys, list) or not keys:
        raise CurvesError("%s: the result has no keys" % where)
    kps = fc.keyframe_points
    if len(kps) != len(keys):
        kps.clear()
        kps.add(len(keys))
    finals = []
    for kp, key in zip(kps, keys):
        t, v = float(key["t"]), float(key["v"])
        hl = key.get("hl") or [t, v]
        hr = key.get("hr") or [t, v]
        kp.handle_left_type = "FREE"
        kp.handle_right_type = "FREE"
        kp.co = (t, v)
        kp.handle_left = (float(hl[0]), float(hl[1]))
        kp.handle_right = (float(hr[0]), float(hr[1]))
        kp.interpolation = _enum(key.get("interp"), INTERPOLATIONS, "bezier",
                                 "interpolation", where)
        kp.easing = _enum(key.get("easing"), EASINGS, "auto", "easing", where)
        kp.type = _enum(key.get("type"), KEY_TYPES, "keyframe", "key type", where)
        for attr in ("back", "amplitude", "period"):
            if attr in key:
                setattr(kp, attr, float(key[attr]))
        finals.append(result_handle_types(
            {"t": t, "v": v, "hl": hl, "hr": hr,
             "hl_type": key.get("hl_type"), "hr_type": key.get("hr_type")},
            keep_auto))
    for kp, (hl_type, hr_type) in zip(kps, finals):
        _enum(hl_type, HANDLE_TYPES, "free", "handle type", where)
        _enum(hr_type, HANDLE_TYPES, "free", "handle type", where)
        kp.handle_left_type = hl_type
        kp.handle_right_type = hr_type
    fc.update()


def find_fcurve(action, data_path, array_index, slot=""):
    """The F-curve of slot ``slot`` (animdata.py: "" before 4.4)."""
    return animdata.find_fcurve(action, data_path, array_index, slot)


# ---------------------------------------------------------------- backup

def backup_of(action):
    """The action's original (``<action>.orig``), or None."""
    import bpy
    name = action.get(PROP_BACKUP)
    if name:
        orig = bpy.data.actions.get(name)
        if orig is not None and orig.get(PROP_BACKUP_OF) == action.name:
            return orig
    return None


def ensure_backup(action):
    """The action's original, made on the first retime: a full copy named
    ``<action>.orig`` with a fake user, so it survives saving with no
    object using it. Later retimes start again from it (the reference take
    was recorded against the original timing), so retiming twice never
    compounds."""
    orig = backup_of(action)
    if orig is not None:
        return orig
    orig = action.copy()
    orig.name = action.name + BACKUP_SUFFIX
    orig.use_fake_user = True
    if PROP_BACKUP in orig:
        del orig[PROP_BACKUP]
    orig[PROP_BACKUP_OF] = action.name
    action[PROP_BACKUP] = orig.name
    return orig


def source_fcurve(action, data_path, array_index, slot=""):
    """Where a retime reads a channel from: the backup when there is one
    (the original timing), else the action itself. The backup is a copy,
    so the same slot identifier names the same channels in it."""
    orig = backup_of(action)
    if orig is not None:
        fc = find_fcurve(orig, data_path, array_index, slot)
        if fc is not None:
            return fc
    return find_fcurve(action, data_path, array_index, slot)


def revert_action(action, slots=("",)):
    """Copies every channel of the backup's ``slots`` back into the
    action (keys, handles and types exactly as they were). Returns the
    number of channels restored; 0 when the action has no backup."""
    orig = backup_of(action)
    if orig is None:
        return 0
    n = 0
    for slot in slots:
        for ofc in animdata.channels(orig, slot):
            fc = find_fcurve(action, ofc.data_path, ofc.array_index, slot)
            if fc is None:
                fc = animdata.new_fcurve(action, ofc.data_path, ofc.array_index,
                                         animdata.group_name(ofc), slot)
            apply_curve(fc, fcurve_to_json(ofc, ""), keep_auto=True)
            n += 1
    return n


# ---------------------------------------------------------------- markers
# Markers at matched impulses are named rt1, rtL1, rtR1, ... (retiming.py);
# the scene remembers which are ours so the animator's are never touched.

def clear_markers(scene, prop=PROP_MARKERS):
    ours = set(scene.get(prop, []))
    for mk in list(scene.timeline_markers):
        if mk.name in ours:
            scene.timeline_markers.remove(mk)
    scene[prop] = []


# The live preview's markers (recording.py) are named rtp1, rtp2, ... for
# matches, rtp?1, ... for gestures without a reference counterpart and
# rtp~1, ... for ambiguous ones (an extra, or a pace change; one the next
# gesture settles as a pace change becomes a match), and remembered apart
# from the retime's, so that neither clears the other.

def add_preview_marker(scene, name, frame):
    """TimelineMarkers.new(name, frame=int): the same call in 3.4, 4.2,
    4.5 and 5.x (checked against each version's API docs; run on 3.4)."""
    scene.timeline_markers.new(name, frame=int(round(frame)))
    scene[PROP_PREVIEW_MARKERS] = list(scene.get(PROP_PREVIEW_MARKERS, [])) + [name]


def remove_preview_marker(scene, name):
    """TimelineMarkers.remove(marker): the same call in 3.4, 4.2, 4.5 and
    5.x (checked against each version's API docs; run on 3.4)."""
    for mk in list(scene.timeline_markers):
        if mk.name == name:
            scene.timeline_markers.remove(mk)
    scene[PROP_PREVIEW_MARKERS] = [n for n in scene.get(PROP_PREVIEW_MARKERS, [])
                                   if n != name]


def clear_preview_markers(scene):
    clear_markers(scene, PROP_PREVIEW_MARKERS)
