"""The retimed client: JSON-RPC 2.0 over the daemon's Unix socket, one JSON
object per line (docs/protocol.md). Standard library only; Python 3.7+.

Two ways to receive events:

* poll style (the default, no thread): events read while calls wait are
  queued (at most max_events, the oldest dropped and counted); a host that
  must stay on its main thread (a Blender timer, a Maya idle callback) calls
  ``poll_events()`` now and then, which reads what has arrived without
  blocking and returns the queued events;
* callback style: ``Client(on_event=fn)`` (or ``start_event_thread(fn)``)
  starts a reader thread that reads everything and calls ``fn(event)`` on
  that thread for each event; calls made from any thread then wait for the
  reader to hand them their reply.

Calls are synchronous, with a timeout (``timeout=`` per call, or the
client's default). Several threads may call at once; replies are matched
by id. A timed-out call leaves the connection usable: its late reply is
dropped when it comes. Costs: one request line and one reply line per call;
reading is O(bytes).
"""

import collections
import itertools
import json
import os
import select
import socket
import stat
import threading
import time

from .errors import (ConnectionClosed, ProtocolError, RetimedError, Timeout,
                     rpc_error)

PROTOCOL_VERSION = 1
DEFAULT_TIMEOUT_S = 30.0
# correspond, retime and take.import run for minutes on hour-long takes:
# the same 10 minutes retimectl waits.
LONG_TIMEOUT_S = 600.0
DEFAULT_MAX_LINE_BYTES = 1 << 30
DEFAULT_MAX_EVENTS = 4096
SYSTEM_SOCKET = "/run/retimed/retimed.sock"
_READ_CHUNK = 1 << 16
# While other threads wait too, one reader never sleeps long in select():
# a reply it did not read for itself may be waiting for someone.
_SHARED_WAIT_S = 0.05
# A host that embeds Python may leave SIGPIPE at its default (death):
# never raise it on a closed socket.
_NOSIGNAL = getattr(socket, "MSG_NOSIGNAL", 0)

Event = collections.namedtuple("Event", "method params")
Event.__doc__ = """A notification from the daemon: method ("event.take",
"event.health", "event.signal", or newer ones to ignore) and params (a dict)."""


def default_socket_path():
    """$RETIMED_SOCKET when set and not empty, else
    $XDG_RUNTIME_DIR/retimed.sock when it exists, else the system socket."""
    env = os.environ.get("RETIMED_SOCKET")
    if env:
        return env
    xdg = os.environ.get("XDG_RUNTIME_DIR")
    if xdg:
        path = os.path.join(xdg, "retimed.sock")
        try:
            os.stat(path)
            return path
        except OSError:
            pass
    return SYSTEM_SOCKET


def monotonic_us():
    """Now on CLOCK_MONOTONIC in microseconds: the clock of take_start's
    playback_start_us (Python's monotonic clock is CLOCK_MONOTONIC on
    Linux)."""
    return time.monotonic_ns() // 1000


def signal(t, values, column="s"):
    """An inline signal for correspond/retime: {"t": [...], column: [...]}."""
    t = [float(x) for x in t]
    values = [float(x) for x in values]
    if len(t) != len(values):
        raise ValueError("t and values differ in length")
    return {"t": t, column: values}


def _not_a_socket(path):
    """What path is when it exists and is no socket (connect() says
    "refused" for those, as for a daemon that is not running), or None."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    if stat.S_ISSOCK(mode):
        return None
    return "directory" if stat.S_ISDIR(mode) else \
        "regular file" if stat.S_ISREG(mode) else "FIFO or device"


def _connect_hint(err):
    if isinstance(err, (FileNotFoundError, ConnectionRefusedError)):
        return " (is retimed running? see $RETIMED_SOCKET)"
    if isinstance(err, PermissionError):
        return " (is this user in the retimed group?)"
    return ""


def _drop_none(d):
    return {k: v for k, v in d.items() if v is not None}


def _long(timeout):
    return LONG_TIMEOUT_S if timeout is None else timeout


class _Recording:
    """Client.take(): started on entering, stopped on leaving."""

    def __init__(self, client, role, name, kw):
        self._client, self._args = client, (role, name, kw)
        self.started = self.take = None

    def __enter__(self):
        role, name, kw = self._args
        self.started = self._client.take_start(role, name, **kw)
        return self

    def __exit__(self, *exc):
        self.take = self._client.take_stop()
        return False


class Client:
    """A connection to retimed. Connects and says hello on construction
    (unless connect=False); use as a context manager or call close().

    path: the socket (default: default_socket_path()); timeout: seconds
    for connect and each call (None = wait forever); name: hello's
    "client"; on_event: a callback run on a reader thread for each Event.
    After connect, server_info holds hello's result (protocol, server,
    capabilities, limits)."""

    def __init__(self, path=None, timeout=DEFAULT_TIMEOUT_S, name=None,
                 max_line_bytes=DEFAULT_MAX_LINE_BYTES,
                 max_events=DEFAULT_MAX_EVENTS, on_event=None, connect=True):
        self.path = path or default_socket_path()
        self.timeout = timeout
        self.name = name or "retimed_client (python)"
        self.max_line_bytes = max_line_bytes
        self.server_info = None
        self.events_dropped = 0
        self.callback_errors = 0
        self.last_callback_error = None
        self._on_event = on_event
        self._sock = None
        self._buf = bytearray()
        self._ids = itertools.count(1)
        self._cond = threading.Condition()
        self._pending = collections.OrderedDict()   # id -> reply or None
        self._progress = {}     # id -> its newest event.progress params
        self._events = collections.deque(maxlen=max_events)
        self._io_lock = threading.Lock()      # whoever reads the socket
        self._send_lock = threading.Lock()
        self._broken = None                   # the exception that broke it
        self._reader = None
        self._handlers = {}
        self._closing = False
        if connect:
            self.connect()

    # ---- connection ----

    def connect(self):
        """Opens the socket and says hello. Raises ConnectionClosed when
        the socket cannot be reached, UnsupportedProtocol when the daemon
        does not speak version 1, ProtocolError when hello's answer is
        wrong."""
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        sock.settimeout(self.timeout)
        try:
            sock.connect(self.path)
        except OSError as e:
            sock.close()
            what = _not_a_socket(self.path) \
                if isinstance(e, ConnectionRefusedError) else None
            if what:
                raise ConnectionClosed("cannot connect to %s: not a socket "
                                       "but a %s (see $RETIMED_SOCKET)" %
                                       (self.path, what)) from e
            raise ConnectionClosed("cannot connect to %s: %s%s" % (
                self.path, e.strerror or e, _connect_hint(e))) from e
        sock.setblocking(False)
        self._sock = sock
        if self._on_event is not None:
            self._start_reader()
        try:
            info = self.call("hello", {"client": self.name,
                                       "protocol": PROTOCOL_VERSION})
            if not isinstance(info, dict) or \
                    info.get("protocol") != PROTOCOL_VERSION:
                raise ProtocolError("retimed's hello does not agree on "
                                    "protocol %d" % PROTOCOL_VERSION)
        except BaseException:
            self.close()
            raise
        self.server_info = info
        return self

    def close(self):
        """Closes the connection (waiting calls get ConnectionClosed)."""
        self._closing = True
        sock = self._sock
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        reader = self._reader
        if reader is not None and reader is not threading.current_thread():
            reader.join()
        if sock is not None:
            sock.close()
        self._sock = None
        self._break(ConnectionClosed("the client was closed"))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def fileno(self):
        """The socket, for select() in a host's loop (then poll_events())."""
        return self._sock.fileno()

    @property
    def capabilities(self):
        return list((self.server_info or {}).get("capabilities", []))

    def has_capability(self, name):
        return name in self.capabilities

    # ---- reading ----

    def _break(self, exc):
        with self._cond:
            if self._broken is None:
                self._broken = exc
            self._cond.notify_all()

    def _check(self):
        if self._broken is not None:
            raise type(self._broken)(str(self._broken))

    def _read_once(self, wait_s):
        """One select + recv, then the complete lines. Caller holds
        _io_lock: one reader at a time, or lines would be torn apart."""
        sock = self._sock
        if sock is None or self._broken is not None:
            return
        try:
            ready, _, _ = select.select([sock], [], [], wait_s)
        except (OSError, ValueError):
            ready = []
            if self._closing:
                return
        if not ready:
            return
        try:
            data = sock.recv(_READ_CHUNK)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as e:
            data = b""
            if not isinstance(e, ConnectionResetError):
                self._break(ConnectionClosed("reading from retimed: %s" % e))
                return
        if not data:
            self._take_lines()
            self._break(ConnectionClosed("retimed closed the connection"))
            return
        self._buf += data
        self._take_lines()

    def _take_lines(self):
        buf, start = self._buf, 0
        try:
            while True:
                lf = buf.find(b"\n", start)
                if lf < 0:
                    if len(buf) - start > self.max_line_bytes + 1:
                        raise ProtocolError(
                            "a line from retimed is longer than the %d-byte "
                            "limit" % self.max_line_bytes)
                    break
                end = lf - 1 if lf > start and buf[lf - 1] == 0x0d else lf
                line, start = bytes(buf[start:end]), lf + 1
                if len(line) > self.max_line_bytes:
                    raise ProtocolError(
                        "a line from retimed is longer than the %d-byte "
                        "limit" % self.max_line_bytes)
                if line.strip(b" \t\r"):
                    self._route(self._parse(line))
        except ProtocolError as e:
            self._break(e)
            if self._sock is not None:
                try:
                    self._sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
        finally:
            del buf[:start]

    @staticmethod
    def _parse(line):
        try:
            msg = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as e:
            raise ProtocolError("malformed message from retimed: %s" % e)
        if not isinstance(msg, dict) or msg.get("jsonrpc") != "2.0":
            raise ProtocolError("malformed message from retimed: "
                                "not a JSON-RPC 2.0 object")
        if "method" in msg:
            if "id" in msg or not isinstance(msg["method"], str) or \
                    not isinstance(msg.get("params", {}), dict):
                raise ProtocolError("malformed event from retimed")
            return msg
        if "id" not in msg or (("result" in msg) == ("error" in msg)):
            raise ProtocolError("malformed reply from retimed: needs an id "
                                "and exactly one of result and error")
        err = msg.get("error")
        if err is not None and not (isinstance(err, dict) and
                                    isinstance(err.get("code"), int) and
                                    isinstance(err.get("message"), str)):
            raise ProtocolError("malformed error from retimed")
        return msg

    def _route(self, msg):
        if msg.get("method") == "event.progress":
            rid = msg.get("params", {}).get("id")
            with self._cond:
                if rid in self._pending:    # the call's, not an event
                    self._progress[rid] = msg["params"]
                    self._cond.notify_all()
                    return
        if "method" in msg:
            ev = Event(msg["method"], msg.get("params", {}))
            if self._on_event is not None and \
                    threading.current_thread() is self._reader:
                self._call_back(ev)
                return
            with self._cond:
                if len(self._events) == self._events.maxlen:
                    self.events_dropped += 1
                self._events.append(ev)
                self._cond.notify_all()
            return
        with self._cond:
            rid = msg["id"]
            if rid is None and "error" in msg:
                # A null id answers the oldest line we sent (parse error,
                # over-limit): it could not be read back.
                rid = next((k for k, v in self._pending.items()
                            if v is None), None)
            if rid in self._pending and self._pending[rid] is None:
                self._pending[rid] = msg
                self._cond.notify_all()
            # else: the late answer to a timed-out call; dropped.

    def _call_back(self, ev):
        try:
            self._on_event(ev)
        except Exception as e:      # the reader must survive its callback
            self.callback_errors += 1
            self.last_callback_error = e

    # ---- the reader thread ----

    def _start_reader(self):
        self._reader = threading.Thread(target=self._reader_main,
                                        name="retimed-client", daemon=True)
        self._reader.start()

    def _reader_main(self):
        with self._cond:
            queued = list(self._events)
            self._events.clear()
        for ev in queued:       # what came before the thread did
            self._call_back(ev)
        while not self._closing and self._broken is None:
            with self._io_lock:
                self._read_once(0.5)

    def start_event_thread(self, on_event):
        """Switches to callback style: on_event(Event) runs on a reader
        thread from now on (queued events are handed to it first)."""
        if self._reader is not None:
            raise RetimedError("the event thread is already running")
        self._on_event = on_event
        self._start_reader()

    # ---- writing and calls ----

    def _send(self, data, deadline):
        view = memoryview(data)
        with self._send_lock:
            while view:
                self._check()
                wait = None if deadline is None else deadline - time.monotonic()
                if wait is not None and wait <= 0:
                    if len(view) < len(data):    # half a line: stream lost
                        self._break(ConnectionClosed(
                            "a request was cut short by its timeout"))
                    raise Timeout("could not send the request in time")
                rd = [self._sock] if self._reader is None else []
                try:
                    r, w, _ = select.select(rd, [self._sock], [], wait)
                except (OSError, ValueError):
                    self._check()
                    raise ConnectionClosed("the connection is closed")
                if r and self._io_lock.acquire(blocking=False):
                    # Drain what the daemon sends meanwhile: a big request
                    # and a stream of events must not deadlock.
                    try:
                        self._read_once(0)
                    finally:
                        self._io_lock.release()
                if not w:
                    continue
                try:
                    view = view[self._sock.send(view, _NOSIGNAL):]
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    return      # closed: its last words may be read yet

    def _reply(self, rid):
        with self._cond:
            return self._pending.get(rid)

    def _wait(self, rid, deadline, method, timeout, on_progress=None):
        while True:
            with self._cond:
                msg = self._pending.get(rid)
                if msg is not None:
                    return msg
                prog = self._progress.pop(rid, None)
            if prog is not None:
                # The call moves: its timeout starts again.
                if deadline is not None:
                    deadline = time.monotonic() + timeout
                if on_progress is not None:
                    on_progress(prog)
            with self._cond:
                if self._pending.get(rid) is not None or rid in self._progress:
                    continue
                if self._broken is not None:
                    raise type(self._broken)("%s (during '%s')" %
                                             (self._broken, method))
                wait = None if deadline is None else deadline - time.monotonic()
                if wait is not None and wait <= 0:
                    raise Timeout("no answer from retimed to '%s' within "
                                  "%.3g s" % (method, timeout))
                if self._reader is not None:
                    self._cond.wait(wait)
                    continue
                if len(self._pending) > 1:
                    wait = _SHARED_WAIT_S if wait is None \
                        else min(wait, _SHARED_WAIT_S)
            if not self._io_lock.acquire(timeout=_SHARED_WAIT_S):
                continue
            try:
                # Another reader may have taken our reply meanwhile.
                if self._reply(rid) is None:
                    self._read_once(wait)
            finally:
                self._io_lock.release()

    def call(self, method, params=None, timeout=None, on_progress=None):
        """Calls any method: params a dict or None; returns the result.
        timeout: seconds (None = the client's default), started again by
        each event.progress of the call; on_progress(params) is called
        with them ({id, done, total, rate, elapsed_s}) on this thread.
        After a Timeout the daemon is sent "cancel" for the call: a long
        one gives up (a timed-out take.import leaves no take). Raises
        RPCError (a subclass per code), Timeout, ConnectionClosed,
        ProtocolError, ValueError (params not JSON: NaN, infinity, other
        types)."""
        self._check()
        rid = next(self._ids)
        req = {"jsonrpc": "2.0", "id": rid, "method": method}
        if params is not None:
            req["params"] = params
        line = json.dumps(req, separators=(",", ":"), ensure_ascii=False,
                          allow_nan=False).encode("utf-8") + b"\n"
        t = self.timeout if timeout is None else timeout
        deadline = None if t is None else time.monotonic() + t
        with self._cond:
            self._pending[rid] = None
        try:
            self._send(line, deadline)
            msg = self._wait(rid, deadline, method, t, on_progress)
        except Timeout:
            self._cancel(rid)
            raise
        finally:
            with self._cond:
                self._pending.pop(rid, None)
                self._progress.pop(rid, None)
        if "error" in msg:
            e = msg["error"]
            raise rpc_error(e["code"], e["message"], e.get("data"), method)
        return msg["result"]

    def _cancel(self, rid):
        """Best effort: a notification, never waited on."""
        line = json.dumps({"jsonrpc": "2.0", "method": "cancel",
                           "params": {"id": rid}},
                          separators=(",", ":")).encode("utf-8") + b"\n"
        try:
            self._send(line, time.monotonic() + 0.1)
        except RetimedError:
            pass

    # ---- events, poll style ----

    def poll_events(self, timeout=0.0):
        """Reads what has arrived (waiting up to timeout seconds when
        nothing is queued; None = forever) and returns the queued events,
        oldest first. Never blocks with timeout 0."""
        if self._reader is None and self._sock is not None:
            deadline = None if timeout is None else time.monotonic() + timeout
            with self._io_lock:
                self._read_once(0)
                while not self._events and self._broken is None:
                    wait = None if deadline is None else \
                        deadline - time.monotonic()
                    if wait is not None and wait <= 0:
                        break
                    self._read_once(wait)
        elif timeout != 0:
            with self._cond:
                if not self._events:
                    self._cond.wait(timeout)
        with self._cond:
            out = list(self._events)
            self._events.clear()
        if not out and self._broken is not None:
            self._check()
        return out

    def next_event(self, timeout=None):
        """The oldest event, waiting up to timeout seconds; None when none
        came. Raises ConnectionClosed when the daemon went away."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            with self._cond:
                if self._events:
                    return self._events.popleft()
            wait = None if deadline is None else deadline - time.monotonic()
            if wait is not None and wait <= 0:
                return None
            if self._reader is None:
                with self._io_lock:
                    self._read_once(wait if wait is not None else 0.5)
            else:
                with self._cond:
                    if not self._events:
                        self._cond.wait(wait)
            self._check()

    # ---- methods (docs/protocol.md, "Methods") ----

    def hello(self, protocol=PROTOCOL_VERSION):
        self.server_info = self.call("hello", {"client": self.name,
                                               "protocol": protocol})
        return self.server_info

    def status(self):
        return self.call("status")

    def camera_get(self):
        return self.call("camera.get")

    def camera_set(self, auto_exposure_off=None, exposure_max_100us=None,
                   focus_lock=None):
        return self.call("camera.set", _drop_none({
            "auto_exposure_off": auto_exposure_off,
            "exposure_max_100us": exposure_max_100us,
            "focus_lock": focus_lock}))

    def take_start(self, role, name, rois=None, playback_start_us=None,
                   scene_fps=None, frame_at_t0=None, keep_frames=None,
                   preview_ref=None, preview_column=None,
                   preview_params=None):
        """Starts recording; returns the TakeMeta. playback_start_us: your
        playback's start on CLOCK_MONOTONIC (monotonic_us()).
        preview_ref: a take id to match the new take against while it
        records (the live match preview: subscribe to "match" for its
        event.match / event.match_unmatched / event.match_ambiguous /
        event.match_stopped; an event.match with "resolved" true matches
        a gesture sent ambiguous before);
        preview_column (default "s") and preview_params as correspond's
        column and params. With it the TakeMeta returned carries the
        result's "preview" too ({ref, column, ref_impulses})."""
        res = self.call("take.start", _drop_none({
            "role": role, "name": name, "rois": rois,
            "playback_start_us": playback_start_us, "scene_fps": scene_fps,
            "frame_at_t0": frame_at_t0, "keep_frames": keep_frames,
            "preview_ref": preview_ref, "preview_column": preview_column,
            "preview_params": preview_params}))
        take = res["take"]
        if "preview" in res:
            take = dict(take, preview=res["preview"])
        return take

    def take_stop(self, timeout=None):
        return self.call("take.stop", timeout=timeout)["take"]

    def take_save(self, take_id, timeout=None):
        """Saves an "unsaved" take again (its first save failed); a saved
        take comes back as it is."""
        return self.call("take.save", {"id": take_id}, timeout=timeout)["take"]

    def take_list(self):
        return self.call("take.list")["takes"]

    def take_get(self, take_id, signals=False):
        """{"take": TakeMeta, "signals": {...} when signals}."""
        return self.call("take.get", _drop_none({
            "id": take_id, "signals": True if signals else None}))

    def take_rename(self, take_id, name):
        return self.call("take.rename", {"id": take_id, "name": name})["take"]

    def take_delete(self, take_id):
        return self.call("take.delete", {"id": take_id})["deleted"]

    def cancel(self, request_id):
        """This connection's long call request_id gives up (call() does it
        itself after a Timeout); True when such a call was found."""
        return self.call("cancel", {"id": request_id})["cancelled"]

    def take_export(self, take_id):
        """{"csv": signal CSV text, "meta": TakeMeta}."""
        return self.call("take.export", {"id": take_id})

    def take_import(self, name, role, path=None, csv=None, frame_at_t0=None,
                    scene_fps=None, rois=None, timeout=None,
                    on_progress=None):
        """A take from a file the *daemon* opens (path: with this client's
        rights, docs/protocol.md) or CSV text (csv). For a CSV on this
        machine, import_csv() reads it here. on_progress(params): the
        video's analysis as it goes (call())."""
        return self.call("take.import", _drop_none({
            "name": name, "role": role, "path": path, "csv": csv,
            "frame_at_t0": frame_at_t0, "scene_fps": scene_fps,
            "rois": rois,
            # Only where the daemon knows it (unknown params are refused).
            "progress": True if self.has_capability("progress") else None}),
            timeout=_long(timeout), on_progress=on_progress)["take"]

    def import_csv(self, path, role, name=None, frame_at_t0=None,
                   scene_fps=None, timeout=None):
        """Reads the signal CSV at path *here* and imports it inline: it
        works whichever machine or user the daemon runs as. name defaults
        to the file's name. A path that is not a regular file is refused
        before it is read (a FIFO would block)."""
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise RetimedError("%s: not a regular file" % path)
            with os.fdopen(os.dup(fd), "r", encoding="utf-8") as f:
                text = f.read()
        finally:
            os.close(fd)
        return self.take_import(name or os.path.basename(path), role,
                                csv=text, frame_at_t0=frame_at_t0,
                                scene_fps=scene_fps, timeout=timeout)

    def record(self, role, name, duration_s, **take_start_kw):
        """Records a take for duration_s seconds (take.start, then
        take.stop); returns the stopped TakeMeta."""
        with self.take(role, name, **take_start_kw) as rec:
            time.sleep(duration_s)
        return rec.take

    def take(self, role, name, **take_start_kw):
        """A recording as a context manager::

            with client.take("new", "retake 2") as rec:
                ...             # the supervisor acts; rec.started is the TakeMeta
            print(rec.take)     # stopped: the TakeMeta as saved

        The take is stopped on leaving the block, also on an exception."""
        return _Recording(self, role, name, take_start_kw)

    def on(self, kind, fn):
        """Calls fn(params) on the reader thread for every event.<kind>
        ("take", "health", "signal", "match", "match_unmatched",
        "match_ambiguous", "match_stopped"), subscribing to its topic
        (the last four are the "match" subscription's). Starts the
        callback style (start_event_thread) on first use; several
        callbacks per kind are called in the order they were added."""
        if self._reader is not None and self._on_event != self._dispatch:
            raise RetimedError("the event thread runs another callback")
        self._handlers.setdefault("event." + kind, []).append(fn)
        self.subscribe([kind.split("_")[0]])
        if self._reader is None:
            self.start_event_thread(self._dispatch)

    def _dispatch(self, ev):
        for fn in self._handlers.get(ev.method, ()):
            fn(ev.params)

    def correspond(self, ref, new, column=None, params=None, timeout=None):
        """ref, new: take ids or inline signals (signal()). Returns the
        correspondence object (as retimectl correspond --json)."""
        return self.call("correspond", _drop_none({
            "ref": ref, "new": new, "column": column, "params": params}),
            timeout=_long(timeout))

    def retime(self, ref, new, curves, ref_frame_at_t0=None,
               new_frame_at_t0=None, regularization=None, channels=None,
               time_only_handles=None, params=None, column=None,
               timeout=None, amplitude=None):
        """Returns the retime document (curves + matches, edits, warp,
        tangent_scales, unmatched). amplitude=True also scales values by
        the impulses' strength (each match then carries its gain)."""
        return self.call("retime", _drop_none({
            "ref": ref, "new": new, "curves": curves, "column": column,
            "ref_frame_at_t0": ref_frame_at_t0,
            "new_frame_at_t0": new_frame_at_t0,
            "regularization": regularization,
            "channels": list(channels) if channels is not None else None,
            "time_only_handles": time_only_handles,
            "amplitude": amplitude, "params": params}),
            timeout=_long(timeout))

    def subscribe(self, events=("take", "health", "signal"),
                  signal_rate_hz=None, roi=None):
        """Adds event subscriptions ("take", "health", "signal", "match");
        returns the whole set."""
        return self.call("subscribe", _drop_none({
            "events": list(events), "signal_rate_hz": signal_rate_hz,
            "roi": roi}))["subscribed"]

    def unsubscribe(self, events=None):
        """Removes subscriptions (None = all); returns what is left."""
        return self.call("unsubscribe", _drop_none({
            "events": list(events) if events is not None else None
        }))["subscribed"]

