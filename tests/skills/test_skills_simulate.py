"""simulate: each run takes the best clearing candidate unlike those already tried, widening the
search only when there is none."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from py_trees.common import Status

from skills import blackboard as keys
from skills.candidate_checks import planned_hand
from skills.estimate import Estimate
from skills.sense_wire import SenseWire
from skills.simulate import Simulate, same_action
from tests.fakes import FakeWorld, fake_plan, fake_services


def run(node, world: FakeWorld) -> Status:  # noqa: ANN001
    node.tick_once()
    for _ in range(20):
        if node.status != Status.RUNNING:
            break
        world.step()
        node.tick_once()
    return node.status


def test_tried_candidates_are_skipped_and_the_search_widens_when_none_is_new():
    levels: list[int] = []

    def plan(scene, level):  # noqa: ANN001, ANN202
        levels.append(level)
        return [fake_plan(n_clear=1), fake_plan(n_clear=3)][level] if level < 2 else None

    services, _ = fake_services()
    world = FakeWorld(dataclasses.replace(services, plan=plan))
    sense, est, sim = SenseWire(world.ctx), Estimate(world.ctx), Simulate(world.ctx)
    assert run(sense, world) == Status.SUCCESS and run(est, world) == Status.SUCCESS
    assert run(sim, world) == Status.SUCCESS
    choice = sim.bb.get(keys.CANDIDATE)
    # the fake's hands all end 8 cm from the target (not hand clear): every level is looked at
    # for a better one, then level 0's best is taken
    assert (choice.index, choice.attempt, levels) == (0, 0, [0, 1, 2])
    assert run(sim, world) == Status.SUCCESS  # level 0 has only the tried one: widen
    choice = sim.bb.get(keys.CANDIDATE)
    assert (choice.index, choice.attempt, levels) == (1, 1, [0, 1, 2, 0, 1, 2])
    assert "search level 1" in sim.feedback_message
    # level 1's third candidate pushes 34 deg farther round, but the taut limit cuts its move
    # to 59 mm, which ends its hand 19.5 mm from the second's: the same action
    assert run(sim, world) == Status.FAILURE
    assert "no clearing candidate left: 2 tried" in sim.failure


def _grasping_node_3(cand):  # noqa: ANN001, ANN202
    """`cand` (node 10 pushed 0.08 m) moved to node 3: node 3 pushed the same way instead."""
    nodes = np.asarray(cand.final_nodes, dtype=float).copy()
    nodes[10] -= 0.08 * np.asarray(cand.push_vector)
    grasp_point = nodes[3].copy()
    nodes[3] += 0.08 * np.asarray(cand.push_vector)
    return dataclasses.replace(cand, grasp_index=3, grasp_point=grasp_point, final_nodes=nodes)


def test_same_action_is_node_and_hand_goal():
    hand = np.array([0.40, 0.05, 0.30])
    assert same_action(10, hand, (10, hand)) and same_action(11, hand, (10, hand))
    assert not same_action(12, hand, (10, hand))  # two nodes away
    assert same_action(10, hand + [0.0, 0.0, 0.019], (10, hand))
    assert not same_action(10, hand + [0.0, 0.0, 0.021], (10, hand))  # SAME_HAND_M = 20 mm


def test_a_farther_move_the_same_way_is_a_new_candidate():
    """Level 0's candidate moves node 10 by 80 mm; level 1's moves it 50 mm farther the same
    way. Once the first is tried, the second is offered: its hand ends elsewhere (the push
    direction alone used to count it as tried)."""
    first = fake_plan(n_clear=1, n_collide=0)
    c0 = first.candidates[0]
    final = np.asarray(c0.final_nodes, dtype=float).copy()
    final[10] += 0.05 * np.asarray(c0.push_vector)
    farther = dataclasses.replace(first, candidates=(dataclasses.replace(c0, final_nodes=final),))

    def plan(scene, level):  # noqa: ANN001, ANN202
        return [first, farther][level] if level < 2 else None

    services, _ = fake_services()
    world = FakeWorld(dataclasses.replace(services, plan=plan))
    sense, est, sim = SenseWire(world.ctx), Estimate(world.ctx), Simulate(world.ctx)
    assert run(sense, world) == Status.SUCCESS and run(est, world) == Status.SUCCESS
    assert run(sim, world) == Status.SUCCESS
    first_hand = sim.tried[0][1]
    assert run(sim, world) == Status.SUCCESS, sim.failure
    choice = sim.bb.get(keys.CANDIDATE)
    assert choice.attempt == 1 and "search level 1" in sim.feedback_message
    assert np.linalg.norm(sim.tried[1][1] - first_hand) > 0.02
    assert run(sim, world) == Status.FAILURE  # both tried


@pytest.mark.parametrize(("radius_m", "stiff_clears"), [(0.00635, True), (0.00635, False),
                                                        (0.0032, False)])
def test_a_candidate_leaving_the_hand_clear_of_the_target_is_preferred(radius_m, stiff_clears):
    """Level 0's candidate ends the hand 0.08 m from the target's axis; level 1 has one that
    grasps 0.14 m to the side: it is taken although level 0 still has an untried candidate. If
    the stiff limit (straight spans) clears as well, the search stops there; else it looks at
    every level for a candidate that has both, and takes the hand-clear one. A thin wire (0.25
    in, by perception's radius) is not asked about its stiff limit."""
    near = fake_plan(n_clear=1)
    far_cand = _grasping_node_3(near.candidates[0])
    far = dataclasses.replace(near, candidates=(far_cand,))
    levels: list[int] = []

    def plan(scene, level):  # noqa: ANN001, ANN202
        levels.append(level)
        return [near, far][level] if level < 2 else None

    services, scripts = fake_services(clear=[stiff_clears], radius_m=radius_m)
    world = FakeWorld(dataclasses.replace(services, plan=plan))
    sense, est, sim = SenseWire(world.ctx), Estimate(world.ctx), Simulate(world.ctx)
    assert run(sense, world) == Status.SUCCESS and run(est, world) == Status.SUCCESS
    target = world.ctx.rig.world_model.target_position_m
    far_hand = np.asarray(far_cand.grasp_point) - target
    assert np.linalg.norm(far_hand[1:]) > 0.10  # the premise: across the x grasp axis
    assert run(sim, world) == Status.SUCCESS
    choice = sim.bb.get(keys.CANDIDATE)
    stops = stiff_clears or radius_m < 0.005
    assert (choice.candidate.grasp_index, levels) == (3, [0, 1] if stops else [0, 1, 2])
    if radius_m < 0.005:
        assert scripts["clear"].seen == []  # no stiff limit asked of a thin wire
        return
    stiff = scripts["clear"].seen[0]  # the stiff limit asked about: straight through the hand
    nodes = est.bb.get(keys.ESTIMATE).nodes
    assert np.allclose(stiff[0], nodes[0]) and np.allclose(stiff[-1], nodes[-1])
    hand = planned_hand(nodes, far_cand, world.ctx.params)  # where Allocate's move ends
    assert np.linalg.norm(hand - np.asarray(far_cand.grasp_point)) > 0.05
    assert np.linalg.norm(stiff - hand, axis=1).min() < 0.02


def test_hand_near_candidates_are_not_offered_once_hand_clear_ones_are_used_up():
    near = fake_plan(n_clear=1)
    far_cand = _grasping_node_3(near.candidates[0])
    far = dataclasses.replace(near, candidates=(far_cand,))

    def plan(scene, level):  # noqa: ANN001, ANN202
        return [near, far][level] if level < 2 else None

    services, _ = fake_services(clear=[True], radius_m=0.00635)
    world = FakeWorld(dataclasses.replace(services, plan=plan))
    sense, est, sim = SenseWire(world.ctx), Estimate(world.ctx), Simulate(world.ctx)
    assert run(sense, world) == Status.SUCCESS and run(est, world) == Status.SUCCESS
    assert run(sim, world) == Status.SUCCESS
    assert sim.bb.get(keys.CANDIDATE).candidate.grasp_index == 3
    assert run(sim, world) == Status.FAILURE  # only the hand-near one is left: not offered
    assert "no clearing candidate left: 1 tried" in sim.failure
    # with no hand-clear candidate anywhere, the hand-near one is offered (the thesis's case)
    world2 = FakeWorld(dataclasses.replace(services, plan=lambda s, lv: near if lv == 0 else None))
    sim2 = Simulate(world2.ctx)
    assert run(SenseWire(world2.ctx), world2) == Status.SUCCESS
    assert run(Estimate(world2.ctx), world2) == Status.SUCCESS
    assert run(sim2, world2) == Status.SUCCESS
    assert sim2.bb.get(keys.CANDIDATE).candidate.grasp_index == 10


def test_a_candidate_whose_move_as_made_no_longer_clears_is_not_offered():
    """The plan judges the candidate's prediction scaled to the move Allocate will make (capped,
    never taut); a blocked one is passed over and counted in the failure."""
    blocked = dataclasses.replace(fake_plan(n_clear=2), other_clearance_m=-0.006)
    services, _ = fake_services()
    world = FakeWorld(dataclasses.replace(
        services, plan=lambda s, lv: blocked if lv == 0 else None))
    sim = Simulate(world.ctx)
    assert run(SenseWire(world.ctx), world) == Status.SUCCESS
    assert run(Estimate(world.ctx), world) == Status.SUCCESS
    assert run(sim, world) == Status.FAILURE
    assert "no clearing candidate left: 0 tried" in sim.failure
    assert "2 in all clear only with more move than the wire allows" in sim.failure
    ok = dataclasses.replace(blocked, other_clearance_m=-0.004)  # 4 mm in: allowed (5 mm)
    world2 = FakeWorld(dataclasses.replace(services, plan=lambda s, lv: ok if lv == 0 else None))
    sim2 = Simulate(world2.ctx)
    assert run(SenseWire(world2.ctx), world2) == Status.SUCCESS
    assert run(Estimate(world2.ctx), world2) == Status.SUCCESS
    assert run(sim2, world2) == Status.SUCCESS
