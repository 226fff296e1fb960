"""The wire-arm move is made feasible for an inextensible wire (models.wire.reach.taut_limited)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.wire.reach import taut_limited


def chain(points: list[list[float]], n: int = 11) -> np.ndarray:
    """Nodes along the polyline through `points`, evenly in parameter."""
    p = np.asarray(points, dtype=float)
    t = np.linspace(0.0, len(p) - 1.0, n)
    i = np.minimum(t.astype(int), len(p) - 2)
    f = (t - i)[:, None]
    return p[i] * (1 - f) + p[i + 1] * f


def arc(sag_m: float, n: int = 21) -> np.ndarray:
    """A circular arc from (0, 0, 0) to (0, 1, 0) sagging by sag_m in -z."""
    r = (0.25 + sag_m**2) / (2 * sag_m)
    half = np.arcsin(0.5 / r)
    a = np.linspace(-half, half, n)
    return np.column_stack([np.zeros(n), 0.5 + r * np.sin(a), (r - sag_m) - r * np.cos(a)])


def test_a_move_within_the_slack_is_kept():
    nodes = arc(0.3)
    move = np.array([0.0, 0.0, 0.1])
    assert np.allclose(taut_limited(nodes, 10, move, 0.95), move)


def test_a_straight_wire_cannot_be_pulled_sideways():
    nodes = chain([[0, 0, 0], [0, 1, 0]])  # taut already
    out = taut_limited(nodes, 5, np.array([0.0, 0.0, 0.2]), 1.0)
    assert np.linalg.norm(out) < 5e-3  # nowhere to go without stretching


def test_lifting_the_middle_past_taut_stops_where_both_spans_are_straight():
    nodes = arc(0.3)
    seg = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    half = float(seg[:10].sum())
    f = 0.99
    out = taut_limited(nodes, 10, np.array([0.0, 0.0, 1.0]), f)
    z = nodes[10, 2] + out[2]  # the middle ends on the z axis where |p - end| = f * half
    assert abs(z - np.sqrt((f * half) ** 2 - 0.25)) < 1e-6
    assert abs(out[0]) < 1e-9 and abs(out[1]) < 1e-9


@settings(max_examples=60, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5),
       st.floats(0.8, 1.0), st.integers(2, 18))
def test_the_result_never_stretches_a_span(dx, dy, dz, f, index):
    nodes = arc(0.25)
    g = nodes[index]
    out = g + taut_limited(nodes, index, np.array([dx, dy, dz]), f)
    seg = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    for end, length in ((nodes[0], seg[:index].sum()), (nodes[-1], seg[index:].sum())):
        limit = max(f * length, float(np.linalg.norm(g - end)))
        assert np.linalg.norm(out - end) <= limit + 1e-6


def _cand(nodes: np.ndarray, index: int, displacement: list[float]):  # noqa: ANN202
    from types import SimpleNamespace

    final = nodes.copy()
    final[index] += np.asarray(displacement, dtype=float)
    return SimpleNamespace(grasp_index=index, grasp_point=nodes[index].copy(), final_nodes=final)


def test_the_part_of_a_move_toward_the_panel_is_dropped():
    from models.planning.wire_move import capped_move
    from skills.context import MissionParams

    nodes = arc(0.3)  # slack: nothing is taut-limited
    out = np.array([-1.0, 0.0, 0.0])  # the panel's normal, out toward the robots (-x)
    p = MissionParams()
    into = capped_move(nodes, _cand(nodes, 10, [0.07, 0.0, 0.04]), p, out)
    assert np.allclose(into, [0.0, 0.0, 0.04], atol=1e-12)  # the +x (into the panel) is gone
    away = capped_move(nodes, _cand(nodes, 10, [-0.03, 0.02, 0.05]), p, out)
    assert np.allclose(away, [-0.03, 0.02, 0.05], atol=1e-12)  # away from the panel is kept
    assert np.allclose(capped_move(nodes, _cand(nodes, 10, [0.07, 0.0, 0.04]), p),
                       [0.07, 0.0, 0.04], atol=1e-12)  # no axis given: as planned
    long = capped_move(nodes, _cand(nodes, 10, [0.0, 0.0, 0.4]), p, out)
    assert np.linalg.norm(long) == pytest.approx(p.max_move_m, rel=1e-12)
    # a reach candidate was planned toward the panel only down to its depth floor: kept
    reach = _cand(nodes, 10, [0.07, 0.0, 0.04])
    reach.solver = "tent"
    assert np.allclose(capped_move(nodes, reach, p, out), [0.07, 0.0, 0.04], atol=1e-12)


def test_a_move_that_as_made_no_longer_clears_fails_before_any_arm_moves():
    """Allocate judges the candidate's prediction scaled to the move it will make (the same
    check Simulate ranks by): a blocked one fails the candidate, naming the move and depth."""
    import dataclasses

    from skills.allocate import Allocate
    from skills.base import StepFailed
    from skills.blackboard import PlanEntry
    from tests.fakes import FakeWorld, fake_plan, fake_services, hanging_wire

    services, _ = fake_services()
    world = FakeWorld(services)
    plan = dataclasses.replace(fake_plan(n_clear=1), other_clearance_m=-0.012)
    entry = PlanEntry(result=plan, estimate_index=0, nodes=hanging_wire(), scene={})
    with pytest.raises(StepFailed, match=r"the move as made \(80 mm of 80 mm\) is predicted to "
                                         r"clear the path by -12.0 mm \(at least -5 mm needed\)"):
        Allocate(world.ctx)._compute(entry, plan.candidates[0])
    near = dataclasses.replace(plan, other_clearance_m=-0.006)  # just past the allowance
    with pytest.raises(StepFailed, match=r"by -6.0 mm \(at least -5 mm needed\)"):
        Allocate(world.ctx)._compute(dataclasses.replace(entry, result=near),
                                     near.candidates[0])
    clear = dataclasses.replace(plan, other_clearance_m=-0.004)
    entry = dataclasses.replace(entry, result=clear)
    found = Allocate(world.ctx)._compute(entry, clear.candidates[0])
    alloc, move = found.entry, found.move_m
    assert np.linalg.norm(move) == pytest.approx(0.08, abs=1e-9)
    assert alloc.wire_arm in ("left", "right")
    # the roles' motions are kept for the skills that execute them
    assert found.motions.wire_arm == alloc.wire_arm
    assert found.motions.target_arm == alloc.target_arm
    # the target arm was checked with the wire arm where the move leaves it
    assert f"{alloc.target_arm}:target_grasp skip=0" in services.motion.calls


# --- longest_move and tent_prediction (models.wire.reach) ---

ORIGIN = np.array([0.0, 0.5, -1.0])  # a target far below the arc: no depth floor binds
OUT = np.array([-1.0, 0.0, 0.0])  # out of the panel


def test_the_longest_move_stops_on_the_taut_sphere():
    from models.wire.reach import ReachLimits, longest_move

    nodes = arc(0.3)
    seg = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    half = float(seg[:10].sum())
    lim = ReachLimits(max_move_m=5.0, taut_fraction=0.99, strain_budget=1e9)
    move = longest_move(nodes, 10, [0.0, 0.0, 1.0], lim, 0.005, ORIGIN, OUT)
    z = nodes[10, 2] + move[2]  # as the exact projection above: |p - end| = f * half
    assert abs(z - np.sqrt((0.99 * half) ** 2 - 0.25)) < 1e-9
    assert np.allclose(move, taut_limited(nodes, 10, move * 3.0, 0.99), atol=1e-9)


def test_the_longest_move_keeps_max_move_and_the_bending_budget():
    from models.wire.reach import ReachLimits, longest_move
    from models.wire.strain import move_strain

    nodes = arc(0.3)
    short = longest_move(nodes, 10, [0.0, 0.0, 1.0], ReachLimits(0.05, 1.0, 1e9), 0.005,
                         ORIGIN, OUT)
    assert abs(np.linalg.norm(short) - 0.05) < 1e-12
    lim = ReachLimits(5.0, 1.0, 0.01)
    bent = longest_move(nodes, 10, [0.0, 0.0, 1.0], lim, 0.005, ORIGIN, OUT)
    assert abs(move_strain(nodes, 10, bent, 0.005).strain - 0.01) < 1e-9


def test_the_move_toward_the_panel_stops_at_the_depth_floor():
    from models.wire.reach import ReachLimits, longest_move

    nodes = arc(0.3) + np.array([-0.2, 0.0, 0.0])  # 0.2 m in front of a panel at x = 0
    origin = np.array([0.0, 0.5, -0.1])  # the target's centre, on the panel
    lim = ReachLimits(max_move_m=5.0, taut_fraction=1.0, strain_budget=1e9,
                      depth_floor_m=0.05, depth_floor_near_m=0.08, near_radius_m=0.0)
    move = longest_move(nodes, 10, [1.0, 0.0, 0.0], lim, 0.005, origin, OUT)
    assert abs((nodes[10, 0] + move[0]) - (-0.05)) < 1e-12  # 0.05 m in front of the target
    near = ReachLimits(5.0, 1.0, 1e9, depth_floor_m=0.05, depth_floor_near_m=0.08,
                       near_radius_m=1.0)  # everything is near: the near floor holds
    move = longest_move(nodes, 10, [1.0, 0.0, 0.0], near, 0.005, origin, OUT)
    assert abs((nodes[10, 0] + move[0]) - (-0.08)) < 1e-12


def test_the_tent_moves_the_grasp_node_fully_and_the_ends_not_at_all():
    from models.wire.reach import tent_prediction

    nodes = arc(0.3)
    move = np.array([0.01, -0.02, 0.05])
    out = tent_prediction(nodes, 6, move)
    assert np.allclose(out[6] - nodes[6], move, atol=1e-15)
    assert np.allclose(out[[0, -1]], nodes[[0, -1]], atol=1e-15)
    assert np.allclose(out[3] - nodes[3], move * 0.5, atol=1e-15)  # linear on each side
    assert np.allclose(out[13] - nodes[13], move * (7 / 14), atol=1e-15)


def test_bad_reach_limits_name_the_field():
    from models.errors import InputError
    from models.wire.reach import ReachLimits

    with pytest.raises(InputError, match="reach.taut_fraction"):
        ReachLimits(taut_fraction=1.5)
    with pytest.raises(InputError, match="reach.min_clearance_m"):
        ReachLimits(min_clearance_m=0.01)
