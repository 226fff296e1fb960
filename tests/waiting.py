"""Bounded polling for tests that talk to real device processes: one copy of the wait loops."""

from __future__ import annotations

import time
from collections.abc import Callable

from devices.client.interfaces import GoalHandle, GoalStatus


def waiters(default_timeout_s: float, poll_s: float = 0.005) -> tuple[
        Callable[..., bool], Callable[..., GoalStatus]]:
    """(wait_until, wait_done) that give up after `default_timeout_s` unless told otherwise."""

    def wait_until(pred: Callable[[], bool], timeout_s: float = default_timeout_s) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if pred():
                return True
            time.sleep(poll_s)
        return pred()

    def wait_done(handle: GoalHandle, timeout_s: float = default_timeout_s) -> GoalStatus:
        wait_until(lambda: handle.snapshot().status.done, timeout_s)
        return handle.snapshot().status

    return wait_until, wait_done
