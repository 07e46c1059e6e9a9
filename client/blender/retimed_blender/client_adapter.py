"""The one place the add-on meets the Python client (``retimed_client``,
client/python/ in the repository).

Why an adapter: the add-on must not grow its own protocol client, and the
rest of the add-on should not care where the client package comes from or
how its exceptions are spelled. Everything here is plain Python (no bpy)
and runs on the session's worker threads.

Where ``retimed_client`` is found, first hit wins:
1. the copy bundled in the add-on (``retimed_blender/vendor/``, put there
   by ``make blender-addon``), imported relatively: the package is
   ``retimed_blender`` as a legacy add-on and
   ``bl_ext.<repository>.retimed_blender`` as a 4.2+ extension, and
   extensions must not edit ``sys.path``;
2. whatever Blender's Python can already import (``pip install
   client/python``, or ``PYTHONPATH=client/python`` when running the add-on
   from the source tree).
"""

import os
import re

_client = None
_import_error = None


def _load():
    """Imports retimed_client once; remembers why it failed."""
    global _client, _import_error
    if _client is not None or _import_error is not None:
        return _client
    try:
        from .vendor import retimed_client
    except ImportError:
        try:
            import retimed_client
        except Exception as e:  # ImportError, or a syntax error in a copy
            _import_error = "the Python client 'retimed_client' cannot be " \
                "imported (%s); reinstall the add-on zip" % e
            return None
    _client = retimed_client
    return _client


def available():
    """(True, "") or (False, why) - for the panel."""
    return (_load() is not None, _import_error or "")


def _errors():
    """retimed_client's exception classes (its errors module)."""
    mod = _load()
    return getattr(mod, "errors", None) if mod else None


def _code(name):
    """The protocol code of the client's exception class called name: the
    client's errors.py is the add-on's table too (tests/error_tables.py
    holds it to protocol/rpc.h). None without the client, when no request
    can be made anyway."""
    return getattr(getattr(_errors(), name, None), "code", None)


# JSON-RPC and retimed error codes (docs/protocol.md, "Errors").
PARSE_ERROR = _code("ParseError")
INVALID_REQUEST = _code("InvalidRequest")
METHOD_NOT_FOUND = _code("MethodNotFound")
INVALID_PARAMS = _code("InvalidParams")
INTERNAL = _code("InternalError")
BUSY = _code("Busy")
NO_SUCH_TAKE = _code("NoSuchTake")
CAMERA_UNAVAILABLE = _code("CameraUnavailable")
TOO_SHORT = _code("TooShort")
NO_IMPULSES = _code("NoImpulses")
STORAGE = _code("StorageError")
INVALID_DATA = _code("InvalidData")
LIMIT = _code("LimitExceeded")
NOT_RECORDING = _code("NotRecording")
INTERRUPTED = _code("Interrupted")
UNSUPPORTED_PROTOCOL = _code("UnsupportedProtocol")
# Ours, never on the wire: the daemon could not be reached at all.
NO_DAEMON = -1
CLIENT_MISSING = -2
TIMEOUT = -3        # no answer in time (the connection stays usable)
PROTOCOL = -4       # the daemon sent something that is not the protocol


class RetimedError(Exception):
    """A failure to show the user: ``code`` (a protocol code above, or
    NO_DAEMON / CLIENT_MISSING), the server's ``message`` and ``data``."""

    def __init__(self, code, message, data=None):
        super().__init__(message)
        self.code = code
        self.message = message
        self.data = data or {}

    def user_message(self):
        """One sentence that says what happened and what to do."""
        c, d = self.code, self.data
        if c == NO_DAEMON:
            return ("No retimed daemon answers at %s (%s). Start it "
                    "('retimed', or 'systemctl --user start retimed') or set "
                    "the socket path in the add-on's preferences."
                    % (d.get("path", "?"), self.message))
        if c == CLIENT_MISSING:
            return self.message
        if c == TIMEOUT:
            return "The daemon did not answer in time (%s)." % self.message
        if c == PROTOCOL:
            return ("The daemon's answer could not be read (%s): are the "
                    "add-on and the daemon of the same version?" % self.message)
        if c == CAMERA_UNAVAILABLE:
            why = ", ".join(str(x) for x in (d.get("device"), d.get("errno")) if x)
            return ("Camera unavailable%s: plug it in, or check the daemon's "
                    "camera setting." % (" (%s)" % why if why else ""))
        if c == BUSY:
            rec = d.get("recording") or {}
            return ("A take is already recording%s: stop it first."
                    % (" ('%s')" % rec["name"] if rec.get("name") else ""))
        if c == TOO_SHORT:
            return ("Take too short to analyse%s: record a longer take."
                    % (" (%s)" % d["field"] if d.get("field") else ""))
        if c == NO_IMPULSES:
            return ("No impulses found: the gestures were not found in the "
                    "signal. Make sharper stops, check the ROI, or record again.")
        if c == NO_SUCH_TAKE:
            return "No such take %s (deleted?): pick another one." % d.get("id", "")
        if c == INTERRUPTED:
            return "The camera went away during the take; what was recorded is kept."
        if c == NOT_RECORDING:
            return "No take is recording."
        if c == STORAGE:
            return "The daemon cannot write its takes (%s): %s" % (
                d.get("errno", "storage error"), d.get("path", ""))
        if c == INVALID_DATA:
            return "The daemon could not use %s: %s." % (
                _place(d.get("where", "")), _plain(d.get("message", self.message)))
        if c == LIMIT:
            return "Over the daemon's limit %s: %s" % (d.get("limit", "?"), self.message)
        if c == UNSUPPORTED_PROTOCOL:
            return ("This add-on and the daemon speak different protocol "
                    "versions (daemon: %s): update one of them." % d.get("supported"))
        if c == INVALID_PARAMS:
            return "The daemon refused a setting: %s." % _plain(self.message)
        if c in (PARSE_ERROR, INVALID_REQUEST, METHOD_NOT_FOUND, INTERNAL):
            return ("The daemon could not handle the request (%s): are the add-on "
                    "and the daemon of the same version?" % _plain(self.message))
        return "%s (code %s)" % (self.message, c)


def _plain(message):
    """The daemon's message without the JSON-RPC wording in front."""
    m = (message or "").strip()
    for prefix in ("invalid params: ", "invalid params", "internal error: "):
        if m.lower().startswith(prefix):
            m = m[len(prefix):]
    return m.rstrip(".") or "no details"


def _place(where):
    """A JSON path of the request in words: 'params.csv:3' is line 3 of
    the imported file (retiming.py names curves itself)."""
    m = re.match(r"^params\.csv:(\d+)", where or "")
    if m:
        return "line %s of the file" % m.group(1)
    return where or "what was sent"


def _translate(exc, path):
    """Any exception of the client as a RetimedError: RPCError keeps the
    daemon's code, message and data; ConnectionClosed (cannot connect, or
    the daemon went away) is NO_DAEMON; Timeout and ProtocolError get
    codes of ours, never seen on the wire."""
    if isinstance(exc, RetimedError):
        return exc
    err = _errors()
    if err is not None and isinstance(exc, err.RPCError):
        return RetimedError(exc.code, exc.message, exc.data)
    if err is not None and isinstance(exc, err.Timeout):
        return RetimedError(TIMEOUT, str(exc))
    if err is not None and isinstance(exc, err.ProtocolError):
        return RetimedError(PROTOCOL, str(exc))
    if isinstance(exc, (ConnectionError, OSError, EOFError)):
        return RetimedError(NO_DAEMON, str(exc) or exc.__class__.__name__,
                            {"path": path})
    return RetimedError(INTERNAL, "%s: %s" % (exc.__class__.__name__, exc))


def default_socket_path():
    """The path clients look at (docs/protocol.md, "Transport"), without
    the explicit one: $RETIMED_SOCKET, the user daemon's, the system's."""
    mod = _load()
    fn = getattr(mod, "default_socket_path", None) if mod else None
    if callable(fn):
        try:
            return fn()
        except Exception:
            pass
    env = os.environ.get("RETIMED_SOCKET")
    if env:
        return env
    run = os.environ.get("XDG_RUNTIME_DIR")
    if run and os.path.exists(os.path.join(run, "retimed.sock")):
        return os.path.join(run, "retimed.sock")
    return "/run/retimed/retimed.sock"


def _client_class(mod):
    cls = getattr(mod, "Client", None)
    return cls if cls is not None else mod.client.Client


class Connection:
    """One connection to the daemon through retimed_client (poll style:
    no reader thread of its own; our worker threads do the waiting).
    Blocking: only the session's worker threads use it, never Blender's
    main thread."""

    def __init__(self, path, client_name, timeout=30.0):
        mod = _load()
        if mod is None:
            raise RetimedError(CLIENT_MISSING, _import_error)
        self.path = path or default_socket_path()
        try:
            self._c = _client_class(mod)(path=self.path, timeout=timeout,
                                         name=client_name)
        except Exception as e:
            raise _translate(e, self.path)
        self.server_info = self._c.server_info or {}

    def call(self, method, params=None, timeout=None, on_progress=None):
        """on_progress(params): the call's event.progress, on this thread
        (the client's own doc)."""
        try:
            return self._c.call(method, params or {}, timeout=timeout,
                                on_progress=on_progress)
        except Exception as e:
            raise _translate(e, self.path)

    def subscribe(self, events, signal_rate_hz=None, roi=None):
        try:
            return self._c.subscribe(events, signal_rate_hz=signal_rate_hz, roi=roi)
        except Exception as e:
            raise _translate(e, self.path)

    def next_event(self, timeout):
        """(method, params) of the next server notification, or None after
        ``timeout`` seconds."""
        try:
            ev = self._c.next_event(timeout=timeout)
        except Exception as e:
            raise _translate(e, self.path)
        if ev is None:
            return None
        return ev[0], ev[1]

    def close(self):
        try:
            self._c.close()
        except Exception:
            pass
