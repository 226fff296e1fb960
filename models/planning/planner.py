"""The clearing planner (thesis 3.4.3-3.4.5, errata 11-13): which node to grasp and which way
to push so that the target and the end effector can travel along the grasp axis.

Pipeline, all K candidates at once:
1. Project the wire on the target plane (eqs 35-36). If the wire (with its radius) already keeps
   out of the swept area (target | end-effector polygons), nothing needs doing: `already_clear`.
2. Grasp node: the interior node whose projection is closest to the target origin; with
   `grasp_nodes > 1`, the next closest too, at least `grasp_spacing` (2) node indices apart
   from each other.
3. Frenet frame at the grasp node on the Bezier curve through the nodes (t = i / (N-1)),
   falling back to the direction toward the panel where the curvature vanishes (errata 11).
   `directions` push/pull vectors evenly spaced in the N-B plane (8 -> 45 degrees, errata 12).
4. Simulate all K = grasp_nodes x directions forces as one (K, N, 3) batch: the quasi-static
   equilibrium (default, errata 6; a candidate that does not converge is re-run with the
   dynamics) or the dynamic Newmark-beta integration for all (`solver="dynamic"`).
5. FCL: drop candidates whose wire touches the panel, floor, target or an obstacle.
6. Free-space polygon per candidate and the thesis's area test (errata 13), and the wire
   clearance: the projected final wire polyline, grown by its radius, against the swept area
   (with `rolled_footprint`, also against the gripper rolled 90 deg, the better counting).
7. Verdict by `criterion`: "wire" (default, beyond the thesis): the wire clearance must be
   positive, the exact form of what the free-space polygon approximates; "polygon": the
   thesis's area test alone; "both": the area test and the wire clearance. The polygon test
   rejects clear paths when the target sits near one end of the wire's span (the kite is thin
   there): on 20 rig scenes, 8 candidates found a clearing push in 20 with "wire", 15 with
   "both" (docs/planner.md).
8. Rank. `method="batched"` ranks the clearing candidates by margin. `method="thesis"` takes the
   first clearing candidate in generation order and, unless `criterion` is given, the thesis's
   area test.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import Polygon

from models.errors import InputError
from models.geometry.bezier import BezierCurve
from models.geometry.collision import (
    DEFAULT_CONTACT_TOLERANCE_M,
    WireCollisionChecker,
    environment_from_scene,
)
from models.geometry.free_space import (
    PathCheck,
    TargetPlane,
    check_paths,
    end_effector_polygon,
    free_space_polygons,
    mirror_across_lines,
    swept_area,
    target_plane,
    target_polygon,
    wire_clearance,
)
from models.geometry.frenet import frenet_frames
from models.geometry.scene import Scene, Wire
from models.planning.candidate import Candidate, Criterion, Verdict, margin_of, rank, verdict_of
from models.wire import dynamics as wire_dynamics
from models.wire.reach import ReachLimits, longest_move, tent_prediction

__all__ = [
    "Candidate",
    "ClearingPlanner",
    "Criterion",
    "PlanResult",
    "PlannerParams",
    "Verdict",
    "choose_grasp_nodes",
    "margin_of",
    "plan_clearing",
    "push_vectors",
    "rank",
    "verdict_of",
]

FloatArray = NDArray[np.float64]
# the rolled footprint is widened by this on each side [m]: the footprint's height (0.06 m) is
# the gripper's thickness across its fingers, and the rolled gripper's approach needs more: a
# wire 7.4 mm beside the bare rolled rectangle left the target arm no approach (the motion
# planner keeps 10 mm from the wire)
ROLLED_SIDE_MARGIN_M = 0.010
METHODS = ("batched", "thesis")
SOLVERS = ("dynamic", "equilibrium")
CRITERIA = ("wire", "polygon", "both")


@dataclass(frozen=True)
class PlannerParams:
    grasp_nodes: int = 1
    directions: int = 8
    grasp_spacing: int = 2  # with grasp_nodes > 1: node indices between chosen grasp nodes
    force_N: float = 2.0
    method: Literal["batched", "thesis"] = "batched"
    # equilibrium: quasi-static (errata 6), with the dynamic run for any candidate that does not
    # converge; dynamic: Newmark-beta for all (the thesis's simulation)
    solver: Literal["dynamic", "equilibrium"] = "equilibrium"
    # what "clears" means; None: "wire" for method="batched", "polygon" for method="thesis"
    criterion: Criterion | None = None
    contact_tolerance_m: float = DEFAULT_CONTACT_TOLERANCE_M
    wire: wire_dynamics.WireParams = field(default_factory=wire_dynamics.WireParams)
    # beyond the thesis: the wire clearance is also judged against the gripper rolled 90 deg
    # about the grasp axis (fingers closing vertically: the footprint's width and height
    # swapped, the width grown by ROLLED_SIDE_MARGIN_M a side), and the better of the two
    # counts. The target grasp repository has both rolls and the motion planner rejects the
    # one whose fingers would meet the wire.
    rolled_footprint: bool = False
    # beyond the thesis: position-controlled candidates instead of forces. Each grasp node is
    # moved in the target plane along each of `directions` angles as far as the limits allow
    # (models.wire.reach.longest_move: taut, max move, bending budget), and the moved wire is
    # the tent prediction: the move the hand makes is the one judged, nothing is cut after.
    reach: ReachLimits | None = None

    def __post_init__(self) -> None:
        if isinstance(self.grasp_nodes, bool) or not isinstance(self.grasp_nodes, int) \
                or self.grasp_nodes < 1:
            raise InputError("grasp_nodes", self.grasp_nodes, "an integer >= 1")
        if isinstance(self.grasp_spacing, bool) or not isinstance(self.grasp_spacing, int) \
                or self.grasp_spacing < 1:
            raise InputError("grasp_spacing", self.grasp_spacing, "an integer >= 1")
        if isinstance(self.directions, bool) or not isinstance(self.directions, int) \
                or self.directions < 1:
            raise InputError("directions", self.directions, "an integer >= 1")
        if not np.isfinite(self.force_N) or self.force_N <= 0:
            raise InputError("force_N", self.force_N, "a positive finite force [N]")
        if self.method not in METHODS:
            raise InputError("method", self.method, " or ".join(METHODS))
        if self.solver not in SOLVERS:
            raise InputError("solver", self.solver, " or ".join(SOLVERS))
        if self.criterion is not None and self.criterion not in CRITERIA:
            raise InputError("criterion", self.criterion, " or ".join(CRITERIA))

    @classmethod
    def wide(cls, **overrides: object) -> PlannerParams:
        """The widened search: 3 grasp nodes x 16 directions = 48 candidates."""
        fields: dict[str, object] = {"grasp_nodes": 3, "directions": 16, **overrides}
        return cls(**fields)  # type: ignore[arg-type]

    @property
    def effective_criterion(self) -> Criterion:
        if self.criterion is not None:
            return self.criterion
        return "polygon" if self.method == "thesis" else "wire"


@dataclass(frozen=True)
class PlanResult:
    action: Candidate | None
    candidates: tuple[Candidate, ...]  # ranked best first
    already_clear: bool
    current_clearance_m: float  # the unmoved wire's clearance from the swept area
    timing_ms: dict[str, float]
    plane: TargetPlane
    target_uv: FloatArray  # (M, 2) target polygon on the target plane
    end_effector_uv: FloatArray  # (4, 2)
    params: PlannerParams
    end_effector_rolled_uv: FloatArray | None = None  # (4, 2) with params.rolled_footprint

    @property
    def clears(self) -> bool:
        return self.action is not None

    def clearance_of(self, nodes_m: FloatArray, radius_m: float) -> float:
        """Clearance [m] of other wire nodes (N, 3) from this plan's swept area (target and end
        effector along the grasp axis), as `current_clearance_m` is for the planned wire: > 0
        clear, < 0 minus the depth inside. Judges a predicted wire without re-planning."""
        uv = self.plane.to_2d(np.asarray(nodes_m, dtype=float))
        return max(float(wire_clearance(uv[None], float(radius_m), swept)[0])
                   for swept in self._swept_areas)

    @functools.cached_property
    def _swept_areas(self) -> tuple[Polygon, ...]:
        """The swept area of each footprint (fixed, and rolled if planned with it), built once
        (Simulate judges every clearing candidate of a search with `clearance_of`)."""
        feet = [self.end_effector_uv] + ([] if self.end_effector_rolled_uv is None
                                         else [self.end_effector_rolled_uv])
        return tuple(swept_area(Polygon(self.target_uv), Polygon(ee)) for ee in feet)


def choose_grasp_nodes(nodes_uv: FloatArray, count: int, spacing: int = 2) -> NDArray[np.intp]:
    """Interior nodes ranked by the distance of their projection to the target origin; with
    count > 1, each next pick at least `spacing` indices from those already chosen."""
    dist = np.linalg.norm(nodes_uv, axis=1)
    interior = np.arange(1, len(nodes_uv) - 1)
    ranked = interior[np.argsort(dist[interior], kind="stable")]
    chosen: list[int] = []
    for i in ranked:
        if all(abs(int(i) - c) >= spacing for c in chosen):
            chosen.append(int(i))
        if len(chosen) == count:
            break
    return np.array(chosen, dtype=np.intp)


def push_vectors(nodes: FloatArray, grasp: NDArray[np.intp], directions: int,
                 toward_panel: FloatArray) -> FloatArray:
    """(G, D, 3) unit vectors cos(theta) N + sin(theta) B, theta = 2 pi j / D, at each grasp
    node's Frenet frame on the Bezier curve through the nodes."""
    curve = BezierCurve(nodes)
    t = grasp / (len(nodes) - 1)
    frames = frenet_frames(curve.d1(t), curve.d2(t), fallback_normal=toward_panel)
    theta = 2 * np.pi * np.arange(directions) / directions
    vec = (np.cos(theta)[None, :, None] * frames.N[:, None, :]
           + np.sin(theta)[None, :, None] * frames.B[:, None, :])
    out: FloatArray = vec / np.linalg.norm(vec, axis=2, keepdims=True)
    return out


REACH_TILTS_DEG = (0.0, 30.0, 60.0)  # reach directions tilted this far toward the panel


def reach_directions(plane: TargetPlane, directions: int) -> FloatArray:
    """(D, 3) unit vectors: D // len(REACH_TILTS_DEG) angles theta = 2 pi j / (that) in the
    target plane (cos(theta) u + sin(theta) v; j = 0: right as seen from the robots), each
    also tilted toward the panel (-normal) by each of REACH_TILTS_DEG."""
    per = directions // len(REACH_TILTS_DEG)
    if per < 1 or per * len(REACH_TILTS_DEG) != directions:
        raise InputError("directions", directions,
                         f"a multiple of {len(REACH_TILTS_DEG)} with reach (one per tilt)")
    theta = 2 * np.pi * np.arange(per) / per
    flat = np.cos(theta)[:, None] * plane.u + np.sin(theta)[:, None] * plane.v
    tilts = np.radians(REACH_TILTS_DEG)
    out: FloatArray = np.concatenate([np.cos(a) * flat - np.sin(a) * plane.normal
                                      for a in tilts])
    return out


def _wire(scene: Scene) -> Wire:
    if scene.wire is None:
        raise InputError("wire", None, "a wire with nodes and radius (required for planning)")
    return scene.wire


class ClearingPlanner:
    """Holds what does not change between plans of one scene (polygons, FCL managers)."""

    def __init__(self, scene: Scene, params: PlannerParams | None = None) -> None:
        self.scene = scene
        self.params = params or PlannerParams()
        wire = _wire(scene)
        self.plane = target_plane(scene.target)
        self.target_poly: Polygon = target_polygon(scene.target, self.plane)
        self.ee_poly: Polygon = end_effector_polygon(scene.end_effector, self.plane)
        self.swept: Polygon = swept_area(self.target_poly, self.ee_poly)
        self.ee_rolled: Polygon | None = None
        self.swept_rolled: Polygon | None = None
        if self.params.rolled_footprint:
            ee = scene.end_effector
            self.ee_rolled = end_effector_polygon(dataclasses.replace(
                ee, width_m=ee.height_m + 2 * ROLLED_SIDE_MARGIN_M, height_m=ee.width_m),
                self.plane)
            self.swept_rolled = swept_area(self.target_poly, self.ee_rolled)
        self.checker = WireCollisionChecker(environment_from_scene(scene), wire.radius_m,
                                            self.params.contact_tolerance_m)

    def simulate(self, nodes: FloatArray, grasp_index: NDArray[np.intp],
                 forces_N: FloatArray) -> tuple[wire_dynamics.SimResult, NDArray[np.str_]]:
        """Final wires of all K candidates, and which solver produced each."""
        wp = self.params.wire
        k = len(grasp_index)
        if self.params.solver == "dynamic":
            sim = wire_dynamics.simulate_batch(nodes, grasp_index, forces_N, wp)
            return sim, np.full(k, "dynamic")
        sim = wire_dynamics.equilibrium_batch(nodes, grasp_index, forces_N, wp)
        used = np.full(k, "equilibrium")
        bad = np.flatnonzero(~np.asarray(sim.at_rest, dtype=bool))
        if bad.size == 0:
            return sim, used
        dyn = wire_dynamics.simulate_batch(nodes, grasp_index[bad], forces_N[bad], wp)
        positions, iterations = sim.positions.copy(), sim.iterations.copy()
        at_rest, velocities = sim.at_rest.copy(), sim.velocities.copy()
        residual = sim.residual_force_N.copy()
        positions[bad], iterations[bad], at_rest[bad] = dyn.positions, dyn.iterations, dyn.at_rest
        velocities[bad], residual[bad] = dyn.velocities, dyn.residual_force_N
        used[bad] = "dynamic"
        return wire_dynamics.SimResult(positions, iterations, at_rest, velocities, residual), used

    @staticmethod
    def reach(nodes: FloatArray, grasp_index: NDArray[np.intp], directions: FloatArray,
              limits: ReachLimits, radius_m: float, origin_m: FloatArray, out_axis: FloatArray
              ) -> tuple[wire_dynamics.SimResult, NDArray[np.str_]]:
        """Tent predictions of the longest allowed move (models.wire.reach.longest_move) of
        each grasp node along each unit direction (K, 3): a SimResult like simulate()'s, every
        candidate at rest."""
        k = len(grasp_index)
        positions = np.stack([
            tent_prediction(nodes, int(g), longest_move(nodes, int(g), d, limits, radius_m,
                                                        origin_m, out_axis))
            for g, d in zip(grasp_index, directions, strict=True)]) if k else \
            np.zeros((0, *np.shape(nodes)))
        sim = wire_dynamics.SimResult(positions, np.zeros(k, dtype=np.int64),
                                      np.ones(k, dtype=bool), np.zeros_like(positions),
                                      np.zeros(k))
        return sim, np.full(k, "tent")

    def plan(self, nodes_m: FloatArray | None = None) -> PlanResult:
        """Plan for the scene's wire, or for other nodes of the same wire (e.g. a new estimate)."""
        p = self.params
        t0 = time.perf_counter()
        wire = _wire(self.scene)
        nodes = np.asarray(wire.nodes_m if nodes_m is None else nodes_m, dtype=float)
        uv = self.plane.to_2d(nodes)
        current = float(self._clearance(uv[None], wire.radius_m)[0])
        timing: dict[str, float] = {}
        if current > 0:
            timing["total"] = (time.perf_counter() - t0) * 1e3
            return self._result(None, (), True, current, timing)

        grasp = choose_grasp_nodes(uv, p.grasp_nodes, p.grasp_spacing)
        if p.reach is None:
            vectors = push_vectors(nodes, grasp, p.directions, -self.plane.normal)
        else:
            vectors = np.repeat(reach_directions(self.plane, p.directions)[None],
                                len(grasp), axis=0)
        grasp_k = np.repeat(grasp, p.directions)
        vec_k = vectors.reshape(-1, 3)
        t1 = time.perf_counter()
        timing["frames"] = (t1 - t0) * 1e3

        if p.reach is None:
            sim, used = self.simulate(nodes, grasp_k, p.force_N * vec_k)
        else:
            sim, used = self.reach(nodes, grasp_k, vec_k, p.reach, wire.radius_m,
                                   self.plane.origin_m, self.plane.normal)
        t2 = time.perf_counter()
        timing["simulate"] = (t2 - t1) * 1e3

        report = self.checker.check(sim.positions)
        t3 = time.perf_counter()
        timing["collision"] = (t3 - t2) * 1e3

        final_uv = self.plane.to_2d(sim.positions)  # (K, N, 2)
        k_idx = np.arange(len(grasp_k))
        ends_a, grasp_uv, ends_b = final_uv[:, 0], final_uv[k_idx, grasp_k], final_uv[:, -1]
        free = free_space_polygons(ends_a, grasp_uv, ends_b)
        check = check_paths(free, final_uv, wire.radius_m, self.target_poly, self.ee_poly)
        if self.swept_rolled is not None:
            check = dataclasses.replace(check, wire_clearance_m=self._clearance(
                final_uv, wire.radius_m))
        quads = np.stack([ends_a, grasp_uv, ends_b,
                          mirror_across_lines(grasp_uv, ends_a, ends_b)], axis=1)
        candidates = _candidates(nodes, grasp_k, vec_k, p, sim, used, report.hits, check, quads,
                                 0.0 if p.reach is None else p.reach.min_clearance_m)
        ranked = rank(candidates, p.method)
        action = ranked[0] if ranked and ranked[0].verdict == "clears" else None
        t4 = time.perf_counter()
        timing["polygons"] = (t4 - t3) * 1e3
        timing["total"] = (t4 - t0) * 1e3
        return self._result(action, ranked, False, current, timing)

    def current_clearance(self) -> float:
        """[m] the scene's wire's clearance from the swept area (with the rolled footprint,
        the better): > 0 clear, < 0 minus its depth inside, as PlanResult.current_clearance_m,
        without planning."""
        wire = _wire(self.scene)
        uv = self.plane.to_2d(np.asarray(wire.nodes_m, dtype=float))
        return float(self._clearance(uv[None], wire.radius_m)[0])

    def _clearance(self, wires_uv: FloatArray, radius_m: float) -> FloatArray:
        """(K,) wire clearance from the swept area; with the rolled footprint, the better."""
        out = wire_clearance(wires_uv, radius_m, self.swept)
        if self.swept_rolled is not None:
            out = np.maximum(out, wire_clearance(wires_uv, radius_m, self.swept_rolled))
        return out

    def _result(self, action: Candidate | None, ranked: tuple[Candidate, ...], clear: bool,
                current: float, timing: dict[str, float]) -> PlanResult:
        rolled = None if self.ee_rolled is None else \
            np.asarray(self.ee_rolled.exterior.coords)[:-1]
        return PlanResult(action, ranked, clear, current, timing, self.plane,
                          np.asarray(self.target_poly.exterior.coords)[:-1],
                          np.asarray(self.ee_poly.exterior.coords)[:-1], self.params, rolled)


def _candidates(nodes: FloatArray, grasp_k: NDArray[np.intp], vec_k: FloatArray,
                p: PlannerParams, sim: wire_dynamics.SimResult, used: NDArray[np.str_],
                hits: tuple[tuple[str, ...], ...], check: PathCheck,
                quads: FloatArray, min_clearance_m: float = 0.0) -> list[Candidate]:
    criterion = p.effective_criterion
    margin = margin_of(check.polygon_margin_m, check.wire_clearance_m, criterion)
    out = []
    for k in range(len(grasp_k)):
        verdict, reason = verdict_of(hits[k], bool(check.contained[k]),
                                     float(check.wire_clearance_m[k]), criterion,
                                     min_clearance_m)
        if verdict == "clears":
            reason = f"clears with margin {margin[k] * 1e3:.1f} mm"
        if not sim.at_rest[k]:
            reason += f" (not at rest after {int(sim.iterations[k])} {used[k]} iterations)"
        out.append(Candidate(
            order=k, grasp_index=int(grasp_k[k]), grasp_point=nodes[grasp_k[k]].copy(),
            push_vector=vec_k[k].copy(), force_N=p.force_N if p.reach is None else 0.0,
            final_nodes=sim.positions[k].copy(),
            verdict=verdict, collides_with=hits[k], margin_m=float(margin[k]),
            contained=bool(check.contained[k]), wire_clearance_m=float(check.wire_clearance_m[k]),
            free_space_uv=quads[k], iterations=int(sim.iterations[k]),
            at_rest=bool(sim.at_rest[k]), reason=reason, solver=str(used[k])))
    return out


def plan_clearing(scene: Scene, params: PlannerParams | None = None) -> PlanResult:
    """docs/contracts.md: plan the clearing action for a scene (builds a ClearingPlanner)."""
    return ClearingPlanner(scene, params).plan()
