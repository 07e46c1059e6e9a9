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
"""

import bpy

from . import client_adapter, session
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
    def _started(self, res):
        self.take = res.get("take") or {}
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
        self.s.refresh()

    def _finish(self, state, level, message):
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


def unregister():
    global _current
    if frame_change_post in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.remove(frame_change_post)
    if _current is not None and _current.active:
        _current.request_stop("add-on disabled")
    _current = None
