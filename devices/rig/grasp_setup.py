"""Set-ups on the simulated rig for its tests and benchmarks (not the mission): an arm grasps
the wire at its middle node with the rig's own IK (devices.rig.mj_ik), approaching along +x."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import GoalStatus, Side
from devices.rig.mj_ik import ArmIK, joint_move
from devices.rig.settle import rod_points
from devices.rig.sim import SimRig

F64 = npt.NDArray[np.float64]
PRE_GRASP_M = 0.08  # the pre-grasp stands this far back along the approach


def wait_goal(rig: SimRig, status: Callable[[], tuple[GoalStatus, float, str]],
              max_s: float = 10.0, dt_s: float = 0.05) -> None:
    """Step the rig until the goal `status` reports is no longer ACTIVE (or `max_s` of sim)."""
    t0 = rig.time_s
    while status()[0] == GoalStatus.ACTIVE and rig.time_s - t0 < max_s:
        rig.step(dt_s)


def grasp_frame(rod: F64, i: int) -> F64:
    """Gripper approaching along +x, fingers closing across the wire's tangent at node i."""
    t = rod[i + 1] - rod[i - 1]
    t /= np.linalg.norm(t)
    x = np.array([1.0, 0.0, 0.0]) - t[0] * t
    x /= np.linalg.norm(x)
    y = np.cross(x, t)
    T = np.eye(4)
    T[:3, :3] = np.c_[x, y, np.cross(x, y)]
    T[:3, 3] = rod[i]
    return T


@dataclass(frozen=True)
class MiddleGrasp:
    ik: ArmIK
    node: int  # the grasped rod node
    T_world_grasp: F64  # (4, 4)


def grasp_middle(rig: SimRig, side: Side, force_N: float) -> MiddleGrasp:
    """Move `side` to the pre-grasp, approach the wire's middle node and close with `force_N`
    (each goal waited out; the caller checks what it needs)."""
    ik = ArmIK(rig.model, side)
    rod = rod_points(rig.data)
    i = len(rod) // 2
    T_grasp = grasp_frame(rod, i)
    T_pre = T_grasp.copy()
    T_pre[:3, 3] -= PRE_GRASP_M * T_grasp[:3, 0]
    pre = ik.solve(T_pre, rig.arm_state(side).q_rad)
    rig.start_trajectory(side, joint_move(rig.arm_state(side).q_rad, pre.q))
    wait_goal(rig, lambda: rig.trajectory_status(side))
    approach, _ = ik.line(T_pre, T_grasp, pre.q, 1.5)
    rig.start_trajectory(side, approach)
    wait_goal(rig, lambda: rig.trajectory_status(side))
    rig.start_gripper(side, "close", force_N)
    wait_goal(rig, lambda: rig.gripper_status(side))
    return MiddleGrasp(ik, i, T_grasp)
