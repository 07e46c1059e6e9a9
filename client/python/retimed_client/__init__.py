"""retimed_client: the Python client of the retimed daemon (docs/protocol.md).

    from retimed_client import Client, monotonic_us
    with Client() as c:                       # connects and says hello
        take = c.take_start("reference", "bounce",
                            playback_start_us=monotonic_us())
        ...
        take = c.take_stop()
        result = c.correspond(ref_id, take["id"])

Standard library only; Python 3.7 or newer (Blender's and Maya's included).
"""

from .client import (DEFAULT_TIMEOUT_S, LONG_TIMEOUT_S, PROTOCOL_VERSION,
                     SYSTEM_SOCKET,
                     Client, Event, default_socket_path, monotonic_us,
                     signal)
from .errors import (Busy, CameraUnavailable, ConnectionClosed, InternalError,
                     Interrupted, InvalidData, InvalidParams, InvalidRequest,
                     LimitExceeded, MethodNotFound, NoImpulses, NoSuchTake,
                     NotRecording, ParseError, ProtocolError, RetimedError,
                     RPCError, StorageError, Timeout, TooShort,
                     UnsupportedProtocol, NotPermitted, rpc_error)

__version__ = "0.1.0"

__all__ = [
    "Client", "Event", "default_socket_path", "monotonic_us", "signal",
    "PROTOCOL_VERSION", "DEFAULT_TIMEOUT_S", "LONG_TIMEOUT_S", "SYSTEM_SOCKET",
    "RetimedError", "ConnectionClosed", "Timeout", "ProtocolError",
    "RPCError", "rpc_error", "ParseError", "InvalidRequest",
    "MethodNotFound", "InvalidParams", "InternalError", "Busy", "NoSuchTake",
    "CameraUnavailable", "TooShort", "NoImpulses", "StorageError",
    "InvalidData", "LimitExceeded", "NotRecording", "Interrupted",
    "UnsupportedProtocol", "NotPermitted",
]
