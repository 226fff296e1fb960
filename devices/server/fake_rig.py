"""A kinematic stand-in for devices.rig.sim.SimRig, for unit tests of the protocol and server only.

A RigBackend (devices/server/backend.py), like SimRig; no physics: joints follow the commanded
trajectory exactly (linear interpolation in time), the gripper moves at a constant speed,
captures are flat synthetic images at the D435i's resolutions. Faults: freeze, raise, stall.
Never used by the demo.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from devices.client.interfaces import SIDES, ArmState, GoalStatus, JointTrajectory
from models.errors import InputError
from perception.frame import Intrinsics, RGBDFrame

GRIPPER_OPEN_M = 0.114
GRIPPER_CLOSED_M = 0.042
GRIPPER_SPEED_M_S = 0.1
FAULTS = ("freeze", "raise", "stall")


def _intrinsics(width: int, height: int, hfov_deg: float) -> Intrinsics:
    f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
    return Intrinsics(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)


class _Arm:
    def __init__(self) -> None:
        self.q = np.zeros(6)
        self.traj: JointTrajectory | None = None
        self.t0 = 0.0
        self.start_q = np.zeros(6)
        self.traj_status: tuple[GoalStatus, float, str] = (GoalStatus.SUCCEEDED, 1.0, "idle")
        self.opening = GRIPPER_OPEN_M
        self.grip_target: float | None = None
        self.grip_status: tuple[GoalStatus, float, str] = (GoalStatus.SUCCEEDED, 1.0, "idle")


class FakeRig:
    time_s: float  # [s], the rig's clock (a plain attribute)

    def __init__(self, scenario: object = "seed=0") -> None:
        self.scenario = scenario
        self.K_rgb = _intrinsics(1920, 1080, 69.0)
        self.K_depth = _intrinsics(1280, 720, 87.0)
        self.reset(scenario)

    def reset(self, scenario: object) -> None:
        self.scenario = scenario
        self.time_s = 0.0
        self.arms: dict[str, _Arm] = {side: _Arm() for side in SIDES}
        self.frozen = False
        self.estopped = False
        self.stall_s = 0.0

    def step(self, dt_s: float) -> None:
        if self.stall_s > 0.0:  # fault: the next step hangs (a stuck physics call)
            stall, self.stall_s = self.stall_s, 0.0
            time.sleep(stall)
        self.time_s += dt_s
        if self.frozen or self.estopped:
            return
        for arm in self.arms.values():
            if arm.traj is not None:
                t = self.time_s - arm.t0
                ts, qs = arm.traj.t_s, arm.traj.q_rad
                times = np.concatenate([[0.0], ts]) if ts[0] > 0 else ts
                points = np.vstack([arm.start_q, qs]) if ts[0] > 0 else qs
                arm.q = np.array([np.interp(t, times, points[:, j]) for j in range(6)])
                if t >= ts[-1]:
                    arm.traj = None
                    arm.traj_status = (GoalStatus.SUCCEEDED, 1.0, "reached")
                else:
                    arm.traj_status = (GoalStatus.ACTIVE, float(t / ts[-1]), "")
            if arm.grip_target is not None:
                delta = arm.grip_target - arm.opening
                move = math.copysign(min(abs(delta), GRIPPER_SPEED_M_S * dt_s), delta)
                arm.opening += move
                if abs(arm.grip_target - arm.opening) < 1e-9:
                    arm.grip_target = None
                    arm.grip_status = (GoalStatus.SUCCEEDED, 1.0, "done")
                else:
                    arm.grip_status = (GoalStatus.ACTIVE, 0.5, "")

    def arm_state(self, side: str) -> ArmState:
        arm = self.arms[side]
        return ArmState(self.time_s, arm.q.copy(), np.zeros(6), np.zeros(6), arm.opening, 0.0,
                        self.estopped)

    def start_trajectory(self, side: str, trajectory: JointTrajectory) -> str | None:
        if self.estopped:
            return "e-stop is engaged"
        arm = self.arms[side]
        arm.traj, arm.t0, arm.start_q = trajectory, self.time_s, arm.q.copy()
        arm.traj_status = (GoalStatus.ACTIVE, 0.0, "")
        return None

    def trajectory_status(self, side: str) -> tuple[GoalStatus, float, str]:
        return self.arms[side].traj_status

    def cancel_trajectory(self, side: str) -> None:
        arm = self.arms[side]
        if arm.traj is not None:
            arm.traj = None
            arm.traj_status = (GoalStatus.CANCELED, arm.traj_status[1], "canceled")

    def start_gripper(self, side: str, command: str, max_force_N: float) -> str | None:
        if self.estopped:
            return "e-stop is engaged"
        arm = self.arms[side]
        arm.grip_target = GRIPPER_OPEN_M if command == "open" else GRIPPER_CLOSED_M
        arm.grip_status = (GoalStatus.ACTIVE, 0.0, "")
        return None

    def gripper_status(self, side: str) -> tuple[GoalStatus, float, str]:
        return self.arms[side].grip_status

    def gripper_result(self, side: str) -> dict[str, float | bool]:
        """No extra result fields: the kinematic gripper measures nothing."""
        return {}

    def cancel_gripper(self, side: str) -> None:
        arm = self.arms[side]
        if arm.grip_target is not None:
            arm.grip_target = None
            arm.grip_status = (GoalStatus.CANCELED, 0.5, "canceled")

    def capture(self) -> RGBDFrame:
        rgb = np.full((self.K_rgb.height, self.K_rgb.width, 3), 128, dtype=np.uint8)
        rgb[:, : self.K_rgb.width // 2, 0] = 255  # a left/right split to check orientation
        depth = np.full((self.K_depth.height, self.K_depth.width), 860, dtype=np.uint16)
        T_rgb_depth = np.eye(4)
        T_rgb_depth[0, 3] = -0.015
        T_world_rgb = np.array([[0.0, 0.0, 1.0, -0.3556], [-1.0, 0.0, 0.0, 0.0],
                                [0.0, -1.0, 0.0, 0.4064], [0.0, 0.0, 0.0, 1.0]])
        return RGBDFrame(rgb, depth, self.K_rgb, self.K_depth, T_rgb_depth, T_world_rgb,
                         self.time_s)

    def world_model(self) -> dict[str, Any]:
        return {"version": 1, "units": "m",
                "panel": {"center": [0.55, 0.0, 0.40], "size": [0.02, 0.9144, 0.6096]},
                "floor": {"z": 0.0}, "obstacles": [],
                "target": {"position": [0.5, 0.0, 0.4], "quat_wxyz": [1.0, 0.0, 0.0, 0.0],
                           "size": [0.04, 0.04, 0.04], "grasp_axis": [1.0, 0.0, 0.0]},
                "end_effector": {"width": 0.12, "height": 0.06}}

    def ground_truth(self) -> dict[str, Any]:
        return {"rod_points_m": np.zeros((20, 3)), "marker_points_m": np.zeros((10, 3)),
                "target_pose": np.eye(4), "contacts": [], "max_strain": 0.0,
                "verdict": self.verdict()}

    def verdict(self) -> dict[str, Any]:
        return {"success": False, "reasons": ["fake rig"]}

    def set_fault(self, name: str, params: dict[str, Any]) -> dict[str, Any]:
        if name == "raise":
            raise RuntimeError("injected handler failure")
        if name == "stall":
            self.stall_s = float(params.get("seconds", 1.0))
            return {"name": name, "seconds": self.stall_s}
        if name != "freeze":
            raise InputError("fault.name", name, ", ".join(FAULTS))
        self.frozen = bool(params.get("on", True))
        return {"name": name, "on": self.frozen}

    def estop(self, on: bool) -> None:
        self.estopped = on
        if on:
            for side in SIDES:
                self.cancel_trajectory(side)
                self.cancel_gripper(side)

    def close(self) -> None:
        """Nothing to release."""
