"""The add-on's link to the daemon: worker threads that do all socket I/O,
and a main-thread queue drained by a ``bpy.app.timers`` timer.

Why: Blender's UI and ``bpy`` live on the main thread; a socket call that
waits (a retime takes seconds, a dead daemon a timeout) must never run
there. So:

* ``quick`` worker: one connection, runs short requests (status, takes,
  take.start/stop) one after the other;
* ``long`` worker: its own connection for correspond/retime/import, so a
  long computation never delays a take.stop;
* ``events`` reader: a third connection subscribed to take, health and
  signal events (and the live match preview's ``match`` events when the
  daemon has them); it only queues what it reads.

Workers never touch ``bpy``: they put ``(kind, ...)`` tuples on one
``queue.Queue``; ``pump()`` (main thread, every 50 ms from the timer, or
called directly by a script in background mode where timers do not run)
drains it, runs the jobs' callbacks and updates ``Session`` state that the
panel reads. Every failure ends as a message in ``Session.messages`` (and
the callbacks' own handling), never as a traceback in the UI.
"""

import collections
import queue
import threading
import time
import traceback

from . import client_adapter
from .client_adapter import RetimedError

_VERSION = "0.1.0"
PUMP_INTERVAL_S = 0.05
STATUS_EVERY_S = 2.0
SIGNAL_RATE_HZ = 20
RECONNECT_S = (0.5, 1.0, 2.0, 5.0)   # back-off of the event reader
_STOP = object()
_RETRY_SAFE = {"hello", "status", "take.list", "take.get", "take.export",
               "camera.get", "correspond", "retime"}
# Hooks of the other modules, kept across session restarts (a new socket
# path makes a new Session): panels redraw, recording and retime tick.
LISTENERS = []
TICKERS = []
# fn(method, params) for the events this module does not handle itself
# (recording.py: event.match*); returns a change kind for the listeners
# or None.
EVENT_HOOKS = []


def monotonic_us():
    """CLOCK_MONOTONIC in microseconds: the clock the daemon dates
    take.start's playback_start_us and its samples with (same machine)."""
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000


class Job:
    """A request and what to do with its answer on the main thread."""

    def __init__(self, method, params=None, on_done=None, on_error=None,
                 timeout=None):
        self.method = method
        self.params = params or {}
        self.on_done = on_done
        self.on_error = on_error
        self.timeout = timeout
        self.result = None
        self.error = None
        self.finished = False


class _Worker(threading.Thread):
    def __init__(self, session, name):
        super().__init__(name="retimed-" + name, daemon=True)
        self.s = session
        self.q = queue.Queue()
        self.conn = None

    def run(self):
        while True:
            job = self.q.get()
            if job is _STOP:
                break
            try:
                job.result = self._call(job)
                self.s._post(("done", job))
            except RetimedError as e:
                if e.code in (client_adapter.NO_DAEMON, client_adapter.CLIENT_MISSING):
                    self._drop()
                    self.s._post(("down", e))
                job.error = e
                self.s._post(("done", job))
            except Exception as e:  # a bug of ours or the client's: report it
                self._drop()
                job.error = RetimedError(client_adapter.INTERNAL,
                                         "%s: %s" % (e.__class__.__name__, e))
                self.s._post(("bug", traceback.format_exc()))
                self.s._post(("done", job))
        self._drop()

    def _call(self, job):
        """One call; a connection that went stale (the daemon restarted
        since it was last used) is reopened once, for methods that are
        safe to send twice. take.start/stop and the edits are never
        resent: the first may have been executed."""
        fresh = self.conn is None
        if fresh:
            self._open()
        def on_progress(p):
            self.s._post(("progress", job, p))
        try:
            return self.conn.call(job.method, job.params, timeout=job.timeout,
                                  on_progress=on_progress)
        except RetimedError as e:
            if e.code != client_adapter.NO_DAEMON or fresh \
                    or job.method not in _RETRY_SAFE:
                raise
            self._drop()
            self._open()
            return self.conn.call(job.method, job.params, timeout=job.timeout,
                                  on_progress=on_progress)

    def _open(self):
        self.conn = self.s._connect(self.name)
        self.s._post(("up", self.conn.server_info))

    def _drop(self):
        if self.conn is not None:
            self.conn.close()
            self.conn = None


class _EventReader(threading.Thread):
    def __init__(self, session):
        super().__init__(name="retimed-events", daemon=True)
        self.s = session
        self.stop = threading.Event()

    def run(self):
        attempt = 0
        while not self.stop.is_set():
            conn = None
            try:
                conn = self.s._connect("events")
                topics = ["take", "health", "signal"]
                # An older daemon refuses a topic it does not know.
                if "events.match" in (conn.server_info or {}).get("capabilities", ()):
                    topics.append("match")
                conn.subscribe(topics, signal_rate_hz=SIGNAL_RATE_HZ)
                self.s._post(("up", conn.server_info))
                attempt = 0
                while not self.stop.is_set():
                    ev = conn.next_event(0.25)
                    if ev is not None:
                        self.s._post(("event", ev))
            except RetimedError as e:
                self.s._post(("down", e))
            except Exception:
                self.s._post(("bug", traceback.format_exc()))
            finally:
                if conn is not None:
                    conn.close()
            self.stop.wait(RECONNECT_S[min(attempt, len(RECONNECT_S) - 1)])
            attempt += 1


class Session:
    """State the panel shows, and the way to send requests. One per
    Blender process (``get()``)."""

    def __init__(self, socket_path):
        self.socket_path = socket_path or client_adapter.default_socket_path()
        self._out = queue.Queue()
        self.connected = None        # None: not known yet
        self.server = {}             # hello's result
        self.error = ""              # why not connected
        self.camera = None           # status.camera / event.health.camera
        self.recording = None        # status.recording
        self.signal = {}             # column -> latest value
        self.signal_t = 0.0          # time.monotonic() of the latest
        self.peaks = {}              # column -> decaying peak, for meters
        self.takes = []              # TakeMeta dicts, oldest first
        self.messages = collections.deque(maxlen=8)   # (level, text)
        self.progress = {}           # Job -> its event.progress params
        self.listeners = LISTENERS   # fn(kind) on the main thread
        self.tickers = TICKERS       # fn() every pump (recording, retime)
        self.event_hooks = EVENT_HOOKS
        self._last_status = 0.0
        self._status_pending = False
        self._quick = _Worker(self, "quick")
        self._long = _Worker(self, "long")
        self._events = _EventReader(self)
        self._started = False

    # ---- lifecycle
    def start(self):
        if not self._started:
            self._started = True
            self._quick.start()
            self._long.start()
            self._events.start()
            self.refresh()

    def stop(self):
        self._events.stop.set()
        for w in (self._quick, self._long):
            w.q.put(_STOP)
        for t in (self._quick, self._long, self._events):
            if t.is_alive():
                t.join(timeout=0.3)   # daemon threads: never hold the UI

    # ---- worker side (any thread)
    def _connect(self, role):
        # Retimes of a whole character can take minutes: no timeout on the
        # long worker (the daemon answers or the connection closes).
        return client_adapter.Connection(
            self.socket_path, "retimed-blender %s (%s)" % (_VERSION, role),
            timeout=None if role.endswith("long") else 30.0)

    def _post(self, item):
        self._out.put(item)

    # ---- main thread
    def request(self, method, params=None, on_done=None, on_error=None,
                long=False, timeout=None):
        """Queues a request; callbacks run later on the main thread."""
        job = Job(method, params, on_done, on_error, timeout)
        (self._long if long else self._quick).q.put(job)
        return job

    def refresh(self):
        """Asks for status and the take list now."""
        self._status()
        self.request("take.list", on_done=self._on_takes, on_error=lambda e: None)

    def progress_lines(self):
        """One line per long call that reports progress (take.import of a
        video): "take.import: 2300 / 5400 frames (43 %), 1100 frames/s"."""
        out = []
        for job, p in list(self.progress.items()):
            done, total = int(p.get("done") or 0), p.get("total")
            rate = float(p.get("rate") or 0.0)
            if total:
                out.append("%s: %d / %d frames (%.0f %%), %.0f frames/s"
                           % (job.method, done, int(total),
                              100.0 * done / max(1, int(total)), rate))
            else:
                out.append("%s: %d frames, %.0f frames/s" % (job.method, done, rate))
        return out

    def note(self, level, text):
        """A message for the panel (level: INFO, WARNING, ERROR), printed
        too so background runs and logs show it."""
        self.messages.append((level, text))
        print("retimed: %s: %s" % (level.lower(), text))
        self._notify("message")

    def pump(self):
        """Drains the worker queue; the timer callback. Never raises."""
        changed = set()
        try:
            for _ in range(2000):
                try:
                    item = self._out.get_nowait()
                except queue.Empty:
                    break
                changed.add(self._handle(item))
            now = time.monotonic()
            if self.connected and not self._status_pending \
                    and now - self._last_status > STATUS_EVERY_S:
                self._status()
            self._decay(now)
            for fn in list(self.tickers):
                fn()
        except Exception:
            print("retimed: internal error (please report):\n" + traceback.format_exc())
        for kind in changed:
            if kind:
                self._notify(kind)
        return PUMP_INTERVAL_S

    def _notify(self, kind):
        for fn in list(self.listeners):
            try:
                fn(kind)
            except Exception:
                print("retimed: listener failed:\n" + traceback.format_exc())

    def _handle(self, item):
        kind = item[0]
        if kind == "progress":
            self.progress[item[1]] = item[2]
            return "progress"
        if kind == "done":
            job = item[1]
            job.finished = True
            self.progress.pop(job, None)
            cb = job.on_done if job.error is None else job.on_error
            if job.error is not None and cb is None:
                self.note("ERROR", job.error.user_message())
            elif cb is not None:
                try:
                    cb(job.result if job.error is None else job.error)
                except Exception:
                    self.note("ERROR", "internal error handling %s (see the "
                              "console)" % job.method)
                    print(traceback.format_exc())
            return "job"
        if kind == "up":
            was = self.connected
            self.connected, self.error = True, ""
            self.server = item[1] or {}
            if not was:
                self.refresh()
            return "connection"
        if kind == "down":
            e = item[1]
            msg = e.user_message()
            if self.connected is not False or msg != self.error:
                self.connected, self.error = False, msg
                self.camera = None
                self.signal = {}
                return "connection"
            return None
        if kind == "event":
            return self._on_event(*item[1])
        if kind == "bug":
            print("retimed: internal error (please report):\n" + item[1])
            self.note("ERROR", "internal error in the add-on (see the console)")
            return "message"
        return None

    def _on_event(self, method, params):
        params = params or {}
        if method == "event.signal":
            self.signal = dict(params.get("values") or {})
            self.signal_t = time.monotonic()
            for col, v in self.signal.items():
                if isinstance(v, (int, float)):
                    self.peaks[col] = max(self.peaks.get(col, 0.0), abs(v))
            return "signal"
        if method == "event.health":
            self.camera = params.get("camera") or self.camera
            reason = params.get("reason", "")
            if reason in ("unplugged", "fps_low", "error"):
                self.note("WARNING", "Camera %s" % {
                    "unplugged": "unplugged", "fps_low": "is dropping frames (fps low)",
                    "error": "failed"}[reason])
            elif reason in ("replugged", "fps_ok"):
                self.note("INFO", "Camera %s" % ("back" if reason == "replugged" else "fps back to normal"))
            return "camera"
        if method == "event.take":
            state = params.get("state")
            take = params.get("take") or {}
            if state in ("started",):
                self.recording = take
            elif state in ("stopped", "saved", "interrupted"):
                self.recording = None
            self.request("take.list", on_done=self._on_takes, on_error=lambda e: None)
            return "takes"
        kind = None
        for fn in list(self.event_hooks):
            kind = fn(method, params) or kind
        return kind

    def _status(self):
        self._status_pending = True
        self._last_status = time.monotonic()
        self.request("status", on_done=self._on_status, on_error=self._on_status_err)

    def _on_status(self, res):
        self._status_pending = False
        self.connected = True
        self.error = ""
        self.camera = res.get("camera")
        self.recording = res.get("recording")
        self._notify("camera")

    def _on_status_err(self, err):
        self._status_pending = False
        if err.code in (client_adapter.NO_DAEMON, client_adapter.CLIENT_MISSING):
            self.connected, self.error = False, err.user_message()
            self.camera = None
        self._notify("connection")

    def _on_takes(self, res):
        self.takes = list(res.get("takes") or [])
        self._notify("takes")

    def _decay(self, now):
        """Meters fall back over ~2 s so a quiet hand reads as quiet."""
        k = 0.97
        for col in self.peaks:
            self.peaks[col] *= k
        if now - self.signal_t > 1.0 and self.signal:
            self.signal = {}
            self._notify("signal")

    def has_capability(self, name):
        """hello listed it (False while not connected)."""
        return name in (self.server or {}).get("capabilities", ())

    def take(self, take_id):
        for t in self.takes:
            if t.get("id") == take_id:
                return t
        return None


# ---------------------------------------------------------------- singleton

_session = None


def get():
    """The running session, or None before register()."""
    return _session


def start(socket_path):
    """Starts (or restarts, when the path changed) the session and its
    timer. Called from register() and the preferences."""
    global _session
    import bpy
    if _session is not None and _session.socket_path == socket_path:
        return _session
    if _session is not None:
        old = _session
        _session = None
        old.stop()
    _session = Session(socket_path)
    _session.start()
    if not bpy.app.timers.is_registered(_timer):
        bpy.app.timers.register(_timer, first_interval=PUMP_INTERVAL_S,
                                persistent=True)
    return _session


def stop():
    global _session
    import bpy
    if bpy.app.timers.is_registered(_timer):
        bpy.app.timers.unregister(_timer)
    if _session is not None:
        s, _session = _session, None
        s.stop()


def _timer():
    s = _session
    if s is None:
        return None
    return s.pump()
