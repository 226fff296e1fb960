"""Goal bookkeeping of the device server: the action semantics (accept, preempt, feedback,
result, cancel) on top of the rig's per-arm trajectory and gripper controllers.

Runs on the sim thread only (the server hands it commands through a queue), so it needs no lock.
Policy: PREEMPT (see docs/protocol.md). At most one trajectory goal and one gripper goal run per
arm; a valid new goal of the same kind cancels the running one first.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, cast

import numpy as np
import numpy.typing as npt
import zenoh

from devices.client.interfaces import SIDES, GoalStatus, GripperAction, JointTrajectory, Side
from devices.protocol import messages as P
from devices.server.backend import GoalProgress, RigBackend

START_TOLERANCE_RAD = 0.05  # a t_s[0] == 0 start may differ this much from the current joints
FINISHED_KEPT = 256  # results kept for status queries


F64 = npt.NDArray[np.float64]
TrajectoryPayload = tuple[Side, P.TrajectoryGoal, F64, F64]  # side, goal, t_s (M,), q_rad (M, 6)
GripperPayload = tuple[Side, P.GripperGoal]


@dataclass(frozen=True)
class Command:
    """One unit of work for the sim thread: `action(query, payload)`."""

    action: Callable[[Any, Any], None]  # the payload's type is the action's own
    query: zenoh.Query | None  # None for a put (nobody to answer)
    payload: object


class GoalServer(Protocol):
    """What GoalBook needs of the device server (DeviceServer implements it)."""

    keys: P.Keys

    def reply(self, query: zenoh.Query, msg: P.Message) -> None: ...

    def reply_error(self, query: zenoh.Query, exc: Exception, goal_id: str | None = None,
                    ) -> None: ...

    def publish(self, key: str, msg: P.Message, critical: bool = False) -> None: ...


@dataclass
class _Goal:
    goal_id: str
    kind: str  # "trajectory" | "gripper"
    side: Side
    started_s: float


class GoalBook:
    def __init__(self, server: GoalServer, rig: RigBackend) -> None:
        self.server = server
        self.rig = rig
        self.active: dict[tuple[str, str], _Goal] = {}
        self.finished: OrderedDict[str, P.GoalResult] = OrderedDict()

    def any_active(self) -> bool:
        return bool(self.active)

    def _known(self, goal_id: str) -> bool:
        return goal_id in self.finished or any(g.goal_id == goal_id for g in self.active.values())

    def _check_start(self, side: Side, t: F64, q: F64) -> None:
        q_now = np.asarray(self.rig.arm_state(side).q_rad, dtype=np.float64)
        gap = np.abs(q[0] - q_now)
        j = int(np.argmax(gap))
        if t[0] <= 0.0:
            if gap[j] > START_TOLERANCE_RAD:
                raise P.ProtocolError("invalid", f"trajectory.q_rad[0][{j}] is {gap[j]:.3f} rad "
                                      f"from the current position at t_s[0] = 0; accepted <= "
                                      f"{START_TOLERANCE_RAD} rad (or start later)")
        elif gap[j] / t[0] > P.JOINT_VELOCITY_LIMIT_RAD_S * P.VELOCITY_TOLERANCE:
            raise P.ProtocolError("invalid", f"reaching trajectory.q_rad[0][{j}] by t_s[0] = "
                                  f"{t[0]:.3f} s needs {gap[j] / t[0]:.3f} rad/s; the limit is "
                                  f"{P.JOINT_VELOCITY_LIMIT_RAD_S:.4f} rad/s")

    def start_trajectory(self, query: zenoh.Query, payload: TrajectoryPayload) -> None:
        side, goal, t, q = payload
        if self._known(goal.goal_id):
            raise P.ProtocolError("invalid", f"goal_id {goal.goal_id!r} was already used")
        self._check_start(side, t, q)
        old = self.active.get((side, "trajectory"))
        if old is not None:
            self.rig.cancel_trajectory(side)
            self._finish(old, GoalStatus.CANCELED, f"preempted by {goal.goal_id}")
        reason = self.rig.start_trajectory(side, JointTrajectory(t, q))
        self._accept_or_reject(query, side, "trajectory", goal.goal_id, reason, old)

    def start_gripper(self, query: zenoh.Query, payload: GripperPayload) -> None:
        side, goal = payload
        if self._known(goal.goal_id):
            raise P.ProtocolError("invalid", f"goal_id {goal.goal_id!r} was already used")
        old = self.active.get((side, "gripper"))
        if old is not None:
            self.rig.cancel_gripper(side)
            self._finish(old, GoalStatus.CANCELED, f"preempted by {goal.goal_id}")
        command = cast(GripperAction, goal.command)  # checked on arrival (P.check_gripper)
        reason = self.rig.start_gripper(side, command, float(goal.max_force_N))
        self._accept_or_reject(query, side, "gripper", goal.goal_id, reason, old)

    def _accept_or_reject(self, query: zenoh.Query, side: Side, kind: str, goal_id: str,
                          reason: str | None, old: _Goal | None) -> None:
        if reason is not None:
            self.server.reply_error(query, P.ProtocolError("rejected", str(reason)), goal_id)
            return
        now = float(self.rig.time_s)
        self.active[(side, kind)] = _Goal(goal_id, kind, side, now)
        self.server.reply(query, P.GoalAccepted(goal_id=goal_id, stamp_s=now,
                                                preempted=old.goal_id if old else None))

    def cancel(self, query: zenoh.Query | None, payload: tuple[Side, str | None]) -> None:
        side, goal_id = payload
        canceled = []
        for (s, kind), goal in list(self.active.items()):
            if s == side and goal_id in (None, goal.goal_id):
                (self.rig.cancel_trajectory if kind == "trajectory" else self.rig.cancel_gripper)(s)
                self._finish(goal, GoalStatus.CANCELED, "canceled by the client")
                canceled.append(goal.goal_id)
        if query is not None:
            self.server.reply(query, P.CancelReply(canceled=canceled))

    def status(self, query: zenoh.Query, payload: tuple[Side, str]) -> None:
        side, goal_id = payload
        if goal_id in self.finished:
            self.server.reply(query, self.finished[goal_id])
            return
        for (s, kind), goal in self.active.items():
            if s == side and goal.goal_id == goal_id:
                _st, progress, message = self._rig_status(goal)
                self.server.reply(query, P.GoalFeedback(
                    goal_id=goal_id, kind=kind, stamp_s=float(self.rig.time_s),
                    progress=float(progress), message=str(message)))
                return
        raise P.ProtocolError("invalid", f"goal_id {goal_id[:64]!r} is unknown on arm {side}")

    def abort_all(self, reason: str) -> None:
        for goal in list(self.active.values()):
            (self.rig.cancel_trajectory if goal.kind == "trajectory"
             else self.rig.cancel_gripper)(goal.side)
            self._finish(goal, GoalStatus.ABORTED, reason)

    def _rig_status(self, goal: _Goal) -> GoalProgress:
        if goal.kind == "trajectory":
            return self.rig.trajectory_status(goal.side)
        return self.rig.gripper_status(goal.side)

    def poll(self, feedback: bool) -> None:
        now = float(self.rig.time_s)
        for goal in list(self.active.values()):
            status, progress, message = self._rig_status(goal)
            if status.done and now > goal.started_s:  # a stale status from the previous goal
                self._finish(goal, status, str(message))  # never ends a goal before a step
            elif feedback:
                self.server.publish(self.server.keys.arm(goal.side, "feedback"), P.GoalFeedback(
                    goal_id=goal.goal_id, kind=goal.kind, stamp_s=now,
                    progress=float(progress), message=str(message)))

    def _finish(self, goal: _Goal, status: GoalStatus, message: str) -> None:
        self.active.pop((goal.side, goal.kind), None)
        state = self.rig.arm_state(goal.side)
        extra: dict[str, float | bool] = {}
        if goal.kind == "gripper":
            extra = {str(k): v for k, v in dict(self.rig.gripper_result(goal.side)).items()}
        result = P.GoalResult(
            goal_id=goal.goal_id, kind=goal.kind, status=status.value,
            stamp_s=float(self.rig.time_s), message=message,
            result={"q_rad": np.asarray(state.q_rad, float).tolist(),
                    "gripper_opening_m": float(state.gripper_opening_m),
                    "gripper_effort_N": float(state.gripper_effort_N), **extra})
        self.finished[goal.goal_id] = result
        while len(self.finished) > FINISHED_KEPT:
            self.finished.popitem(last=False)
        self.server.publish(self.server.keys.arm(goal.side, "result"), result, critical=True)


__all__ = ["Command", "GoalBook", "SIDES"]
