"""Build the rig's MuJoCo model: the scene MJCF (panel, tracks, glands, socket, target, wire,
cameras, lights) with the robot URDF included, plus servos and finger drives.

One URDF feeds placo and MuJoCo: MuJoCo compiles it (`MjSpec.from_file`), its MJCF worldbody
(both arms on their bases, names unchanged) is included in the scene's worldbody, and
actuators, armature, gravity compensation and contact parameters are then set on the scene's
spec, never by editing the URDF. (MjSpec attach would work too, but an empty name prefix, which
keeps the contract's joint names, makes MuJoCo print a warning.)
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from devices.rig import layout as L
from devices.rig.camera_model import DEPTH_INTRINSICS, RGB_INTRINSICS, camera_poses_world
from devices.rig.scenario_spec import Scenario
from devices.rig.sensing import RealisticDraw
from devices.rig.wire_rod import POISSON, YOUNG_PA, reference_points, wire_properties

ARM_JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate")
EFFORT_NM = (10.0, 20.0, 15.0, 2.0, 5.0, 1.0)
KP = (400.0, 800.0, 600.0, 60.0, 120.0, 30.0)  # [N m / rad]
ARMATURE = (0.06, 0.06, 0.05, 0.01, 0.01, 0.004)  # reflected servo rotor inertia [kg m^2]
FINGER_DAMPING = 60.0  # [N s/m]: closes at ~0.08 m/s under a 5 N drive
FINGER_MAX_FORCE_N = 20.0
TIMESTEP_S = 0.002
STIFF_SOLREF = "0.004 1"
STIFF_SOLIMP = "0.99 0.9999 0.0005"  # contacts
EDGE_SOLIMP = "0.99 0.9999 0.001"  # wire inextensibility: ~0.1 % stretch under gravity
SIDES = ("left", "right")
PINK = "1 0.42 0.71 1"
ORANGE = "1 0.45 0.05 1"


@dataclass(frozen=True)
class BuiltScene:
    model: mujoco.MjModel
    rest_points: np.ndarray  # (N, 3) reference (compiled) rod points
    rest_lengths: np.ndarray  # (N-1,) edge rest lengths


def _v(a: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(f"{float(x):.6g}" for x in a)


def _box(name: str, center: np.ndarray, size: np.ndarray, material: str) -> str:
    return (f'<geom name="{name}" type="box" pos="{_v(center)}" size="{_v(np.asarray(size) / 2)}"'
            f' material="{material}"/>')


def _static_xml(scenario: Scenario) -> str:
    parts = [_box("panel", L.PANEL_CENTER, np.array([L.PANEL_THICK, L.PANEL_WIDTH_Y,
                                                      L.PANEL_HEIGHT_Z]), "wood"),
             _box("panel_side", L.SIDE_CENTER, np.array([L.SIDE_DEPTH_X, L.PANEL_THICK,
                                                         L.PANEL_HEIGHT_Z]), "wood"),
             _box("panel_riser", np.array([L.PANEL_CENTER[0] + 0.05, 0.0,
                                           (L.PANEL_CENTER[2] - L.PANEL_HEIGHT_Z / 2) / 2]),
                  np.array([0.12, L.PANEL_WIDTH_Y,
                            L.PANEL_CENTER[2] - L.PANEL_HEIGHT_Z / 2]), "wood_dark")]
    for name, tr in L.tracks().items():
        extent = np.abs(tr.axis) * 2 * tr.half_length
        size = np.where(extent > 0, extent, L.TRACK_WIDTH)
        size[0] = L.TRACK_THICK
        parts.append(_box(f"track_{name}", tr.center, size, "alu"))
    for label, end, exit_dir in (("a", scenario.end_a_m, scenario.exit_a_dir),
                                 ("b", scenario.end_b_m, scenario.exit_b_dir)):
        e = np.array(exit_dir)
        c = np.array(end) - e * (L.GLAND_LENGTH / 2 + 0.004)  # wire end 4 mm proud of the tip
        parts.append(f'<geom name="gland_{label}" type="cylinder" pos="{_v(c)}"'
                     f' size="{L.GLAND_RADIUS} {L.GLAND_LENGTH / 2}" zaxis="{_v(-e)}"'
                     f' material="gland"/>')
    return "\n      ".join(parts)


def _target_xml(scenario: Scenario) -> str:
    """Every part in its socket: the first as it always was (body `target`), the others
    (`targets=N`) the same part in a socket of its own (`target_2`, `target_3`)."""
    return "\n      ".join(_one_target_xml(np.array(t), k)
                           for k, t in enumerate(scenario.target_positions_m))


def _one_target_xml(t: np.ndarray, index: int) -> str:
    half = L.CUBE_SIZE / 2
    body = L.target_body(index)
    walls = [_box(name, c, size, "socket") for name, c, size in L.socket_walls(t, index)]
    # Target frame: local +x is the grasp axis (world -x), so rotate 180 deg about z.
    return "\n      ".join(walls) + f"""
      <body name="{body}" pos="{_v(t)}" quat="0 0 0 1">
        <joint name="{body}_slide" type="slide" axis="1 0 0" range="0 0.3" frictionloss="1.5"
               damping="2" armature="0.05"/>
        <geom name="{body}_cube" type="box" size="{half} {half} {half}" material="orange"
              mass="0.15" friction="1.2 0.01 0.001" solref="{STIFF_SOLREF}"
              solimp="{STIFF_SOLIMP}"/>
        <site name="{body}_center" size="0.004"/>
      </body>"""


def _rgba(rgb: tuple[float, float, float]) -> str:
    return f"{rgb[0]:.4g} {rgb[1]:.4g} {rgb[2]:.4g} 1"


def _distractors_xml(look: RealisticDraw | None) -> str:
    """Distractor cables (realistic profile): capsule chains on the panel's face that collide
    with nothing (contype = conaffinity = 0), so the wire and the arms behave as without them."""
    if look is None or not look.has("distractors"):
        return ""
    out = []
    for k, d in enumerate(look.distractors):
        pts = np.asarray(d.points_m)
        for i in range(len(pts) - 1):
            out.append(f'<geom name="distractor{k}_{i}" type="capsule" size="{d.radius_m:.4g}"'
                       f' fromto="{_v(pts[i])} {_v(pts[i + 1])}" rgba="{_rgba(d.rgb)}"'
                       f' contype="0" conaffinity="0" group="1"/>')
    return "\n      ".join(out)


def _wire_xml(scenario: Scenario, points: np.ndarray, rgba: str = PINK) -> str:
    props = wire_properties(scenario.thickness_m)
    n = len(points)
    length = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    elements = " ".join(f"{i} {i + 1}" for i in range(n - 1))
    return f"""
      <flexcomp name="wire" type="direct" dim="1" radius="{props.radius_m:.6g}"
                mass="{props.mass_per_length_kg_m * length:.6g}" rgba="{rgba}"
                point="{_v(points.ravel())}" element="{elements}">
        <edge equality="true" solref="{STIFF_SOLREF}" solimp="{EDGE_SOLIMP}"/>
        <elasticity young="{YOUNG_PA:.6g}" poisson="{POISSON}" damping="0.002"/>
        <contact condim="3" friction="1.0 0.005 0.0001" solref="{STIFF_SOLREF}"
                 solimp="{STIFF_SOLIMP}" selfcollide="none"/>
        <pin id="0 1 {n - 2} {n - 1}"/>
      </flexcomp>"""


def _camera_xml() -> str:
    out = []
    for name, K, T in (("d435_depth", DEPTH_INTRINSICS, camera_poses_world()[1]),
                       ("d435_rgb", RGB_INTRINSICS, camera_poses_world()[0])):
        # OpenCV (x right, y down, z forward) -> MuJoCo camera (x right, y up, looks along -z)
        x_axis, y_axis = T[:3, 0], -T[:3, 1]
        fovy = np.degrees(2 * np.arctan(K.height / 2 / K.fy))
        out.append(f'<camera name="{name}" pos="{_v(T[:3, 3])}" xyaxes="{_v(x_axis)} '
                   f'{_v(y_axis)}" fovy="{fovy:.9g}" resolution="{K.width} {K.height}"/>')
    for name, eye, at, fovy in (("overview", (-0.45, 0.95, 1.05), (0.32, 0.0, 0.33), 55.0),
                                ("side", (0.20, 1.35, 0.62), (0.30, 0.0, 0.38), 50.0)):
        x_axis, y_axis = _look_at(np.array(eye), np.array(at))
        out.append(f'<camera name="{name}" pos="{_v(eye)}" xyaxes="{_v(x_axis)} {_v(y_axis)}"'
                   f' fovy="{fovy}"/>')
    return "\n      ".join(out)


def _look_at(eye: np.ndarray, at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo camera x and y axes looking from eye to at with world z up in the image."""
    fwd = (at - eye) / np.linalg.norm(at - eye)
    x_axis = np.cross(fwd, [0.0, 0.0, 1.0])
    x_axis /= np.linalg.norm(x_axis)
    return x_axis, np.cross(x_axis, fwd)


def scene_xml(scenario: Scenario, points: np.ndarray, include_target: bool = True,
              look: RealisticDraw | None = None) -> str:
    """The scene MJCF. `look`: the realistic profile's draw (devices.rig.sensing); with its
    `rgb` effect the wire takes the drawn pink and the key light casts shadows (the arms shade
    the panel and the wire), with `distractors` the extra cables are added. The physics is the
    same with or without it."""
    target = _target_xml(scenario) if include_target else ""
    shaded = look is not None and look.has("rgb")
    wire_rgba = _rgba(look.wire_rgb) if shaded and look is not None else PINK
    shadow = "true" if shaded else "false"
    shadowsize = 4096 if shaded else 0
    return f"""<mujoco model="wireclear_rig">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP_S}" integrator="discrete" solver="Newton" cone="elliptic"
          iterations="50" tolerance="1e-8"/>
  <size memory="64M"/>
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="{shadowsize}" offsamples="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <map znear="0.02" zfar="10"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.58 0.62" rgb2="0.2 0.22 0.25"
             width="64" height="64"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.42 0.42 0.44" rgb2="0.38 0.38 0.4"
             width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
    <material name="wood" rgba="0.80 0.68 0.50 1"/>
    <material name="wood_dark" rgba="0.55 0.45 0.33 1"/>
    <material name="alu" rgba="0.62 0.64 0.67 1"/>
    <material name="gland" rgba="0.15 0.15 0.16 1"/>
    <material name="socket" rgba="0.30 0.30 0.32 1"/>
    <material name="orange" rgba="{ORANGE}"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.1 0.3 1.6" dir="0.2 -0.1 -1" directional="true"
           diffuse="0.55 0.55 0.55" castshadow="{shadow}"/>
    <light name="fill" pos="-0.6 -0.4 0.9" dir="1 0.3 -0.4" directional="true"
           diffuse="0.25 0.25 0.25" castshadow="false"/>
    <geom name="table" type="plane" size="1.2 1.2 0.02" pos="0.2 0 0" material="table"/>
      {_static_xml(scenario)}
      {target}
      {_wire_xml(scenario, points, wire_rgba)}
      {_distractors_xml(look)}
      {_camera_xml()}
  </worldbody>
</mujoco>"""


def _configure_robot(spec: mujoco.MjSpec) -> None:
    for side in SIDES:
        for name, effort, kp, arm in zip(ARM_JOINTS, EFFORT_NM, KP, ARMATURE, strict=True):
            joint = spec.joint(f"{side}_{name}")
            joint.armature = arm
            joint.damping = [0.05, 0.0, 0.0]
            joint.actgravcomp = 1
            joint.actfrclimited = 1
            joint.actfrcrange = [-effort, effort]
            act = spec.add_actuator(name=f"{side}_{name}_servo", target=f"{side}_{name}",
                                    trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=kp, dampratio=1.0)
            act.forcelimited = 1
            act.forcerange = [-effort, effort]
            act.ctrllimited = 1
            act.ctrlrange = list(joint.range)
        for finger in ("left_finger", "right_finger"):
            joint = spec.joint(f"{side}_{finger}")
            joint.armature = 0.05
            joint.damping = [FINGER_DAMPING, 0.0, 0.0]
            act = spec.add_actuator(name=f"{side}_{finger}_drive", target=f"{side}_{finger}",
                                    trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_motor()  # effort (current-limited PWM) mode, as the real gripper
            act.ctrllimited = 1
            act.ctrlrange = [-FINGER_MAX_FORCE_N, FINGER_MAX_FORCE_N]
        spec.add_equality(name=f"{side}_finger_coupling", type=mujoco.mjtEq.mjEQ_JOINT,
                          name1=f"{side}_left_finger", name2=f"{side}_right_finger",
                          solref=[0.01, 1.0])
    for body in spec.bodies:
        body_name = str(body.name)
        if not body_name.startswith(SIDES) or body_name.endswith("base_link"):
            continue
        body.gravcomp = 1.0
        is_finger = "finger" in body_name
        for geom in body.geoms:
            geom.rgba = [0.30, 0.30, 0.32, 1] if is_finger else [0.10, 0.10, 0.11, 1]
            if is_finger:
                geom.friction = [1.5, 0.02, 0.001]
                geom.solref = [0.004, 1.0]
                geom.solimp = [0.99, 0.9999, 0.0005, 0.5, 2.0]
    for side in SIDES:
        # the base is welded to the world, so MuJoCo's parent-child filter does not apply
        spec.add_exclude(bodyname1=f"{side}_base_link", bodyname2=f"{side}_shoulder_link")
        for geom in spec.body(f"{side}_base_link").geoms:
            geom.rgba = [0.10, 0.10, 0.11, 1]


def robot_mjcf() -> str:
    robot = mujoco.MjSpec.from_file(str(L.URDF_PATH))
    robot.compile()
    return str(robot.to_xml())


def _with_robot(scene: str) -> str:
    robot_world = ET.fromstring(robot_mjcf()).find("worldbody")
    root = ET.fromstring(scene)
    world = root.find("worldbody")
    if robot_world is None or world is None:
        raise RuntimeError("robot or scene MJCF without a worldbody")
    world.extend(list(robot_world))
    return ET.tostring(root, encoding="unicode")


def build_spec(scenario: Scenario, include_target: bool = True,
               look: RealisticDraw | None = None, *,
               fiducial: str | None = None) -> tuple[mujoco.MjSpec, np.ndarray]:
    points = reference_points(np.array(scenario.end_a_m), np.array(scenario.end_b_m),
                              scenario.wire_length_m, np.array(scenario.bulge_dir),
                              np.array(scenario.exit_a_dir), np.array(scenario.exit_b_dir))
    spec = mujoco.MjSpec.from_string(_with_robot(scene_xml(scenario, points, include_target,
                                                           look)))
    _configure_robot(spec)
    if fiducial is not None:  # the calibration plate on that gripper (devices/rig/fiducial.py)
        from devices.rig.fiducial import add_fiducial
        add_fiducial(spec, fiducial)
    return spec, points


def build_model(scenario: Scenario, include_target: bool = True,
                look: RealisticDraw | None = None, *,
                fiducial: str | None = None) -> BuiltScene:
    spec, points = build_spec(scenario, include_target, look, fiducial=fiducial)
    model = spec.compile()
    return BuiltScene(model, points, np.linalg.norm(np.diff(points, axis=0), axis=1))
