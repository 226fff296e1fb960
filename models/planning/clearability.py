"""clearability: can any move of the wire clear the target's path at all?

A wire of length L [m], fixed at both ends, clears the target's path only if its projection
onto the target plane runs from one end to the other around the swept area (target and
end-effector footprints, grown by the wire's radius). A projection is never longer than the
wire, so if the shortest such route (the geodesic around the grown area) is longer than L, no
strategy (any number of grasps, pushes or pulls) can clear the path: the configuration is
infeasible. The bound holds for the mission's clearance test, which judges the wire projected
along the plane normal (models.geometry.free_space.wire_clearance).

The geodesic is the shortest path in a visibility graph over the obstacle's vertices: exact for
a polygonal obstacle. The swept area (a union of rectangles) is grown by the wire's radius with
round corners (`growth="round"`, the exact Minkowski sum up to its polygon: chords of
`ROUND_QUAD_SEGS` per quarter circle, at most r (1 - cos(pi/16)) = 0.2 mm inside it for a 0.5 in
wire). `growth="mitre"` keeps the earlier, looser bound (mitred corners contain the round growth
and lengthen the route by up to 2.2 mm on the rig's configurations).

The gland pin: each end leaves its gland along the gland's axis, tilted out of the target plane
(51 deg on the rig), and the wire cannot turn into the plane tighter than its minimum bend radius
(`MIN_BEND_RADII` wire radii: the 0.125 bend-strain cap). Turning by theta at that radius R takes
R theta of wire and covers only R sin(theta) in the plane, so R (theta - sin theta) per end never
counts toward the projected route (`pin_loss`): 2.2 - 3.6 % of the rig's wires.

A single grasp makes the route two straight spans, end -> hand -> end, once the spans are taut
(`single_grasp_route`): where the geodesic wraps two corners of the area, one grasp needs more
of the wire than the geodesic does, and more still when the hand itself must keep out of the
area (`HAND_MARGIN_M`). That is the bound for a planner that moves one grasp node by position
within a taut limit (models.wire.reach): no such move clears a configuration whose single-grasp
route exceeds the limit times the wire's length.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, Polygon

from models.errors import InputError

FloatArray = NDArray[np.float64]
_EPS_M = 1e-9
# [m] the grasping hand's half-width in the target plane, kept out of the grown swept area on
# top of the wire's radius: the ViperX fingers reach 21 - 57 mm from the gripper's centre line
# and close to the wire's width, so about 30 mm of finger and pad stand beside a held wire
HAND_MARGIN_M = 0.03
_FAR_M = 100.0  # shadows are cast this far [m]; the rig's geometry spans under 2 m
# minimum bend radius in wire radii: four diameters, the cable rule the rig's damage limit uses
# (bend strain r / R = 0.125)
MIN_BEND_RADII = 8.0
ROUND_QUAD_SEGS = 8  # polygon segments per quarter circle of the round growth
GROWTHS = ("round", "mitre")


@dataclass(frozen=True)
class Clearability:
    wire_length_m: float
    straight_m: float  # end to end, projected onto the plane
    geodesic_m: float  # shortest projected route around the grown swept area
    footprint: str  # the swept area (of those given) with the shortest route
    # shortest end -> hand -> end route in two straight spans, the hand HAND_MARGIN_M outside
    # the grown area (`single_grasp_route`), over the footprints given; inf when none exists
    single_grasp_m: float = float("inf")
    pin_loss_m: float = 0.0  # wire at both ends that cannot lie in the plane (`pin_loss`)

    @property
    def length_needed(self) -> float:
        """(geodesic + pin loss) / wire length: above 1, no move of the wire can clear the
        path."""
        return (self.geodesic_m + self.pin_loss_m) / self.wire_length_m

    @property
    def single_grasp_needed(self) -> float:
        """(single-grasp route + pin loss) / wire length: above a taut limit, no single grasp
        moved within it clears the path."""
        return (self.single_grasp_m + self.pin_loss_m) / self.wire_length_m

    @property
    def clearable(self) -> bool:
        return self.geodesic_m + self.pin_loss_m <= self.wire_length_m


def pin_loss(exit_angle_rad: float, radius_m: float,
             min_bend_radii: float = MIN_BEND_RADII) -> float:
    """Wire [m] spent turning from `exit_angle_rad` out of the plane into it at the minimum
    bend radius (min_bend_radii x radius_m) beyond what that turn covers in the plane:
    R (theta - sin theta). 0 for an end that leaves in the plane."""
    theta = abs(float(exit_angle_rad))
    if not (math.isfinite(theta) and theta <= math.pi / 2 + 1e-9):
        raise InputError("clearability.exit_angle_rad", exit_angle_rad,
                         "an angle out of the plane in [-pi/2, pi/2] [rad]")
    if not (math.isfinite(radius_m) and radius_m >= 0):
        raise InputError("clearability.radius_m", radius_m, "a radius >= 0 [m]")
    bend_m = min_bend_radii * radius_m
    return bend_m * (theta - math.sin(theta))


def _visible(a: FloatArray, b: FloatArray, inner: Polygon) -> bool:
    seg = LineString([a, b])
    return bool(seg.length < _EPS_M or not seg.intersects(inner))


def geodesic_around(a_uv: Sequence[float] | FloatArray, b_uv: Sequence[float] | FloatArray,
                    obstacle: Polygon) -> float:
    """Length [m] of the shortest planar path from a to b that does not enter the obstacle's
    interior (it may run along its edges). inf if a or b lies inside the obstacle."""
    a = np.asarray(a_uv, dtype=float)
    b = np.asarray(b_uv, dtype=float)
    if a.shape != (2,) or b.shape != (2,) or not (np.all(np.isfinite(a))
                                                  and np.all(np.isfinite(b))):
        raise InputError("geodesic_around.ends", (a_uv, b_uv), "two finite (u, v) points")
    if obstacle.is_empty:
        return float(np.linalg.norm(b - a))
    inner = obstacle.buffer(-1e-7, join_style="mitre")
    if any(shapely.contains_xy(inner, *p) for p in (a, b)):
        return float("inf")
    rings = [obstacle] if isinstance(obstacle, Polygon) else list(getattr(obstacle, "geoms", []))
    verts = [np.asarray(r.exterior.coords, dtype=float)[:-1] for r in rings]
    nodes = [a, b, *np.concatenate(verts)]
    n = len(nodes)
    dist = np.full(n, np.inf)
    dist[0] = 0.0
    heap: list[tuple[float, int]] = [(0.0, 0)]
    done = np.zeros(n, dtype=bool)
    while heap:
        d, i = heapq.heappop(heap)
        if done[i]:
            continue
        done[i] = True
        if i == 1:
            return float(d)
        for j in range(n):
            if done[j] or not _visible(nodes[i], nodes[j], inner):
                continue
            nd = d + float(np.linalg.norm(nodes[j] - nodes[i]))
            if nd < dist[j]:
                dist[j] = nd
                heapq.heappush(heap, (nd, j))
    return float("inf")


def _shadow(eye: FloatArray, obstacle: Polygon) -> shapely.Geometry:
    """Points g whose segment from `eye` enters the obstacle: the obstacle and, for each edge,
    the quadrilateral between the edge and its projection away from the eye."""
    quads = [obstacle]
    rings = [obstacle] if isinstance(obstacle, Polygon) else list(getattr(obstacle, "geoms", []))
    for ring in rings:
        pts = np.asarray(ring.exterior.coords, dtype=float)
        for p, q in zip(pts[:-1], pts[1:], strict=True):
            dp, dq = p - eye, q - eye
            if np.linalg.norm(dp) < _EPS_M or np.linalg.norm(dq) < _EPS_M:
                continue
            quad = Polygon([p, q, q + _FAR_M * dq / np.linalg.norm(dq),
                            p + _FAR_M * dp / np.linalg.norm(dp)])
            if quad.is_valid and quad.area > 0:
                quads.append(quad)
    return shapely.union_all(quads)


def _min_on_segment(p: FloatArray, q: FloatArray, a: FloatArray, b: FloatArray) -> float:
    """min over g on [p, q] of |a - g| + |g - b| (convex along the segment: golden section)."""
    def f(t: float) -> float:
        g = p + t * (q - p)
        return float(np.linalg.norm(a - g) + np.linalg.norm(g - b))
    lo, hi, r = 0.0, 1.0, (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(60):
        m1, m2 = hi - r * (hi - lo), lo + r * (hi - lo)
        if f(m1) <= f(m2):
            hi = m2
        else:
            lo = m1
    return min(f(0.0), f(1.0), f((lo + hi) / 2.0))


def single_grasp_route(a_uv: Sequence[float] | FloatArray, b_uv: Sequence[float] | FloatArray,
                       obstacle: Polygon, keepout: Polygon | None = None) -> float:
    """Length [m] of the shortest route a -> g -> b of two straight segments that do not enter
    `obstacle`, with g outside `keepout` (default: the obstacle). inf if none exists.

    The length is convex in g, so when the straight line a -> b is blocked the best g lies on
    the boundary of the feasible region (the plane minus the keepout and both ends' shadows):
    each boundary edge is searched exactly for its minimum."""
    a = np.asarray(a_uv, dtype=float)
    b = np.asarray(b_uv, dtype=float)
    if a.shape != (2,) or b.shape != (2,) or not (np.all(np.isfinite(a))
                                                  and np.all(np.isfinite(b))):
        raise InputError("single_grasp_route.ends", (a_uv, b_uv), "two finite (u, v) points")
    inner = obstacle.buffer(-1e-7, join_style="mitre")
    if obstacle.is_empty or _visible(a, b, inner):
        return float(np.linalg.norm(b - a))
    if any(shapely.contains_xy(inner, *p) for p in (a, b)):
        return float("inf")
    banned = shapely.union_all([obstacle if keepout is None else keepout,
                                _shadow(a, inner), _shadow(b, inner)])
    span = float(np.linalg.norm(b - a)) + 4.0 * math.sqrt(obstacle.envelope.area) + 1.0
    c = (a + b) / 2.0
    feasible = Polygon([c + span * np.array(v) for v in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
                       ).difference(banned)
    best = float("inf")
    parts = [feasible] if isinstance(feasible, Polygon) else list(getattr(feasible, "geoms", []))
    for part in parts:
        if not isinstance(part, Polygon) or part.is_empty:
            continue
        for ring in [part.exterior, *part.interiors]:
            pts = np.asarray(ring.coords, dtype=float)
            for p, q in zip(pts[:-1], pts[1:], strict=True):
                best = min(best, _min_on_segment(p, q, a, b))
    return best


def clearability(end_a_uv: Sequence[float], end_b_uv: Sequence[float], wire_length_m: float,
                 radius_m: float, swept: dict[str, Polygon],
                 hand_margin_m: float = HAND_MARGIN_M, *,
                 exit_angles_rad: tuple[float, float] = (0.0, 0.0),
                 growth: str = "round") -> Clearability:
    """The bound for a wire with ends at end_a/end_b (projected onto the target plane, [m]),
    against each swept area in `swept` (e.g. fixed and rolled gripper): the best one counts,
    since the mission may use either. `exit_angles_rad`: how far each end leaves its gland out
    of the plane (the gland pin, `pin_loss`)."""
    if not (np.isfinite(wire_length_m) and wire_length_m > 0):
        raise InputError("clearability.wire_length_m", wire_length_m, "a length > 0 [m]")
    if not (np.isfinite(radius_m) and radius_m >= 0):
        raise InputError("clearability.radius_m", radius_m, "a radius >= 0 [m]")
    if not (np.isfinite(hand_margin_m) and hand_margin_m >= 0):
        raise InputError("clearability.hand_margin_m", hand_margin_m, "a margin >= 0 [m]")
    if not swept:
        raise InputError("clearability.swept", swept, "at least one named swept polygon")
    if growth not in GROWTHS:
        raise InputError("clearability.growth", growth, " | ".join(GROWTHS))
    a = np.asarray(end_a_uv, dtype=float)
    b = np.asarray(end_b_uv, dtype=float)
    grown = {name: poly.buffer(radius_m, quad_segs=ROUND_QUAD_SEGS, join_style=growth)
             for name, poly in swept.items()}
    best = min(((geodesic_around(a, b, g), name) for name, g in grown.items()),
               key=lambda t: t[0])
    single = min(single_grasp_route(a, b, g, g.buffer(hand_margin_m, quad_segs=ROUND_QUAD_SEGS,
                                                      join_style=growth))
                 for g in grown.values())
    loss = sum(pin_loss(t, radius_m) for t in exit_angles_rad)
    return Clearability(float(wire_length_m), float(np.linalg.norm(b - a)), best[0], best[1],
                        single, loss)
