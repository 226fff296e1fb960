"""wire_reach: where the hand holding the wire can take the grasp node, and what the wire does.

- `taut_limited`: an inextensible wire with fixed ends lets the grasp node go only where both
  straight spans (end to grasp) stay within a fraction of the wire's length on that side.
- `longest_move`: the farthest the grasp node goes along a direction within those limits (at
  most `max_move_m`, within the bending budget of models.wire.strain).
- `tent_prediction`: the moved wire as the perceived one displaced by a tent profile (the
  move at the grasp node, falling linearly along the wire to 0 at the fixed ends. Its mean node
  error against the wire seen after a move is about 11 mm, and it errs toward less clearance
  than seen (`python -m executive.evaluation.moves` measures it; docs/decisions.md, "Tent
  prediction").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.wire.strain import strain_limited

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ReachLimits:
    max_move_m: float = 0.15  # the grasp node moves at most this far [m]
    taut_fraction: float = 0.92  # each span (end to grasp) stays within this of its length
    strain_budget: float = 0.16  # models.wire.strain.move_strain of the move, at most
    # the grasp node may move toward the panel, but not nearer than this in front of the
    # target's centre along its grasp axis [m]: the glands' tips stand 35 mm in front of it,
    # and the perceived wires bow 35 - 115 mm out of the panel; only pulled back in can their
    # length go sideways (docs/decisions.md, "Reach depth floors", has the offline count)
    depth_floor_m: float = 0.035
    # ... and not nearer than this where the node ends within near_radius_m of the target's
    # axis: the 2 in cube's face is 25.4 mm in front of its centre, which leaves 35 mm for the
    # fingertips reaching past the wire (the arm's collision check still judges them)
    depth_floor_near_m: float = 0.06
    near_radius_m: float = 0.08
    # a tent-predicted wire counts as clear down to this far into the target's path [m]: on 68
    # executed moves the tent prediction's clearance was 4.2 mm (median) less than seen; of the
    # 7 it put 0 - 10 mm into the path, 4 were seen clear (MissionParams.executed_clearance_m
    # is the same -5 mm for every candidate's move as made; PathClear judges the wire seen
    # after the move before any arm reaches in)
    min_clearance_m: float = -0.005

    def __post_init__(self) -> None:
        if not (np.isfinite(self.max_move_m) and self.max_move_m > 0):
            raise InputError("reach.max_move_m", self.max_move_m, "a length > 0 [m]")
        if not (np.isfinite(self.taut_fraction) and 0 < self.taut_fraction <= 1):
            raise InputError("reach.taut_fraction", self.taut_fraction, "a fraction in (0, 1]")
        if not (np.isfinite(self.strain_budget) and self.strain_budget > 0):
            raise InputError("reach.strain_budget", self.strain_budget, "a strain > 0")
        for name in ("depth_floor_m", "depth_floor_near_m", "near_radius_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise InputError(f"reach.{name}", value, "a distance >= 0 [m]")
        if not (np.isfinite(self.min_clearance_m) and self.min_clearance_m <= 0):
            raise InputError("reach.min_clearance_m", self.min_clearance_m,
                             "a clearance <= 0 [m] (an allowance into the path)")


def _span_balls(pts: Array, i: int, taut_fraction: float) -> list[tuple[Array, float]]:
    """(end, radius) of the two balls the grasp node must stay in (a span already straighter
    than the fraction may not lengthen)."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    g = pts[i]
    return [(end, max(taut_fraction * float(length), float(np.linalg.norm(g - end))))
            for end, length in ((pts[0], seg[:i].sum()), (pts[-1], seg[i:].sum()))]


def taut_limited(nodes: np.ndarray, grasp_index: int, move: np.ndarray,
                 taut_fraction: float) -> np.ndarray:
    """`move` made feasible for an inextensible wire: with its ends fixed, the grasp point can
    only go where both straight spans (end to grasp) stay within `taut_fraction` of the
    estimated wire length on that side (a span already straighter than that may not lengthen).
    The planner's spring model stretches (ks = 260 N/m) and the real wire does not, so its
    predicted rest can ask for more than the wire has: the move goes to the feasible point
    nearest it (the exact projection onto the intersection of the two balls)."""
    pts = np.asarray(nodes, dtype=float)
    i = int(grasp_index)
    g = pts[i]
    balls = _span_balls(pts, i, taut_fraction)
    x = g + np.asarray(move, dtype=float)
    return np.asarray(nearest_in_two_balls(x, *balls[0], *balls[1]) - g, dtype=float)


def _in(x: np.ndarray, center: np.ndarray, radius: float) -> bool:
    return float(np.linalg.norm(x - center)) <= radius * (1 + 1e-12) + 1e-12


def nearest_in_two_balls(x: np.ndarray, c1: np.ndarray, r1: float, c2: np.ndarray,
                         r2: float) -> np.ndarray:
    """The point of the intersection of two (intersecting) balls nearest to x, exactly: x, or
    its projection onto one sphere when that lies in the other ball, or the nearest point of
    the circle where the two spheres meet."""
    if _in(x, c1, r1) and _in(x, c2, r2):
        return x
    for (ca, ra), (cb, rb) in (((c1, r1), (c2, r2)), ((c2, r2), (c1, r1))):
        r = x - ca
        n = float(np.linalg.norm(r))
        p = ca + r * (ra / n) if n > 1e-15 else ca
        if not _in(x, ca, ra) and _in(p, cb, rb):
            return np.asarray(p, dtype=float)
    axis = c2 - c1
    d = float(np.linalg.norm(axis))
    u = axis / d
    a = (d * d + r1 * r1 - r2 * r2) / (2 * d)
    h = float(np.sqrt(max(r1 * r1 - a * a, 0.0)))
    m = c1 + a * u
    v = (x - m) - float((x - m) @ u) * u
    nv = float(np.linalg.norm(v))
    if nv < 1e-15:  # x on the axis: every point of the circle is as near; take one
        v = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
        nv = float(np.linalg.norm(v))
    return np.asarray(m + h * v / nv, dtype=float)


def longest_move(nodes: npt.ArrayLike, grasp_index: int, direction: npt.ArrayLike,
                 limits: ReachLimits, radius_m: float, origin_m: npt.ArrayLike,
                 out_axis: npt.ArrayLike) -> Array:
    """The longest move of node `grasp_index` along the unit `direction` that keeps both spans
    within the taut fraction (exact: the ray leaves the first of the two balls it started in),
    at most limits.max_move_m, and no deeper toward the panel than limits.depth_floor_m in
    front of `origin_m` (the target's centre) along the unit `out_axis` (out of the panel;
    a node already nearer may not go deeper), or depth_floor_near_m where the node would end
    within near_radius_m of the target's axis, then scaled into the bending budget
    (strain_limited)."""
    pts = np.asarray(nodes, dtype=float)
    i = int(grasp_index)
    d = np.asarray(direction, dtype=float).reshape(3)
    norm = float(np.linalg.norm(d))
    if not np.isfinite(norm) or norm < 1e-12:
        raise InputError("direction", direction, "a finite nonzero 3-vector")
    d = d / norm
    g = pts[i]
    t_max = float(limits.max_move_m)
    for end, radius in _span_balls(pts, i, limits.taut_fraction):
        r = g - end  # |r + t d| = radius: t = -b + sqrt(b^2 - c), b = r.d, c = |r|^2 - R^2 <= 0
        b = float(r @ d)
        c = float(r @ r) - radius * radius
        t_max = min(t_max, max(-b + float(np.sqrt(max(b * b - c, 0.0))), 0.0))
    n = np.asarray(out_axis, dtype=float).reshape(3)
    origin = np.asarray(origin_m, dtype=float).reshape(3)
    toward = -float(d @ n)
    if toward > 1e-12:
        depth = float((g - origin) @ n)
        t_far = min(t_max, max(depth - limits.depth_floor_m, 0.0) / toward)
        end = g + d * t_far - origin
        lateral = float(np.linalg.norm(end - (end @ n) * n))
        floor = limits.depth_floor_m if lateral >= limits.near_radius_m else \
            limits.depth_floor_near_m
        t_max = min(t_max, max(depth - floor, 0.0) / toward)
    return strain_limited(pts, i, d * t_max, radius_m, limits.strain_budget)


def tent_prediction(nodes: npt.ArrayLike, grasp_index: int, move_m: npt.ArrayLike) -> Array:
    """(N, 3) the wire after node `grasp_index` moves by `move_m`: each node displaced by the
    move times its tent weight (1 at the grasp node, linear to 0 at the fixed ends)."""
    pts = np.asarray(nodes, dtype=float)
    n, i = len(pts), int(grasp_index)
    if not 0 < i < n - 1:
        raise InputError("grasp_index", grasp_index, f"an interior node, 1 .. {n - 2}")
    j = np.arange(n, dtype=float)
    tent = np.where(j <= i, j / i, (n - 1 - j) / (n - 1 - i))
    return np.asarray(pts + tent[:, None] * np.asarray(move_m, dtype=float).reshape(1, 3),
                      dtype=float)
