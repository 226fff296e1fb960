"""The tick loop: ticks a tree until it finishes, on an injected mission clock.

Ticks never block: device replies arrive on the transport's threads and are handed over through
GoalHandles, computations run on an executor, and the loop only sleeps *between* ticks. The
mission clock is injected: the rig's device time (sim time, which runs faster than real time) or
monotonic time on hardware. Wall time is read here, outside behaviours, for the record and for a
watchdog that halts the tree when the mission clock stops advancing (a hung rig).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import py_trees
from py_trees.common import Status

from devices.client.interfaces import SIDES
from skills.context import Rig


class TickObserver(Protocol):
    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None: ...


class DeviceClock:
    """Mission clock from the arms' state stamps (device time): never decreases; 0 before the
    first state arrives."""

    def __init__(self, rig: Rig) -> None:
        self.rig = rig
        self._t = 0.0

    def __call__(self) -> float:
        for side in SIDES:
            state = self.rig.arm(side).read_state()
            if state is not None and state.stamp_s > self._t:
                self._t = float(state.stamp_s)
        return self._t


class MonotonicClock:
    def __init__(self, wall: Callable[[], float] = time.monotonic) -> None:
        self._wall = wall
        self._t0 = wall()

    def __call__(self) -> float:
        return self._wall() - self._t0


@dataclass(frozen=True)
class TickOutcome:
    status: Status  # SUCCESS or FAILURE
    ticks: int
    sim_s: float  # mission clock at the end [s]
    wall_s: float  # wall time the loop ran [s]
    halted: str  # why the loop stopped the tree itself ("" when the tree finished)
    error: str  # a traceback when a tick raised ("" otherwise)


class TickLoop:
    def __init__(self, root: py_trees.behaviour.Behaviour, clock: Callable[[], float], *,
                 period_s: float = 0.01, observers: Sequence[TickObserver] = (),
                 before_tick: Callable[[], None] | None = None,
                 stall_timeout_s: float | None = 30.0, max_ticks: int | None = None,
                 max_wall_s: float | None = None, wall: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.root = root
        self.clock = clock
        self.period_s = period_s
        self.observers = list(observers)
        self.before_tick = before_tick
        self.stall_timeout_s = stall_timeout_s
        self.max_ticks = max_ticks
        self.max_wall_s = max_wall_s
        self.wall = wall
        self.sleep = sleep
        self.ticks = 0
        self._wall0 = wall()

    def tick(self) -> Status:
        self.root.tick_once()
        self.ticks += 1
        self._notify()
        return self.root.status

    def run(self) -> TickOutcome:
        self._wall0 = self.wall()
        last_sim, last_change = self.clock(), self._wall0
        halted, error = "", ""
        while True:
            try:
                if self.before_tick is not None:
                    self.before_tick()
                status = self.tick()
            except Exception:  # noqa: BLE001 - a bug in a skill must still end with a record
                error = traceback.format_exc()
                halted = "a tick raised: " + error.strip().splitlines()[-1]
                self._halt()
                break
            if status in (Status.SUCCESS, Status.FAILURE):
                break
            now, sim = self.wall(), self.clock()
            if sim > last_sim:
                last_sim, last_change = sim, now
            elif self.stall_timeout_s is not None and now - last_change > self.stall_timeout_s:
                halted = f"mission clock stalled at {sim:.3f} s for {now - last_change:.1f} s"
            if self.max_ticks is not None and self.ticks >= self.max_ticks:
                halted = f"stopped after {self.ticks} ticks"
            if self.max_wall_s is not None and now - self._wall0 > self.max_wall_s:
                halted = f"stopped after {now - self._wall0:.1f} s wall time"
            if halted:
                self._halt()
                break
            try:
                self.sleep(self.period_s)
            except Exception as exc:  # noqa: BLE001 - a lockstep rig gone: halt, keep the record
                halted = f"pacing failed: {exc}"
                self._halt()
                break
        final = Status.SUCCESS if (not halted and self.root.status == Status.SUCCESS) \
            else Status.FAILURE
        return TickOutcome(final, self.ticks, self.clock(), self.wall() - self._wall0,
                           halted, error)

    def _halt(self) -> None:
        """Stop the tree: every running skill is terminated (INVALID) and cancels its goals."""
        try:
            self.root.stop(Status.INVALID)
        finally:
            self._notify()

    def _notify(self) -> None:
        sim, wall = self.clock(), self.wall() - self._wall0
        for obs in self.observers:
            obs.on_tick(self.ticks, self.root, sim, wall)
