"""Who may talk to the live server: the ``Host`` and ``Origin`` checks and the URL token.

A page of another site must never steer the robot. Two attacks are stopped here:

* **Cross-site WebSocket.** A page of ``http://evil.example`` opens ``ws://127.0.0.1:8765/ws``.
  The browser sends ``Origin: http://evil.example``; it must equal the server's own URL.
* **DNS rebinding.** ``evil.example`` first resolves to the attacker's server, then to 127.0.0.1.
  The page is then same-origin with the robot (``Host: evil.example:8765`` and ``Origin:
  http://evil.example:8765`` agree), so the Origin check alone lets it in. The ``Host`` header
  must therefore name this server: ``127.0.0.1``, ``localhost``, ``[::1]`` or the bound address,
  with the server's port. A rebinding attack always arrives with the attacker's name in ``Host``.

When the server listens on a wildcard address (``0.0.0.0``, ``::``) it cannot know every name a
client may use, so an IP literal and this machine's host name are accepted too (a rebinding
attack needs a DNS name, never an IP literal), and a secret **token** is required in the URL of
the page, the WebSocket and ``/api/state`` (``?token=...``). Any non-loopback address requires
the token.

A request without ``Origin`` comes from a program, not a page (browsers always send ``Origin`` on
a WebSocket handshake); it is accepted when its ``Host`` (and token) is good: a program that can
reach the port can reach it without a browser anyway. ``Origin: null`` (sandboxed frames, files)
is refused.

:class:`AccessPolicy` is pure (strings in, a reason out) and needs no networking.
"""

from __future__ import annotations

import contextlib
import hmac
import ipaddress
import secrets
import socket
from dataclasses import dataclass, field

#: Names that always mean this machine.
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")

#: Bind addresses that listen on every interface.
WILDCARD_ADDRESSES = ("0.0.0.0", "::", "")

#: Length of a generated token [bytes of randomness, before URL-safe base64].
TOKEN_BYTES = 18


def is_loopback(host: str) -> bool:
    """Whether binding ``host`` listens on this machine only (``127.0.0.0/8``, ``::1``, ``localhost``)."""
    name = host.strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def is_wildcard(host: str) -> bool:
    """Whether binding ``host`` listens on every interface."""
    return host.strip("[]") in WILDCARD_ADDRESSES


def _is_ip_literal(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


def split_host_header(value: str) -> tuple[str, int] | None:
    """``(name, port)`` of a ``Host`` header (or the authority of an ``Origin``); ``None`` if malformed.

    The name is lower-cased and an IPv6 literal loses its brackets (``[::1]:8765`` → ``("::1", 8765)``);
    a missing port is 80 (the default of ``http``).
    """
    value = value.strip()
    if not value or any(c.isspace() or c in "/?#@\\" for c in value):
        return None
    if value.startswith("["):
        end = value.find("]")
        if end < 0:
            return None
        name, rest = value[1:end], value[end + 1:]
        if not _is_ip_literal(name) or ":" not in name:
            return None
    elif value.count(":") > 1:
        return None                                  # an IPv6 literal must be bracketed
    else:
        name, sep, port_text = value.partition(":")
        rest = sep + port_text
    if rest == "":
        port = 80
    elif rest.startswith(":") and rest[1:].isdigit() and len(rest) <= 6:
        port = int(rest[1:])
    else:
        return None
    if not name or not 0 < port < 65536:
        return None
    return name.lower(), port


def new_token() -> str:
    """A fresh random URL token (URL-safe, 24 characters)."""
    return secrets.token_urlsafe(TOKEN_BYTES)


@dataclass(frozen=True)
class AccessPolicy:
    """The checks one server applies to every request.

    Args:
        bind_host: The address the server listens on.
        port: Its port.
        token: The secret every page, WebSocket and ``/api/state`` request must carry
            (``?token=...``); ``None``: no token (allowed on loopback only).
        extra_hosts: More names clients may use in ``Host`` (e.g. ``robot.lan``).
        extra_origins: More ``Origin`` values accepted (exact, e.g. ``http://robot.lan:8765``).
        machine_names: This machine's names, accepted when listening on a wildcard address
            (default: :func:`socket.gethostname` and :func:`socket.getfqdn`).
    """

    bind_host: str
    port: int
    token: str | None = None
    extra_hosts: tuple[str, ...] = ()
    extra_origins: tuple[str, ...] = ()
    machine_names: tuple[str, ...] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.token is None and not is_loopback(self.bind_host):
            raise ValueError(f"a token is required when listening on {self.bind_host!r} (not loopback)")

    @property
    def names(self) -> frozenset[str]:
        """Names accepted in ``Host`` (lower case, IPv6 without brackets)."""
        names = {*LOOPBACK_NAMES, *(h.strip("[]").lower() for h in self.extra_hosts)}
        bound = self.bind_host.strip("[]").lower()
        if is_wildcard(bound):
            machine = self.machine_names if self.machine_names is not None else _machine_names()
            names.update(n.lower() for n in machine if n)
        elif bound:
            names.add(bound)
        return frozenset(names)

    def host_ok(self, host_header: str | None) -> str | None:
        """``None`` if ``Host`` names this server, else the reason it does not."""
        if not host_header:
            return "no Host header"
        parsed = split_host_header(host_header)
        if parsed is None:
            return f"malformed Host {host_header[:80]!r}"
        name, port = parsed
        if port != self.port:
            return f"Host {host_header[:80]!r} has port {port}, this server listens on {self.port}"
        if name in self.names:
            return None
        if is_wildcard(self.bind_host) and _is_ip_literal(name):
            return None
        return f"Host {host_header[:80]!r} does not name this server (DNS rebinding?)"

    def origin_ok(self, origin: str | None, host_header: str) -> str | None:
        """``None`` if ``Origin`` is absent or is this server's URL as the client names it, else the reason."""
        if origin is None:
            return None
        if origin in self.extra_origins:
            return None
        scheme, sep, authority = origin.partition("://")
        if sep and scheme.lower() == "http":
            mine, theirs = split_host_header(authority), split_host_header(host_header)
            if mine is not None and mine == theirs:
                return None
        return f"Origin {origin[:80]!r} is not this server's page"

    def token_ok(self, token: str | None) -> str | None:
        """``None`` if no token is required or ``token`` is right (compared in constant time)."""
        if self.token is None:
            return None
        if token is None:
            return "no token in the URL (add ?token=... as printed at start-up)"
        if not hmac.compare_digest(token.encode("utf-8", "replace"), self.token.encode("utf-8")):
            return "wrong token"
        return None

    def check(self, host_header: str | None, origin: str | None, token: str | None, *,
              needs_token: bool = True) -> str | None:
        """All checks of one request: ``None`` to serve it, else the reason to refuse it (403)."""
        reason = self.host_ok(host_header)
        if reason is None:
            reason = self.origin_ok(origin, host_header or "")
        if reason is None and needs_token:
            reason = self.token_ok(token)
        return reason


def _machine_names() -> tuple[str, ...]:
    names = []
    for getter in (socket.gethostname, socket.getfqdn):
        with contextlib.suppress(OSError):
            names.append(getter())
    return tuple(names)


__all__ = ["LOOPBACK_NAMES", "AccessPolicy", "is_loopback", "is_wildcard", "new_token", "split_host_header"]
