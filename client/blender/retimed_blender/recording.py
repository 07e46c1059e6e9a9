"""Recording a take in step with the animation.

Why it is its own object: a take spans many UI events (the take.start
reply, frames going by, the end frame or a click, the take.stop reply), so
the state lives here, driven from three places that all run on the main
thread: the session pump (``tick``), the ``frame_change_post`` handler
(``on_frame``) and the operators (start, stop).

Timing (the point of the exercise): the reference take's t = 0 is the
CLOCK_MONOTONIC instant at which playback starts from the scene's start
frame; take.start carries it as ``playback_start_us`` with
``frame_at_t0`` = the start frame and ``scene_fps`` = fps / fps_base, so
the daemon maps take time t to frame ``frame_at_t0 + t * fps``. The
instant is read right after ``frame_set(frame_start)`` and right before
playback starts; the request goes out afterwards (the daemon accepts a t = 0
in the past, from its sample history), so the socket round trip never
delays the playback.

Playback must keep real time for the take's frames to be the animation's:
while a take plays the animation, the scene's sync mode is set to drop
frames if it was "play every frame" (or audio sync without an audio
device, which is the same), since that slows down when drawing is slow,
and put back afterwards.

The new take is the same without the animation (unless asked), with an
optional count-in: t = 0 lies ``count_in`` seconds after the click (the
daemon accepts up to 10 s in the future).

Live match preview: a new take recorded while the scene has a reference
take (and "Live match preview" is on, and the daemon announces
``take.preview``) is started with ``preview_ref``; each ``event.match``
the daemon sends while it records becomes a timeline marker (rtp1, ...)
at the new impulse's frame (``frame_at_t0 + new_t * fps``, the take's own
mapping) and a line of the Record panel ("3 of 5 gestures"), each
``event.match_unmatched`` a marker rtp?N and a "no reference counterpart"
line, each ``event.match_ambiguous`` (a gesture that matches a reference
impulse only if the pace changed that much: a retiming, or an extra) a
marker rtp~N and a line saying both readings; an ``event.match`` marked
``resolved`` (a later gesture, or the take's end, settled it as a pace
change) replaces that
marker and line with a match's. The preview is a hint: when the take is saved its markers go and a
``correspond`` on the whole takes replaces its count (the retime's own
markers come with the retime, as before). The preview's column is the
one a retime would use when that is already known (a single ROI and a
chosen signal), else ``s``.
"""

import bpy

from . import client_adapter, fcurves, props, session
from .fcurves import scene_fps

_current = None


def current():
    """The recording in progress (or just finished, until the next), or None."""
    return _current


class Recorder:
    STARTING, RECORDING, STOPPING, DONE, FAILED = (
        "starting", "recording", "stopping", "done", "failed")

    def __init__(self, sess, scene, role, name, play, count_in_s=0.0,
                 max_s=0.0, t0_us=None):
        self.s = sess
        self.scene_name = scene.name
        self.role = role                  # "reference" | "new"
        self.name = name
        self.play = play
        self.count_in_s = count_in_s
        self.max_s = max_s
        self.t0_us = t0_us
        self.state = self.STARTING
        self.take = None                  # TakeMeta once started / saved
        self.message = ""                 # what the operator reports
        self.level = "INFO"
        self.playing = False
        self._stop_reason = None
        self._last_frame = None
        self._sync_mode = None          # to restore after playback
        self.end_us = None              # when the end frame was seen
        self.preview = None             # Preview, when one was asked for

    # ---- main thread entry points
    def start(self):
        scene = bpy.data.scenes[self.scene_name]
        fps = scene_fps(scene)
        if self.play:
            scene.frame_set(scene.frame_start)
            self._last_frame = scene.frame_start
        if self.t0_us is None:
            self.t0_us = session.monotonic_us() + int(self.count_in_s * 1e6)
        if self.play and self.count_in_s <= 0:
            self._start_playback()
        params = {
            "role": self.role, "name": self.name,
            "rois": ["left", "right"],
            "playback_start_us": int(self.t0_us),
            "scene_fps": fps,
            "frame_at_t0": float(scene.frame_start),
        }
        st = scene.retimed
        if self.role == "new" and st.live_preview and st.ref_take \
                and self.s.has_capability("take.preview"):
            self.preview = Preview(st.ref_take, preview_column(st), fps,
                                   float(scene.frame_start))
            params["preview_ref"] = self.preview.ref
            params["preview_column"] = self.preview.column
        self.s.request("take.start", params, on_done=self._started,
                       on_error=self._start_failed)

    def request_stop(self, reason="stopped"):
        """End frame reached, Stop pressed, or max length: ends the take."""
        if self.state == self.STARTING:
            self._stop_reason = reason    # stop as soon as it has started
        elif self.state == self.RECORDING:
            self._stop_reason = reason
            self.state = self.STOPPING
            self._stop_playback()
            self.s.request("take.stop", on_done=self._stopped,
                           on_error=self._stop_failed)

    def on_frame(self, scene):
        """frame_change_post: the reference stops at the end frame, or when
        playback wrapped round to the start (it loops in Blender)."""
        if not self.play or scene.name != self.scene_name \
                or self.state not in (self.STARTING, self.RECORDING):
            return
        f = scene.frame_current
        if f >= scene.frame_end or (self._last_frame is not None and f < self._last_frame):
            self.end_us = session.monotonic_us()
            self.request_stop("end frame")
        self._last_frame = f

    def tick(self):
        """Called every pump: count-in and the maximum length."""
        if self.state not in (self.STARTING, self.RECORDING):
            return
        now = session.monotonic_us()
        if self.play and not self.playing and self.count_in_s > 0 and now >= self.t0_us:
            scene = bpy.data.scenes.get(self.scene_name)
            if scene is not None:
                scene.frame_set(scene.frame_start)
                self._last_frame = scene.frame_start
            self._start_playback()
        if self.max_s > 0 and now - self.t0_us > self.max_s * 1e6:
            self.request_stop("maximum length")

    def countdown_s(self):
        """Seconds until t = 0 (count-in), or 0."""
        return max(0.0, (self.t0_us - session.monotonic_us()) / 1e6) if self.t0_us else 0.0

    @property
    def active(self):
        return self.state in (self.STARTING, self.RECORDING, self.STOPPING)

    # ---- replies
    def on_event(self, method, p):
        """event.match* from the session (main thread): the preview's."""
        pv = self.preview
        if pv is None or p.get("ref") != pv.ref or not self.active:
            return None
        # Matches may come before take.start's answer (a t = 0 in the
        # past replays the daemon's history at once): the ref names ours.
        if self.take and p.get("take") != self.take.get("id"):
            return None
        scene = bpy.data.scenes.get(self.scene_name)
        if scene is None:
            return None
        pv.on_event(scene, method, p)
        return "preview"

    def _started(self, res):
        self.take = res.get("take") or {}
        if self.preview is not None:
            self.preview.ref_impulses = int((res.get("preview") or {}).get(
                "ref_impulses") or self.preview.ref_impulses)
        self.state = self.RECORDING
        if self._stop_reason:
            self.request_stop(self._stop_reason)

    def _start_failed(self, err):
        self._stop_playback()
        self._finish(self.FAILED, "ERROR", "Could not start the take: " + err.user_message())

    def _stopped(self, res):
        self._saved(res.get("take") or {}, "")

    def _stop_failed(self, err):
        take = (err.data or {}).get("take")
        if err.code == client_adapter.INTERRUPTED and take:
            self._saved(take, " (the camera went away during it: "
                        "the take ends where it stopped)")
        elif err.code == client_adapter.STORAGE and take:
            # Usable either way: only in the daemon's memory until its
            # disk has room, or saved without the raw frames.
            why = err.data.get("errno", "storage error")
            self._saved(take, " (NOT SAVED YET: the daemon cannot write it (%s); "
                        "it is kept in memory and saved again when there is "
                        "room)" % why if take.get("state") == "unsaved" else
                        " (saved without its raw frames: %s)" % why)
        else:
            self._finish(self.FAILED, "ERROR", "Could not stop the take: " + err.user_message())

    def _saved(self, take, note):
        self.take = take
        scene = bpy.data.scenes.get(self.scene_name)
        if scene is not None and take.get("id"):
            if self.role == "reference":
                scene.retimed.ref_take = take["id"]
            else:
                scene.retimed.new_take = take["id"]
        dur = float(take.get("duration_s") or 0.0)
        n = int(take.get("n_samples") or 0)
        level = "WARNING" if note else "INFO"
        if n < 2:
            level, note = "WARNING", note + " - it holds no signal: is the camera streaming?"
        self._finish(self.DONE, level, "%s take '%s' recorded: %.2f s, %d samples%s"
                     % (self.role.capitalize(), take.get("name", self.name), dur, n, note))
        if self.preview is not None and scene is not None:
            self.preview.replace(self.s, scene, take)
        self.s.refresh()

    def _finish(self, state, level, message):
        scene = bpy.data.scenes.get(self.scene_name)
        if state == self.FAILED and self.preview is not None and scene is not None:
            fcurves.clear_preview_markers(scene)
        self.state = state
        self.level = level
        self.message = message
        self.s.note(level, message)

    # ---- playback (needs a window: nothing to do in background mode)
    def _start_playback(self):
        self.playing = True
        if bpy.app.background:
            return
        scene = bpy.data.scenes.get(self.scene_name)
        if scene is not None and _slows_down(scene):
            self._sync_mode = scene.sync_mode
            scene.sync_mode = 'FRAME_DROP'
        _with_screen(lambda: bpy.ops.screen.animation_play()
                     if not bpy.context.screen.is_animation_playing else None)

    def _stop_playback(self):
        if not self.playing:
            return
        self.playing = False
        if bpy.app.background:
            return
        scene = bpy.data.scenes.get(self.scene_name)
        if scene is not None and self._sync_mode is not None:
            scene.sync_mode = self._sync_mode
            self._sync_mode = None
        _with_screen(lambda: bpy.ops.screen.animation_cancel(restore_frame=False)
                     if bpy.context.screen and bpy.context.screen.is_animation_playing else None)


def _line(f, kind, p):
    if kind == "match":
        return "Frame %d: matched, ahead %+.2f s" % (round(f), float(p.get("ahead_s") or 0))
    if kind == "ambiguous":
        return "Frame %d: an extra, or ref %.2f s at pace x%.1f" % (
            round(f), float(p.get("ref_t") or 0), float(p.get("tempo_change") or 0))
    return "Frame %d: no reference counterpart" % round(f)


def preview_column(st):
    """The column a retime of the scene's bindings would use, when it is
    known before the takes are (one ROI, a chosen signal), else "s"."""
    rois = {b.roi for b in st.bindings}
    if len(rois) == 1 and st.feature != "AUTO":
        return props.signal_column(rois.pop(), st.feature)
    return "s"


class Preview:
    """The live match preview of one new take: what the panel shows and
    the markers it put."""

    def __init__(self, ref, column, fps, frame_at_t0):
        self.ref = ref
        self.column = column
        self.fps = fps
        self.frame_at_t0 = frame_at_t0
        self.ref_impulses = 0          # 0: not known
        self.matches = []              # (new frame, event params)
        self.unmatched = []            # (new frame, event params)
        self.ambiguous = []            # (new frame, event params), unresolved
        self._ambiguous_markers = {}   # new_index: its marker's name
        self._ambiguous_sent = 0
        self.stopped = ""              # why it stopped early ("" = it did not)
        self.final = None              # (pairs, unmatched) of correspond
        self.final_pairs = []          # its pairs
        self.final_error = ""

    def frame(self, p):
        return self.frame_at_t0 + float(p.get("new_t") or 0.0) * self.fps

    def on_event(self, scene, method, p):
        if p.get("ref_impulses"):
            self.ref_impulses = int(p["ref_impulses"])
        if method == "event.match":
            f = self.frame(p)
            if p.get("resolved"):
                self._resolve(scene, p.get("new_index"))
            self.matches.append((f, p))
            fcurves.add_preview_marker(scene, "rtp%d" % len(self.matches), f)
        elif method == "event.match_unmatched":
            f = self.frame(p)
            self.unmatched.append((f, p))
            fcurves.add_preview_marker(scene, "rtp?%d" % len(self.unmatched), f)
        elif method == "event.match_ambiguous":
            f = self.frame(p)
            self.ambiguous.append((f, p))
            self._ambiguous_sent += 1
            name = "rtp~%d" % self._ambiguous_sent
            self._ambiguous_markers[p.get("new_index")] = name
            fcurves.add_preview_marker(scene, name, f)
        elif method == "event.match_stopped" and p.get("reason") != "ended":
            self.stopped = p.get("message") or p.get("reason") or "stopped"
            print("retimed: the live match preview stopped: %s (the take records on)"
                  % self.stopped)

    def _resolve(self, scene, new_index):
        """The ambiguous gesture at new_index is a match after all: its
        marker and line go (the match's come instead)."""
        self.ambiguous = [(f, q) for f, q in self.ambiguous
                          if q.get("new_index") != new_index]
        name = self._ambiguous_markers.pop(new_index, None)
        if name:
            fcurves.remove_preview_marker(scene, name)

    def count_text(self):
        """ "3 of 5 gestures matched", or "3 gestures matched" when the
        reference's count is not known."""
        n = len(self.matches)
        if self.ref_impulses:
            return "%d of %d gestures matched" % (n, self.ref_impulses)
        return "%d gesture%s matched" % (n, "" if n == 1 else "s")

    def lines(self):
        """What the Record panel shows, newest last (at most 4 lines)."""
        ev = sorted([(f, "match", p) for f, p in self.matches[-3:]] +
                    [(f, "unmatched", p) for f, p in self.unmatched[-2:]] +
                    [(f, "ambiguous", p) for f, p in self.ambiguous[-2:]],
                    key=lambda x: x[0])[-4:]
        return [_line(f, kind, p) for f, kind, p in ev]

    def replace(self, sess, scene, take):
        """The take is saved: the markers go, the whole takes' correspondence
        gives the count from now on."""
        fcurves.clear_preview_markers(scene)
        if not take.get("id"):
            return

        def done(res):
            self.final_pairs = list(res.get("pairs") or [])
            self.final = (len(self.final_pairs), len(res.get("unmatched") or []))

        def failed(err):
            self.final_error = err.user_message()
        sess.request("correspond", {"ref": self.ref, "new": take["id"],
                                    "column": self.column},
                     on_done=done, on_error=failed, long=True)


def on_event(method, params):
    """Session event hook: the live preview's events to the recording."""
    rec = _current
    if rec is None or not method.startswith("event.match"):
        return None
    return rec.on_event(method, params)


def _slows_down(scene):
    """True when playback would fall behind real time under load: "play
    every frame", or "sync to audio" with no audio device (Blender then
    plays every frame too). False where this Blender has no
    Scene.sync_mode (not checked against every release: never break
    playback over it)."""
    mode = getattr(scene, "sync_mode", None)
    if mode == 'NONE':
        return True
    if mode == 'AUDIO_SYNC':
        dev = getattr(bpy.context.preferences.system, "audio_device", "None")
        return dev in ("None", "NONE", "")
    return False


def _with_screen(fn):
    """Runs an operator that needs a screen from a timer or handler."""
    wm = bpy.context.window_manager
    for win in wm.windows:
        scr = win.screen
        if scr is None:
            continue
        try:
            with bpy.context.temp_override(window=win, screen=scr):
                fn()
        except Exception as e:
            print("retimed: playback control failed: %s" % e)
        return


def begin(sess, scene, role, name, play, count_in_s=0.0, max_s=0.0, t0_us=None):
    """Starts a recording; refuses while one is active (one take at a
    time on the daemon too). Returns (recorder or None, error message)."""
    global _current
    if _current is not None and _current.active:
        return None, "A take is already recording: stop it first."
    rec = Recorder(sess, scene, role, name, play, count_in_s, max_s, t0_us)
    _current = rec
    rec.start()
    return rec, ""


@bpy.app.handlers.persistent
def frame_change_post(scene, *args):
    rec = _current
    if rec is not None:
        try:
            rec.on_frame(scene)
        except Exception as e:   # never break playback
            print("retimed: frame handler: %s" % e)


def pump_tick():
    """Hooked into the session pump."""
    rec = _current
    if rec is not None:
        rec.tick()


def register():
    bpy.app.handlers.frame_change_post.append(frame_change_post)
    if on_event not in session.EVENT_HOOKS:
        session.EVENT_HOOKS.append(on_event)


def unregister():
    global _current
    if frame_change_post in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.remove(frame_change_post)
    if on_event in session.EVENT_HOOKS:
        session.EVENT_HOOKS.remove(on_event)
    if _current is not None and _current.active:
        _current.request_stop("add-on disabled")
    _current = None
