"""Exceptions of the retimed client (docs/protocol.md, "Errors").

RetimedError is the base of everything the client raises for the daemon's
sake. A JSON-RPC error from the daemon is an RPCError carrying code,
message and data; each code of the protocol's table has its own subclass,
so callers can write ``except NoSuchTake:`` or switch on ``e.code``.
Local failures are ConnectionClosed (also a ConnectionError), Timeout
(also a TimeoutError) and ProtocolError (a reply that is not JSON-RPC).
"""


class RetimedError(Exception):
    """Base of the client's exceptions."""


class ConnectionClosed(RetimedError, ConnectionError):
    """The daemon closed the connection, or it could not be opened."""


class Timeout(RetimedError, TimeoutError):
    """No answer in time. The connection stays usable: the late answer is
    recognised by its id and dropped."""


class ProtocolError(RetimedError):
    """The daemon sent something that is not JSON-RPC 2.0 as documented, or a
    line over max_line_bytes. The connection is closed."""


class RPCError(RetimedError):
    """The daemon answered with a JSON-RPC error."""

    code = None

    def __init__(self, code, message, data=None, method=None):
        super().__init__(message)
        self.code = code
        self.message = message
        self.data = data if data is not None else {}
        self.method = method

    def __str__(self):
        return "%s (%d)" % (self.message, self.code)

    def __repr__(self):
        return "%s(code=%r, message=%r, data=%r)" % (
            type(self).__name__, self.code, self.message, self.data)


def _code_class(name, code, doc):
    return type(name, (RPCError,), {"__doc__": doc, "code": code})


ParseError = _code_class("ParseError", -32700, "The line was not JSON.")
InvalidRequest = _code_class("InvalidRequest", -32600,
                             "Not a valid JSON-RPC request.")
MethodNotFound = _code_class("MethodNotFound", -32601, "No such method.")
InvalidParams = _code_class("InvalidParams", -32602,
                            "A param is missing, mistyped or unknown; "
                            "data names the field and what was expected.")
InternalError = _code_class("InternalError", -32603, "The daemon failed.")
Busy = _code_class("Busy", -32000, "A take is recording.")
NoSuchTake = _code_class("NoSuchTake", -32001, "No take has that id.")
CameraUnavailable = _code_class("CameraUnavailable", -32002,
                                "No camera, or it failed to start.")
TooShort = _code_class("TooShort", -32003, "A take or signal is too short.")
NoImpulses = _code_class("NoImpulses", -32004,
                         "The correspondence found nothing usable.")
StorageError = _code_class("StorageError", -32005,
                           "The daemon could not write (data.errno says why).")
InvalidData = _code_class("InvalidData", -32006,
                          "Curves or signals that cannot be used "
                          "(data.where names the place).")
LimitExceeded = _code_class("LimitExceeded", -32007,
                            "A documented limit (data.limit, data.max).")
NotRecording = _code_class("NotRecording", -32008, "No take is recording.")
Interrupted = _code_class("Interrupted", -32009,
                          "The camera went away during the take "
                          "(data.take is what was kept).")
UnsupportedProtocol = _code_class("UnsupportedProtocol", -32010,
                                  "The daemon does not speak our protocol "
                                  "version (data.supported).")
NotPermitted = _code_class("NotPermitted", -32011,
                           "The take is another user's (data.owner_uid), "
                           "or the file is not readable by this client.")

_BY_CODE = {cls.code: cls for cls in (
    ParseError, InvalidRequest, MethodNotFound, InvalidParams, InternalError,
    Busy, NoSuchTake, CameraUnavailable, TooShort, NoImpulses, StorageError,
    InvalidData, LimitExceeded, NotRecording, Interrupted,
    UnsupportedProtocol, NotPermitted)}


def rpc_error(code, message, data=None, method=None):
    """The RPCError subclass for code (RPCError itself for unknown codes)."""
    return _BY_CODE.get(code, RPCError)(code, message, data, method)
