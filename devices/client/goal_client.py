"""Zenoh client plumbing shared by the device clients: a liveliness watcher and goal handles
updated from reply callbacks (decode and update under the handle's lock; never block)."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TypeVar

import zenoh

from devices.client.interfaces import GoalHandle, GoalStatus
from devices.protocol import messages as P

M = TypeVar("M")


class Liveliness:
    """Tracks one liveliness token: seen / alive, and calls on_lost when it disappears."""

    def __init__(self, session: zenoh.Session, key: str, on_lost: Callable[[], None]) -> None:
        self.key = key
        self.ever_seen = False
        self._alive = False
        self._on_lost = on_lost
        self._sub = session.liveliness().declare_subscriber(key, self._on_sample, history=True)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            self._alive = self.ever_seen = True
        else:
            self._alive = False
            self._on_lost()

    def alive(self) -> bool:
        return self._alive

    def close(self) -> None:
        self._sub.undeclare()


class GoalClient:
    """Shared goal plumbing: handles by goal id, reply callbacks, result/feedback routing."""

    def __init__(self, session: zenoh.Session, device: str, keys: P.Keys) -> None:
        self.session = session
        self.device = device
        self.keys = keys
        self._lock = threading.Lock()
        self._handles: dict[str, GoalHandle] = {}
        self._live: Liveliness | None = None

    def alive(self) -> bool:
        return self._live is not None and self._live.alive()

    def _start_liveliness(self) -> None:
        self._live = Liveliness(self.session, self.keys.alive(self.device), self._lost_all)

    def _lost_all(self) -> None:
        with self._lock:
            handles, self._handles = list(self._handles.values()), {}
        for handle in handles:
            handle.update(GoalStatus.LOST, f"device {self.device} vanished (liveliness lost)")

    def _track(self, handle: GoalHandle) -> None:
        with self._lock:
            self._handles[handle.goal_id] = handle

    def _forget(self, goal_id: str) -> GoalHandle | None:
        with self._lock:
            return self._handles.pop(goal_id, None)

    def _find(self, goal_id: str) -> GoalHandle | None:
        with self._lock:
            return self._handles.get(goal_id)

    def _no_reply_message(self, timeout_s: float) -> str:
        if self._live is None or not self._live.ever_seen:
            return f"no reply: nobody serves {self.device} (no liveliness token seen)"
        if not self._live.alive():
            return f"no reply: device {self.device} vanished"
        return f"no reply from {self.device} within {timeout_s:g} s"

    refused = GoalStatus.REJECTED  # what an error reply means for this device's goals

    def _query(self, key: str, payload: bytes, handle: GoalHandle, timeout_s: float,
               on_ok: Callable[[GoalHandle, bytes], None]) -> None:
        replied = threading.Event()

        def on_reply(reply: zenoh.Reply) -> None:
            replied.set()
            try:
                if reply.ok is not None:
                    on_ok(handle, reply.ok.payload.to_bytes())
                else:
                    err = P.decode_error(err_bytes(reply))
                    status = self.refused if err.code != "internal" else GoalStatus.ABORTED
                    handle.update(status, str(err))
                    self._forget(handle.goal_id)
            except P.ProtocolError as exc:
                handle.update(GoalStatus.ABORTED, f"bad reply: {exc}")
                self._forget(handle.goal_id)

        def on_done() -> None:
            if not replied.is_set():
                handle.update(GoalStatus.LOST, self._no_reply_message(timeout_s))
                self._forget(handle.goal_id)

        self.session.get(key, zenoh.handlers.Callback(on_reply, on_done), payload=payload,
                         timeout=timeout_s)


def err_bytes(reply: zenoh.Reply) -> bytes:
    return b"" if reply.err is None else reply.err.payload.to_bytes()


def call(session: zenoh.Session, key: str, msg: P.Message, expect: type[M], timeout_s: float,
         ) -> M:
    """One blocking query (caller's thread, never a callback): the decoded reply or raise."""
    for reply in session.get(key, payload=P.encode(msg), timeout=timeout_s):
        if reply.ok is not None:
            decoded: M = P.decode(reply.ok.payload.to_bytes(), expect)
            return decoded
        raise P.decode_error(err_bytes(reply))
    raise P.ProtocolError("no_reply", f"no reply on {key} within {timeout_s:g} s")
