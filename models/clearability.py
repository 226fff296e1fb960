"""clearability: can any move of the wire clear the target's path at all?

A wire of length L [m], fixed at both ends, clears the target's path only if its projection
onto the target plane runs from one end to the other around the swept area (target and
end-effector footprints, grown by the wire's radius). A projection is never longer than the
wire, so if the shortest such route (the geodesic around the grown area) is longer than L, no
strategy (any number of grasps, pushes or pulls) can clear the path: the configuration is
infeasible. The bound holds for the mission's clearance test, which judges the wire projected
along the plane normal (models.free_space.wire_clearance).

The geodesic is the shortest path in a visibility graph over the obstacle's vertices: exact for
a polygonal obstacle (the swept area is a union of rectangles; it is grown with mitred corners,
which contains the round-cornered growth, so the route found is never too short).
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, Polygon

from models.errors import InputError

FloatArray = NDArray[np.float64]
_EPS_M = 1e-9


@dataclass(frozen=True)
class Clearability:
    wire_length_m: float
    straight_m: float  # end to end, projected onto the plane
    geodesic_m: float  # shortest projected route around the grown swept area
    footprint: str  # the swept area (of those given) with the shortest route

    @property
    def length_needed(self) -> float:
        """geodesic / wire length: above 1, no move of the wire can clear the path."""
        return self.geodesic_m / self.wire_length_m

    @property
    def clearable(self) -> bool:
        return self.geodesic_m <= self.wire_length_m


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


def clearability(end_a_uv: Sequence[float], end_b_uv: Sequence[float], wire_length_m: float,
                 radius_m: float, swept: dict[str, Polygon]) -> Clearability:
    """The bound for a wire with ends at end_a/end_b (projected onto the target plane, [m]),
    against each swept area in `swept` (e.g. fixed and rolled gripper): the best one counts,
    since the mission may use either."""
    if not (np.isfinite(wire_length_m) and wire_length_m > 0):
        raise InputError("clearability.wire_length_m", wire_length_m, "a length > 0 [m]")
    if not (np.isfinite(radius_m) and radius_m >= 0):
        raise InputError("clearability.radius_m", radius_m, "a radius >= 0 [m]")
    if not swept:
        raise InputError("clearability.swept", swept, "at least one named swept polygon")
    a = np.asarray(end_a_uv, dtype=float)
    b = np.asarray(end_b_uv, dtype=float)
    best = min(((geodesic_around(a, b, poly.buffer(radius_m, join_style="mitre")), name)
                for name, poly in swept.items()), key=lambda t: t[0])
    return Clearability(float(wire_length_m), float(np.linalg.norm(b - a)), best[0], best[1])
