"""The wire arm's turning move: the other wrist branch, the swing about the wire, and how the
skills carry a swing from Allocate to the executed move."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from models.geometry.scene import load_scene
from models.motion.planner import MotionPlanner
from models.planning.planner import plan_clearing
from models.planning.wire_grasp import GraspParams, plan_wire_grasp
from models.planning.wire_move import swung, with_move
from models.robot.kinematics import DualArmKinematics, rotation_angle, wrist_flipped
from tests.paths import EXAMPLE_SCENES as SCENES

REST = np.array([0.0, -1.0, 1.2, 0.0, 0.5, 0.0])


def test_the_other_wrist_branch_is_the_same_pose(kin: DualArmKinematics) -> None:
    rng = np.random.default_rng(3)
    for _ in range(40):
        q = rng.uniform(kin.lower["left"], kin.upper["left"])
        qf = wrist_flipped(q)
        np.testing.assert_allclose(kin.fk("left", qf), kin.fk("left", q), atol=1e-9)
        assert abs(qf[4] + q[4]) < 1e-12
        np.testing.assert_allclose(wrist_flipped(qf), q, atol=1e-12)


def _rz(a: float) -> np.ndarray:
    return np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0],
                     [0.0, 0.0, 1.0]])


def _grasp_and_planner(kin: DualArmKinematics):  # type: ignore[no-untyped-def]
    scene = load_scene(SCENES / "horizontal_blocking.json")
    assert scene.wire is not None
    action = plan_clearing(scene).action
    assert action is not None
    gi = action.grasp_index
    move = float(np.linalg.norm(action.final_nodes[gi] - action.grasp_point))
    grasp = plan_wire_grasp(scene.wire.nodes_m, gi, action.push_vector,
                            params=GraspParams(move_distance_m=move))
    return MotionPlanner(kin, scene), grasp


def test_swung_turns_only_the_post_grasp_about_the_wire(kin: DualArmKinematics) -> None:
    _, grasp = _grasp_and_planner(kin)
    g = swung(grasp, math.radians(30.0))
    np.testing.assert_allclose(g.T_world_postgrasp[:3, 3], grasp.T_world_postgrasp[:3, 3])
    np.testing.assert_allclose(g.T_world_grasp, grasp.T_world_grasp)
    R_rel = grasp.T_world_grasp[:3, :3].T @ g.T_world_postgrasp[:3, :3]
    np.testing.assert_allclose(R_rel, _rz(math.radians(30.0)), atol=1e-12)
    # the tool's z axis (along the wire) does not turn
    np.testing.assert_allclose(g.T_world_postgrasp[:3, 2], grasp.T_world_grasp[:3, 2],
                               atol=1e-12)
    # the executed move (with_move of the grasp as planned, shallower here) keeps the swing
    shallow = dataclasses.replace(grasp, T_world_grasp=grasp.T_world_grasp.copy())
    shallow.T_world_grasp[:3, 3] -= 0.01 * grasp.approach_world
    d = np.array([0.0, -0.05, 0.01])
    out = with_move(shallow, g, d)
    np.testing.assert_allclose(out.T_world_postgrasp[:3, 3], shallow.T_world_grasp[:3, 3] + d)
    np.testing.assert_allclose(out.T_world_postgrasp[:3, :3],
                               shallow.T_world_grasp[:3, :3] @ _rz(math.radians(30.0)),
                               atol=1e-12)
    # no swing: the post-grasp keeps the grasp's orientation (the thesis's straight move)
    plain = with_move(shallow, grasp, d)
    np.testing.assert_allclose(plain.T_world_postgrasp[:3, :3], shallow.T_world_grasp[:3, :3])


@pytest.mark.parametrize("flip", [False, True])
def test_a_flipped_grasp_reaches_the_other_branch_and_a_swung_move_turns_the_tool(
        kin: DualArmKinematics, flip: bool) -> None:
    mp, grasp = _grasp_and_planner(kin)
    q = {"left": REST.copy(), "right": REST.copy()}
    side = "right"
    g = dataclasses.replace(swung(grasp, math.radians(15.0)), wrist_flip=flip)
    plain = mp.plan_wire_grasp_motion(side, q, grasp)
    gm = mp.plan_wire_grasp_motion(side, q, g)
    assert plain.ok and gm.ok, (plain.reason, gm.reason)
    q_pre_plain = dict(plain.stages)["reach"].q_end
    q_pre = dict(gm.stages)["reach"].q_end
    if flip:  # the same pre-grasp pose on the other wrist branch
        np.testing.assert_allclose(q_pre, wrist_flipped(q_pre_plain), atol=1e-9)
    else:
        np.testing.assert_allclose(q_pre, q_pre_plain, atol=1e-9)
    # the approach ends at the same grasp pose on either branch
    np.testing.assert_allclose(kin.fk(side, dict(gm.stages)["approach"].q_end)[:3, 3],
                               kin.fk(side, dict(plain.stages)["approach"].q_end)[:3, 3],
                               atol=0.002)
    if flip:
        return  # this scene's turning move runs wrist_rotate into its limit on this branch
    q_grasp = {**q, side: dict(gm.stages)["approach"].q_end}
    T0 = kin.fk(side, q_grasp[side])
    assert gm.grasp is not None
    mv = mp.plan_move_wire(side, q_grasp, with_move(gm.grasp, g, grasp.T_world_postgrasp[:3, 3]
                                                   - grasp.T_world_grasp[:3, 3]))
    assert mv.ok, mv.reason
    T1 = kin.fk(side, mv.q_end)
    np.testing.assert_allclose(T1[:3, 3], T0[:3, 3] + grasp.T_world_postgrasp[:3, 3]
                               - grasp.T_world_grasp[:3, 3], atol=0.002)
    assert rotation_angle(T1[:3, :3], T0[:3, :3] @ _rz(math.radians(15.0))) < math.radians(1.0)
