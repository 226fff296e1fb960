"""drag_watch: while one arm holds the wire still and the other reaches for, grasps or pulls out
the target, a rise of the pull on the wire hand says the moving arm is dragging the wire.

The wire hand does not move then, so its joint-effort wrench (models.robot.hand_wrench) is the
static estimate it is made for: the wire's tension, its weight and the fingers' pressure, not
the arm's own dynamics (a moving arm read 5 - 12 N with no contact; a still one does not).
What the wire hand felt when the watch started is the baseline; the watch reports the largest
rise of the filtered pull above it (`peak_rise_N`). With a limit, a rise above it for
`hold_s` of mission clock cancels the moving arm's goal where it is and fails the step, naming
the rise: a reach that drags the wire is stopped, not finished, and the mission never calls a
part taken out through a dragged wire a success (skills.context.MissionParams.max_drag_rise_N).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import Side
from skills.arm_ops import arm_state
from skills.context import SkillContext
from skills.ops import Op, OpResult, OpStatus

DRAG_HOLD_S = 0.1  # [s] a filtered rise above the limit must last this long to stop the move
DRAG_WINDOW_S = 0.1  # [s] the pull is the median of the samples of this last stretch


class HoldTimer:
    """Whether a condition has held for `hold_s` of mission clock without a break: a watch's
    answer to a transient (a spike of the servos' torques) versus a lasting state."""

    def __init__(self, hold_s: float) -> None:
        self.hold_s = hold_s
        self._since: float | None = None

    def held(self, active: bool, now_s: float) -> bool:
        if not active:
            self._since = None
            return False
        self._since = now_s if self._since is None else self._since
        return now_s - self._since >= self.hold_s


class PullFilter:
    """The median of the pull samples [N] of the last `window_s` of mission clock: the servos'
    torques ripple with their control updates, and a median over a window takes that out."""

    def __init__(self, window_s: float) -> None:
        self.window_s = window_s
        self._samples: deque[tuple[float, float]] = deque()

    def add(self, now_s: float, pull_N: float) -> float:
        self._samples.append((now_s, float(pull_N)))
        while self._samples[0][0] < now_s - self.window_s:
            self._samples.popleft()
        return float(np.median([p for _, p in self._samples]))


class DragWatchOp(Op):
    """Runs `inner` (the other arm's move) while watching `pull()` on the still wire hand."""

    def __init__(self, inner: Op, pull: Callable[[], float], limit_rise_N: float,
                 clock: Callable[[], float], what: str, hold_s: float = DRAG_HOLD_S,
                 window_s: float = DRAG_WINDOW_S, baseline_N: float | None = None) -> None:
        """`baseline_N`: the pull before the move was sent (None: the first poll's)."""
        self.inner, self.pull, self.limit_rise_N, self.clock = inner, pull, limit_rise_N, clock
        self.what = what
        self._filter = PullFilter(window_s)
        self.baseline_N = baseline_N
        self.peak_rise_N = 0.0
        self.peak_N = 0.0  # the largest filtered pull
        self._hold = HoldTimer(hold_s)

    def poll(self) -> OpResult:
        now = self.clock()
        pull = self._filter.add(now, self.pull())
        if self.baseline_N is None:
            self.baseline_N = pull
        rise = pull - self.baseline_N
        self.peak_rise_N = max(self.peak_rise_N, rise)
        self.peak_N = max(self.peak_N, pull)
        result = self.inner.poll()
        if result.status is not OpStatus.RUNNING:
            return result
        if not self._hold.held(rise > self.limit_rise_N, now):
            return result
        self.inner.cancel()
        return OpResult(OpStatus.FAILURE,
                        f"{self.what} stopped: it drags the wire (the wire hand's pull rose "
                        f"{rise:.1f} N, from {self.baseline_N:.1f} N; the limit is "
                        f"{self.limit_rise_N:.1f} N)")

    def cancel(self) -> None:
        self.inner.cancel()


def hand_force(ctx: SkillContext, side: Side) -> Callable[[], npt.NDArray[np.float64]] | None:
    """The force on `side`'s hand now (world axes) [N], from its joint efforts; None: the
    mission has no wrench estimate."""
    estimate = ctx.services.hand_wrench
    if estimate is None:
        return None
    wrench = estimate

    def force() -> npt.NDArray[np.float64]:
        state = arm_state(ctx, side)
        return np.asarray(wrench(side, np.asarray(state.q_rad, dtype=float),
                                 np.asarray(state.effort_Nm, dtype=float)).force_N, dtype=float)

    return force


def hand_pull(ctx: SkillContext, side: Side) -> Callable[[], float] | None:
    """The magnitude of the force on `side`'s hand now [N]; None: no wrench estimate."""
    force = hand_force(ctx, side)
    if force is None:
        return None
    read = force
    return lambda: float(np.linalg.norm(read()))


def drag_watched(ctx: SkillContext, holder: Side | None, start: Callable[[], Op],
                 what: str) -> Op:
    """The move `start()` sends (of the arm that does not hold the wire), watched by the still
    wire hand from its pull just before; the move alone when no arm holds the wire or there is
    no wrench estimate."""
    pull = None if holder is None else hand_pull(ctx, holder)
    if pull is None:
        return start()
    baseline = pull()
    limit = ctx.params.max_drag_rise_N
    return DragWatchOp(start(), pull, math.inf if limit is None else float(limit), ctx.clock,
                       what, baseline_N=baseline)


def drag_report(watches: list[DragWatchOp]) -> str:
    """'; the wire hand's pull rose at most 1.2 N (from 4.0 N)' over the watched moves; ''
    when none was."""
    if not watches:
        return ""
    worst = max(watches, key=lambda w: w.peak_rise_N)
    return (f"; the wire hand's pull rose at most {worst.peak_rise_N:.1f} N (from "
            f"{worst.baseline_N or 0.0:.1f} N)")
