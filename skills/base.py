"""The skill base class: a py_trees leaf that runs a short list of steps, each a pollable op.

`initialise` starts the first step (sends the goal, submits the computation); `update` polls the
current op and starts the next step as soon as one succeeds, all without blocking; a failed step
runs the skill's `recovery()` steps (e.g. open the gripper and back off) before the leaf reports
FAILURE with the first failure's message; `terminate(INVALID)` (the tree preempted the leaf: a
guard tripped, a timeout fired) cancels whatever is running on the devices.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import py_trees
from py_trees.common import Status

from models.errors import WireclearError
from skills.blackboard import MissingKey
from skills.context import SkillContext
from skills.ops import Op, OpResult, OpStatus

StepFn = Callable[[], Op]


class StepFailed(WireclearError):
    """A step decided the skill cannot succeed (failed check, infeasible plan)."""


class Skill(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, ctx: SkillContext) -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.results: dict[str, Any] = {}
        self.failure: str | None = None  # why the last run failed
        self._steps: list[tuple[str, StepFn]] = []
        self._i = 0
        self._op: Op | None = None
        self._first_failure: str | None = None
        self._recovering = False

    # -- what subclasses define -------------------------------------------------------------
    def steps(self) -> Sequence[tuple[str, StepFn]]:
        raise NotImplementedError

    def recovery(self) -> Sequence[tuple[str, StepFn]]:
        """Steps run after a failure, best effort (their own failures are only reported)."""
        return ()

    def finish(self) -> None:
        """All steps succeeded: write the blackboard."""

    # -- py_trees hooks ---------------------------------------------------------------------
    def initialise(self) -> None:
        self.results = {}
        self.failure = None
        self._first_failure = None
        self._recovering = False
        self._i = 0
        self._op = None
        try:
            self._steps = list(self.steps())
            self._start()
        except (WireclearError, MissingKey) as exc:
            self._first_failure = str(exc)

    def update(self) -> Status:
        if self._first_failure is not None and not self._recovering:
            return self._begin_recovery(self._first_failure)
        while True:
            if self._op is None:
                if self._i >= len(self._steps):
                    return self._done()
                try:
                    self._start()
                except (WireclearError, MissingKey) as exc:
                    if self._recovering:
                        self._note_recovery_failure(str(exc))
                        continue
                    return self._begin_recovery(str(exc))
            op = self._op
            if op is None:
                continue
            try:
                result = op.poll()
            except (WireclearError, MissingKey) as exc:
                result = OpResult(OpStatus.FAILURE, str(exc))
            name = self._steps[self._i][0]
            if result.status is OpStatus.RUNNING:
                self.feedback_message = f"{name}: {result.message}"
                return Status.RUNNING
            self._op = None
            if result.status is OpStatus.FAILURE:
                if self._recovering:
                    self._note_recovery_failure(result.message)
                    continue
                return self._begin_recovery(result.message or f"{name} failed")
            self.results[name] = result.value
            self._i += 1

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self._op is not None:
            self._op.cancel()
            self.feedback_message = "preempted: cancelled"
        self._op = None

    # -- internals ----------------------------------------------------------------------------
    def _start(self) -> None:
        name, fn = self._steps[self._i]
        self.feedback_message = f"{name}: starting"
        self._op = fn()

    def _done(self) -> Status:
        if self._recovering:
            self.failure = self._first_failure
            self.feedback_message = f"failed: {self._first_failure}"
            return Status.FAILURE
        self.feedback_message = ""
        try:
            self.finish()
        except (WireclearError, MissingKey) as exc:
            return self._begin_recovery(str(exc))
        if not self.feedback_message:
            self.feedback_message = "done"
        return Status.SUCCESS

    def _begin_recovery(self, message: str) -> Status:
        self._first_failure = message
        self._recovering = True
        self._op = None
        self._i = 0
        self._steps = list(self.recovery())
        if not self._steps:
            return self._done()
        return self.update()

    def _note_recovery_failure(self, message: str) -> None:
        self._first_failure = f"{self._first_failure}; recovery: {message}"
        self._i += 1
        self._op = None
