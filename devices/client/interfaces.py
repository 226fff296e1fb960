"""The executive's view of the devices: small client base classes that the Zenoh clients and the
unit-test fakes both implement (lerobot style: connect, read with timestamp, disconnect).

Nothing here blocks. Commands return a GoalHandle at once; the device's replies update the handle
from the transport's thread (a lock guards it) and the ticking thread polls `handle.snapshot()`.
Nothing on this side may depend on the device being a simulation, except `SimControl`, which only
evaluation and the launcher use.
"""

from __future__ import annotations

import enum
import threading
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, TypedDict

import numpy as np
import numpy.typing as npt

from perception.frame import RGBDFrame

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")
GripperAction = Literal["open", "close"]
ARM_JOINTS: tuple[str, ...] = (
    "waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate",
)


class GoalStatus(enum.Enum):
    PENDING = "pending"  # sent, no answer yet
    ACTIVE = "active"  # accepted and running
    SUCCEEDED = "succeeded"
    ABORTED = "aborted"  # the device gave up (limit, fault, e-stop)
    REJECTED = "rejected"  # refused before it started (bad goal, busy)
    CANCELED = "canceled"
    LOST = "lost"  # no answer in time, or the device vanished

    @property
    def done(self) -> bool:
        return self not in (GoalStatus.PENDING, GoalStatus.ACTIVE)


@dataclass(frozen=True)
class JointTrajectory:
    """Time-stamped joint positions for one arm, in ARM_JOINTS order."""

    t_s: npt.NDArray[np.float64]  # (M,), strictly increasing, t_s[0] >= 0 [s]
    q_rad: npt.NDArray[np.float64]  # (M, 6) [rad]


@dataclass(frozen=True)
class ArmState:
    stamp_s: float  # device clock [s]
    q_rad: npt.NDArray[np.float64]  # (6,)
    qd_rad_s: npt.NDArray[np.float64]  # (6,)
    effort_Nm: npt.NDArray[np.float64]  # (6,)
    gripper_opening_m: float  # distance between the finger pads [m]
    gripper_effort_N: float  # squeeze force measured at the fingers [N]
    estop: bool = False


@dataclass(frozen=True)
class GoalSnapshot:
    goal_id: str
    status: GoalStatus
    message: str = ""
    progress: float = 0.0  # 0..1
    # The device's result, decoded from msgpack: str keys, JSON-like values. Arm goals: q_rad
    # (6 floats) [rad], gripper_opening_m [m], gripper_effort_N [N], stamp_s [s] and, for
    # gripper goals, the rig's extras (opening_m, effort_N, grasped); captures: stamp_s.
    result: dict[str, Any] = field(default_factory=dict)


class GoalHandle:
    """Thread-safe holder of one goal's latest status; written by the transport, read by ticks."""

    def __init__(self, goal_id: str) -> None:
        self.goal_id = goal_id
        self._lock = threading.Lock()
        self._snap = GoalSnapshot(goal_id, GoalStatus.PENDING)

    def update(self, status: GoalStatus, message: str = "", progress: float | None = None,
               result: Mapping[str, object] | None = None) -> None:
        with self._lock:
            if self._snap.status.done:  # terminal states are final
                return
            self._snap = GoalSnapshot(
                self.goal_id, status, message,
                self._snap.progress if progress is None else progress,
                dict(result) if result else dict(self._snap.result),
            )

    def snapshot(self) -> GoalSnapshot:
        with self._lock:
            return self._snap


class Device(ABC):
    @abstractmethod
    def connect(self) -> None: ...

    @abstractmethod
    def disconnect(self) -> None: ...

    @abstractmethod
    def alive(self) -> bool:
        """True while the device's liveliness token is visible."""


class ArmClient(Device):
    side: Side

    @abstractmethod
    def read_state(self) -> ArmState | None:
        """The latest published state, or None before the first one. Never blocks."""

    @abstractmethod
    def send_trajectory(self, trajectory: JointTrajectory) -> GoalHandle: ...

    @abstractmethod
    def send_gripper(self, command: GripperAction, max_force_N: float) -> GoalHandle:
        """Open fully, or close until the squeeze reaches max_force_N or the fingers meet."""

    @abstractmethod
    def cancel(self, handle: GoalHandle) -> None: ...


class CameraClient(Device):
    @abstractmethod
    def request_capture(self) -> GoalHandle:
        """Start a capture; when the handle succeeds, `take_frame(handle)` returns it."""

    @abstractmethod
    def take_frame(self, handle: GoalHandle) -> RGBDFrame | None: ...


class ResetResult(TypedDict):
    """What `SimControl.reset` returns (the device server's sim/reset reply)."""

    # the parsed scenario as plain data, as the rig takes it: the Scenario's fields (a dict) for
    # the SimRig, the SPEC string for the FakeRig
    scenario: Any
    world: dict[str, Any]  # the new world model: scene-file object without `wire`, metres
    time_s: float  # the rig clock after the reset (0.0) [s]


class SimControl(ABC):
    """Sim-only keys: reset, ground truth, fault injection. Never used by skills."""

    @abstractmethod
    def reset(self, scenario_spec: str) -> ResetResult: ...

    @abstractmethod
    def ground_truth(self) -> dict[str, Any]:
        """The rig's truth (rod_points_m, marker_points_m, target_pose, contacts, verdict, ...),
        JSON-like values, world frame [m]."""

    @abstractmethod
    def inject_fault(self, name: str, params: Mapping[str, object]) -> dict[str, Any]: ...
