"""Write `vx300s_dual.urdf` and `collisions.json`: two ViperX 300s arms on their bases.

Run `python -m models.robot.generate_urdf` after changing a number here; the generated files are
committed. Kinematics follow `rig.md` (the manufacturer's description). Collision geometry uses
only URDF primitives (box, cylinder) so that both MuJoCo and pinocchio/placo read it.
Masses are the manufacturer's link masses; inertias are those of the collision primitives.

Conventions chosen here (documented in docs/rig.md):
- Bases stand on the table top, z = 0 (the world origin is midway between them on that plane).
- Fingers: prismatic, each joint value is the finger's distance from the gripper centre line
  (0.021 .. 0.057 m; left finger slides along +y of the gripper link, right along -y). The pad's
  inner face sits 0.020 m inboard of the joint value, so the pad-to-pad opening is
  2 * (q - 0.020) = 0.002 .. 0.074 m.
- Tool frame `<side>_ee_pinch`: 0.1 m along the gripper link's x axis.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
BASE_Y_M = {"left": 0.1778, "right": -0.1778}
PINCH_X_M = 0.1
FINGER_LIMITS_M = (0.021, 0.057)
FINGER_PAD_INSET_M = 0.020  # joint value minus pad inner face distance from the centre line
FINGER_ORIGIN_X_M = 0.065  # finger carriage origin along the gripper link x
FINGER_EFFORT_N = 20.0
FINGER_VELOCITY_M_S = 0.2


@dataclass(frozen=True)
class Joint:
    name: str
    parent: str
    child: str
    axis: tuple[float, float, float]
    xyz: tuple[float, float, float]
    lower: float
    upper: float
    effort: float
    velocity: float


# (joint, parent link, child link, axis, origin in parent, lower, upper, effort [N m])
ARM_JOINTS: tuple[Joint, ...] = (
    Joint("waist", "base_link", "shoulder_link", (0, 0, 1), (0, 0, 0.079),
          -3.14158, 3.14158, 10.0, math.pi),
    Joint("shoulder", "shoulder_link", "upper_arm_link", (0, 1, 0), (0, 0, 0.04805),
          -1.85005, 1.25664, 20.0, math.pi),
    Joint("elbow", "upper_arm_link", "upper_forearm_link", (0, 1, 0), (0.05955, 0, 0.3),
          -1.76278, 1.6057, 15.0, math.pi),
    Joint("forearm_roll", "upper_forearm_link", "lower_forearm_link", (1, 0, 0), (0.2, 0, 0),
          -3.14158, 3.14158, 2.0, math.pi),
    Joint("wrist_angle", "lower_forearm_link", "wrist_link", (0, 1, 0), (0.1, 0, 0),
          -1.8675, 2.23402, 5.0, math.pi),
    Joint("wrist_rotate", "wrist_link", "gripper_link", (1, 0, 0), (0.069744, 0, 0),
          -3.14158, 3.14158, 1.0, math.pi),
)

# link -> mass [kg] (manufacturer's description, gripper parts lumped into gripper_link)
MASS_KG = {
    "base_link": 0.969, "shoulder_link": 0.798, "upper_arm_link": 0.792,
    "upper_forearm_link": 0.322, "lower_forearm_link": 0.414, "wrist_link": 0.115,
    "gripper_link": 0.251, "left_finger_link": 0.016, "right_finger_link": 0.016,
}

Shape = tuple[str, tuple[float, ...], tuple[float, float, float], tuple[float, float, float]]
HALF_PI = math.pi / 2
_UPPER_PITCH = math.atan2(0.05955, 0.3)
_UPPER_LEN = math.hypot(0.05955, 0.3)

# link -> collision primitives: (type, size, xyz, rpy). box size = full extents; cylinder =
# (radius, length) along its local z.
GEOMS: dict[str, list[Shape]] = {
    "base_link": [("box", (0.14, 0.13, 0.065), (0.0, 0.0, 0.0325), (0.0, 0.0, 0.0))],
    "shoulder_link": [("cylinder", (0.045, 0.07), (0.0, 0.0, 0.01), (0.0, 0.0, 0.0))],
    "upper_arm_link": [("cylinder", (0.032, _UPPER_LEN), (0.05955 / 2, 0.0, 0.15),
                        (0.0, _UPPER_PITCH, 0.0))],
    "upper_forearm_link": [("cylinder", (0.03, 0.2), (0.1, 0.0, 0.0), (0.0, HALF_PI, 0.0))],
    "lower_forearm_link": [("cylinder", (0.027, 0.1), (0.05, 0.0, 0.0), (0.0, HALF_PI, 0.0))],
    "wrist_link": [("box", (0.06, 0.045, 0.05), (0.035, 0.0, 0.0), (0.0, 0.0, 0.0))],
    "gripper_link": [("box", (0.055, 0.13, 0.045), (0.0375, 0.0, 0.0), (0.0, 0.0, 0.0))],
    # pad: 0.045 along x centred on the pinch point, 0.012 thick, 0.025 tall; its inner face is
    # FINGER_PAD_INSET_M inboard of the finger origin.
    "left_finger_link": [("box", (0.045, 0.012, 0.025),
                          (PINCH_X_M - FINGER_ORIGIN_X_M, -(FINGER_PAD_INSET_M - 0.006), 0.0),
                          (0.0, 0.0, 0.0))],
    "right_finger_link": [("box", (0.045, 0.012, 0.025),
                           (PINCH_X_M - FINGER_ORIGIN_X_M, FINGER_PAD_INSET_M - 0.006, 0.0),
                           (0.0, 0.0, 0.0))],
}


def _inertia(mass: float, shape: Shape) -> tuple[float, float, float]:
    kind, size = shape[0], shape[1]
    if kind == "box":
        a, b, c = size
        return (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12,
                mass * (a * a + b * b) / 12)
    r, h = size
    side = mass * (3 * r * r + h * h) / 12
    return (side, side, mass * r * r / 2)


def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def _link(name: str, local: str) -> str:
    lines = [f'  <link name="{name}">']
    shapes = GEOMS.get(local, [])
    mass = MASS_KG.get(local)
    if mass is not None and shapes:
        shape = shapes[0]
        ixx, iyy, izz = _inertia(mass, shape)
        lines += [
            "    <inertial>",
            f'      <origin xyz="{_fmt(shape[2])}" rpy="{_fmt(shape[3])}"/>',
            f'      <mass value="{mass}"/>',
            f'      <inertia ixx="{ixx:.9g}" ixy="0" ixz="0" iyy="{iyy:.9g}" iyz="0"'
            f' izz="{izz:.9g}"/>',
            "    </inertial>",
        ]
    for kind, size, xyz, rpy in shapes:
        geo = (f'<box size="{_fmt(size)}"/>' if kind == "box"
               else f'<cylinder radius="{size[0]:.9g}" length="{size[1]:.9g}"/>')
        for tag in ("visual", "collision"):
            lines += [f"    <{tag}>", f'      <origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>',
                      f"      <geometry>{geo}</geometry>", f"    </{tag}>"]
    lines.append("  </link>")
    return "\n".join(lines)


def _joint(name: str, kind: str, parent: str, child: str, xyz: tuple[float, ...],
           axis: tuple[float, ...] | None = None, limit: tuple[float, float, float, float] |
           None = None) -> str:
    lines = [f'  <joint name="{name}" type="{kind}">', f'    <parent link="{parent}"/>',
             f'    <child link="{child}"/>', f'    <origin xyz="{_fmt(xyz)}" rpy="0 0 0"/>']
    if axis is not None:
        lines.append(f'    <axis xyz="{_fmt(axis)}"/>')
    if limit is not None:
        lo, hi, effort, vel = limit
        lines.append(f'    <limit lower="{lo:.9g}" upper="{hi:.9g}" effort="{effort:.9g}"'
                     f' velocity="{vel:.9g}"/>')
    lines.append("  </joint>")
    return "\n".join(lines)


def urdf_text() -> str:
    parts = ['<?xml version="1.0"?>',
             "<!-- Generated by models/robot/generate_urdf.py; edit that file, not this. -->",
             '<robot name="vx300s_dual">',
             "  <mujoco>",
             '    <compiler fusestatic="false" discardvisual="true" strippath="false"/>',
             "  </mujoco>",
             '  <link name="world"/>']
    for side, y in BASE_Y_M.items():
        p = f"{side}_"
        parts.append(_joint(f"{p}base_joint", "fixed", "world", f"{p}base_link", (0, y, 0)))
        parts.append(_link(f"{p}base_link", "base_link"))
        for j in ARM_JOINTS:
            parts.append(_link(f"{p}{j.child}", j.child))
            parts.append(_joint(f"{p}{j.name}", "revolute", f"{p}{j.parent}", f"{p}{j.child}",
                                j.xyz, j.axis, (j.lower, j.upper, j.effort, j.velocity)))
        for finger, sign in (("left", 1.0), ("right", -1.0)):
            link = f"{finger}_finger_link"
            parts.append(_link(f"{p}{link}", link))
            parts.append(_joint(f"{p}{finger}_finger", "prismatic", f"{p}gripper_link",
                                f"{p}{link}", (FINGER_ORIGIN_X_M, 0, 0), (0, sign, 0),
                                (*FINGER_LIMITS_M, FINGER_EFFORT_N, FINGER_VELOCITY_M_S)))
        parts.append(f'  <link name="{p}ee_pinch"/>')
        parts.append(_joint(f"{p}ee_pinch_joint", "fixed", f"{p}gripper_link", f"{p}ee_pinch",
                            (PINCH_X_M, 0, 0)))
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


# Links of one arm, base first. Adjacent links (parent-child) never collide meaningfully.
ARM_LINKS = ("base_link", "shoulder_link", "upper_arm_link", "upper_forearm_link",
             "lower_forearm_link", "wrist_link", "gripper_link", "left_finger_link",
             "right_finger_link")
_REACHING = ("upper_forearm_link", "lower_forearm_link", "wrist_link", "gripper_link",
             "left_finger_link", "right_finger_link")
_SELF = (("base_link", ("lower_forearm_link", "wrist_link", "gripper_link", "left_finger_link",
                        "right_finger_link")),
         ("shoulder_link", ("lower_forearm_link", "wrist_link", "gripper_link",
                            "left_finger_link", "right_finger_link")),
         ("upper_arm_link", ("wrist_link", "gripper_link", "left_finger_link",
                             "right_finger_link")))


def collision_pairs() -> list[list[str]]:
    """Pairs placo checks: every reaching link of one arm against the other arm's links from the
    upper arm out, plus each arm's wrist and gripper against its own base, shoulder and upper arm.
    """
    pairs: list[list[str]] = []
    others = ("upper_arm_link",) + _REACHING
    for a in _REACHING:
        for b in others:
            pair = sorted([f"left_{a}", f"right_{b}"])
            if pair not in pairs:
                pairs.append(pair)
    for a in others:
        for b in _REACHING:
            pair = sorted([f"left_{a}", f"right_{b}"])
            if pair not in pairs:
                pairs.append(pair)
    for side in BASE_Y_M:
        for a, bs in _SELF:
            for b in bs:
                pairs.append([f"{side}_{a}", f"{side}_{b}"])
    return pairs


def main() -> None:
    (HERE / "vx300s_dual.urdf").write_text(urdf_text())
    (HERE / "collisions.json").write_text(json.dumps(collision_pairs(), indent=1) + "\n")


if __name__ == "__main__":
    main()
