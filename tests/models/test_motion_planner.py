"""MotionPlanner end to end on an example scene: wire grasp, move, target grasp while holding."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.geometry.scene import load_scene
from models.motion.planner import MotionPlanner
from models.planning.allocation import allocate
from models.planning.planner import plan_clearing
from models.planning.wire_grasp import GraspParams, plan_wire_grasp
from models.robot.kinematics import DualArmKinematics, rotation_angle
from tests.paths import EXAMPLE_SCENES as SCENES

REST = np.array([0.0, -1.0, 1.2, 0.0, 0.5, 0.0])


def _planned(kin: DualArmKinematics, scene_name: str):  # type: ignore[no-untyped-def]
    """The scene's best clearing action, its arm allocation, a planner and the wire grasp."""
    scene = load_scene(SCENES / scene_name)
    assert scene.wire is not None
    action = plan_clearing(scene).action
    assert action is not None
    gi = action.grasp_index
    move = float(np.linalg.norm(action.final_nodes[gi] - action.grasp_point))
    alloc = allocate(action.grasp_point, action.push_vector, move, scene.target.position_m)
    grasp = plan_wire_grasp(scene.wire.nodes_m, gi, action.push_vector,
                            params=GraspParams(move_distance_m=move))
    return scene, action, alloc, MotionPlanner(kin, scene), grasp


@pytest.mark.parametrize("scene_name", ["horizontal_blocking.json", "vertical_blocking.json"])
def test_full_sequence(kin: DualArmKinematics, scene_name: str) -> None:
    scene, action, alloc, mp, grasp = _planned(kin, scene_name)
    wire, tgt = alloc.wire_arm, alloc.target_arm
    q = {"left": REST.copy(), "right": REST.copy()}

    gm = mp.plan_wire_grasp_motion(wire, q, grasp)
    assert gm.ok, gm.reason
    assert gm.grasp is not None
    approach = gm.stages[-1][1]
    # the approach line runs along the tool's own x axis, ending at the (possibly shallower)
    # grasp pose, within 2 mm
    T_a = kin.fk(wire, approach.q_rad[0])
    T_b = kin.fk(wire, approach.q_end)
    d = T_b[:3, 3] - T_a[:3, 3]
    assert np.linalg.norm(np.cross(d / np.linalg.norm(d), gm.grasp.approach_world)) < 0.02
    assert np.linalg.norm(T_b[:3, 3] - gm.grasp.T_world_grasp[:3, 3]) <= 0.002
    for _name, stage in gm.stages:
        np.testing.assert_allclose(stage.q_rad[0], q[wire], atol=1e-9)
        q[wire] = stage.q_end

    mv = mp.plan_move_wire(wire, q, gm.grasp)
    assert mv.ok, mv.reason
    T_end = kin.fk(wire, mv.q_end)
    np.testing.assert_allclose(T_end[:3, 3], gm.grasp.T_world_postgrasp[:3, 3], atol=0.002)
    q[wire] = mv.q_end

    T_hold = kin.fk(wire, q[wire])
    tg = mp.plan_target_grasp(tgt, q, action.final_nodes)
    assert tg.ok, tg.reason
    names = [n for n, _ in tg.stages]
    assert names == ["reach", "approach", "extract"]
    for _n, stage in tg.stages:  # the wire arm holds while the target arm reaches
        for qi in stage.q_rad[:: max(len(stage.q_rad) // 20, 1)]:
            full = {tgt: qi, wire: q[wire]}
            T_w = kin.fk(wire, full[wire])
            assert np.linalg.norm(T_w[:3, 3] - T_hold[:3, 3]) <= 1e-3
            assert rotation_angle(T_w[:3, :3], T_hold[:3, :3]) <= math.radians(1.0)
            assert kin.min_distance(full) >= 0.0
    ext = tg.stages[-1][1]
    g_world = scene.target.R_world_target @ scene.target.grasp_axis_local
    moved = kin.fk(tgt, ext.q_end)[:3, 3] - kin.fk(tgt, ext.q_rad[0])[:3, 3]
    assert moved @ g_world == pytest.approx(0.15, abs=0.002)  # extracted along the grasp axis


def test_joint_move_goes_around_a_planted_box(kin: DualArmKinematics) -> None:
    scene = load_scene(SCENES / "horizontal_blocking.json")
    mp = MotionPlanner(kin, scene)
    mp.set_wire(None)
    q0 = np.array([-0.5, -0.4, 0.3, 0.0, 0.4, 0.0])
    q1 = np.array([0.3, -0.4, 0.3, 0.0, 0.4, 0.0])
    direct = mp.joint_move("right", {"left": REST, "right": q0}, q1)
    assert direct.ok and direct.method == "direct"
    mid = kin.fk("right", np.array([-0.1, -0.4, 0.3, 0.0, 0.4, 0.0]))[:3, 3]
    mp.checker.env.make_box("planted", mid, [0.08, 0.08, 0.08])
    around = mp.joint_move("right", {"left": REST, "right": q0}, q1)
    assert around.ok, around.reason
    assert around.method in ("waypoint", "rrt_connect")
    ok, _, _ = mp.checker.check_path("right", around.q_rad, REST)
    assert ok


def test_target_grasp_blocked_by_the_unmoved_wire(kin: DualArmKinematics) -> None:
    """With the wire still in front of the target every repository grasp is rejected."""
    scene = load_scene(SCENES / "horizontal_blocking.json")
    assert scene.wire is not None
    mp = MotionPlanner(kin, scene)
    q = {"left": REST.copy(), "right": REST.copy()}
    tg = mp.plan_target_grasp("left", q, scene.wire.nodes_m, max_candidates=3)
    assert not tg.ok
    assert len(tg.tried) == 3 and "no feasible target grasp" in tg.reason
    assert any("wire" in why for _n, why in tg.tried)
    mp.set_wire(None)  # the same grasps without the wire: the first one is feasible
    free = mp.plan_target_grasp("left", q, None, max_candidates=3)
    assert free.ok, free.reason


def test_a_wire_move_whose_fingers_would_hit_something_goes_out_and_back(
        kin: DualArmKinematics) -> None:
    """A box planted where the fingers pass halfway along the straight wire move: the move is
    made out along the tool's approach axis, across and back in, ending at the same pose."""
    _, _, alloc, mp, grasp = _planned(kin, "horizontal_blocking.json")
    wire = alloc.wire_arm
    q = {"left": REST.copy(), "right": REST.copy()}
    gm = mp.plan_wire_grasp_motion(wire, q, grasp)
    assert gm.ok and gm.grasp is not None, gm.reason
    q[wire] = gm.stages[-1][1].q_end
    straight = mp.plan_move_wire(wire, q, gm.grasp)
    assert straight.ok and straight.method == "line", straight.reason
    T0 = kin.fk(wire, q[wire])
    mid = 0.5 * (T0[:3, 3] + kin.fk(wire, straight.q_end)[:3, 3])
    mp.checker.env.make_box("planted", mid + 0.005 * T0[:3, 0], [0.02, 0.02, 0.02])
    lifted = mp.plan_move_wire(wire, q, gm.grasp)
    assert lifted.ok, lifted.reason
    assert lifted.method.startswith("lifted")
    np.testing.assert_allclose(kin.fk(wire, lifted.q_end)[:3, 3],
                               kin.fk(wire, straight.q_end)[:3, 3], atol=0.002)
    ok, _, _ = mp.checker.check_path(wire, lifted.q_rad, q["left" if wire == "right" else "right"])
    assert ok
    out = [float((T0[:3, 3] - kin.fk(wire, qi)[:3, 3]) @ T0[:3, 0]) for qi in lifted.q_rad]
    assert max(out) >= 0.035  # it went out along -x_tool by about the lift (40 mm)


def test_lines_of_the_arm_taking_the_target_may_stray_4_mm_others_2_mm(
        kin: DualArmKinematics, monkeypatch: pytest.MonkeyPatch) -> None:
    """The target's approach and extraction (grasping_target = the moving side) are checked
    against TARGET_LINE_DEVIATION_M; every other line against CartesianLimits' 2 mm."""
    import models.motion.planner as motion

    seen: list[float] = []

    def fake_line(kin_, side, q, T, limits):  # noqa: ANN001, ANN202
        seen.append(limits.max_deviation_m)
        return real(kin_, side, q, T, limits)

    real = motion.cartesian_line
    monkeypatch.setattr(motion, "cartesian_line", fake_line)
    scene = load_scene(SCENES / "horizontal_blocking.json")
    mp = MotionPlanner(kin, scene)
    q = {"left": REST.copy(), "right": REST.copy()}
    T = kin.fk("left", REST)
    T[:3, 3] += [0.0, 0.0, 0.02]
    mp.cartesian_line("left", q, T)
    mp.cartesian_line("left", q, T, holding_wire="right", grasping_target="left")
    mp.cartesian_line("left", q, T, grasping_target="right")  # the other arm holds the target
    assert seen == [0.002, motion.TARGET_LINE_DEVIATION_M, 0.002]


def test_a_target_pregrasp_reached_within_the_line_tolerance_is_near_enough(
        kin: DualArmKinematics) -> None:
    """The IK's arm-arm margin can hold the tool a few mm off the target's pre-grasp: within
    TARGET_LINE_DEVIATION_M, the line's rotation limit and collision-free it is used."""
    import models.motion.planner as motion
    from models.robot.kinematics import IKResult

    mp = MotionPlanner(kin, load_scene(SCENES / "horizontal_blocking.json"))
    q = {"left": REST.copy(), "right": REST.copy()}
    tol = motion.TARGET_LINE_DEVIATION_M

    def ik(pos_m: float, rot_rad: float = 1e-3, dist_m: float = 0.004) -> IKResult:
        return IKResult(q, False, pos_m, rot_rad, "residual", dist_m, 4)

    assert mp._near_pregrasp(ik(0.9 * tol))
    assert not mp._near_pregrasp(ik(1.1 * tol))
    assert not mp._near_pregrasp(ik(0.5 * tol, rot_rad=math.radians(2.0)))
    assert not mp._near_pregrasp(ik(0.5 * tol, dist_m=-0.001))  # in collision


def test_rejected_target_grasps_past_the_first_three_are_counted_by_cause() -> None:
    from models.motion.planner import _tally

    tried = [("a", "pre-grasp IK: all 4 branches failed; best: residual 5 mm"),
             ("b", "approach: line collides at t=0.41 s: (('x', 'wire_12'),)"),
             ("c", "approach: line collides at t=0.00 s: ()"),
             ("d", "pre-grasp IK: all 3 branches failed; best: residual 9 mm")]
    assert _tally(tried) == (" (and 1 x pre-grasp IK: all 4 branches failed, 2 x approach: "
                             "line collides, 1 x pre-grasp IK: all 3 branches failed)")
    assert _tally([]) == ""
