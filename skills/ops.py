"""Pollable operations: what one step of a skill waits on. Starting one never blocks; `poll()`
only reads state that another thread (the Zenoh transport, an executor worker) has written."""

from __future__ import annotations

import enum
import logging
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any

from devices.client.interfaces import GoalHandle, GoalStatus
from models.errors import WireclearError

log = logging.getLogger("wireclear.skills")


class OpStatus(enum.Enum):
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"


@dataclass(frozen=True)
class OpResult:
    status: OpStatus
    message: str = ""
    value: Any = None


class Op:
    def poll(self) -> OpResult:
        raise NotImplementedError

    def cancel(self) -> None:
        """Stop what is running (a device goal); a finished op ignores it."""


class DoneOp(Op):
    """Already finished: a check, or a value computed inline."""

    def __init__(self, value: Any = None, failure: str | None = None) -> None:
        self._result = (OpResult(OpStatus.FAILURE, failure) if failure is not None
                        else OpResult(OpStatus.SUCCESS, "", value))

    def poll(self) -> OpResult:
        return self._result


class GoalOp(Op):
    """A device goal: succeeds when the device reports SUCCEEDED, fails on any other end."""

    def __init__(self, what: str, handle: GoalHandle,
                 cancel: Callable[[GoalHandle], None]) -> None:
        self.what = what
        self.handle = handle
        self._cancel = cancel

    def poll(self) -> OpResult:
        snap = self.handle.snapshot()
        if snap.status is GoalStatus.SUCCEEDED:
            return OpResult(OpStatus.SUCCESS, snap.message, snap)
        if snap.status.done:
            detail = f": {snap.message}" if snap.message else ""
            return OpResult(OpStatus.FAILURE, f"{self.what} {snap.status.value}{detail}", snap)
        return OpResult(OpStatus.RUNNING, f"{self.what} {snap.status.value} "
                        f"{100.0 * snap.progress:.0f}%", snap)

    def cancel(self) -> None:
        if not self.handle.snapshot().status.done:
            self._cancel(self.handle)


class ComputeOp(Op):
    """A computation running on the executor. A WireclearError (bad estimate, unreachable pose)
    is a FAILURE with its message. Any other exception is a bug in that computation: a FAILURE
    too, named as an internal error (its traceback logged), so the tree's recovery and the safe
    abort still run; raised into the tick, it ended the mission with the wire held and an arm
    out (0.375 in #24 of the loose-wire run at 20e84b6)."""

    def __init__(self, what: str, future: Future[Any]) -> None:
        self.what = what
        self.future = future

    def poll(self) -> OpResult:
        if not self.future.done():
            return OpResult(OpStatus.RUNNING, f"{self.what} computing")
        exc = self.future.exception()
        if isinstance(exc, WireclearError):
            return OpResult(OpStatus.FAILURE, f"{self.what}: {exc}")
        if exc is not None:
            log.error("%s: internal error", self.what, exc_info=exc)
            return OpResult(OpStatus.FAILURE,
                            f"{self.what}: internal error ({type(exc).__name__}: {exc})")
        return OpResult(OpStatus.SUCCESS, "", self.future.result())

    def cancel(self) -> None:
        self.future.cancel()  # a running computation finishes; its result is dropped


class AllOp(Op):
    """Several ops at once (both arms homing): succeeds when all do, fails on the first failure
    after cancelling the others."""

    def __init__(self, ops: Sequence[Op]) -> None:
        self.ops = tuple(ops)

    def poll(self) -> OpResult:
        results = [op.poll() for op in self.ops]
        failed = [r for r in results if r.status is OpStatus.FAILURE]
        if failed:
            self.cancel()
            return OpResult(OpStatus.FAILURE, "; ".join(r.message for r in failed))
        if all(r.status is OpStatus.SUCCESS for r in results):
            return OpResult(OpStatus.SUCCESS, "", tuple(r.value for r in results))
        return OpResult(OpStatus.RUNNING, "; ".join(r.message for r in results
                                                    if r.status is OpStatus.RUNNING))

    def cancel(self) -> None:
        for op in self.ops:
            op.cancel()


class NearGoalOp(Op):
    """A motion under load: when the device gives up but the arm stopped near enough its goal
    (`near()` says so, from the measured joints), the step still succeeds, saying so."""

    def __init__(self, inner: Op, near: Callable[[], bool]) -> None:
        self.inner = inner
        self.near = near

    def poll(self) -> OpResult:
        result = self.inner.poll()
        if result.status is OpStatus.FAILURE and self.near():
            return OpResult(OpStatus.SUCCESS, f"near the goal after: {result.message}",
                            result.value)
        return result

    def cancel(self) -> None:
        self.inner.cancel()


SKIPPED = "skipped: "  # the value (and message) of a BestEffortOp whose op did not succeed


class BestEffortOp(Op):
    """An op whose failure is reported but does not fail the skill: its value is then
    SKIPPED + the reason."""

    def __init__(self, start: Callable[[], Op]) -> None:
        try:
            self.inner: Op = start()
        except WireclearError as exc:
            self.inner = DoneOp(f"{SKIPPED}{exc}")

    def poll(self) -> OpResult:
        result = self.inner.poll()
        if result.status is OpStatus.FAILURE:
            return OpResult(OpStatus.SUCCESS, f"{SKIPPED}{result.message}",
                            f"{SKIPPED}{result.message}")
        return result

    def cancel(self) -> None:
        self.inner.cancel()
