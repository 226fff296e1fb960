"""The D435i's two sensors: intrinsics and poses (OpenCV convention: x right, y down, z forward).

Square pixels with the principal point at the image centre (MuJoCo renders a symmetric frustum).
RGB: 1920 x 1080, vertical fov 42 deg (horizontal 68.6 deg). Depth: 1280 x 720, vertical fov
57 deg (horizontal 88.0 deg). The depth origin (left imager) sits at the stand point of rig.md;
the RGB sensor is 15 mm along the camera's +x (image right). See docs/camera-model.md.
"""

from __future__ import annotations

import math

import numpy as np

from devices.rig.layout import CAMERA_PITCH_DOWN_RAD, CAMERA_POS, RGB_OFFSET_X_CAM
from perception.frame import Intrinsics


def _intrinsics(width: int, height: int, vfov_deg: float) -> Intrinsics:
    f = (height / 2) / math.tan(math.radians(vfov_deg) / 2)
    return Intrinsics(width, height, f, f, (width - 1) / 2, (height - 1) / 2)


RGB_INTRINSICS = _intrinsics(1920, 1080, 42.0)
DEPTH_INTRINSICS = _intrinsics(1280, 720, 57.0)
STEREO_BASELINE_M = 0.050


def _R_world_cam(pitch_down: float) -> np.ndarray:
    """Camera looking along +x world, image right = -y world, image down = -z world."""
    base = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    c, s = math.cos(pitch_down), math.sin(pitch_down)
    # pitch down: rotate about the camera's x axis so z (forward) tilts toward -z world
    R_x = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return base @ R_x


def camera_poses_world() -> tuple[np.ndarray, np.ndarray]:
    """(T_world_rgb, T_world_depth), 4x4, OpenCV camera axes."""
    R = _R_world_cam(CAMERA_PITCH_DOWN_RAD)
    T_depth = np.eye(4)
    T_depth[:3, :3] = R
    T_depth[:3, 3] = CAMERA_POS
    T_rgb = T_depth.copy()
    T_rgb[:3, 3] = CAMERA_POS + RGB_OFFSET_X_CAM * R[:, 0]
    return T_rgb, T_depth


def T_rgb_depth() -> np.ndarray:
    T_rgb, T_depth = camera_poses_world()
    return np.asarray(np.linalg.inv(T_rgb) @ T_depth)


def project(T_world_cam: np.ndarray, K: Intrinsics, points_world: np.ndarray) -> np.ndarray:
    """(M, 3) world points -> (M, 2) pixel (u, v)."""
    p = (np.linalg.inv(T_world_cam) @ np.c_[points_world, np.ones(len(points_world))].T)[:3]
    return np.stack([K.fx * p[0] / p[2] + K.cx, K.fy * p[1] / p[2] + K.cy], axis=1)
