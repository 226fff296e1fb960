"""Fixed geometry of the simulated rig (world frame, metres). docs/rig.md explains the choices.

The table top is z = 0: the robot bases stand on it, the panel stands on a 4 in riser.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

INCH = 0.0254
URDF_PATH = Path(__file__).resolve().parents[2] / "models" / "robot" / "vx300s_dual.urdf"

# Panel: 36 x 24 in plywood sheet, 3/4 in thick, face at x = 20 in, centred on y = 0 and on the
# camera's height; a 12 x 24 in side sheet at its right edge, at a right angle (toward the robots).
PANEL_FACE_X = 0.508
PANEL_THICK = 0.75 * INCH
PANEL_WIDTH_Y = 36 * INCH
PANEL_HEIGHT_Z = 24 * INCH
PANEL_CENTER = np.array([PANEL_FACE_X + PANEL_THICK / 2, 0.0, 0.4064])
SIDE_DEPTH_X = 12 * INCH
SIDE_CENTER = np.array([PANEL_FACE_X - SIDE_DEPTH_X / 2, -PANEL_WIDTH_Y / 2 - PANEL_THICK / 2,
                        0.4064])

# T-tracks: 3/4 in wide, 3/8 in proud of the panel face.
TRACK_WIDTH = 0.75 * INCH
TRACK_THICK = 0.375 * INCH
TRACK_FACE_X = PANEL_FACE_X - TRACK_THICK
SIDE_TRACK_Y = 0.25  # left (+y) and right (-y) tracks, vertical
SIDE_TRACK_Z = (0.20, 0.60)  # their extent along z
TOPBOT_TRACK_Z = (0.18, 0.64)  # bottom and top tracks, horizontal
TOPBOT_TRACK_Y = (-0.20, 0.20)  # their extent along y
# Cable gland (end fixture): a cylinder on the track standing off the panel along -x.
GLAND_LENGTH = 0.06
GLAND_RADIUS = 0.012
END_MARGIN = 0.03  # gland centres stay this far from a track's ends

# Target: an orange 2 in cube in a socket whose walls hold its back 0.75 in.
CUBE_SIZE = 2 * INCH
SOCKET_DEPTH = 0.75 * INCH
SOCKET_WALL = 0.01
SOCKET_CLEARANCE = 0.0015
EXTRACT_MARGIN = 0.02  # beyond the full cube depth, for the verdict
TARGET_Y = (-0.10, 0.10)
TARGET_Z = (0.28, 0.52)
END_EFFECTOR_WIDTH = 0.12  # gripper footprint across the grasp axis [m]
END_EFFECTOR_HEIGHT = 0.06

# Camera (rig.md): depth origin (left imager) at the stand point, RGB 15 mm to its right.
CAMERA_POS = np.array([-0.3556, 0.0, 0.4064])
RGB_OFFSET_X_CAM = 0.015  # along the camera's x (image right) axis
CAMERA_PITCH_DOWN_RAD = 0.0


@dataclass(frozen=True)
class Track:
    name: str
    center: np.ndarray  # (3,) track centre on its face
    axis: np.ndarray  # (3,) unit, along the track
    half_length: float


def tracks() -> dict[str, Track]:
    zc = 0.5 * (SIDE_TRACK_Z[0] + SIDE_TRACK_Z[1])
    zh = 0.5 * (SIDE_TRACK_Z[1] - SIDE_TRACK_Z[0])
    yc = 0.5 * (TOPBOT_TRACK_Y[0] + TOPBOT_TRACK_Y[1])
    yh = 0.5 * (TOPBOT_TRACK_Y[1] - TOPBOT_TRACK_Y[0])
    ez, ey = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    x = PANEL_FACE_X - TRACK_THICK / 2
    return {
        "left": Track("left", np.array([x, SIDE_TRACK_Y, zc]), ez, zh),
        "right": Track("right", np.array([x, -SIDE_TRACK_Y, zc]), ez, zh),
        "top": Track("top", np.array([x, yc, TOPBOT_TRACK_Z[1]]), ey, yh),
        "bottom": Track("bottom", np.array([x, yc, TOPBOT_TRACK_Z[0]]), ey, yh),
    }


def cube_home_center() -> np.ndarray:
    """x of the seated cube's centre: its back face against the panel face."""
    return np.array([PANEL_FACE_X - CUBE_SIZE / 2, 0.0, 0.0])


def target_body(index: int) -> str:
    """The MuJoCo body of part `index` (0-based): `target` for the first, as every scenario
    had it, `target_2`, `target_3` for the others (`targets=N`)."""
    return "target" if index == 0 else f"target_{index + 1}"


def socket_prefix(index: int) -> str:
    """The first part's socket walls are `socket_top`, ...; the others' `socket_2_top`, ...
    (every name starts `socket_`: the verdict counts them as the panel)."""
    return "socket" if index == 0 else f"socket_{index + 1}"


SOCKET_HALF_OUTER = CUBE_SIZE / 2 + SOCKET_CLEARANCE + SOCKET_WALL  # socket's outer half-width


def socket_walls(target_position_m: np.ndarray, index: int = 0,
                 ) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The four socket walls around part `index`'s cube: (name, centre [m], full size [m]) in
    world axes. Used by the MJCF builder and by the world model, so the two never disagree."""
    prefix = socket_prefix(index)
    t = np.asarray(target_position_m, dtype=float)
    inner = CUBE_SIZE / 2 + SOCKET_CLEARANCE
    wx, w = SOCKET_DEPTH, SOCKET_WALL
    cx = PANEL_FACE_X - wx / 2
    walls = []
    for name, dy, dz, sy, sz in (
            ("top", 0.0, inner + w / 2, 2 * (inner + w), w),
            ("bottom", 0.0, -(inner + w / 2), 2 * (inner + w), w),
            ("left", inner + w / 2, 0.0, w, 2 * inner),
            ("right", -(inner + w / 2), 0.0, w, 2 * inner)):
        walls.append((f"{prefix}_{name}", np.array([cx, t[1] + dy, t[2] + dz]),
                      np.array([wx, sy, sz])))
    return walls
