"""The executive's side of lockstep (docs/lockstep.md): a session that counts what the device
clients send and receive, and the advance that steps a lockstep rig by one tick.

A rig started with `--lockstep` (devices/server/sim_loop.py) stands still until asked to
advance. `LockstepLink.advance(until_s)`:
1. waits until every query the clients sent (goals, captures, status) has been answered;
2. asks `sim/advance` with the number of commands sent so far, so the rig steps only once
   they have all arrived, cancels (puts) included;
3. waits until the subscribers have seen the last message the rig published on each key
   during that window (each carries its per-key sequence number as its attachment).

So every command takes effect at the sim time it was sent at, and every message reaches the
tree at the same tick, run after run.
"""

from __future__ import annotations

import threading
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

import zenoh

from devices.client.goal_client import call
from devices.protocol import messages as P
from models.errors import WireclearError

LOCKSTEP_TIMEOUT_S = 60.0  # an answer, an advance or a message that takes longer: the rig is gone


class LockstepError(WireclearError):
    """The lockstep rig did not answer, advance or publish in time."""


def seq_of(sample: zenoh.Sample) -> int | None:
    attachment = sample.attachment
    return P.seq_from_attachment(None if attachment is None else attachment.to_bytes())


class CountingSession:
    """A zenoh.Session as the arm and camera clients use it (put, get, declare_subscriber,
    liveliness), counting the commands sent to the rig's devices, the queries not yet answered,
    and the highest sequence number seen per subscribed key. Everything else passes through."""

    def __init__(self, session: zenoh.Session, keys: P.Keys) -> None:
        self.inner = session
        self.keys = keys
        self._cond = threading.Condition()
        self.sent = 0
        self.in_flight = 0
        self.seen: Counter[str] = Counter()
        self.subscribed: set[str] = set()

    def _is_command(self, key: str) -> bool:
        relative = self.keys.relative(key)
        return relative is not None and (relative.startswith("arm/")
                                         or relative == "camera/capture")

    def put(self, key: str, payload: bytes, **kwargs: Any) -> None:
        if self._is_command(key):
            with self._cond:
                self.sent += 1
        self.inner.put(key, payload, **kwargs)

    def get(self, key: str, handler: Any = None, **kwargs: Any) -> Any:
        if handler is None:
            return self.inner.get(key, **kwargs)
        if not self._is_command(key):
            return self.inner.get(key, handler, **kwargs)
        if isinstance(handler, zenoh.handlers.Callback):
            on_reply, on_drop = handler.callback, handler.drop
        else:
            on_reply, on_drop = handler, None

        def done() -> None:
            try:
                if on_drop is not None:
                    on_drop()
            finally:
                with self._cond:
                    self.in_flight -= 1
                    self._cond.notify_all()

        with self._cond:
            self.sent += 1
            self.in_flight += 1
        try:
            return self.inner.get(key, zenoh.handlers.Callback(on_reply, done), **kwargs)
        except BaseException:
            with self._cond:
                self.in_flight -= 1
            raise

    def declare_subscriber(self, key: str, handler: Callable[[zenoh.Sample], None],
                           **kwargs: Any) -> zenoh.Subscriber[None]:
        def counted(sample: zenoh.Sample) -> None:
            try:
                handler(sample)
            finally:
                seq = seq_of(sample)
                if seq is not None:
                    with self._cond:
                        name = str(sample.key_expr)
                        self.seen[name] = max(self.seen[name], seq)
                        self._cond.notify_all()

        with self._cond:
            self.subscribed.add(key)
        return self.inner.declare_subscriber(key, counted, **kwargs)

    def liveliness(self) -> zenoh.Liveliness:
        return self.inner.liveliness()

    def close(self) -> None:
        self.inner.close()

    def wait(self, done: Callable[[], bool], what: str, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not done():
                left = deadline - time.monotonic()
                if left <= 0:
                    raise LockstepError(f"lockstep: {what} not within {timeout_s:g} s")
                self._cond.wait(left)


class LockstepLink:
    """Advances a lockstep rig one tick at a time (see the module's docstring)."""

    def __init__(self, session: CountingSession, timeout_s: float = LOCKSTEP_TIMEOUT_S) -> None:
        self.session = session
        self.timeout_s = timeout_s
        self.time_s: float | None = None  # the rig's sim time after the last advance [s]
        self.advances = 0

    def advance(self, until_s: float) -> float:
        """Step the rig to `until_s` (whole control steps), return the sim time reached."""
        s = self.session
        s.wait(lambda: s.in_flight == 0, f"answers to {s.in_flight} queries", self.timeout_s)
        with s._cond:
            sent = s.sent
        reply = call(s.inner, s.keys.sim("advance"),
                     P.AdvanceRequest(until_s=float(until_s), commands=sent), P.AdvanceReply,
                     self.timeout_s)
        # the first advance's window can hold messages published before these subscribers
        # existed (a previous mission's): it waits only for the arm states, published last
        wanted = {k: n for k, n in reply.published.items() if k in s.subscribed
                  and (self.advances or k.endswith("/state"))}
        s.wait(lambda: all(s.seen[k] >= n for k, n in wanted.items()),
               f"messages on {sorted(wanted)}", self.timeout_s)
        self.advances += 1
        self.time_s = float(reply.time_s)
        return self.time_s

    def sync(self) -> float:
        """Before the first tick: the rig's current states, without stepping."""
        return self.advance(-1.0)

    def step(self, dt_s: float) -> float:
        """Advance `dt_s` of sim time from where the last advance left the rig (synced first
        when none has been made)."""
        now = self.time_s if self.time_s is not None else self.sync()
        return self.advance(now + dt_s)
