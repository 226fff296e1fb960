"""What a robot knows of the rig for a scenario: `world_model_dict(scenario)`, the world-file
object (docs/world-model.md: the scene-file schema without `wire`, plus the camera's nominal
pose and the rack's tolerances). Pure geometry (world frame, metres): no MuJoCo, so it can be
computed from a parsed explicit scenario alone.

Under the realistic profile (devices.rig.sensing) this is the CAD, not the build: the glands and
the target sit where the drawing says, a few mm from where the sim built them, and the camera's
pose is the bracket's nominal, about 3 mm and 0.5 deg from the true one.

With more than one part (`targets=N`) the file lists every part in `targets` (named `part_1`,
`part_2`, ...; the first is also `target`, as every file had it) and every part's socket walls
among the obstacles; a one-part scenario's file is unchanged."""

from __future__ import annotations

from typing import Any

import numpy as np

from devices.rig import layout as L
from devices.rig.camera_model import camera_poses_world
from devices.rig.scenario_spec import Scenario
from devices.rig.sensing import (
    CAMERA_OFFSET_M,
    CAMERA_ROTATION_DEG,
    FIXTURE_TOLERANCE_M,
    TARGET_TOLERANCE_M,
    draw_realistic,
    extra_target_offsets,
)
from models.geometry.world import CameraMount, camera_to_dict


def nominal_camera(scenario: Scenario) -> np.ndarray:
    """(4, 4) T_world_rgb the rig's configuration gives: the truth under `ideal`, the bracket's
    nominal (off the truth by the drawn error) when the `camera` effect is on."""
    T_true = camera_poses_world()[0]
    effects = scenario.effects
    if "camera" not in effects:
        return T_true
    return np.asarray(T_true @ draw_realistic(scenario.seed, effects).T_true_nominal())


def world_model_dict(scenario: Scenario, as_built: bool = False) -> dict[str, Any]:
    """The world-file object: what a robot knows (the CAD), or with `as_built` where the sim
    built everything (the truth, for the evaluation's ground-truth bounds only)."""
    def box(name: str, center: np.ndarray, size: np.ndarray) -> dict[str, Any]:
        return {"name": name, "type": "box", "center": [float(v) for v in center],
                "size": [float(v) for v in size]}

    effects = frozenset() if as_built else scenario.effects
    draw = draw_realistic(scenario.seed, effects) if "cad" in effects else None
    gland_off = [np.zeros(3), np.zeros(3)] if draw is None else \
        [np.array(o) for o in draw.fixture_offsets_m]
    target_off = np.zeros(3) if draw is None else np.array(draw.target_offset_m)
    target_m = np.array(scenario.target_position_m) + target_off
    obstacles = [box("panel_side", L.SIDE_CENTER,
                     np.array([L.SIDE_DEPTH_X, L.PANEL_THICK, L.PANEL_HEIGHT_Z]))]
    for name, tr in L.tracks().items():
        extent = np.abs(tr.axis) * 2 * tr.half_length
        size = np.where(extent > 0, extent, L.TRACK_WIDTH)
        size[0] = L.TRACK_THICK
        obstacles.append(box(f"track_{name}", tr.center, size))
    for label, end, exit_dir, off in (("a", scenario.end_a_m, scenario.exit_a_dir, gland_off[0]),
                                      ("b", scenario.end_b_m, scenario.exit_b_dir, gland_off[1])):
        e = np.array(exit_dir)  # the gland cylinder's axis; its axis-aligned bounding box
        c = np.array(end) + off - e * (L.GLAND_LENGTH / 2 + 0.004)
        size = np.abs(e) * L.GLAND_LENGTH + 2 * L.GLAND_RADIUS * np.sqrt(1 - e * e)
        obstacles.append(box(f"gland_{label}", c, size))
    parts_m = [target_m]
    extra_off = extra_target_offsets(scenario.seed, len(scenario.extra_targets_m)) \
        if draw is not None else [(0.0, 0.0, 0.0)] * len(scenario.extra_targets_m)
    for t, o in zip(scenario.extra_targets_m, extra_off, strict=True):
        parts_m.append(np.array(t) + np.array(o))
    for k, part_m in enumerate(parts_m):
        for name, c, size in L.socket_walls(part_m, k):
            obstacles.append(box(name, c, size))

    def part(k: int, centre: np.ndarray) -> dict[str, Any]:
        return {**({"name": f"part_{k + 1}"} if len(parts_m) > 1 else {}),
                "position": [float(v) for v in centre],
                "quat_wxyz": list(scenario.target_quat_wxyz),
                "size": [L.CUBE_SIZE] * 3, "grasp_axis": [1.0, 0.0, 0.0]}

    more = {"targets": [part(k, c) for k, c in enumerate(parts_m)]} if len(parts_m) > 1 else {}
    return {
        "version": 1, "units": "m",
        "panel": {"center": [float(v) for v in L.PANEL_CENTER],
                  "size": [L.PANEL_THICK, L.PANEL_WIDTH_Y, L.PANEL_HEIGHT_Z]},
        "floor": {"z": 0.0},
        "obstacles": obstacles,
        "target": {k: v for k, v in part(0, target_m).items() if k != "name"},
        **more,
        "end_effector": {"width": L.END_EFFECTOR_WIDTH, "height": L.END_EFFECTOR_HEIGHT},
        "camera": camera_to_dict(CameraMount(
            camera_poses_world()[0] if as_built else nominal_camera(scenario), "nominal")),
        "tolerances": {
            "fixtures": FIXTURE_TOLERANCE_M if "cad" in effects else 0.0,
            "target": TARGET_TOLERANCE_M if "cad" in effects else 0.0,
            "camera_position": CAMERA_OFFSET_M[1] if "camera" in effects else 0.0,
            "camera_rotation_deg": CAMERA_ROTATION_DEG[1] if "camera" in effects else 0.0},
    }
