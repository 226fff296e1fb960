"""SimRig: the in-process simulated rig (docs/contracts.md, "Simulated rig").

Sim time only: `step(dt_s)` advances physics, trajectory tracking and the grippers; nothing reads
the wall clock, so a run is deterministic for a given scenario and call sequence. The device
server (devices/server/process.py) drives it, one thread at a time (SimRig is not thread-safe).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from devices.client.interfaces import SIDES, ArmState, GoalStatus, JointTrajectory
from devices.rig import layout as L
from devices.rig.arms import ArmDriver
from devices.rig.camera_model import DEPTH_INTRINSICS, RGB_INTRINSICS
from devices.rig.d435_noise import (
    DepthNoiseParams,
    apply_depth_noise,
    apply_realistic_depth,
    rgb_noise,
)
from devices.rig.depth_render import DepthSegRenderer, release_current_context
from devices.rig.extra_targets import blocked
from devices.rig.faults import CameraFault, FaultState, corrupt_depth, parse_fault
from devices.rig.gripper import GripperDriver
from devices.rig.rgb_model import apply_realistic_rgb
from devices.rig.scenario import parse_spec
from devices.rig.scenario_spec import Scenario
from devices.rig.scene_xml import build_model
from devices.rig.sensing import CAPTURE_STREAM, RealisticDraw, draw_realistic
from devices.rig.settle import rod_points, settle
from devices.rig.verdict import VerdictTracker
from devices.rig.wire_rod import wire_properties
from devices.rig.world_model import (  # world_model_dict re-exported: callers import it here
    nominal_camera,
    world_model_dict,
)
from models.errors import InputError
from perception.frame import Intrinsics, RGBDFrame

N_MARKERS = 10
CONTROL_EVERY = 2  # physics steps (2 ms each) per servo update and verdict sample: 250 Hz
MAX_STEP_S = 600.0
_CV_FROM_GL = np.diag([1.0, -1.0, -1.0])  # MuJoCo camera (y up, looks -z) -> OpenCV axes


def _side(side: Any) -> str:
    if side not in SIDES:
        raise InputError("side", side, "left | right")
    return str(side)


class SimRig:
    def __init__(self, scenario: Scenario | str, noise: bool = True, *,
                 fiducial: str | None = None) -> None:
        self.noise = noise
        self.fiducial = fiducial  # the calibration plate's gripper (devices/rig/fiducial.py)
        self._renderers: dict[str, mujoco.Renderer] = {}
        self._depth_renderer: DepthSegRenderer | None = None
        self.reset(scenario)

    # -- lifecycle -------------------------------------------------------------------------
    def reset(self, scenario: Scenario | str | object) -> None:
        """Rebuild the world for a scenario (or a SPEC string), settle the wire, zero the clock.
        Anything else raises InputError (typed `object`: RigBackend.reset's opaque scenario)."""
        if isinstance(scenario, str):
            scenario = parse_spec(scenario)
        if not isinstance(scenario, Scenario):
            raise InputError("scenario", scenario, "a Scenario or a SPEC string")
        self.close()
        self.scenario = scenario
        effects = scenario.effects
        self.look: RealisticDraw | None = draw_realistic(scenario.seed, effects) \
            if effects else None
        # what the rig's configuration says of the camera: fixed per scenario, so drawn once
        self._T_world_rgb_nominal = nominal_camera(scenario)
        built = build_model(scenario, look=self.look, fiducial=self.fiducial)
        self.model = built.model
        self.data = mujoco.MjData(self.model)
        self.rest_lengths = built.rest_lengths
        self.arms: dict[str, ArmDriver] = {s: ArmDriver(self.model, s) for s in SIDES}
        self.grippers: dict[str, GripperDriver] = {s: GripperDriver(self.model, s)
                                                   for s in SIDES}
        for s in SIDES:
            self.arms[s].set_home(self.data)
            self.grippers[s].set_open(self.data)
        mujoco.mj_forward(self.model, self.data)
        self.settle_s = settle(self.model, self.data)
        self._t0 = float(self.data.time)
        self._pending_s = 0.0
        self._captures = 0
        self._estop = False
        self.faults = FaultState()
        self.tracker = VerdictTracker(self.model, self.rest_lengths,
                                      wire_properties(scenario.thickness_m).radius_m,
                                      blocked=blocked(rod_points(self.data), scenario))

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers = {}
        if self._depth_renderer is not None:
            self._depth_renderer.close()
            self._depth_renderer = None

    @property
    def time_s(self) -> float:
        return float(self.data.time) - self._t0

    def step(self, dt_s: float) -> None:
        if isinstance(dt_s, bool) or not isinstance(dt_s, int | float) or \
                not math.isfinite(dt_s) or not 0.0 <= dt_s <= MAX_STEP_S:
            raise InputError("dt_s", dt_s, f"a finite number of seconds in [0, {MAX_STEP_S}]")
        ts = self.model.opt.timestep
        self._pending_s += float(dt_s)
        n = int(math.floor(self._pending_s / ts + 1e-9))
        self._pending_s -= n * ts
        while n > 0:
            k = min(CONTROL_EVERY, n)
            now = self.time_s
            for s in SIDES:
                self.arms[s].control(self.data, now)
                self.grippers[s].control(self.data, now)
            mujoco.mj_step(self.model, self.data, k)
            for s in SIDES:
                self.arms[s].sense_effort(self.data, k * ts)
                self.grippers[s].sense(self.data, k * ts)
            self.tracker.update(self.data, self.time_s, self.data.flexvert_xpos)
            n -= k

    # -- arms ------------------------------------------------------------------------------
    def arm_state(self, side: str) -> ArmState:
        arm, grip = self.arms[_side(side)], self.grippers[side]
        return ArmState(stamp_s=self.time_s, q_rad=arm.q(self.data), qd_rad_s=arm.qd(self.data),
                        effort_Nm=arm.effort(self.data),
                        gripper_opening_m=grip.opening_m(self.data),
                        gripper_effort_N=grip.effort_N(self.data), estop=self._estop)

    def start_trajectory(self, side: str, trajectory: JointTrajectory) -> str | None:
        """None when accepted (a running goal is preempted), else the reason it was rejected."""
        if side not in SIDES:
            return f"side: got {side!r}; accepted: left | right"
        if not isinstance(trajectory, JointTrajectory):
            return "trajectory: not a JointTrajectory"
        return self.arms[side].start(trajectory, self.data, self.time_s)

    def trajectory_status(self, side: str) -> tuple[GoalStatus, float, str]:
        arm = self.arms[_side(side)]
        return arm.status, arm.progress, arm.message

    def cancel_trajectory(self, side: str) -> None:
        self.arms[_side(side)].cancel(self.data)

    def start_gripper(self, side: str, command: str, max_force_N: float) -> str | None:
        if side not in SIDES:
            return f"side: got {side!r}; accepted: left | right"
        if self._estop:
            return "e-stop is engaged"
        return self.grippers[side].start(command, max_force_N, self.time_s)

    def gripper_status(self, side: str) -> tuple[GoalStatus, float, str]:
        g = self.grippers[_side(side)]
        return g.status, g.progress, g.message

    def gripper_result(self, side: str) -> dict[str, Any]:
        return dict(self.grippers[_side(side)].result)

    def cancel_gripper(self, side: str) -> None:
        self.grippers[_side(side)].cancel(self.data)

    def estop(self, on: bool) -> None:
        self._estop = bool(on)
        for s in SIDES:
            self.arms[s].estop = self._estop
            if self._estop:
                self.arms[s].abort(self.data, "e-stop")
                self.grippers[s].cancel(self.data, "e-stop")

    # -- camera ----------------------------------------------------------------------------
    def _renderer(self, key: str, K: Intrinsics) -> mujoco.Renderer:
        r = self._renderers.get(key)
        if r is None:
            r = mujoco.Renderer(self.model, K.height, K.width)
            self._renderers[key] = r
        return r

    def camera_pose(self, name: str) -> np.ndarray:
        """T_world_cam (OpenCV axes) of a MuJoCo camera."""
        T = np.eye(4)
        T[:3, :3] = self.data.cam(name).xmat.reshape(3, 3) @ _CV_FROM_GL
        T[:3, 3] = self.data.cam(name).xpos
        return T

    def render_rgb(self, camera: str = "d435_rgb", K: Intrinsics = RGB_INTRINSICS,
                   scene_option: mujoco.MjvOption | None = None) -> np.ndarray:
        r = self._renderer(f"rgb{K.width}x{K.height}", K)
        if scene_option is None:
            r.update_scene(self.data, camera=camera)
        else:
            r.update_scene(self.data, camera=camera, scene_option=scene_option)
        try:
            return np.asarray(r.render())
        finally:
            release_current_context()  # closed later from another thread (docs: depth_render)

    def render_depth(self) -> tuple[np.ndarray, np.ndarray]:
        """True z-depth [m] (H, W) and segmentation (H, W, 2: object id, mjtObj type), both from
        the depth sensor. Background (no object) is id -1."""
        if self._depth_renderer is None:
            self._depth_renderer = DepthSegRenderer(self.model, "d435_depth",
                                                    DEPTH_INTRINSICS.width,
                                                    DEPTH_INTRINSICS.height)
        return self._depth_renderer.render(self.data)

    def capture(self) -> RGBDFrame:
        index = self._captures
        self._captures += 1
        f = self.faults
        if f.camera_drop:
            f.camera_drop -= 1 if f.camera_drop > 0 else 0
            raise CameraFault("camera: frame dropped (injected fault camera_drop)")
        rng = np.random.default_rng([self.scenario.seed, index])
        rgb = self.render_rgb()
        z, seg = self.render_depth()
        wire = seg[:, :, 1] == int(mujoco.mjtObj.mjOBJ_FLEX)
        params = DepthNoiseParams(f_px=DEPTH_INTRINSICS.fx, enabled=self.noise)
        look = self.look
        # the realistic effects draw from their own stream, so the ideal draws stay as they were
        rng_real = np.random.default_rng([self.scenario.seed, index, CAPTURE_STREAM])
        if look is not None and look.has("depth") and self.noise:
            depth = apply_realistic_depth(z, wire, params, look.depth, rng_real)
        else:
            depth = apply_depth_noise(z, wire, params, rng)
        if look is not None and look.has("rgb") and self.noise:
            rgb = apply_realistic_rgb(rgb, look.rgb, rng_real)
        elif self.noise:
            rgb = rgb_noise(rgb, rng)
        if f.rgb_blackout:
            f.rgb_blackout -= 1 if f.rgb_blackout > 0 else 0
            rgb = np.zeros_like(rgb)
        if f.depth_corrupt:
            f.depth_corrupt -= 1 if f.depth_corrupt > 0 else 0
            depth = corrupt_depth(depth, f.depth_mode, rng)
        T_world_rgb = self.camera_pose("d435_rgb")
        T_world_depth = self.camera_pose("d435_depth")
        # the sensor pair's extrinsics are the factory's (exact); the pose in the world is what
        # the rig's configuration says: the nominal one, not the truth (devices.rig.sensing)
        return RGBDFrame(rgb=rgb, depth_mm=depth, K_rgb=RGB_INTRINSICS, K_depth=DEPTH_INTRINSICS,
                         T_rgb_depth=np.linalg.inv(T_world_rgb) @ T_world_depth,
                         T_world_rgb=self._T_world_rgb_nominal.copy(), stamp_s=self.time_s)

    # -- world model, ground truth, verdict ----------------------------------------------------
    def world_model(self) -> dict[str, Any]:
        return world_model_dict(self.scenario)

    def target_pose(self, index: int = 0) -> dict[str, Any]:
        """Part `index`'s pose (0: the first part, `target`)."""
        b = self.data.body(L.target_body(index))
        return {"position": [float(v) for v in b.xpos],
                "quat_wxyz": [float(v) for v in b.xquat]}

    def ground_truth(self) -> dict[str, Any]:
        rod = rod_points(self.data)
        return {"stamp_s": self.time_s, "rod_points_m": rod.tolist(),
                "T_world_rgb": self.camera_pose("d435_rgb").tolist(),
                "sensing": self.scenario.sensing,
                "marker_points_m": marker_points(rod, N_MARKERS).tolist(),
                "target_pose": self.target_pose(),
                "target_poses": [self.target_pose(k) for k in range(self.scenario.targets)],
                "contacts": dict(self.tracker.pairs),
                "max_strain": self.tracker.max_axial_strain,
                "max_tension_N": self.tracker.max_tension_N,
                "verdict": self.verdict(),
                "faults": self.faults.active(),
                "warnings": [int(v) for v in self.data.warning.number]}

    def verdict(self) -> dict[str, Any]:
        return self.tracker.verdict()

    def set_fault(self, name: str, params: dict[str, Any] | None = None) -> dict[str, Any]:
        name, p = parse_fault(name, params)
        f = self.faults
        if name == "camera_drop":
            f.camera_drop = p["count"]
        elif name == "depth_corrupt":
            f.depth_corrupt, f.depth_mode = p["count"], p["mode"]
        elif name == "rgb_blackout":
            f.rgb_blackout = p["count"]
        elif name == "gripper_slip":
            f.slip[p["side"]] = (p["force_scale"], p["friction_scale"])
            self.grippers[p["side"]].set_slip(p["force_scale"], p["friction_scale"])
        elif name == "arm_hung":
            f.hung.add(p["side"])
            self.arms[p["side"]].hung = True
        elif name == "estop":
            self.estop(p["on"])
        else:  # clear
            for s in SIDES:
                self.grippers[s].set_slip(1.0, 1.0)
                self.arms[s].hung = False
            self.faults = FaultState()
            self.estop(False)
        return {"fault": name, "params": p, "active": self.faults.active()}


def marker_points(rod: np.ndarray, n: int = N_MARKERS) -> np.ndarray:
    """n points evenly spaced by arc length along the rod, ends included."""
    seg = np.linalg.norm(np.diff(rod, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, rod[:, i]) for i in range(3)], axis=1)
