"""A Timeout decorator on the mission's injected clock (py_trees' own Timeout reads
time.monotonic(), which would run in wall time against a faster-than-real-time sim)."""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import Status


class ClockTimeout(py_trees.decorators.Decorator):
    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration_s: float,
                 clock: Callable[[], float]) -> None:
        super().__init__(name=name, child=child)
        self.duration_s = duration_s
        self.clock = clock
        self.finish_s = 0.0

    def initialise(self) -> None:
        self.finish_s = self.clock() + self.duration_s
        self.feedback_message = ""

    def update(self) -> Status:
        if self.decorated.status == Status.RUNNING and self.clock() > self.finish_s:
            self.feedback_message = f"timed out after {self.duration_s:g} s"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        return self.decorated.status
