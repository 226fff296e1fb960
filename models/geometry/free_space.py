"""The target plane and the free-space test (thesis 3.4.3 eqs 35-36, 3.4.5, errata 13).

Everything is evaluated on the target plane: the plane through the target origin normal to the
grasp axis n (world). Points are projected with eq 36, `proj = p - ((p - P_target) . n) n`, and
expressed in a right-handed in-plane basis (u, v, n): v is the target's local z projected on the
plane (up for a target standing on a vertical panel), u = v x n. Seen from the robots (n points
at them), u is to the right and v up, so a picture in (u, v) is what the robots see.

Per candidate wire (all K at once, shapely 2 vectorised):
- free-space polygon: end A, grasp point, end B, grasp point mirrored across line AB (errata 13);
- contained: area(free & target) == area(target) and the same for the end-effector polygon,
  within a relative tolerance (the thesis's area test);
- polygon margin: distance from the swept area (target | end effector) to the free-space
  boundary when contained, else minus the farthest swept vertex outside the polygon;
- wire clearance (beyond the thesis): distance from the projected wire polyline to the swept
  area, minus the wire radius; negative (minus the depth) when the wire crosses it. The
  free-space polygon alone can hold a sagging stretch of wire through the target; this catches it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Polygon

from models.geometry.scene import EndEffector, Target

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
AREA_REL_TOL = 1e-6
GRID_M = 1e-9  # overlay precision [m]: far below any length the planner resolves


@dataclass(frozen=True)
class TargetPlane:
    origin_m: FloatArray  # (3,) P_target
    normal: FloatArray  # (3,) n, unit: the grasp axis in the world
    u: FloatArray  # (3,) in-plane, right as seen from the robots
    v: FloatArray  # (3,) in-plane, up

    def project(self, points_m: FloatArray) -> FloatArray:
        """Eq 35-36 for (..., 3) points: the 3D projection onto the plane."""
        r = points_m - self.origin_m  # eq 35
        return points_m - (r @ self.normal)[..., None] * self.normal  # eq 36

    def to_2d(self, points_m: FloatArray) -> FloatArray:
        """(..., 3) world points -> (..., 2) plane coordinates (u, v) [m], origin at P_target."""
        r = points_m - self.origin_m
        return np.stack([r @ self.u, r @ self.v], axis=-1)

    def from_2d(self, uv_m: FloatArray) -> FloatArray:
        return self.origin_m + uv_m[..., :1] * self.u + uv_m[..., 1:2] * self.v


def target_plane(target: Target) -> TargetPlane:
    n = target.grasp_axis_world
    R = target.R_world_target
    v = R[:, 2] - (R[:, 2] @ n) * n
    if np.linalg.norm(v) < 1e-6:  # grasp axis along the target's local z: use local y
        v = R[:, 1] - (R[:, 1] @ n) * n
    v = np.asarray(v / np.linalg.norm(v), dtype=np.float64)
    u = np.asarray(np.cross(v, n), dtype=np.float64)
    return TargetPlane(np.array(target.position_m, dtype=float), n, u, v)


def target_polygon(target: Target, plane: TargetPlane) -> Polygon:
    """The target box's silhouette along the grasp axis: hull of its 8 projected corners."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    corners = target.position_m + (signs * target.size_m / 2) @ target.R_world_target.T
    hull = shapely.convex_hull(shapely.multipoints(plane.to_2d(corners)))
    if not isinstance(hull, Polygon):  # cannot happen for positive sizes; keep mypy honest
        raise ValueError("degenerate target silhouette")
    return hull


def end_effector_polygon(ee: EndEffector, plane: TargetPlane) -> Polygon:
    """The gripper's footprint on the target plane, centred on the target origin."""
    w, h = ee.width_m / 2, ee.height_m / 2
    return Polygon([(-w, -h), (w, -h), (w, h), (-w, h)])


def mirror_across_lines(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Mirror (K, 2) points p across the lines through a and b (K, 2). Where a == b the line is
    undefined and p is returned (the polygon then has no area and contains nothing)."""
    d = b - a
    dd = np.einsum("ki,ki->k", d, d)
    safe = np.where(dd > 1e-18, dd, 1.0)
    t = np.einsum("ki,ki->k", p - a, d) / safe
    foot = a + t[:, None] * d
    return np.where((dd > 1e-18)[:, None], 2 * foot - p, p)


def free_space_polygons(end_a: FloatArray, grasp: FloatArray, end_b: FloatArray) -> NDArray:
    """(K,) shapely polygons: end A, grasp, end B, mirrored grasp (errata 13)."""
    mirrored = mirror_across_lines(grasp, end_a, end_b)
    rings = np.stack([end_a, grasp, end_b, mirrored], axis=1)  # (K, 4, 2)
    return shapely.polygons(rings)


@dataclass(frozen=True)
class PathCheck:
    contained: BoolArray  # (K,) thesis area test: free space holds target and end effector
    polygon_margin_m: FloatArray  # (K,)
    wire_clearance_m: FloatArray  # (K,)

    @property
    def margin_m(self) -> FloatArray:
        return np.minimum(self.polygon_margin_m, self.wire_clearance_m)


def contains_by_area(free: NDArray, part: Polygon) -> BoolArray:
    """The thesis's test: area(free & part) equals area(part), to AREA_REL_TOL."""
    # GEOS overlay on raw doubles can fail to node nearly-touching edges (TopologyException,
    # found by hypothesis with subnormal coordinates); on a 1 nm grid it cannot. Snapping a
    # degenerate polygon (zero area, a coordinate near 1e-308) divides by zero inside GEOS: it
    # snaps to an empty polygon of area 0, which is the right answer, so the warning is noise.
    with np.errstate(divide="ignore", invalid="ignore"):
        inter = shapely.area(shapely.intersection(shapely.set_precision(free, GRID_M),
                                                  shapely.set_precision(part, GRID_M)))
    return np.asarray(inter >= part.area * (1 - AREA_REL_TOL), dtype=bool)


def wire_clearance(wires_uv: FloatArray, radius_m: float, swept: Polygon) -> FloatArray:
    """(K,) distance from each projected wire polyline (K, N, 2) to the swept area minus the
    radius; where the wire enters the area, minus (deepest node depth + radius)."""
    lines = shapely.linestrings(wires_uv)
    dist = shapely.distance(lines, swept)
    out = np.asarray(dist, dtype=float) - radius_m
    hit = dist <= 0
    if np.any(hit):
        k_hit = np.flatnonzero(hit)
        pts = wires_uv[k_hit]
        inside = shapely.contains_xy(swept, pts[..., 0], pts[..., 1])
        depth = shapely.distance(shapely.points(pts), swept.boundary) * inside
        out[k_hit] = -np.max(depth, axis=1) - radius_m
    return out


def check_paths(free: NDArray, wires_uv: FloatArray, radius_m: float, target_poly: Polygon,
                ee_poly: Polygon) -> PathCheck:
    """Vectorised verdict ingredients for K candidates (see the module docstring)."""
    swept = swept_area(target_poly, ee_poly)
    contained = contains_by_area(free, target_poly) & contains_by_area(free, ee_poly)
    inner = np.asarray(shapely.distance(shapely.boundary(free), swept), dtype=float)
    vertices = shapely.points(np.asarray(swept.exterior.coords)[:-1])
    outside = np.asarray(shapely.distance(free[:, None], vertices[None, :]), dtype=float)
    poly_margin = np.where(contained, inner, -np.max(outside, axis=1))
    return PathCheck(contained, poly_margin, wire_clearance(wires_uv, radius_m, swept))


def swept_area(target_poly: Polygon, ee_poly: Polygon) -> Polygon:
    out = shapely.union(target_poly, ee_poly)
    if not isinstance(out, Polygon):
        raise ValueError("target and end-effector polygons do not overlap")
    return out
