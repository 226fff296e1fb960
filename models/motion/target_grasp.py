"""Repository of predefined target grasps, relative to the target frame (thesis 3.5.2).

Target frame: origin at the cube's centre, the grasp axis g (scene `target.grasp_axis`, local)
is the removal direction, out of the panel toward the robots. Every grasp approaches against g
(x_tool = -g: the gripper moves toward the panel) and differs by the roll of the fingers about
the approach axis and a small pitch of the approach (from above / below), in this order of
preference: fingers closing horizontally, then vertically, then rolled 45 deg, each first
straight, then pitched +-15 deg. The fingers hold only the front `grip_depth_m` of the target
(default: its front half): the back of a part in a rack sits in its socket or connector, which
the world model may not describe (the simulated rig's socket walls hold the cube's back 19 mm
and are not in its world model), so the fingertips stop at the target's middle. The palm always
clears the front face.

Each grasp gives three tool poses: pre-grasp (`pregrasp_distance_m` out along g), grasp, and
post-grasp (`extract_distance_m` out along g: the extraction, tool and target together).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.geometry.scene import Target
from models.planning.wire_grasp import PAD_HALF_LENGTH_M
from models.robot.generate_urdf import FINGER_ORIGIN_X_M, PINCH_X_M

PALM_FROM_PINCH_M = PINCH_X_M - FINGER_ORIGIN_X_M  # palm front (finger carriage) behind pinch
PALM_CLEARANCE_M = 0.003
ROLLS_DEG = (0.0, 180.0, 90.0, -90.0, 45.0, -45.0)
PITCHES_DEG = (0.0, 15.0, -15.0)


@dataclass(frozen=True)
class TargetGraspPoses:
    name: str
    T_world_pregrasp: npt.NDArray[np.float64]
    T_world_grasp: npt.NDArray[np.float64]
    T_world_postgrasp: npt.NDArray[np.float64]


def _rx(a: float) -> npt.NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> npt.NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _base_rotation(R_world_target: npt.NDArray[np.float64],
                   g_local: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Tool frame with x_tool = -g (world) and z_tool as close to world up as possible."""
    x = -(R_world_target @ g_local)
    x = x / np.linalg.norm(x)
    up = np.array([0.0, 0.0, 1.0])
    if abs(float(x @ up)) > 0.95:
        up = np.array([1.0, 0.0, 0.0])
    y = np.cross(up, x)
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def grasp_candidates(target: Target, pregrasp_distance_m: float = 0.10,
                     extract_distance_m: float = 0.15,
                     grip_depth_m: float | None = None) -> list[TargetGraspPoses]:
    """The repository for `target`, in order of preference. `grip_depth_m`: how far the
    fingertips reach behind the target's front face (default half its depth)."""
    R_t = target.R_world_target
    g = R_t @ target.grasp_axis_local
    g = g / np.linalg.norm(g)
    half_depth = 0.5 * float(np.abs(target.size_m @ np.abs(target.grasp_axis_local)))
    depth = half_depth if grip_depth_m is None else float(grip_depth_m)
    # fingertips (PAD_HALF_LENGTH_M past the pinch, along -g) at depth behind the front face
    offset = half_depth - depth + PAD_HALF_LENGTH_M
    offset = max(offset, half_depth + PALM_CLEARANCE_M - PALM_FROM_PINCH_M)  # palm clear
    p = target.position_m + offset * g
    R0 = _base_rotation(R_t, target.grasp_axis_local)
    out: list[TargetGraspPoses] = []
    for roll in ROLLS_DEG:
        for pitch in PITCHES_DEG:
            R = R0 @ _ry(math.radians(pitch)) @ _rx(math.radians(roll))
            approach = R[:, 0]  # pitched approach: back off along the tool's own axis
            poses = []
            for d in (pregrasp_distance_m, 0.0):
                T = np.eye(4)
                T[:3, :3] = R
                T[:3, 3] = p - d * approach
                poses.append(T)
            post = poses[1].copy()
            post[:3, 3] = p + extract_distance_m * g
            out.append(TargetGraspPoses(f"roll{roll:+.0f}_pitch{pitch:+.0f}", poses[0],
                                        poses[1], post))
    return out
