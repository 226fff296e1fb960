"""The dual-arm URDF: forward kinematics against an independent chain built from rig.md's table,
read by both MuJoCo and placo; limits and names as docs/contracts.md states."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import placo
import pytest

from tests.paths import ROOT

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

ROBOT_DIR = ROOT / "models" / "robot"
URDF = ROBOT_DIR / "vx300s_dual.urdf"
JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate")

# rig.md's table, typed in by hand: axis, origin offset in the parent link, limits [rad].
TABLE = (
    ("z", (0.0, 0.0, 0.079), (-3.14158, 3.14158)),
    ("y", (0.0, 0.0, 0.04805), (-1.85005, 1.25664)),
    ("y", (0.05955, 0.0, 0.3), (-1.76278, 1.6057)),
    ("x", (0.2, 0.0, 0.0), (-3.14158, 3.14158)),
    ("y", (0.1, 0.0, 0.0), (-1.8675, 2.23402)),
    ("x", (0.069744, 0.0, 0.0), (-3.14158, 3.14158)),
)
EFFORT_NM = (10.0, 20.0, 15.0, 2.0, 5.0, 1.0)
BASE_Y = {"left": 0.1778, "right": -0.1778}
PINCH_M = 0.1


def _rot(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def table_fk(side: str, q: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[1, 3] = BASE_Y[side]
    for (axis, offset, _lim), angle in zip(TABLE, q, strict=True):
        step = np.eye(4)
        step[:3, 3] = offset
        step[:3, :3] = _rot(axis, angle)
        T = T @ step
    tool = np.eye(4)
    tool[0, 3] = PINCH_M
    return T @ tool


@pytest.fixture(scope="module")
def mj() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjSpec.from_file(str(URDF)).compile()
    return model, mujoco.MjData(model)


def _random_q(rng: np.random.Generator) -> np.ndarray:
    lo = np.array([lim[0] for _a, _o, lim in TABLE])
    hi = np.array([lim[1] for _a, _o, lim in TABLE])
    return rng.uniform(lo, hi)


@pytest.mark.parametrize("side", ["left", "right"])
def test_mujoco_fk_matches_table(mj: tuple[mujoco.MjModel, mujoco.MjData], side: str) -> None:
    model, data = mj
    rng = np.random.default_rng(11 if side == "left" else 12)
    adr = [model.jnt_qposadr[model.joint(f"{side}_{j}").id] for j in JOINTS]
    for _ in range(50):
        q = _random_q(rng)
        data.qpos[:] = 0.0
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        expected = table_fk(side, q)
        body = data.body(f"{side}_ee_pinch")
        np.testing.assert_allclose(body.xpos, expected[:3, 3], atol=1e-6)
        np.testing.assert_allclose(body.xmat.reshape(3, 3), expected[:3, :3], atol=1e-9)


def test_placo_fk_matches_table() -> None:
    robot = placo.RobotWrapper(str(URDF))
    rng = np.random.default_rng(5)
    for _ in range(20):
        qs = {side: _random_q(rng) for side in BASE_Y}
        for side, q in qs.items():
            for name, value in zip(JOINTS, q, strict=True):
                robot.set_joint(f"{side}_{name}", float(value))
        robot.update_kinematics()
        for side, q in qs.items():
            got = robot.get_T_world_frame(f"{side}_ee_pinch")
            np.testing.assert_allclose(got, table_fk(side, q), atol=1e-6)


def test_limits_names_and_collision_pairs(mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, _data = mj
    text = URDF.read_text()
    for side in BASE_Y:
        for name, (_axis, _off, lim), effort in zip(JOINTS, TABLE, EFFORT_NM, strict=True):
            jid = model.joint(f"{side}_{name}").id
            np.testing.assert_allclose(model.jnt_range[jid], lim, atol=1e-9)
            assert f'effort="{effort:.9g}"' in text
        for finger in ("left_finger", "right_finger"):
            jid = model.joint(f"{side}_{finger}").id
            assert model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_SLIDE
            np.testing.assert_allclose(model.jnt_range[jid], (0.021, 0.057))
    for geom in range(model.ngeom):
        assert int(model.geom_type[geom]) in (int(mujoco.mjtGeom.mjGEOM_BOX),
                                              int(mujoco.mjtGeom.mjGEOM_CYLINDER),
                                              int(mujoco.mjtGeom.mjGEOM_SPHERE))
    pairs = json.loads((ROBOT_DIR / "collisions.json").read_text())
    bodies = {model.body(i).name for i in range(model.nbody)}
    parent = {model.body(i).name: model.body(model.body_parentid[i]).name
              for i in range(model.nbody)}
    for a, b in pairs:
        assert a in bodies and b in bodies
        assert parent[a] != b and parent[b] != a, (a, b)
    cross = [p for p in pairs if p[0].split("_")[0] != p[1].split("_")[0]]
    assert ["left_gripper_link", "right_gripper_link"] in cross


def test_fingers_move_symmetrically_outward(mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = mj
    data.qpos[:] = 0.0
    for side in BASE_Y:
        for finger in ("left_finger", "right_finger"):
            data.qpos[model.jnt_qposadr[model.joint(f"{side}_{finger}").id]] = 0.05
    mujoco.mj_kinematics(model, data)
    for side, y in BASE_Y.items():
        left = data.body(f"{side}_left_finger_link").xpos
        right = data.body(f"{side}_right_finger_link").xpos
        np.testing.assert_allclose(left[1] - y, 0.05, atol=1e-9)
        np.testing.assert_allclose(right[1] - y, -0.05, atol=1e-9)
