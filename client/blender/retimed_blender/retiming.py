"""One retime pass: gather the bound F-curves, ask the daemon, apply.

Why a separate object: the daemon answers seconds later (the correspondence
runs on its worker), on our long worker thread; the answer is applied on
the main thread by the session pump or by the modal operator. Bindings are
grouped by ROI: each group is one ``retime`` request (its own signal
column), and all groups are applied together, as one undo step, only when
every group succeeded, so two hands retime two objects in one pass or
nothing changes.

What is sent: each bound channel's keys as the original timing had them
(the ``<action>.orig`` backup once there is one: the reference take was
performed over the original, so re-retiming never compounds), with
interpolation, absolute handles and their types, easing and key type
(fcurves.py).
"""

import json
import math
import re
import time

import bpy

from . import animdata, client_adapter, fcurves, props
from .fcurves import CurvesError

_ROI_MARK = {"FULL": "rt", "LEFT": "rtL", "RIGHT": "rtR"}
_RMS = {}   # take id -> {column: RMS}: a saved take's signals never change


def _column_rms(columns):
    out = {}
    for name, vals in columns.items():
        xs = [x for x in vals if isinstance(x, (int, float))]
        if xs:
            out[name] = math.sqrt(sum(x * x for x in xs) / len(xs))
    return out


class Group:
    def __init__(self, roi):
        self.roi = roi
        self.targets = {}     # (object name, data_path, index) -> (obj, action)
        self.curves = []
        self.result = None
        self.error = None
        self.before = {}      # key -> key count before
        self.feature = None   # MAG, VY or VX once sent
        self.column = None


class RetimeRun:
    def __init__(self, scene, keep_auto=False):
        self.scene_name = scene.name
        self.keep_auto = keep_auto
        self.by_roi = {}
        self.jobs = []
        self.applied = False
        self.summary = None
        self.message = ""
        self.level = "INFO"
        self.takes = {}
        self._waiting = 0
        self._sess = None

    # ---- main thread: build and send
    def gather(self, scene):
        """Groups the scene's bindings by ROI and builds each group's
        curves document. Raises CurvesError with a message for the user."""
        st = scene.retimed
        if not st.bindings:
            raise CurvesError("No channels are bound: select F-curves and "
                              "press Bind (whole frame, left or right hand).")
        for i, b in enumerate(st.bindings):
            ob = b.object
            if ob is None:
                raise CurvesError("Binding %d: its object was deleted; "
                                  "remove the binding." % (i + 1))
            act = animdata.action_of(ob)
            if act is None:
                raise CurvesError("%s has no action to retime." % ob.name)
            if fcurves.find_fcurve(act, b.data_path, b.array_index, b.slot) is None:
                raise CurvesError("%s: channel %s is gone; remove the binding."
                                  % (ob.name, fcurves.channel_name(b.data_path, b.array_index)))
            src = fcurves.source_fcurve(act, b.data_path, b.array_index, b.slot)
            g = self.by_roi.setdefault(b.roi, Group(b.roi))
            key = (ob.name, b.data_path, b.array_index)
            if key in g.targets:
                continue
            g.targets[key] = (ob, act, b.slot)
            g.before[key] = len(src.keyframe_points)
            g.curves.append(fcurves.fcurve_to_json(src, ob.name))
        owners = {}
        for g in self.by_roi.values():
            for key in g.targets:
                if key in owners and owners[key] != g.roi:
                    raise CurvesError("%s %s is bound to two ROIs; keep one."
                                      % (key[0], fcurves.channel_name(key[1], key[2])))
                owners[key] = g.roi

    def send(self, sess, scene):
        """Sends one retime request per ROI group. With the signal "From
        the takes", first fetches the takes' signals (once per take: a
        take's signals never change) to choose each group's column."""
        st = scene.retimed
        if not st.ref_take or not st.new_take:
            raise CurvesError("Pick a reference take and a new take first "
                              "(record them, or use the takes list).")
        if st.ref_take == st.new_take:
            raise CurvesError("The reference and the new take are the same take.")
        try:
            extra = props.parse_params(st.daemon_params)
        except ValueError as e:
            raise CurvesError("Parameters: %s (expected NAME=VALUE, ...)" % e)
        self._sess = sess
        self.takes = {"reference": st.ref_take, "new": st.new_take}
        self._base = {"ref": st.ref_take, "new": st.new_take,
                      "regularization": float(st.regularization),
                      "time_only_handles": bool(st.time_only_handles),
                      "amplitude": bool(st.amplitude)}
        if extra:
            self._base["params"] = extra
        self._fps = fcurves.scene_fps(scene)
        self._feature = st.feature
        missing = [t for t in (st.ref_take, st.new_take) if t not in _RMS] \
            if st.feature == "AUTO" else []
        self._waiting = len(missing)
        for tid in missing:
            self.jobs.append(sess.request(
                "take.get", {"id": tid, "signals": True}, long=True,
                on_done=lambda res, tid=tid: self._got_signals(tid, res, None),
                on_error=lambda err: self._got_signals(None, None, err)))
        if not missing:
            self._send_groups()

    def _got_signals(self, tid, res, err):
        if err is not None:
            for g in self.by_roi.values():
                g.error = g.error or err
        else:
            _RMS[tid] = _column_rms((res.get("signals") or {}).get("columns") or {})
        self._waiting -= 1
        if self._waiting == 0 and err is None and not any(g.error for g in self.by_roi.values()):
            self._send_groups()
        elif self._waiting == 0:
            self._waiting = -1       # failed: nothing more will be sent

    def _send_groups(self):
        for g in self.by_roi.values():
            g.feature = self._feature
            if g.feature == "AUTO":
                rms = {}
                for tid in self.takes.values():
                    for c, v in _RMS.get(tid, {}).items():
                        rms[c] = rms.get(c, 0.0) + v
                g.feature = props.choose_feature(rms, g.roi)
            g.column = props.signal_column(g.roi, g.feature)
            params = dict(self._base, curves=fcurves.curves_document(g.curves, self._fps),
                          column=g.column)
            self.jobs.append(self._sess.request(
                "retime", params, long=True,
                on_done=lambda res, g=g: setattr(g, "result", res),
                on_error=lambda err, g=g: setattr(g, "error", err)))

    @property
    def done(self):
        return self._waiting <= 0 and all(j.finished for j in self.jobs)

    @property
    def failed(self):
        return any(g.error is not None or not (g.result or {}).get("matches")
                   for g in self.by_roi.values())

    def errors(self):
        """Why each failed group failed. A result without a single matched
        impulse counts as failed: its warp would come from the takes' end
        points alone and squeeze the animation into the take's length."""
        out = []
        for g in self.by_roi.values():
            if g.error is not None:
                out.append("%s: %s" % (props.roi_name(g.roi), self._why(g)))
            elif not (g.result or {}).get("matches"):
                n = len((g.result or {}).get("unmatched") or [])
                out.append("%s: no impulse of the reference was found in the new take "
                           "(%d unmatched): check the ROI and the signal, or record again"
                           % (props.roi_name(g.roi), n))
        return out

    def _why(self, g):
        """The group's error for an animator: a signal the take lacks
        (the daemon's -32602 on 'column') names the take and what it has."""
        e = g.error
        where = (e.data or {}).get("where", "") if e.code == client_adapter.INVALID_DATA else ""
        m = re.match(r"^params\.curves\.curves\[(\d+)\](?:\.keys\[(\d+)\])?", where)
        if m and int(m.group(1)) < len(g.curves):
            c = g.curves[int(m.group(1))]
            key = " key %d" % (int(m.group(2)) + 1) if m.group(2) else ""
            return "%s %s%s: %s" % (c.get("object", ""), c.get("name", ""), key,
                                   (e.data or {}).get("message", e.message))
        if e.code == client_adapter.INVALID_PARAMS and "column" in (e.message or "") and g.column:
            for role, tid in self.takes.items():
                t = self._sess.take(tid) if self._sess else None
                cols = (t or {}).get("columns")
                if cols and g.column not in cols:
                    has = sorted({props.column_label(c) for c in cols})
                    return ("the %s take '%s' has no '%s' signal; it has: %s. Pick another "
                            "signal under Retime." % (role, t.get("name", tid),
                                                       props.column_label(g.column),
                                                       ", ".join(has)))
        return e.user_message()

    # ---- main thread: apply
    def apply(self, scene):
        """Writes every group's result into its F-curves (backups first),
        the markers and the summary. Does not push undo: the caller does
        (operator UNDO flag, or ed.undo_push)."""
        plan = []
        for g in self.by_roi.values():
            by_key = {}
            for c in g.result.get("curves") or []:
                if "data_path" in c and "array_index" in c:
                    k = (c.get("object"), c["data_path"], int(c["array_index"]))
                else:
                    dp, idx = fcurves.parse_channel_name(c.get("name", ""))
                    k = (c.get("object"), dp, idx)
                by_key[k] = c
            for key, (ob, act, slot) in g.targets.items():
                c = by_key.get(key)
                if c is None:
                    raise CurvesError("The daemon's result lacks %s %s."
                                      % (key[0], fcurves.channel_name(key[1], key[2])))
                plan.append((g, key, act, slot, c))
        for act in {id(p[2]): p[2] for p in plan}.values():
            fcurves.ensure_backup(act)
        for g, key, act, slot, c in plan:
            fc = fcurves.find_fcurve(act, key[1], key[2], slot)
            fcurves.apply_curve(fc, c, keep_auto=self.keep_auto)
        matches = []
        for g in self.by_roi.values():
            for m in g.result.get("matches") or []:
                matches.append((_ROI_MARK[g.roi], m))
        if scene.retimed.markers:
            _markers(scene, matches)
        self.summary = summarize(self, scene)
        scene.retimed.last_result = json.dumps(self.summary)
        self.applied = True
        self.level = "WARNING" if any(gr["unmatched"] for gr in self.summary["groups"]) else "INFO"
        self.message = headline(self.summary)


def _markers(scene, matches):
    fcurves.clear_markers(scene)
    names, counts = [], {}
    for prefix, m in matches:
        f = m.get("new_frame")
        if not isinstance(f, (int, float)):
            continue
        counts[prefix] = counts.get(prefix, 0) + 1
        name = "%s%d" % (prefix, counts[prefix])
        scene.timeline_markers.new(name, frame=int(round(f)))
        names.append(name)
    scene[fcurves.PROP_MARKERS] = names


def summarize(run, scene):
    """What was matched and what was not, per group, for the report and
    the panel's results box (stored as JSON on the scene)."""
    groups = []
    for g in run.by_roi.values():
        r = g.result
        keys = []
        for key in g.targets:
            after = None
            for c in r.get("curves") or []:
                if c.get("object") == key[0] and c.get("data_path") == key[1] \
                        and int(c.get("array_index", -1)) == key[2]:
                    after = len(c.get("keys") or [])
            keys.append([key[0], fcurves.channel_name(key[1], key[2]),
                         g.before.get(key), after])
        groups.append({
            "roi": props.roi_name(g.roi),
            "signal": props.column_label(g.column) if g.column else "",
            "matched": [[m.get("ref_frame"), m.get("new_frame"), m.get("delta_e")]
                        for m in r.get("matches") or []],
            "unmatched": [{"take": u.get("take"), "frame": u.get("frame"),
                           "t": u.get("t"), "action": u.get("action")}
                          for u in r.get("unmatched") or []],
            "edits": [{"kind": e.get("kind"), "f0": e.get("f0"), "f1": e.get("f1"),
                       "applied": e.get("applied")} for e in r.get("edits") or []],
            "keys": keys,
        })
    return {"time": time.strftime("%H:%M:%S"), "groups": groups,
            "ref": scene.retimed.ref_take, "new": scene.retimed.new_take}


def _f(x):
    return "?" if not isinstance(x, (int, float)) else ("%.0f" % x)


def headline(summary):
    parts = []
    for g in summary["groups"]:
        n = len(g["matched"])
        added = sum((k[3] or 0) - (k[2] or 0) for k in g["keys"])
        s = "%s: %d impulse%s matched" % (g["roi"], n, "" if n == 1 else "s")
        if g["unmatched"]:
            s += ", %d unmatched" % len(g["unmatched"])
        if added:
            s += ", %+d keys" % added
        parts.append(s)
    return "Retimed (" + "; ".join(parts) + ")"


def summary_lines(summary):
    """Lines for the results box and the console."""
    out = []
    for g in summary.get("groups", []):
        chans = len(g["keys"])
        out.append("%s: %d channel%s%s" % (g["roi"].capitalize(), chans, "" if chans == 1 else "s",
                                           ", impulses from %s" % g["signal"] if g.get("signal") else ""))
        if g["matched"]:
            out.append("  matched: " + ", ".join("%s→%s" % (_f(a), _f(b))
                                                 for a, b, _ in g["matched"]))
        else:
            out.append("  matched: none")
        for u in g["unmatched"]:
            out.append("  unmatched: %s take at frame %s (%s)" % (
                u.get("take"), _f(u.get("frame")), u.get("action") or "none"))
        for e in g["edits"]:
            out.append("  %s frames %s–%s%s" % (e.get("kind"), _f(e.get("f0")), _f(e.get("f1")),
                                              "" if e.get("applied", True) else " (not applied)"))
        changed = [k for k in g["keys"] if k[2] != k[3]]
        for k in changed:
            out.append("  %s %s: %s → %s keys" % (k[0], k[1], k[2], k[3]))
    return out


def undo_push(message):
    """One undo step for what was just applied (ed.undo_push works from
    timers and in background mode, where operators' UNDO flag does not
    push)."""
    try:
        bpy.ops.ed.undo_push(message=message)
    except Exception as e:
        print("retimed: undo push failed: %s" % e)
