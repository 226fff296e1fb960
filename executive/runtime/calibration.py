"""Hand-eye calibration of the fixed colour camera (eye-to-hand), as the executive runs it.

One arm carries the ChArUco plate (perception.calibration: BOARD, T_TOOL_BOARD) through a fixed,
deterministic set of tool poses in front of the camera (`tool_poses`), planned collision-free
against the world model by the motion planner the skills use (models.motion.planner), plus a
keep-out slab in front of the panel where the wire hangs. At each pose it waits for the arm to
stand still, reads the measured joints, captures a frame and detects the board's corners; the
solver (perception.calibration.solve_camera) then takes the camera pose from all poses at once,
from forward kinematics on the measured joints alone: the frames' own T_world_rgb is never read.
The arm then goes back to where it started. `wireclear calibrate` (executive.cli.calibrate) and
the evaluation's trials run it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import (
    SIDES,
    ArmClient,
    ArmState,
    GoalStatus,
    JointTrajectory,
    Side,
)
from executive.runtime.capture import CaptureError
from executive.runtime.capture import capture_frame as _capture
from models.errors import InputError, WireclearError
from models.geometry.scene import Box, Scene
from models.geometry.world import CameraMount, WorldModel, parse_world_model, with_camera
from perception.calibration import (
    BOARD,
    T_TOOL_BOARD,
    CalibrationError,
    CameraCalibration,
    PoseObservation,
    detect_charuco,
    solve_camera,
)
from perception.frame import Intrinsics

if TYPE_CHECKING:
    from executive.runtime.launch import Devices
    from models.motion.planner import MotionPlanner

F64 = npt.NDArray[np.float64]

POSES_RANGE = (10, 20)
DEFAULT_POSES = 15
# The pose set (board centre and tilt), for the left arm; the right arm's is mirrored in y.
POSE_CENTRE_M = (0.15, 0.10, 0.36)  # the middle pose's board centre, world [m]
POSE_HALF_EXTENT_M = (0.07, 0.08, 0.06)  # the offsets below are in these units
# (dx, dy, dz, yaw, pitch, roll): offsets in POSE_HALF_EXTENT_M, angles [deg] about world z (the
# board turned left/right), the board's x axis (tipped up/down) and its normal (in-plane), each
# from the board facing the camera squarely. Corners of the box and its face centres first, so
# that any prefix of 10 or more spreads over the volume; neighbours are near each other.
POSE_PATTERN: tuple[tuple[float, float, float, float, float, float], ...] = (
    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (-1.0, -1.0, -1.0, 22.0, -18.0, 10.0),
    (-1.0, 1.0, -1.0, -22.0, -18.0, -10.0),
    (-1.0, 1.0, 1.0, -22.0, 18.0, 10.0),
    (-1.0, -1.0, 1.0, 22.0, 18.0, -10.0),
    (1.0, -1.0, 1.0, -22.0, 18.0, 10.0),
    (1.0, 1.0, 1.0, 22.0, 18.0, -10.0),
    (1.0, 1.0, -1.0, 22.0, 12.0, 10.0),
    (1.0, -1.0, -1.0, -22.0, 12.0, -10.0),
    (0.0, 0.0, 1.4, 0.0, 22.0, 0.0),
    (0.0, 1.3, 0.0, 25.0, 0.0, 15.0),
    (0.0, -1.3, 0.0, -25.0, 0.0, -15.0),
    (1.4, 0.0, 0.0, 0.0, 0.0, 20.0),
    (-1.4, 0.0, 0.0, 0.0, 0.0, -20.0),
    (0.0, 0.0, -1.4, 0.0, -22.0, 0.0),
    (-0.5, 0.6, 0.5, 12.0, -10.0, 0.0),
    (0.5, -0.6, -0.5, -12.0, 10.0, 0.0),
    (0.6, 0.6, -0.6, -15.0, 15.0, -8.0),
    (-0.6, -0.6, 0.6, 15.0, -15.0, 8.0),
    (0.0, 0.0, 0.0, 18.0, 18.0, 0.0),
)
# the arm keeps out of this deep a slab in front of the panel face, where the wire hangs (the
# world model has no wire; the sim's wire comes out to ~0.16 m from the face)
KEEP_OUT_FROM_PANEL_M = 0.18
MOVE_TIMEOUT_S = 60.0  # [s] wall time for one motion
STILL_SPEED_RAD_S = 2e-3  # the arm counts as still below this joint speed
STILL_TIMEOUT_S = 5.0
SETTLE_S = 0.3  # [s] after the goal succeeded, before reading the joints
DRIFT_TOLERANCE_RAD = 2e-4  # joints read before and after the capture must agree this well
STATE_TIMEOUT_S = 10.0
BLEND_SPEED_RAD_S = 0.5
START_TOLERANCE_RAD = 2e-3


class CalibrationRunError(WireclearError):
    """The calibration run could not go on (an arm motion failed, no arm state)."""


@dataclass(frozen=True)
class PoseRecord:
    index: int  # into POSE_PATTERN
    status: str  # "captured" | "unreachable" | "no path" | "no frame"
    corners: int = 0
    reason: str = ""
    q_rad: tuple[float, ...] = ()


@dataclass(frozen=True)
class CalibrationRun:
    calibration: CameraCalibration | None
    error: CalibrationError | None  # the solver's refusal, if it refused
    poses: tuple[PoseRecord, ...]
    K_rgb: Intrinsics | None
    elapsed_s: float
    parked: bool  # the arm went back to where it started


def _rot(axis: npt.ArrayLike, deg: float) -> F64:
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    t = math.radians(deg)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.asarray(np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * (K @ K))


def tool_poses(side: Side, n: int, camera_position_m: npt.ArrayLike) -> list[F64]:
    """The first n poses of POSE_PATTERN as T_world_tool for `side`: the board centred on
    POSE_CENTRE_M + offset (y mirrored for the right arm), facing `camera_position_m` (board z,
    into the board, along the line of sight; board y toward the floor), then tilted."""
    if side not in SIDES:
        raise InputError("side", side, "left | right")
    s = 1.0 if side == "left" else -1.0
    cam = np.asarray(camera_position_m, dtype=np.float64)
    T_board_tool = np.linalg.inv(T_TOOL_BOARD)
    half = np.asarray(BOARD.size_m + (0.0,), dtype=np.float64) / 2.0
    out = []
    for dx, dy, dz, yaw, pitch, roll in POSE_PATTERN[:n]:
        e = np.asarray(POSE_HALF_EXTENT_M)
        c = np.asarray(POSE_CENTRE_M) * np.array([1.0, s, 1.0]) + e * np.array([dx, s * dy, dz])
        z = (c - cam) / np.linalg.norm(c - cam)
        down = np.array([0.0, 0.0, -1.0])
        y = down - z * float(down @ z)
        y /= np.linalg.norm(y)
        R = np.stack([np.cross(y, z), y, z], axis=1)
        R = _rot([0.0, 0.0, 1.0], s * yaw) @ _rot(R[:, 0], pitch) @ R @ _rot([0.0, 0.0, 1.0],
                                                                              s * roll)
        T_world_board = np.eye(4)
        T_world_board[:3, :3] = R
        T_world_board[:3, 3] = c - R @ half
        out.append(np.asarray(T_world_board @ T_board_tool))
    return out


def keep_out_scene(world: WorldModel, depth_m: float = KEEP_OUT_FROM_PANEL_M) -> Scene:
    """The world model's scene with a slab `depth_m` deep in front of the panel's face (the face
    toward the robots, -x), as tall and wide as the panel: the arm stays out of the wire's way."""
    panel = world.panel
    half = np.asarray(panel.size_m, dtype=np.float64) / 2.0
    axis = int(np.argmin(panel.size_m))
    R = panel.R_world_box
    normal = R[:, axis] * (-1.0 if R[0, axis] > 0 else 1.0)  # out of the face toward the robots
    size = np.asarray(panel.size_m, dtype=np.float64).copy()
    size[axis] = depth_m
    centre = np.asarray(panel.center_m) + normal * (half[axis] + depth_m / 2.0)
    slab = Box("calibration_keep_out", centre, size, np.asarray(panel.quat_wxyz))
    return dataclasses.replace(world.scene, obstacles=(*world.scene.obstacles, slab))


Pause = Callable[[float], None]  # lets time pass: wall time, or a lockstep rig's sim time


def _state(arm: ArmClient, pause: Pause, timeout_s: float = STATE_TIMEOUT_S) -> ArmState:
    deadline = time.monotonic() + timeout_s
    while True:
        state = arm.read_state()
        if state is not None:
            return state
        if time.monotonic() > deadline:
            raise CalibrationRunError(f"{arm.side} arm: no joint state within {timeout_s:g} s")
        pause(0.01)


def _still(arm: ArmClient, pause: Pause) -> ArmState:
    """The arm's state once it stands still (every joint slower than STILL_SPEED_RAD_S)."""
    pause(SETTLE_S)
    deadline = time.monotonic() + STILL_TIMEOUT_S
    while True:
        state = _state(arm, pause)
        if float(np.max(np.abs(state.qd_rad_s))) < STILL_SPEED_RAD_S:
            return state
        if time.monotonic() > deadline:
            raise CalibrationRunError(f"{arm.side} arm: still moving {STILL_TIMEOUT_S:g} s after "
                                      "its goal")
        pause(0.02)


def _execute(arm: ArmClient, t_s: F64, q_rad: F64, what: str, pause: Pause) -> None:
    """Send a planned joint trajectory and wait for its end (as skills.arm_ops.run_plan does:
    a plan that starts away from where the arm is gets a short blend)."""
    t = np.asarray(t_s, dtype=np.float64)
    q = np.asarray(q_rad, dtype=np.float64)
    if t.size == 0:
        return
    gap = float(np.max(np.abs(q[0] - _state(arm, pause).q_rad)))
    if t[0] <= 0.0 and gap > START_TOLERANCE_RAD:
        t = t + max(0.1, gap / BLEND_SPEED_RAD_S)
    if t.size == 1 and gap <= START_TOLERANCE_RAD:
        return
    handle = arm.send_trajectory(JointTrajectory(t_s=t, q_rad=q))
    deadline = time.monotonic() + MOVE_TIMEOUT_S + float(t[-1])
    while not handle.snapshot().status.done:
        if time.monotonic() > deadline:
            arm.cancel(handle)
            raise CalibrationRunError(f"{arm.side} arm: {what} not done within "
                                      f"{MOVE_TIMEOUT_S + float(t[-1]):.0f} s")
        pause(0.01)
    snap = handle.snapshot()
    if snap.status is not GoalStatus.SUCCEEDED:
        raise CalibrationRunError(f"{arm.side} arm: {what} {snap.status.value}: {snap.message}")


def run_calibration(dev: Devices, world: WorldModel, side: Side, n_poses: int,
                    camera_position_m: npt.ArrayLike | None = None,
                    log: Callable[[str], None] | None = None) -> CalibrationRun:
    """Move `side` through n_poses, capture at each, solve, and park the arm where it started.

    `dev` is an executive.runtime.launch.Devices (arms, camera); `camera_position_m` is where the
    poses aim the board (default: the world model's nominal camera, else the first frame's
    reported pose; either is only an aim). The solver's refusal is returned in `error`; a failed
    motion raises CalibrationRunError (after trying to park)."""
    from models.motion.planner import MotionPlanner
    from models.robot.kinematics import DualArmKinematics

    say = log or (lambda _m: None)
    t0 = time.perf_counter()
    arm: ArmClient = dev.arms[side]
    pause = dev.pause
    q = {s: np.asarray(_state(dev.arms[s], pause).q_rad, dtype=np.float64) for s in SIDES}
    home = q[side].copy()
    kin = DualArmKinematics()
    planner = MotionPlanner(kin, keep_out_scene(world))
    K: Intrinsics | None = None
    if camera_position_m is None:
        if world.camera is not None:
            camera_position_m = world.camera.T_world_rgb[:3, 3]
        else:
            frame, _ms = _capture(dev.camera)
            K, camera_position_m = frame.K_rgb, frame.T_world_rgb[:3, 3]
    records: list[PoseRecord] = []
    observations: list[PoseObservation] = []
    try:
        for i, T_goal in enumerate(tool_poses(side, n_poses, camera_position_m)):
            ik = kin.ik(side, T_goal, q)
            if not ik.success:
                records.append(PoseRecord(i, "unreachable", reason=ik.reason))
                say(f"pose {i + 1}/{n_poses}: unreachable ({ik.reason})")
                continue
            plan = planner.joint_move(side, q, ik.q[side])
            if not plan.ok:
                records.append(PoseRecord(i, "no path", reason=plan.reason))
                say(f"pose {i + 1}/{n_poses}: no collision-free path ({plan.reason})")
                continue
            _execute(arm, plan.t_s, plan.q_rad, f"pose {i + 1}", pause)
            before = _still(arm, pause)
            q = {**q, side: np.asarray(before.q_rad, dtype=np.float64)}
            try:
                frame, _ms = _capture(dev.camera)
                if float(np.max(np.abs(_state(arm, pause).q_rad - before.q_rad))) \
                        > DRIFT_TOLERANCE_RAD:
                    # moved during the capture: read again, capture again
                    before = _still(arm, pause)
                    frame, _ms = _capture(dev.camera)
            except CaptureError as exc:
                records.append(PoseRecord(i, "no frame", reason=str(exc)))
                say(f"pose {i + 1}/{n_poses}: no frame ({exc})")
                continue
            K = frame.K_rgb
            q_meas = np.asarray(before.q_rad, dtype=np.float64)
            q = {**q, side: q_meas}
            detection = detect_charuco(frame.rgb)
            observations.append(PoseObservation(kin.fk(side, q_meas), detection))
            records.append(PoseRecord(i, "captured", corners=len(detection.ids),
                                      q_rad=tuple(float(v) for v in q_meas)))
            say(f"pose {i + 1}/{n_poses}: {len(detection.ids)} corners")
    finally:
        parked = _park(dev, planner, side, home, say)
    calibration: CameraCalibration | None = None
    error: CalibrationError | None = None
    if K is None:
        error = CalibrationError(f"calibration: no pose of {n_poses} could be reached")
    else:
        try:
            calibration = solve_camera(observations, K)
        except CalibrationError as exc:
            error = exc
    return CalibrationRun(calibration, error, tuple(records), K, time.perf_counter() - t0,
                          parked)


def _park(dev: Devices, planner: MotionPlanner, side: Side, home: F64,
          say: Callable[[str], None]) -> bool:
    """Take the arm back to where the run started; False (and said why) if it could not."""
    try:
        q = {s: np.asarray(_state(dev.arms[s], dev.pause).q_rad, dtype=np.float64)
             for s in SIDES}
        if float(np.max(np.abs(q[side] - home))) <= START_TOLERANCE_RAD:
            return True
        plan = planner.joint_move(side, q, home)
        if not plan.ok:
            say(f"park: no collision-free path back ({plan.reason})")
            return False
        _execute(dev.arms[side], plan.t_s, plan.q_rad, "park", dev.pause)
    except WireclearError as exc:
        say(f"park failed: {exc}")
        return False
    say("parked")
    return True




@dataclass(frozen=True)
class SimCalibration:
    """A calibration run on its own fiducial-carrying sim process, for missions that then run on
    a sim of the same scenario: the world model with the calibrated camera (`world`), or the
    refusal (`error`, and `world` is the rig's own, nominal one)."""

    world: WorldModel
    run: CalibrationRun
    error: str | None

    def summary(self, wall_s: float) -> dict[str, object]:
        """What a mission's result or a trial records of it: `wall_s`, and the residual and
        poses used, or the refusal's reason."""
        out: dict[str, object] = {"wall_s": round(wall_s, 3), "error": self.error}
        cal = self.run.calibration
        if self.error is None and cal is not None:
            out.update(residual_px=round(cal.residual_px, 4), poses_used=cal.poses_used,
                       poses_seen=cal.poses_seen)
        return out


def calibrate_on_sim(scenario_spec: str, side: Side = "left", n_poses: int = DEFAULT_POSES,
                     world: WorldModel | None = None, lockstep: bool = False) -> SimCalibration:
    """Start the sim for `scenario_spec` with the plate on `side`, calibrate, stop it. A real
    rig is calibrated once with `wireclear calibrate --out`; on the sim every scenario draws its
    own camera error, so each is calibrated on its own. `lockstep`: the sim advances only with
    the calibration's waits, so a seed gives one calibration (docs/lockstep.md)."""
    from executive.runtime.launch import connect, start_sim  # noqa: PLC0415

    with start_sim(scenario_spec, fiducial=side, lockstep=lockstep) as sim, \
            connect(sim.endpoint, fetch_world=world is None, lockstep=lockstep) as dev:
        base = world if world is not None else parse_world_model(dev.world_model)
        run = run_calibration(dev, base, side, n_poses)
    if run.calibration is None:
        return SimCalibration(base, run, str(run.error))
    cal = run.calibration
    mount = CameraMount(cal.T_world_rgb, "calibrated", cal.residual_px, cal.poses_used)
    return SimCalibration(parse_world_model(with_camera(base, mount)), run, None)
