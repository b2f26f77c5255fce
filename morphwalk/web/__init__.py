"""Live view: steer the walking robot from a browser in real time (extra ``[web]``: aiohttp).

>>> from morphwalk.web import serve
>>> serve("straight", record_dir="runs/live-1")     # doctest: +SKIP  (open http://127.0.0.1:8765/)

:mod:`morphwalk.web.protocol` validates the client messages and builds the state frames (no
aiohttp needed); :mod:`morphwalk.web.recorder` writes a session as a run directory;
:mod:`morphwalk.web.server` runs the session and the aiohttp server (imported lazily).
"""

from morphwalk.web.protocol import PROTOCOL_VERSION, ClientMessage, Limits, ProtocolError, parse_message
from morphwalk.web.server import DEFAULT_HOST, DEFAULT_PORT, LiveError, LiveServer, LiveSession, run_live, serve

__all__ = [
    "DEFAULT_HOST", "DEFAULT_PORT", "PROTOCOL_VERSION", "ClientMessage", "Limits", "LiveError", "LiveServer",
    "LiveSession", "ProtocolError", "parse_message", "run_live", "serve",
]
