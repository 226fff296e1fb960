"""The gripper footprint the rig's world model declares holds the gripper's real silhouette.

The planner judges a wire clear by its distance from the footprint (models/free_space.py); the
motion planner then checks the arm's URDF shapes against the same wire with FCL. A footprint
smaller than the gripper lets the first call a wire clear that the second finds in the way
(0.5 in #19 of the f9f6f42 run: a wire 5 mm outside the 0.12 m rectangle met the 0.13 m
gripper link on every approach)."""

from __future__ import annotations

import itertools

import fcl
import numpy as np
import pytest

from devices.rig import layout as L
from devices.rig.scenario import generate
from devices.rig.sim import world_model_dict
from models.arm_collision import link_shapes
from models.kinematics import DualArmKinematics
from models.planner import ROLLED_SIDE_MARGIN_M
from models.scene import parse_scene
from models.target_grasp import grasp_candidates

GRIPPER = ("gripper_link", "left_finger_link", "right_finger_link")


def _corners(shape: fcl.CollisionGeometry) -> np.ndarray:
    if not isinstance(shape, fcl.Box):
        raise TypeError(f"gripper shapes are boxes, got {type(shape).__name__}")
    half = np.asarray(shape.side, dtype=float) / 2
    return np.array(list(itertools.product(*[(-h, h) for h in half])))


@pytest.mark.parametrize(("roll", "rolled"), [(0.0, False), (180.0, False), (90.0, True),
                                              (-90.0, True)])
def test_the_declared_footprint_holds_the_gripper_on_its_straight_approach(roll, rolled):
    scenario = generate(7, 0.5 * L.INCH, "horizontal")
    world = world_model_dict(scenario)
    ends = np.array([scenario.end_a_m, scenario.end_b_m])
    nodes = ends[0] + np.linspace(0.0, 1.0, 5)[:, None] * (ends[1] - ends[0])
    world["wire"] = {"nodes": nodes.tolist(), "radius": 0.006}
    scene = parse_scene(world)
    ee = scene.end_effector
    half_u, half_v = ee.width_m / 2, ee.height_m / 2  # along world y and z (grasp axis x)
    if rolled:  # the planner's rolled footprint (models.planner, rolled_footprint)
        half_u, half_v = ee.height_m / 2 + ROLLED_SIDE_MARGIN_M, ee.width_m / 2
    grasp = next(g for g in grasp_candidates(scene.target) if g.name == f"roll{roll:+.0f}_pitch+0")
    kin = DualArmKinematics()
    q0 = {"left": np.zeros(6), "right": np.zeros(6)}
    ik = kin.ik("left", grasp.T_world_grasp, q0)
    assert ik.success, ik.reason
    kin.set_configuration(ik.q)
    shapes = [s for s in link_shapes(str(kin.urdf_path))
              if s.link in {f"left_{g}" for g in GRIPPER}]
    assert len(shapes) == 3
    rel = []
    for s in shapes:
        T = kin.frame_pose(s.link) @ s.T_link_shape
        rel.append(_corners(s.geometry) @ T[:3, :3].T + T[:3, 3] - scene.target.position_m)
    pts = np.vstack(rel)
    # every corner of the gripper's boxes (fingers fully open) lies inside the footprint,
    # within 1 mm of IK residual
    assert np.abs(pts[:, 1]).max() <= half_u + 1e-3, (np.abs(pts[:, 1]).max(), half_u)
    assert np.abs(pts[:, 2]).max() <= half_v + 1e-3, (np.abs(pts[:, 2]).max(), half_v)
