"""Zenoh session configuration for the rig: peer mode on an explicit endpoint, no scouting.

The device process listens on one endpoint (tcp/127.0.0.1:PORT by default); the executive
connects to it. Multicast and gossip scouting are off, so two rigs on one machine never find each
other by accident. The transport lease is lowered to 2.5 s so that a hung (not killed) process's
liveliness tokens disappear within about a second (a killed one's vanish at once: its socket
closes).

Security (devices/security/credentials.py, docs/security.md): the listener requires user/password
authentication and enforces an access-control list; on a `tls/` endpoint both sides also present
certificates of the local CA (mutual TLS). Without arguments both ends use the local credential
(created on first use), so the default demo needs no extra steps.
"""

from __future__ import annotations

import atexit
import json
import re
import socket
import threading

import zenoh

from devices.security import credentials as security
from models.errors import InputError

LEASE_MS = 2500  # transport lease [ms]: a silent peer is dropped after this (1 s lapsed
# spuriously on a loaded 2-core machine and halted live missions; 2.5 s still finds a hung
# device 4x sooner than the 10 s default)
KEEP_ALIVE_PER_LEASE = 4  # keep-alive messages per lease period
CONNECT_RETRY_MS = 100  # first retry period while the listener is not up yet
_ENDPOINT_RE = re.compile(
    r"^(?:tcp|tls)/(\d{1,3}(?:\.\d{1,3}){3}|localhost|\[[0-9a-fA-F:]+\]):(\d{1,5})$")


def check_endpoint(endpoint: str) -> str:
    """Accept tcp/<host>:<port> or tls/<host>:<port>; raise InputError naming the option."""
    match = _ENDPOINT_RE.match(endpoint)
    if match is None or not 0 < int(match.group(2)) < 65536:
        accepted = ("tcp/<ip>:<port>, e.g. tcp/127.0.0.1:7447" if endpoint.startswith("tcp/")
                    else "tcp/<ip>:<port> or tls/<ip>:<port> (mutual TLS), "
                         "e.g. tcp/127.0.0.1:7447")
        raise InputError("endpoint", endpoint, accepted)
    return endpoint


def is_tls(endpoint: str) -> bool:
    return endpoint.startswith("tls/")


def free_endpoint(host: str = "127.0.0.1", scheme: str = "tcp") -> str:
    """A loopback endpoint on a port the OS just reported free (`scheme` tcp or tls)."""
    if scheme not in ("tcp", "tls"):
        raise InputError("scheme", scheme, "tcp or tls")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        port = sock.getsockname()[1]
    return f"{scheme}/{host}:{port}"


def _base_config() -> zenoh.Config:
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("scouting/gossip/enabled", "false")
    config.insert_json5("transport/link/tx/lease", str(LEASE_MS))
    config.insert_json5("transport/link/tx/keep_alive", str(KEEP_ALIVE_PER_LEASE))
    return config


def _insert(config: zenoh.Config, settings: dict[str, object]) -> None:
    for path, value in settings.items():
        config.insert_json5(path, json.dumps(value))


def listen_config(endpoint: str, guard: security.Guard | None = None) -> zenoh.Config:
    """Device process: listen on `endpoint`, connect nowhere; fail if the port is taken.

    `guard` (default: the local credential's) sets the users file, the ACL and, on tls/, the
    device certificate with mutual TLS."""
    check_endpoint(endpoint)
    if guard is None:
        guard = security.local().device(is_tls(endpoint))
    config = _base_config()
    config.insert_json5("listen/endpoints", json.dumps([endpoint]))
    config.insert_json5("listen/exit_on_failure", "true")
    config.insert_json5("connect/endpoints", "[]")
    _insert(config, security.listen_settings(guard, is_tls(endpoint)))
    return config


def connect_config(endpoint: str, identity: security.Identity | None = None) -> zenoh.Config:
    """Executive: connect to the device process, listen nowhere; keep retrying while it starts.

    `identity` (default: the local executive credential) is the user/password and, on tls/,
    the client certificate presented; `security.Identity()` is an anonymous peer."""
    check_endpoint(endpoint)
    if identity is None:
        identity = security.local().executive(is_tls(endpoint))
    config = _base_config()
    config.insert_json5("listen/endpoints", "[]")
    config.insert_json5("connect/endpoints", json.dumps([check_endpoint(endpoint)]))
    config.insert_json5("connect/timeout_ms", "300")  # then retry in the background
    config.insert_json5("connect/exit_on_failure", "false")
    config.insert_json5("connect/retry", json.dumps(
        {"period_init_ms": CONNECT_RETRY_MS, "period_max_ms": 500, "period_increase_factor": 2}))
    _insert(config, security.connect_settings(identity, is_tls(endpoint)))
    return config


def open_listening(endpoint: str, guard: security.Guard | None = None) -> zenoh.Session:
    return _tracked(zenoh.open(listen_config(endpoint, guard)))


def open_connecting(endpoint: str, identity: security.Identity | None = None) -> zenoh.Session:
    return _tracked(zenoh.open(connect_config(endpoint, identity)))


# A session with Python callbacks runs non-daemon threads: a program that exits without closing
# it hangs forever at interpreter shutdown. Close whatever is still open at exit. The hook must
# run before threading joins those threads, which plain `atexit` does not: threading's own
# (private, stable since 3.9, used by concurrent.futures) exit hook does.
_open_sessions: list[zenoh.Session] = []
_lock = threading.Lock()


def _close_all() -> None:
    with _lock:
        sessions, _open_sessions[:] = list(_open_sessions), []
    for session in sessions:
        if not session.is_closed():
            session.close()


def _tracked(session: zenoh.Session) -> zenoh.Session:
    with _lock:
        _open_sessions[:] = [s for s in _open_sessions if not s.is_closed()]
        _open_sessions.append(session)
    return session


_register = getattr(threading, "_register_atexit", None)
if _register is not None:
    _register(_close_all)
else:  # pragma: no cover - older or other Pythons
    atexit.register(_close_all)
