"""The clearability bound (models.planning.clearability) of one wire in one scene: its ends and
their exit directions projected onto the target plane, against the swept areas the mission
plans with (the fixed and, with the mission's rolled footprint, the rolled gripper).

One function for both sides of the seam: the mission judges its own estimate with it (the
estimate's end nodes and end tangents, its length and radius: skills.clearable), and the
evaluation judges the scenario's ground truth (the gland tips, their axes, the true length and
radius: executive.evaluation.clearability). Only the inputs differ."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.geometry.scene import Scene
from models.planning.clearability import Clearability, clearability
from models.planning.ladder import mission_params
from models.planning.planner import ClearingPlanner

F64 = npt.NDArray[np.float64]


def exit_angle_rad(direction: npt.ArrayLike, normal: npt.ArrayLike) -> float:
    """How far `direction` (3,) leaves the plane with unit `normal` (3,) [rad, 0 .. pi/2]."""
    d = np.asarray(direction, dtype=float).reshape(3)
    n = np.asarray(normal, dtype=float).reshape(3)
    length = float(np.linalg.norm(d))
    if not (np.isfinite(length) and length > 1e-12):
        raise InputError("clearability.exit_direction", d.tolist(), "a non-zero direction")
    return float(np.arcsin(min(1.0, abs(float(d @ n)) / length)))


def wire_clearability(scene: Scene, ends_m: npt.ArrayLike, exit_dirs: npt.ArrayLike,
                      wire_length_m: float, radius_m: float) -> Clearability:
    """The bound for a wire of `wire_length_m` and `radius_m` whose ends `ends_m` (2, 3) [m]
    leave their glands along `exit_dirs` (2, 3), in `scene` (which must hold a wire: any chain
    between the ends will do, the swept areas do not depend on it)."""
    ends = np.asarray(ends_m, dtype=float)
    dirs = np.asarray(exit_dirs, dtype=float)
    if ends.shape != (2, 3) or not np.all(np.isfinite(ends)):
        raise InputError("clearability.ends_m", ends.tolist(), "two finite (x, y, z) points [m]")
    if dirs.shape != (2, 3):
        raise InputError("clearability.exit_dirs", dirs.tolist(), "two (x, y, z) directions")
    planner = ClearingPlanner(scene, mission_params())
    swept = {"fixed": planner.swept}
    if planner.swept_rolled is not None:
        swept["rolled"] = planner.swept_rolled
    uv = planner.plane.to_2d(ends)
    normal = np.asarray(planner.plane.normal, dtype=float)
    angles = (exit_angle_rad(dirs[0], normal), exit_angle_rad(dirs[1], normal))
    return clearability(uv[0], uv[1], wire_length_m, radius_m, swept, exit_angles_rad=angles)


def estimate_clearability(scene: Scene, nodes_m: npt.ArrayLike, wire_length_m: float,
                          radius_m: float) -> Clearability:
    """The bound from what the robot sees: the estimate's end nodes, its end segments as the
    exit directions (a chord of the turn out of the gland: it leans less out of the plane than
    the gland does, so the pin loss is under-, never over-stated) and its length."""
    nodes = np.asarray(nodes_m, dtype=float)
    if nodes.ndim != 2 or nodes.shape[1] != 3 or len(nodes) < 3:
        raise InputError("clearability.nodes_m", nodes.shape, "an (N >= 3, 3) wire [m]")
    ends = np.stack([nodes[0], nodes[-1]])
    dirs = np.stack([nodes[1] - nodes[0], nodes[-2] - nodes[-1]])
    return wire_clearability(scene, ends, dirs, wire_length_m, radius_m)
