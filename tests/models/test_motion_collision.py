"""Arm collision checks (FCL), planted collisions, and planning around them."""

from __future__ import annotations

import numpy as np
import pytest

from models.errors import InputError
from models.geometry.collision import CollisionGroup
from models.motion.arm_collision import ARM_ARM_CLEARANCE_M, ArmCollisionChecker
from models.motion.path_planner import JointPathPlanner, PlannerParams
from models.robot.kinematics import DualArmKinematics

HOME = np.array([0.0, -1.0, 1.2, 0.0, 0.5, 0.0])


def _env(box_center: list[float] | None, size: list[float] | None = None) -> CollisionGroup:
    env = CollisionGroup()
    env.make_box("floor", [0.0, 0.0, -0.5], [20.0, 20.0, 1.0])
    if box_center is not None:
        env.make_box("box", box_center, size or [0.06, 0.06, 0.06])
    return env


def _sweep(kin: DualArmKinematics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Right arm: waist sweeps from -0.8 to 0.3 rad with the arm stretched forward."""
    q0 = np.array([-0.8, 0.2, 0.0, 0.0, 0.4, 0.0])
    q1 = np.array([0.3, 0.2, 0.0, 0.0, 0.4, 0.0])
    mid = kin.fk("right", np.array([-0.25, 0.2, 0.0, 0.0, 0.4, 0.0]))[:3, 3]
    return q0, q1, mid


def test_free_path_is_free(kin: DualArmKinematics) -> None:
    chk = ArmCollisionChecker(kin, _env(None))
    q0, q1, _ = _sweep(kin)
    ok, i, _ = chk.check_path("right", np.stack([q0, q1]), HOME)
    assert ok and i == -1


def test_box_on_the_path_is_found(kin: DualArmKinematics) -> None:
    """A 6 cm box where the tool passes halfway: the two end samples are free, only the
    1 cm subdivision between them can find it."""
    q0, q1, mid = _sweep(kin)
    chk = ArmCollisionChecker(kin, _env(list(mid)))
    assert chk.check({"right": q0, "left": HOME}).ok
    assert chk.check({"right": q1, "left": HOME}).ok
    ok, i, res = chk.check_path("right", np.stack([q0, q1]), HOME)
    assert not ok and i == 1 and res is not None
    assert any(obj == "box" for _link, obj in res.hits)


def test_small_box_between_samples_is_found(kin: DualArmKinematics) -> None:
    """A 2.5 cm sphere-sized box: found though the tool moves ~0.6 m along the sweep."""
    q0, q1, mid = _sweep(kin)
    chk = ArmCollisionChecker(kin, _env(list(mid), [0.025, 0.025, 0.025]))
    ok, _, res = chk.check_path("right", np.stack([q0, q1]), HOME)
    assert not ok and res is not None


def test_other_arm_in_the_way_is_found(kin: DualArmKinematics) -> None:
    """The left arm's gripper waits, pointing along -y, where the right arm's tool passes
    halfway through a waist sweep; both ends are free, the sweep is not."""
    chk = ArmCollisionChecker(kin, _env(None))
    q0 = np.array([-0.3, -0.2, 0.6, 0.0, 0.8, 0.0])
    q1 = np.array([1.0, -0.2, 0.6, 0.0, 0.8, 0.0])
    T = kin.fk("right", np.array([0.35, -0.2, 0.6, 0.0, 0.8, 0.0]))
    T[:3, :3] = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    ik = kin.ik("left", T, {"left": HOME, "right": q0})
    assert ik.success, ik.reason
    q_left = ik.q["left"]
    assert chk.check({"right": q0, "left": q_left}).ok
    assert chk.check({"right": q1, "left": q_left}).ok
    ok, _, res = chk.check_path("right", np.stack([q0, q1]), q_left)
    assert not ok and res is not None
    # stopped by the other arm: in contact, or nearer than the arm-arm clearance
    assert any(a.startswith("left_") and b.startswith("right_") for a, b in res.hits) or \
        res.min_arm_arm_distance_m < ARM_ARM_CLEARANCE_M


def test_wire_spheres_and_allowed_holding(kin: DualArmKinematics) -> None:
    chk = ArmCollisionChecker(kin, _env(None))
    q = np.array([0.0, 0.2, 0.0, 0.0, 0.4, 0.0])
    p = kin.fk("right", q)[:3, 3]
    nodes = np.column_stack([np.full(11, p[0]), p[1] + np.linspace(-0.3, 0.3, 11),
                             np.full(11, p[2])])  # a wire through the pinch point
    chk.set_wire(nodes, 0.0047625)
    res = chk.check({"right": q, "left": HOME})
    assert not res.ok and any(o.startswith("wire_") for _l, o in res.hits)
    assert chk.check({"right": q, "left": HOME}, holding_wire="right").ok


def test_planner_goes_around_a_box(kin: DualArmKinematics) -> None:
    q0, q1, mid = _sweep(kin)
    chk = ArmCollisionChecker(kin, _env(list(mid), [0.10, 0.10, 0.10]))
    plan = JointPathPlanner(chk, PlannerParams(seed=3)).plan("right", q0, q1, HOME)
    assert plan.ok, plan.reason
    assert plan.method in ("waypoint", "rrt_connect")
    np.testing.assert_array_equal(plan.waypoints[0], q0)
    np.testing.assert_array_equal(plan.waypoints[-1], q1)
    ok, _, _ = chk.check_path("right", plan.waypoints, HOME)
    assert ok


@pytest.mark.parametrize("seed", [1, 2])
def test_rrt_connect_around_a_wall(kin: DualArmKinematics, seed: int) -> None:
    """A tall thin wall across the sweep, waypoints disabled: RRT-Connect must find a way."""
    q0, q1, mid = _sweep(kin)
    chk = ArmCollisionChecker(kin, _env([mid[0] + 0.02, mid[1], 0.25], [0.05, 0.04, 0.5]))
    params = PlannerParams(seed=seed, max_iterations=800, use_waypoints=False)
    plan = JointPathPlanner(chk, params).plan("right", q0, q1, HOME)
    assert plan.ok, plan.reason
    assert plan.method == "rrt_connect"
    assert not chk.check_path("right", np.stack([q0, q1]), HOME)[0]  # direct really blocked
    ok, _, _ = chk.check_path("right", plan.waypoints, HOME)
    assert ok


def test_carried_box_is_checked(kin: DualArmKinematics) -> None:
    """A box carried 0.1 m beyond the tool point (clear of the fingers) touches a wire there."""
    chk = ArmCollisionChecker(kin, _env(None))
    q = np.array([0.0, 0.2, 0.0, 0.0, 0.4, 0.0])
    T = kin.fk("right", q)
    p = T[:3, 3] + 0.12 * T[:3, 0]
    nodes = np.stack([p + [0, -0.3, 0], p, p + [0, 0.3, 0]])
    chk.set_wire(nodes, 0.005)
    assert chk.check({"right": q, "left": HOME}).ok
    T_tool_box = np.eye(4)
    T_tool_box[0, 3] = 0.12
    chk.carry("right", [0.04, 0.04, 0.04], T_tool_box)
    res = chk.check({"right": q, "left": HOME})
    assert not res.ok and any(a == "right_carried_target" for a, _b in res.hits)
    chk.carry(None)
    assert chk.check({"right": q, "left": HOME}).ok


def test_several_wire_chains(kin: DualArmKinematics) -> None:
    """An estimate that misses the part of the wire hidden by the gripper, plus the planner's
    prediction that has it: the union is checked."""
    chk = ArmCollisionChecker(kin, _env(None))
    q = np.array([0.0, 0.2, 0.0, 0.0, 0.4, 0.0])
    T = kin.fk("right", q)
    p = T[:3, 3]
    far = np.column_stack([np.full(5, p[0] + 0.3), np.linspace(-0.3, 0.3, 5), np.full(5, 0.4)])
    # through the gripper body (5 cm behind the pinch point), across it along y_tool
    through = (p - 0.05 * T[:3, 0]) + np.outer(np.linspace(-0.2, 0.2, 5), T[:3, 1])
    chk.set_wire(far, 0.005)
    assert chk.check({"right": q, "left": HOME}).ok
    chk.set_wire([far, through], 0.005)
    res = chk.check({"right": q, "left": HOME})
    assert not res.ok and any(o.startswith("wire1_") for _l, o in res.hits)
    with pytest.raises(InputError, match="wire nodes"):
        chk.set_wire([np.zeros((1, 3))], 0.005)


def test_arms_closer_than_the_clearance_are_rejected(kin: DualArmKinematics) -> None:
    """Both arms stretched forward, the right waist turned toward the left arm: bisect for the
    angle where the arm-arm distance is half the clearance. There nothing touches (no FCL hit,
    placo distance > 0), yet the check refuses, because servos track within a few mm."""
    chk = ArmCollisionChecker(kin, _env(None))
    left = np.array([0.0, 0.2, 0.0, 0.0, 0.4, 0.0])

    def right(waist: float) -> np.ndarray:
        return np.array([waist, 0.2, 0.0, 0.0, 0.4, 0.0])

    def gap(waist: float) -> float:
        return kin.min_arm_arm_distance({"left": left, "right": right(waist)})

    lo, hi = 0.0, 1.2  # arms parallel (far apart) .. turned across (overlapping)
    assert gap(lo) > 0.1 and gap(hi) < 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if gap(mid) > 0.5 * ARM_ARM_CLEARANCE_M:
            lo = mid
        else:
            hi = mid
    res = chk.check({"left": left, "right": right(lo)})
    assert 0.0 < res.min_arm_arm_distance_m < ARM_ARM_CLEARANCE_M
    assert res.hits == ()  # not in contact
    assert not res.ok
    far = chk.check({"left": left, "right": right(0.0)})
    assert far.ok and far.min_arm_arm_distance_m > ARM_ARM_CLEARANCE_M


def test_only_the_moving_arms_contacts_with_the_wire_count(kin: DualArmKinematics) -> None:
    """The right arm's open fingers around a released wire: the left arm may still move (its
    path and its start are judged on its own contacts), while the right arm may not."""
    chk = ArmCollisionChecker(kin, _env(None))
    q = np.array([0.0, 0.2, 0.0, 0.0, 0.4, 0.0])
    p = kin.fk("right", q)[:3, 3]
    nodes = np.column_stack([np.full(11, p[0]), p[1] + np.linspace(-0.3, 0.3, 11),
                             np.full(11, p[2])])  # through the right arm's pinch point
    chk.set_wire(nodes, 0.0047625)
    both = chk.check({"right": q, "left": HOME})
    assert not both.ok and all(link.startswith("right_") for link, _o in both.hits)
    assert chk.check({"right": q, "left": HOME}, moving="left").ok
    assert not chk.check({"right": q, "left": HOME}, moving="right").ok
    q_left = HOME + np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert chk.check_path("left", np.stack([HOME, q_left]), q)[0]
    plan = JointPathPlanner(chk, PlannerParams(seed=0)).plan("left", HOME, q_left, q)
    assert plan.ok and plan.method == "direct", plan.reason
    stuck = JointPathPlanner(chk, PlannerParams(seed=0)).plan("right", q, q + 0.1, HOME)
    assert not stuck.ok and "start in collision" in stuck.reason
