"""was_halted: did the guard (devices alive, no e-stop) halt the mission? SUCCESS when one of
the guard's conditions ended in FAILURE, else FAILURE: a mission that failed on its own has
already run its safe abort, and must not run it twice."""

from __future__ import annotations

from collections.abc import Sequence

import py_trees
from py_trees.common import Status


class WasHalted(py_trees.behaviour.Behaviour):
    def __init__(self, guards: Sequence[py_trees.behaviour.Behaviour],
                 name: str = "Halted by the guard?") -> None:
        super().__init__(name=name)
        self.guards = tuple(guards)

    def update(self) -> Status:
        failed = [g for g in self.guards if g.status == Status.FAILURE]
        if failed:
            self.feedback_message = "; ".join(g.feedback_message for g in failed)
            return Status.SUCCESS
        self.feedback_message = "the mission ended on its own"
        return Status.FAILURE
