"""The clearing planner on the shipped scenes, checked independently of shapely and FCL."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from models.errors import InputError
from models.geometry.free_space import target_plane
from models.geometry.scene import Box, Scene, Sphere, load_scene
from models.planning.planner import (
    ClearingPlanner,
    PlannerParams,
    PlanResult,
    choose_grasp_nodes,
    plan_clearing,
    push_vectors,
    verdict_of,
)
from tests.paths import EXAMPLE_SCENES as EXAMPLES

BLOCKING = ["horizontal_blocking", "vertical_blocking"]
_CACHE: dict[tuple[str, PlannerParams], PlanResult] = {}


def scene_of(name: str) -> Scene:
    return load_scene(EXAMPLES / f"{name}.json")


def planned(name: str, params: PlannerParams | None = None) -> PlanResult:
    key = (name, params or PlannerParams())
    if key not in _CACHE:
        _CACHE[key] = plan_clearing(scene_of(name), key[1])
    return _CACHE[key]


def swept_rectangles(scene: Scene) -> list[tuple[float, float]]:
    """Half extents (u, v) of the target square and the gripper rectangle, both centred on the
    target origin (the example targets are axis-aligned on the plane)."""
    t = scene.target
    return [(t.size_m[1] / 2, t.size_m[2] / 2),
            (scene.end_effector.width_m / 2, scene.end_effector.height_m / 2)]


def nodes_outside_swept(scene: Scene, nodes: np.ndarray) -> bool:
    """Independent check: every projected node, grown by the wire radius, outside both
    rectangles (plain numpy, no shapely)."""
    n = scene.target.grasp_axis_world
    r = nodes - scene.target.position_m
    proj = r - np.outer(r @ n, n)  # eq 36 relative to the target origin
    # in-plane axes for these scenes: world y and z
    uy, vz = np.abs(proj[:, 1]), np.abs(proj[:, 2])
    rad = scene.wire.radius_m
    for hu, hv in swept_rectangles(scene):
        inside = (uy < hu + rad) & (vz < hv + rad)
        if np.any(inside):
            return False
    return True


def sphere_box_gap(p: np.ndarray, radius: float, box: Box) -> np.ndarray:
    local = (p - box.center_m) @ box.R_world_box
    excess = np.maximum(np.abs(local) - box.size_m / 2, 0)
    inside = np.all(np.abs(local) <= box.size_m / 2, axis=-1)
    return np.where(inside, -1.0, np.linalg.norm(excess, axis=-1)) - radius


def gaps(scene: Scene, nodes: np.ndarray) -> dict[str, float]:
    """Independent: the smallest gap [m] between the interior nodes' spheres and each object
    (analytic sphere-box, sphere-sphere and floor distances; negative = overlap)."""
    inner = nodes[1:-1]
    rad = scene.wire.radius_m
    t = scene.target
    boxes = [scene.panel, Box("target", t.position_m, t.size_m, t.quat_wxyz)]
    boxes += [ob for ob in scene.obstacles if isinstance(ob, Box)]
    out = {box.name: float(sphere_box_gap(inner, rad, box).min()) for box in boxes}
    for ob in scene.obstacles:
        if isinstance(ob, Sphere):
            out[ob.name] = float(np.min(np.linalg.norm(inner - ob.center_m, axis=1))
                                 - ob.radius_m - rad)
    out["floor"] = float(np.min(inner[:, 2]) - rad - scene.floor_z_m)
    return out


def touched(scene: Scene, nodes: np.ndarray) -> set[str]:
    return {name for name, gap in gaps(scene, nodes).items() if gap < 0}


@pytest.mark.parametrize("solver", ["equilibrium", "dynamic"])
@pytest.mark.parametrize("name", BLOCKING)
def test_blocking_example_is_blocked_and_the_chosen_push_clears_it(name: str, solver: str) -> None:
    scene = scene_of(name)
    assert not nodes_outside_swept(scene, np.asarray(scene.wire.nodes_m))  # blocked as seen
    result = planned(name, PlannerParams(solver=solver))  # type: ignore[arg-type]
    assert not result.already_clear
    assert result.action is not None and result.clears
    a = result.action
    assert a.verdict == "clears" and a.margin_m > 0 and a.collides_with == ()
    assert nodes_outside_swept(scene, a.final_nodes)
    assert touched(scene, a.final_nodes) == set()
    assert a.force_N == 2.0
    assert np.linalg.norm(a.push_vector) == pytest.approx(1.0, abs=1e-12)
    assert result.candidates[0] is a
    assert all(c.solver == solver for c in result.candidates)  # both converge on these scenes


@pytest.mark.parametrize("name", BLOCKING)
def test_both_solvers_choose_the_same_push(name: str) -> None:
    eq = planned(name)
    dyn = planned(name, PlannerParams(solver="dynamic"))
    assert [c.verdict for c in eq.candidates] == [c.verdict for c in dyn.candidates]
    assert eq.action.order == dyn.action.order
    np.testing.assert_allclose(eq.action.final_nodes, dyn.action.final_nodes, atol=2e-3)


@pytest.mark.parametrize("name", BLOCKING)
def test_every_verdict_agrees_with_independent_checks(name: str) -> None:
    scene = scene_of(name)
    result = planned(name)
    assert len(result.candidates) == 8
    for c in result.candidates:
        for name, gap in gaps(scene, c.final_nodes).items():
            # FCL inflates the spheres by 0.1 mm: a gap inside that band may go either way
            if abs(gap) > 2e-4:
                assert (name in c.collides_with) == (gap < 0), (c.order, name, gap)
        if c.verdict == "clears":
            assert nodes_outside_swept(scene, c.final_nodes)
        assert (c.verdict == "collides") == bool(c.collides_with)
    # ranked: clears first, by decreasing margin
    verdicts = [c.verdict for c in result.candidates]
    assert verdicts == sorted(verdicts, key=["clears", "not_contained", "collides"].index)
    margins = [c.margin_m for c in result.candidates if c.verdict == "clears"]
    assert margins == sorted(margins, reverse=True)


def test_pushes_into_the_panel_collide() -> None:
    """A push with a component toward the panel that carries the wire past the panel face is
    dropped; the example's straight +x push must be one of them."""
    result = planned("horizontal_blocking")
    n = target_plane(scene_of("horizontal_blocking").target).normal
    most_inward = min(result.candidates, key=lambda c: c.push_vector @ n)
    assert most_inward.verdict == "collides"
    assert "panel" in most_inward.collides_with or "target" in most_inward.collides_with


def test_already_clear_example() -> None:
    result = planned("already_clear")
    assert result.already_clear and result.action is None and result.candidates == ()
    scene = scene_of("already_clear")
    assert nodes_outside_swept(scene, np.asarray(scene.wire.nodes_m))
    assert result.current_clearance_m > 0
    assert "total" in result.timing_ms


def test_grasp_node_is_the_closest_projection() -> None:
    uv = np.stack([np.linspace(-0.3, 0.3, 20), np.full(20, 0.01)], axis=1)
    uv[:, 0] -= 0.06  # the target sits 6 cm along u from the middle
    expected = int(np.argmin(np.hypot(uv[:, 0], uv[:, 1])))
    assert choose_grasp_nodes(uv, 1).tolist() == [expected]
    three = choose_grasp_nodes(uv, 3).tolist()
    assert three[0] == expected and len(set(three)) == 3
    assert all(abs(a - b) >= 2 for a in three for b in three if a != b)
    # the ends are never grasped, even when closest
    uv[0] = [0.0, 0.0]
    assert 0 not in choose_grasp_nodes(uv, 5)


def test_push_vectors_span_the_normal_plane_45_degrees_apart() -> None:
    scene = scene_of("horizontal_blocking")
    nodes = np.asarray(scene.wire.nodes_m)
    vec = push_vectors(nodes, np.array([11]), 8, np.array([1.0, 0, 0]))[0]
    tangent = nodes[12] - nodes[10]
    tangent /= np.linalg.norm(tangent)
    np.testing.assert_allclose(np.linalg.norm(vec, axis=1), 1, atol=1e-12)
    assert np.max(np.abs(vec @ tangent)) < 0.05  # the Bezier tangent ~ the chord tangent
    cos = np.clip(np.sum(vec * np.roll(vec, -1, axis=0), axis=1), -1, 1)
    np.testing.assert_allclose(np.degrees(np.arccos(cos)), 45, atol=1e-9)
    np.testing.assert_allclose(vec[:4], -vec[4:], atol=1e-12)  # push and pull pairs
    # a straight wire has no curvature: the fallback (toward the panel) is the first vector
    straight = np.stack([np.full(20, 0.45), np.linspace(-0.3, 0.3, 20), np.full(20, 0.4)], 1)
    v0 = push_vectors(straight, np.array([10]), 8, np.array([1.0, 0, 0]))[0, 0]
    np.testing.assert_allclose(v0, [1, 0, 0], atol=1e-9)


def test_widened_search_48_candidates() -> None:
    params = PlannerParams.wide()
    assert params == PlannerParams(grasp_nodes=3, directions=16)
    result = planned("horizontal_blocking", params)
    assert len(result.candidates) == 48
    keys = {(c.grasp_index, tuple(np.round(c.push_vector, 9))) for c in result.candidates}
    assert len(keys) == 48
    assert len({c.grasp_index for c in result.candidates}) == 3
    assert result.action is not None
    assert nodes_outside_swept(scene_of("horizontal_blocking"), result.action.final_nodes)
    # the wider search can only do as well or better than the eight of the thesis
    assert result.action.margin_m >= planned("horizontal_blocking").action.margin_m - 1e-9


def test_thesis_method_takes_the_first_clearing_candidate_in_order() -> None:
    thesis = planned("horizontal_blocking", PlannerParams(method="thesis"))
    batched = planned("horizontal_blocking")
    clearing = [c for c in thesis.candidates if c.verdict == "clears"]
    assert thesis.action is not None
    assert thesis.action.order == min(c.order for c in clearing)
    # thesis: the area test decides; batched: the wire clearance decides
    assert {c.order for c in clearing} == {c.order for c in thesis.candidates
                                           if not c.collides_with and c.contained}
    assert {c.order for c in batched.candidates if c.verdict == "clears"} == {
        c.order for c in batched.candidates if not c.collides_with and c.wire_clearance_m > 0}
    assert batched.action.margin_m == max(c.wire_clearance_m for c in batched.candidates
                                          if c.verdict == "clears")


def test_criterion_both_needs_the_polygon_and_the_wire() -> None:
    both = planned("vertical_blocking", PlannerParams(criterion="both"))
    for c in both.candidates:
        if c.verdict == "clears":
            assert c.contained and c.wire_clearance_m > 0
            assert c.margin_m == pytest.approx(min(c.wire_clearance_m, c.margin_m))
        elif not c.collides_with:
            assert not (c.contained and c.wire_clearance_m > 0)


def test_verdict_rules() -> None:
    assert verdict_of(("panel",), True, 0.1, "wire")[0] == "collides"
    assert verdict_of((), False, 0.1, "both")[0] == "not_contained"
    assert verdict_of((), False, 0.1, "wire")[0] == "clears"  # the wire is out of the path
    # the polygon holds the target but a stretch of wire still crosses the path
    assert verdict_of((), True, -0.002, "both")[0] == "not_contained"
    assert verdict_of((), True, -0.002, "wire")[0] == "not_contained"
    assert verdict_of((), True, -0.002, "polygon")[0] == "clears"
    assert verdict_of((), True, 0.002, "both")[0] == "clears"
    assert PlannerParams().effective_criterion == "wire"
    assert PlannerParams(method="thesis").effective_criterion == "polygon"
    assert PlannerParams(method="thesis", criterion="both").effective_criterion == "both"


def test_a_weak_push_clears_nothing() -> None:
    result = planned("horizontal_blocking", PlannerParams(force_N=0.01))
    assert result.action is None and not result.clears and not result.already_clear
    assert all(c.verdict != "clears" for c in result.candidates)


def test_planner_reuse_and_bad_parameters() -> None:
    scene = scene_of("vertical_blocking")
    planner = ClearingPlanner(scene)
    first, second = planner.plan(), planner.plan()
    assert first.action is not None and second.action is not None
    np.testing.assert_allclose(first.action.final_nodes, second.action.final_nodes, atol=0)
    with pytest.raises(InputError, match="directions"):
        PlannerParams(directions=0)
    with pytest.raises(InputError, match="criterion"):
        PlannerParams(criterion="vibes")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="solver"):
        PlannerParams(solver="magic")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="wire"):
        plan_clearing(dataclasses.replace(scene, wire=None))


def test_unconverged_equilibrium_candidates_are_rerun_with_the_dynamics(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from models.wire import dynamics as wire_dynamics

    real = wire_dynamics.equilibrium_batch

    def half_converged(*args: object, **kwargs: object) -> wire_dynamics.SimResult:
        sim = real(*args, **kwargs)
        at_rest = sim.at_rest.copy()
        at_rest[::2] = False  # pretend candidates 0, 2, 4, 6 did not converge
        return dataclasses.replace(sim, at_rest=at_rest)

    monkeypatch.setattr(wire_dynamics, "equilibrium_batch", half_converged)
    scene = scene_of("horizontal_blocking")
    result = plan_clearing(scene)
    dyn = planned("horizontal_blocking", PlannerParams(solver="dynamic"))
    by_order = {c.order: c for c in result.candidates}
    dyn_by_order = {c.order: c for c in dyn.candidates}
    for k in range(8):
        assert by_order[k].solver == ("dynamic" if k % 2 == 0 else "equilibrium")
        if k % 2 == 0:  # re-run: the dynamic answer (a smaller batch: Newton round-off only)
            np.testing.assert_allclose(by_order[k].final_nodes, dyn_by_order[k].final_nodes,
                                       atol=1e-9)


def test_a_scene_in_inches_plans_the_same_push() -> None:
    import json

    from models.geometry.scene import parse_scene

    obj = json.loads((EXAMPLES / "horizontal_blocking.json").read_text())

    def scale(value: object) -> object:
        if isinstance(value, list):
            return [scale(v) for v in value]
        return value / 0.0254 if isinstance(value, float | int) else value

    for key in ("panel", "target", "wire", "floor", "end_effector"):
        for field_name, value in obj[key].items():
            if field_name not in ("quat_wxyz", "grasp_axis"):
                obj[key][field_name] = scale(value)
    for ob in obj["obstacles"]:
        for field_name in ("center", "size", "radius"):
            if field_name in ob:
                ob[field_name] = scale(ob[field_name])
    obj["units"] = "in"
    inches = plan_clearing(parse_scene(obj))
    metres = planned("horizontal_blocking")
    assert inches.action.order == metres.action.order
    np.testing.assert_allclose(inches.action.final_nodes, metres.action.final_nodes, atol=1e-6)


def test_a_coarse_wire_of_eight_nodes() -> None:
    scene = scene_of("horizontal_blocking")
    nodes = np.asarray(scene.wire.nodes_m)[::3]  # nodes 0, 3, ..., 18, then the end node 19
    nodes = np.vstack([nodes, np.asarray(scene.wire.nodes_m)[-1:]])
    coarse = dataclasses.replace(scene, wire=dataclasses.replace(scene.wire, nodes_m=nodes))
    result = plan_clearing(coarse)
    assert len(result.candidates) == 8
    assert all(c.final_nodes.shape == nodes.shape for c in result.candidates)
    assert result.action is not None
    assert nodes_outside_swept(coarse, result.action.final_nodes)


@pytest.mark.parametrize("name", BLOCKING)
def test_clearance_of_other_wires_matches_an_analytic_straight_wire(name: str) -> None:
    """`PlanResult.clearance_of`: the planned wire's own clearance is `current_clearance_m`; a
    straight wire across the plane at height h over the target's origin clears the taller of
    the target square and gripper rectangle by h - half height - radius (tolerance 1e-9 m)."""
    scene = scene_of(name)
    result = planned(name)
    r = scene.wire.radius_m
    assert result.clearance_of(scene.wire.nodes_m, r) == pytest.approx(
        result.current_clearance_m, abs=1e-12)
    half_v = max(hv for _, hv in swept_rectangles(scene))
    n = scene.target.grasp_axis_world
    for h in (0.02, 0.05, 0.09):  # below, near and above the swept area's top edge
        line = scene.target.position_m + np.outer(np.linspace(-0.3, 0.3, 20), [0, 1, 0]) \
            + np.array([0.0, 0.0, h]) + 0.01 * n
        got = result.clearance_of(line, r)
        if h > half_v + r:
            assert got == pytest.approx(h - half_v - r, abs=1e-9)
        else:
            assert got < 0  # inside: minus the depth


@pytest.mark.parametrize("offset_m", [0.05, 0.058])
def test_a_vertical_wire_beside_the_target_clears_the_rolled_gripper(offset_m: float) -> None:
    """A straight vertical wire `offset_m` to the side of the target's origin crosses the
    gripper's 0.12 m-wide footprint, but clears the gripper rolled 90 deg (0.06 m wide, plus
    ROLLED_SIDE_MARGIN_M a side) by offset - 0.03 - margin - radius exactly (tolerance 1e-9 m);
    without `rolled_footprint` it is blocked.
    """
    from models.planning.planner import ROLLED_SIDE_MARGIN_M

    scene = scene_of("vertical_blocking")
    ee, r = scene.end_effector, scene.wire.radius_m
    half_rolled = ee.height_m / 2 + ROLLED_SIDE_MARGIN_M
    assert ee.width_m / 2 + r > offset_m > half_rolled + r  # the premise
    plane = target_plane(scene.target)
    uv = np.column_stack([np.full(20, offset_m), np.linspace(-0.3, 0.3, 20)])
    nodes = plane.from_2d(uv) + 0.02 * plane.normal
    fixed = ClearingPlanner(scene).plan(nodes)
    rolled = ClearingPlanner(scene, PlannerParams(rolled_footprint=True)).plan(nodes)
    assert not fixed.already_clear and fixed.current_clearance_m < 0
    assert rolled.already_clear
    assert rolled.current_clearance_m == pytest.approx(offset_m - half_rolled - r, abs=1e-9)
    assert rolled.clearance_of(nodes, r) == pytest.approx(rolled.current_clearance_m, abs=1e-12)
    assert fixed.clearance_of(nodes, r) == pytest.approx(fixed.current_clearance_m, abs=1e-12)


@pytest.mark.parametrize("name", BLOCKING)
def test_reach_candidates_are_tent_moves_within_the_limits(name: str) -> None:
    from models.wire.reach import ReachLimits, taut_limited, tent_prediction
    from models.wire.strain import move_strain

    scene = scene_of(name)
    lim = ReachLimits()
    result = plan_clearing(scene, PlannerParams(grasp_nodes=3, directions=24, reach=lim))
    nodes = np.asarray(scene.wire.nodes_m)
    plane = target_plane(scene.target)
    assert len(result.candidates) == 3 * 24
    for c in result.candidates:
        move = c.final_grasp_point - c.grasp_point
        assert c.solver == "tent" and c.force_N == 0.0
        np.testing.assert_allclose(c.final_nodes, tent_prediction(nodes, c.grasp_index, move),
                                   atol=1e-12)
        assert np.linalg.norm(move) <= lim.max_move_m + 1e-12
        np.testing.assert_allclose(taut_limited(nodes, c.grasp_index, move, lim.taut_fraction),
                                   move, atol=1e-9)  # within the taut balls already
        assert move_strain(nodes, c.grasp_index, move, scene.wire.radius_m).strain \
            <= lim.strain_budget + 1e-12
        depth = float((c.final_grasp_point - plane.origin_m) @ plane.normal)
        start = float((c.grasp_point - plane.origin_m) @ plane.normal)
        assert depth >= min(start, lim.depth_floor_m) - 1e-12
        # the push is the move's direction: in the plane or tilted toward the panel
        assert float(c.push_vector @ plane.normal) <= 1e-12
        if c.verdict == "clears":
            assert c.wire_clearance_m > lim.min_clearance_m


def test_reach_directions_must_split_over_the_tilts() -> None:
    from models.wire.reach import ReachLimits

    with pytest.raises(InputError, match="directions"):  # 8 is not a multiple of 3 tilts
        plan_clearing(scene_of(BLOCKING[0]), PlannerParams(directions=8, reach=ReachLimits()))


@pytest.mark.parametrize("offset_m", [0.045, 0.10])
def test_current_clearance_is_the_plans_without_planning(offset_m: float) -> None:
    """`ClearingPlanner.current_clearance`: the scene's wire's clearance, as the plan reports
    it. A straight vertical wire at `offset_m` across the fixed 0.12 m footprint (its half
    width 0.06 m plus the radius): 0.045 m is 15 mm + r inside, 0.10 m is 40 mm - r clear."""
    scene = scene_of("vertical_blocking")
    r = scene.wire.radius_m
    plane = target_plane(scene.target)
    uv = np.column_stack([np.full(21, offset_m), np.linspace(-0.3, 0.3, 21)])  # one at v = 0
    nodes = plane.from_2d(uv) + 0.02 * plane.normal
    moved = dataclasses.replace(scene, wire=dataclasses.replace(scene.wire, nodes_m=nodes))
    planner = ClearingPlanner(moved)
    expected = offset_m - scene.end_effector.width_m / 2 - r  # outside: distance - r
    if offset_m < scene.end_effector.width_m / 2:  # inside: -(deepest node's depth + r)
        expected = -(scene.end_effector.width_m / 2 - offset_m) - r
    assert planner.current_clearance() == pytest.approx(expected, abs=1e-9)
    assert planner.current_clearance() == pytest.approx(
        ClearingPlanner(moved).plan().current_clearance_m, abs=1e-12)


@pytest.mark.parametrize(("name", "clear"), [("vertical_blocking", False), ("already_clear", True)])
def test_the_mission_services_bind_the_clearance_its_path_check_uses(name: str,
                                                                     clear: bool) -> None:
    """`default_services().clearance` (asked by skills/target_reachable.py) is the mission's
    path check as a number: > 0 exactly where `path_clear` says clear."""
    from skills.bindings import default_services

    services = default_services("robust", motion=object())  # type: ignore[arg-type]
    scene = scene_of(name)
    assert services.clearance is not None
    clearance = services.clearance(scene)
    assert services.path_clear(scene) is clear
    assert (clearance > 0) is clear
    assert clearance == pytest.approx(
        plan_clearing(scene, PlannerParams(rolled_footprint=True)).current_clearance_m, abs=1e-12)
