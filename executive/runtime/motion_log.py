"""What the mission asked the arms to do, as the runtime saw it: a wrapper around each arm
client that counts the goals sent and stamps the first, and a tick observer that stamps the
first wire estimate. From them the mission's outcome knows whether anything moved (a refusal
moves nothing) and its decision time: from the first estimate to the first arm motion.

Both stamps use one injected clock (the runtime passes `time.monotonic`: the decision time is
computation, measured in wall time), and a second one for the process's CPU time
(`time.process_time`): on a shared machine the wall time also counts the time spent waiting for
a core, the CPU time does not. The skills never see either."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import py_trees

from devices.client.interfaces import (
    ArmClient,
    ArmState,
    GoalHandle,
    GripperAction,
    JointTrajectory,
    Side,
)
from skills.blackboard import ESTIMATE
from skills.context import Rig


@dataclass
class MotionLog:
    clock: Callable[[], float]
    cpu_clock: Callable[[], float] | None = None
    trajectories: int = 0  # trajectory goals sent to either arm
    gripper_goals: int = 0
    first_motion_s: float | None = None  # clock at the first trajectory goal
    first_estimate_s: float | None = None  # clock at the end of the tick that made it
    first_motion_cpu_s: float | None = None  # cpu_clock at the same two moments
    first_estimate_cpu_s: float | None = None
    # told of every trajectory goal as it is sent (the MCAP record); must not raise
    listeners: list[Callable[[Side, JointTrajectory], None]] = field(default_factory=list)
    # told of every goal and cancel as it is sent: (side, "trajectory" | "gripper" | "cancel",
    # the trajectory | (command, max_force_N) | None) (the decision digest); must not raise
    goal_listeners: list[Callable[[Side, str, object], None]] = field(default_factory=list)

    def tell(self, side: Side, kind: str, detail: object) -> None:
        for listener in self.goal_listeners:
            listener(side, kind, detail)

    def moved(self) -> bool:
        return self.trajectories > 0

    def decision_s(self) -> float | None:
        """First estimate to first arm motion [s]; None when either never happened."""
        if self.first_motion_s is None or self.first_estimate_s is None:
            return None
        return max(0.0, self.first_motion_s - self.first_estimate_s)

    def decision_cpu_s(self) -> float | None:
        """The same span in the process's CPU time [s]; None without a CPU clock."""
        if self.first_motion_cpu_s is None or self.first_estimate_cpu_s is None:
            return None
        return max(0.0, self.first_motion_cpu_s - self.first_estimate_cpu_s)

    def on_trajectory(self) -> None:
        self.trajectories += 1
        if self.first_motion_s is None:
            self.first_motion_s = self.clock()
            if self.cpu_clock is not None:
                self.first_motion_cpu_s = self.cpu_clock()

    def wrap(self, rig: Rig) -> Rig:
        return Rig(arms={s: LoggedArm(a, self) for s, a in rig.arms.items()},
                   camera=rig.camera, world_model=rig.world_model)


class LoggedArm(ArmClient):
    def __init__(self, inner: ArmClient, log: MotionLog) -> None:
        self.inner = inner
        self.side = inner.side
        self.log = log

    def connect(self) -> None:
        self.inner.connect()

    def disconnect(self) -> None:
        self.inner.disconnect()

    def alive(self) -> bool:
        return self.inner.alive()

    def read_state(self) -> ArmState | None:
        return self.inner.read_state()

    def send_trajectory(self, trajectory: JointTrajectory) -> GoalHandle:
        self.log.on_trajectory()
        for listener in self.log.listeners:
            listener(self.side, trajectory)
        self.log.tell(self.side, "trajectory", trajectory)
        return self.inner.send_trajectory(trajectory)

    def send_gripper(self, command: GripperAction, max_force_N: float) -> GoalHandle:
        self.log.gripper_goals += 1
        self.log.tell(self.side, "gripper", (command, max_force_N))
        return self.inner.send_gripper(command, max_force_N)

    def cancel(self, handle: GoalHandle) -> None:
        self.log.tell(self.side, "cancel", None)
        self.inner.cancel(handle)


class EstimateStamp:
    """A tick observer: stamps the log when the first wire estimate appears."""

    def __init__(self, log: MotionLog) -> None:
        self.log = log
        self._bb = py_trees.blackboard.Client(name="estimate stamp")
        self._bb.register_key(key=ESTIMATE.name, access=py_trees.common.Access.READ)

    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None:
        if self.log.first_estimate_s is None and self._bb.exists(ESTIMATE.name):
            self.log.first_estimate_s = self.log.clock()
            if self.log.cpu_clock is not None:
                self.log.first_estimate_cpu_s = self.log.cpu_clock()
