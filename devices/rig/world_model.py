"""What a robot knows of the rig for a scenario: `world_model_dict(scenario)`, the scene-file
object (models/geometry/scene.py schema) without `wire`. Pure geometry (world frame, metres):
no MuJoCo, so it can be computed from a parsed explicit scenario alone."""

from __future__ import annotations

from typing import Any

import numpy as np

from devices.rig import layout as L
from devices.rig.scenario_spec import Scenario


def world_model_dict(scenario: Scenario) -> dict[str, Any]:
    """The scene-file object (models/geometry/scene.py schema) without `wire`: what a robot
    knows."""
    def box(name: str, center: np.ndarray, size: np.ndarray) -> dict[str, Any]:
        return {"name": name, "type": "box", "center": [float(v) for v in center],
                "size": [float(v) for v in size]}

    obstacles = [box("panel_side", L.SIDE_CENTER,
                     np.array([L.SIDE_DEPTH_X, L.PANEL_THICK, L.PANEL_HEIGHT_Z]))]
    for name, tr in L.tracks().items():
        extent = np.abs(tr.axis) * 2 * tr.half_length
        size = np.where(extent > 0, extent, L.TRACK_WIDTH)
        size[0] = L.TRACK_THICK
        obstacles.append(box(f"track_{name}", tr.center, size))
    for label, end, exit_dir in (("a", scenario.end_a_m, scenario.exit_a_dir),
                                 ("b", scenario.end_b_m, scenario.exit_b_dir)):
        e = np.array(exit_dir)  # the gland cylinder's axis; its axis-aligned bounding box
        c = np.array(end) - e * (L.GLAND_LENGTH / 2 + 0.004)
        size = np.abs(e) * L.GLAND_LENGTH + 2 * L.GLAND_RADIUS * np.sqrt(1 - e * e)
        obstacles.append(box(f"gland_{label}", c, size))
    for name, c, size in L.socket_walls(np.array(scenario.target_position_m)):
        obstacles.append(box(name, c, size))
    return {
        "version": 1, "units": "m",
        "panel": {"center": [float(v) for v in L.PANEL_CENTER],
                  "size": [L.PANEL_THICK, L.PANEL_WIDTH_Y, L.PANEL_HEIGHT_Z]},
        "floor": {"z": 0.0},
        "obstacles": obstacles,
        "target": {"position": list(scenario.target_position_m),
                   "quat_wxyz": list(scenario.target_quat_wxyz),
                   "size": [L.CUBE_SIZE] * 3, "grasp_axis": [1.0, 0.0, 0.0]},
        "end_effector": {"width": L.END_EFFECTOR_WIDTH, "height": L.END_EFFECTOR_HEIGHT},
    }
