"""The literal thesis pipeline, kept as the reference the batched planner is measured against.

It follows the thesis step by step with Python loops: eq 35-36 node by node, Algorithm 2
(`simulate_thesis`: one candidate after another, node by node), one wire collision group built per
candidate and collided with the environment (3.4.5), and one shapely polygon per candidate.
It applies the same verdict rules as `models.planning.planner` (so the two can be compared
answer for answer) and is deliberately not optimised: `bench/planner.py` reports the speed-up
measured against it in the same run.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import fcl
import numpy as np
from numpy.typing import NDArray
from shapely.geometry import LineString, Point, Polygon

from models.errors import InputError
from models.geometry.collision import CollisionGroup, environment_from_scene
from models.geometry.free_space import (
    AREA_REL_TOL,
    end_effector_polygon,
    swept_area,
    target_plane,
    target_polygon,
)
from models.geometry.scene import Scene
from models.planning.planner import (
    Candidate,
    PlannerParams,
    PlanResult,
    push_vectors,
    rank,
    verdict_of,
)
from models.wire import dynamics as wire_dynamics

FloatArray = NDArray[np.float64]
Simulate = Callable[..., wire_dynamics.SimResult]


def _project_2d(p: FloatArray, origin: FloatArray, n: FloatArray, u: FloatArray,
                v: FloatArray) -> tuple[float, float]:
    r = p - origin  # eq 35
    proj = p - float(r @ n) * n  # eq 36
    d = proj - origin
    return float(d @ u), float(d @ v)


def _clearance(proj: list[tuple[float, float]], swept: Polygon, radius_m: float) -> float:
    """The wire polyline's distance to the swept area minus the radius; minus the deepest node's
    depth (plus the radius) when it crosses."""
    gap = float(LineString(proj).distance(swept))
    if gap > 0:
        return gap - radius_m
    depth = max((swept.boundary.distance(Point(q)) if swept.contains(Point(q)) else 0.0)
                for q in proj)
    return -float(depth) - radius_m


def plan_reference(scene: Scene, params: PlannerParams | None = None,
                   simulate: Simulate | None = None) -> PlanResult:
    p = params or PlannerParams()
    if scene.wire is None:
        raise InputError("wire", None, "a wire with nodes and radius (required for planning)")
    sim_fn: Simulate = simulate or wire_dynamics.simulate_thesis  # type: ignore[assignment]
    t0 = time.perf_counter()
    wire = scene.wire
    nodes = np.asarray(wire.nodes_m, dtype=float)
    plane = target_plane(scene.target)
    o, n, u, v = plane.origin_m, plane.normal, plane.u, plane.v
    target_poly = target_polygon(scene.target, plane)
    ee_poly = end_effector_polygon(scene.end_effector, plane)
    swept = swept_area(target_poly, ee_poly)

    seen = [_project_2d(nodes[i], o, n, u, v) for i in range(len(nodes))]
    current = _clearance(seen, swept, wire.radius_m)
    if current > 0:
        timing = {"total": (time.perf_counter() - t0) * 1e3}
        return PlanResult(None, (), True, current, timing, plane,
                          np.asarray(target_poly.exterior.coords)[:-1],
                          np.asarray(ee_poly.exterior.coords)[:-1], p)

    # grasp nodes: closest projections, interior only, two indices apart
    dist = [(float(np.hypot(*seen[i])), i) for i in range(1, len(nodes) - 1)]
    dist.sort()
    grasp: list[int] = []
    for _d, i in dist:
        if all(abs(i - c) >= 2 for c in grasp):
            grasp.append(i)
        if len(grasp) == p.grasp_nodes:
            break
    vectors = push_vectors(nodes, np.array(grasp, dtype=np.intp), p.directions, -n)
    grasp_k = np.repeat(np.array(grasp, dtype=np.intp), p.directions)
    vec_k = vectors.reshape(-1, 3)
    sim = sim_fn(nodes, grasp_k, p.force_N * vec_k, p.wire)

    env = environment_from_scene(scene)
    env_manager = env.manager()
    candidates: list[Candidate] = []
    for k in range(len(grasp_k)):
        final = sim.positions[k]
        # collision: one wire group per candidate (the thesis's second group)
        group = CollisionGroup()
        for i in range(1, len(final) - 1):
            group.make_sphere(f"node{i}", final[i], wire.radius_m + p.contact_tolerance_m)
        hits: set[str] = set()

        def callback(o1: fcl.CollisionObject, o2: fcl.CollisionObject, _d: object,
                     hits: set[str] = hits) -> bool:
            result = fcl.CollisionResult()
            request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
            if fcl.collide(o1, o2, request, result) and result.contacts:
                c = result.contacts[0]
                for geom in (c.o1, c.o2):
                    idx = env.index_of_geometry(geom)
                    if idx is not None:
                        hits.add(env.names[idx])
            return False

        env_manager.collide(group.manager(), None, callback)

        # polygons on the target plane, one candidate at a time
        proj = [_project_2d(final[i], o, n, u, v) for i in range(len(final))]
        a, g, b = np.array(proj[0]), np.array(proj[grasp_k[k]]), np.array(proj[-1])
        d = b - a
        dd = float(d @ d)
        mirrored = g if dd <= 1e-18 else 2 * (a + float((g - a) @ d) / dd * d) - g
        quad = np.array([a, g, b, mirrored])
        free = Polygon(quad)
        contained = (free.intersection(target_poly).area >= target_poly.area * (1 - AREA_REL_TOL)
                     and free.intersection(ee_poly).area >= ee_poly.area * (1 - AREA_REL_TOL))
        if contained:
            poly_margin = free.boundary.distance(swept)
        else:
            poly_margin = -max(free.distance(Point(c)) for c in swept.exterior.coords[:-1])
        clearance = _clearance(proj, swept, wire.radius_m)
        names = tuple(sorted(hits))
        criterion = p.effective_criterion
        verdict, reason = verdict_of(names, contained, clearance, criterion)
        margin = {"wire": clearance, "polygon": poly_margin}.get(criterion,
                                                                  min(poly_margin, clearance))
        if verdict == "clears":
            reason = f"clears with margin {margin * 1e3:.1f} mm"
        candidates.append(Candidate(
            order=k, grasp_index=int(grasp_k[k]), grasp_point=nodes[grasp_k[k]].copy(),
            push_vector=vec_k[k].copy(), force_N=p.force_N, final_nodes=final.copy(),
            verdict=verdict, collides_with=names, margin_m=float(margin), contained=contained,
            wire_clearance_m=float(clearance), free_space_uv=quad,
            iterations=int(sim.iterations[k]), at_rest=bool(sim.at_rest[k]), reason=reason,
            solver="thesis"))
    ranked = rank(candidates, p.method)
    action = ranked[0] if ranked and ranked[0].verdict == "clears" else None
    timing = {"total": (time.perf_counter() - t0) * 1e3}
    return PlanResult(action, ranked, False, current, timing, plane,
                      np.asarray(target_poly.exterior.coords)[:-1],
                      np.asarray(ee_poly.exterior.coords)[:-1], p)
