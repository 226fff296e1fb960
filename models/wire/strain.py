"""How hard a wire move bends the wire where it leaves its fixtures (a strain budget for moves).

The wire's ends are clamped in cable glands and the gripper clamps it too, so each span between
a gland and the grasp point behaves like a clamped-guided beam: moving the grasp point by
delta across the span's chord (length l) bends it most at the gland mouth and at the fingers,
with surface strain

    eps = 6 r delta / l^2           (small-deflection clamped-guided beam, r the wire radius)

The rig measured this at the gland mouths: moves swinging a 0.13 m span by 60 degrees bent a
0.25 in wire to eps = 0.145 (formula: 0.12), and a 0.5 in wire, 0.12 m span, to 0.150 (formula:
0.23; the wire is not fully clamped in the fingers, so the formula over-predicts large swings).
`strain_limited` scales a move down until the formula's strain on both spans is within a budget.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.errors import InputError

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class SpanStrain:
    strain: float  # the larger of the two spans' predicted surface strains [-]
    span_m: tuple[float, float]  # chord lengths end A -> grasp, grasp -> end B [m]
    across_m: tuple[float, float]  # the move's component across each chord [m]


def move_strain(nodes: npt.ArrayLike, grasp_index: int, move_m: npt.ArrayLike,
                radius_m: float) -> SpanStrain:
    """The clamped-guided beam strain of moving node `grasp_index` of `nodes` (N, 3) by
    `move_m` (3,) with both end nodes fixed."""
    pts = np.asarray(nodes, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 3:
        raise InputError("nodes", pts.shape, "an (N >= 3, 3) array of wire nodes [m]")
    i = int(grasp_index)
    if not 0 < i < len(pts) - 1:
        raise InputError("grasp_index", grasp_index, f"an interior node, 1 .. {len(pts) - 2}")
    if not (np.isfinite(radius_m) and radius_m > 0.0):
        raise InputError("radius_m", radius_m, "a finite wire radius > 0 m")
    move = np.asarray(move_m, dtype=float).reshape(3)
    spans, across, worst = [], [], 0.0
    for end in (pts[0], pts[-1]):
        chord = pts[i] - end
        length = float(np.linalg.norm(chord))
        if length < 1e-9:
            raise InputError("grasp_index", grasp_index, "a node away from the wire's ends")
        u = chord / length
        d = float(np.linalg.norm(move - (move @ u) * u))
        spans.append(length)
        across.append(d)
        worst = max(worst, 6.0 * radius_m * d / length**2)
    return SpanStrain(worst, (spans[0], spans[1]), (across[0], across[1]))


def strain_limited(nodes: npt.ArrayLike, grasp_index: int, move_m: npt.ArrayLike,
                   radius_m: float, max_strain: float) -> Array:
    """`move_m` scaled down (never up) so that `move_strain` is at most `max_strain`. The
    strain is linear in the move's length, so the scale is exact."""
    if not (np.isfinite(max_strain) and max_strain > 0.0):
        raise InputError("max_strain", max_strain, "a finite strain budget > 0")
    move = np.asarray(move_m, dtype=float).reshape(3)
    s = move_strain(nodes, grasp_index, move, radius_m).strain
    if s <= max_strain:
        return move.copy()
    return np.asarray(move * (max_strain / s), dtype=float)
