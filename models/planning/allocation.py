"""Task allocation between the two arms (thesis 3.4.6, errata 16).

The wire is moved from its grasp point along the push vector for a given distance; the end of
that trajectory is compared with the target's position along the world y axis. The robots face
+x, so "right" is toward -y (errata 16). If the end lies to the right of the target, the right arm
moves the wire and the left arm grasps the target; if it lies to the left, the other way round.
Each arm then works on its own side of the target, so the arms never cross.

Ties (the end within `tie_tolerance_m` of the target's y) are not covered by the thesis: the
grasp point's side decides, then the push vector's y component, then the right arm takes the wire
(a fixed, documented default so the allocation stays deterministic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.robot.arm_side import Side, other_side

TIE_TOLERANCE_M = 1e-3  # [m] |y_end - y_target| below this counts as "level with the target"


@dataclass(frozen=True)
class Allocation:
    wire_arm: Side
    target_arm: Side
    reason: str
    trajectory_end: npt.NDArray[np.float64]  # (3,) world [m], where the wire's grasp point ends
    lateral_offset_m: float  # y_end - y_target [m]; < 0 means right of the target


def _vec3(field: str, value: object) -> npt.NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError(field, value, "a finite 3-vector in metres (world frame)")
    return arr


def allocate(
    grasp_point: npt.ArrayLike,
    push_vector: npt.ArrayLike,
    move_distance_m: float,
    target_position: npt.ArrayLike,
    tie_tolerance_m: float = TIE_TOLERANCE_M,
) -> Allocation:
    """Which arm moves the wire and which grasps the target (thesis 3.4.6).

    `push_vector` is normalised here; `move_distance_m` is how far the grasp point travels.
    """
    p = _vec3("grasp_point", grasp_point)
    v = _vec3("push_vector", push_vector)
    tgt = _vec3("target_position", target_position)
    norm = float(np.linalg.norm(v))
    if norm < 1e-9:
        raise InputError("push_vector", push_vector, "a non-zero direction")
    if not np.isfinite(move_distance_m) or move_distance_m < 0.0:
        raise InputError("move_distance_m", move_distance_m, "a finite distance >= 0 m")
    if not np.isfinite(tie_tolerance_m) or tie_tolerance_m < 0.0:
        raise InputError("tie_tolerance_m", tie_tolerance_m, "a finite tolerance >= 0 m")
    v = v / norm
    end = p + move_distance_m * v
    dy = float(end[1] - tgt[1])
    wire_arm: Side
    if dy < -tie_tolerance_m:
        wire_arm, why = "right", f"trajectory end {-dy * 1e3:.1f} mm right of the target (-y)"
    elif dy > tie_tolerance_m:
        wire_arm, why = "left", f"trajectory end {dy * 1e3:.1f} mm left of the target (+y)"
    elif abs(p[1] - tgt[1]) > tie_tolerance_m:
        wire_arm = "right" if p[1] < tgt[1] else "left"
        why = f"trajectory end level with the target; grasp point on the {wire_arm}"
    elif abs(v[1]) > 1e-9:
        wire_arm = "right" if v[1] < 0.0 else "left"
        why = f"end and grasp point level with the target; push points {wire_arm}"
    else:
        wire_arm, why = "right", "end, grasp point and push level with the target; default right"
    return Allocation(wire_arm, other_side(wire_arm), why, end, dy)
