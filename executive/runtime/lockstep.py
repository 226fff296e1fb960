"""Lockstep pacing of the tick loop (docs/lockstep.md): between two ticks the sim advances by
one tick period, once the tick's computations have finished.

In free-running mode the sim steps on its own while the executive thinks, so how far the world
moved before a plan came back depends on the machine's load. In lockstep a computation costs no
sim time: the pacer waits for the skills' executor to go idle, then advances the rig
(devices.client.lockstep.LockstepLink). The allocation's time budget is counted in variants
(WorkClock), not in CPU seconds, for the same reason. A seed and a commit then give one
mission: `decision_digest` (executive.runtime.digest) says so.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Executor, Future, ThreadPoolExecutor, wait
from typing import Any, ParamSpec, TypeVar

from devices.client.lockstep import LockstepError, LockstepLink
from models.errors import WireclearError

LOCKSTEP_TICK_S = 0.01  # sim time between two ticks [s]: two control steps of the rig
COMPUTE_TIMEOUT_S = 900.0  # a computation running longer than this ends the mission
WORK_STEP_S = 1.0  # the allocation budget's charge per variant in lockstep [budget s]
RETRY_WALL_S = 0.05  # after a failed advance, the wall time before the next tick [s]

log = logging.getLogger("wireclear.executive")

P = ParamSpec("P")
T = TypeVar("T")


class TrackedExecutor(Executor):
    """A single-worker executor that knows whether any computation is still running."""

    def __init__(self, thread_name_prefix: str = "skills") -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=thread_name_prefix)
        self._lock = threading.Lock()
        self._pending: list[Future[Any]] = []

    def submit(self, fn: Callable[P, T], /, *args: P.args, **kwargs: P.kwargs) -> Future[T]:
        future = self._pool.submit(fn, *args, **kwargs)
        with self._lock:
            self._pending = [f for f in self._pending if not f.done()] + [future]
        return future

    def wait_idle(self, timeout_s: float = COMPUTE_TIMEOUT_S) -> None:
        with self._lock:
            pending = list(self._pending)
        if not pending:
            return
        _done, running = wait(pending, timeout=timeout_s)
        if running:
            raise LockstepError(f"lockstep: a computation still running after {timeout_s:g} s")

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)


class WorkClock:
    """A compute clock for lockstep: each reading costs `step_s`, so a budget of B seconds
    allows about B / step_s checks (the allocation checks once per variant)."""

    def __init__(self, step_s: float = WORK_STEP_S) -> None:
        self.step_s = step_s
        self._t = 0.0
        self._lock = threading.Lock()

    def __call__(self) -> float:
        with self._lock:
            self._t += self.step_s
            return self._t


class LockstepPacer:
    """The tick loop's `sleep` in lockstep: wait for the computations, then advance the rig by
    `tick_s` of sim time.

    An advance that fails (the rig died, or stopped answering) does not end the mission here:
    the pacer waits `retry_wall_s` of wall time and returns, so the tree's own guards see the
    device go (liveliness) and halt it with that cause, as they do on a free-running rig; a rig
    that only hangs stops the mission clock, and the tick loop's stall watchdog ends it."""

    def __init__(self, link: LockstepLink, executor: TrackedExecutor,
                 tick_s: float = LOCKSTEP_TICK_S, retry_wall_s: float = RETRY_WALL_S,
                 wall_sleep: Callable[[float], None] = time.sleep) -> None:
        self.link = link
        self.executor = executor
        self.tick_s = tick_s
        self.retry_wall_s = retry_wall_s
        self.wall_sleep = wall_sleep
        self.failed_advances = 0
        self.last_error = ""

    def __call__(self, _period_s: float) -> None:
        self.executor.wait_idle()
        try:
            self.link.step(self.tick_s)
        except WireclearError as exc:  # the rig gone or silent: the guards and watchdog judge
            self.failed_advances += 1
            if str(exc) != self.last_error:
                log.warning("lockstep advance failed: %s", exc)
            self.last_error = str(exc)
            self.wall_sleep(self.retry_wall_s)
