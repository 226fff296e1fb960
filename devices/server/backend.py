"""`RigBackend`: the contract between the device server and a rig (simulated or real).

`DeviceServer` (devices/server/device_server.py) serves any object with these members over
Zenoh: the MuJoCo `devices.rig.sim.SimRig`, the kinematic `devices.server.fake_rig.FakeRig` of
the unit tests, and the real rig's drivers (Dynamixel arms, RealSense camera) when they come.
The server never looks past this Protocol, so a driver author implements exactly this.

Units are SI: seconds, metres, radians, newtons, newton metres; depth images in millimetres.
Frames: the world frame is docs/rig.md's (origin on the table top midway between the two robot
bases, +x toward the panel, +y to the robots' left, +z up); camera frames use OpenCV axes (x
right, y down, z forward) and `T_a_b` maps points in frame b into frame a
(perception/frame.py). Joint vectors are in `devices.client.interfaces.ARM_JOINTS` order
(waist, shoulder, elbow, forearm_roll, wrist_angle, wrist_rotate), zero as in the URDF.

Threading: the server calls every member from its one sim thread, never two at once, so a
backend needs no locks; one exception: diagnostics read `time_s` from a Zenoh thread (keep it a
plain float). `close` is the sim thread's last call, after its loop stopped (the device process;
from the main thread only when the sim thread never ran). No call may block for long: the sim
thread also answers every query and publishes the arms' state (a thread silent for
DeviceServer.watchdog_s withdraws the devices' liveliness).

Clock: the server advances the backend with `step(dt_s)` (CONTROL_DT_S, 5 ms) and reads
`time_s` for every stamp. Without `--realtime` it steps as fast as it can while a goal runs, so a
hardware backend, whose clock is the wall clock, must be served with `realtime=True`.

Errors: a member raising `models.errors.WireclearError` (InputError, CameraFault...) answers
the query with an "invalid" error reply naming the problem; any other exception is an "internal"
error reply, counted, and the server keeps serving. A goal the rig refuses (e-stop, a limit)
is not an exception: `start_*` return the reason, which becomes a "rejected" reply.

The sim-only members (`reset`, `ground_truth`, `set_fault`) serve the `sim/*` keys that
evaluation and the launcher use; a real rig may raise WireclearError from them.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from devices.client.interfaces import ArmState, GoalStatus, GripperAction, JointTrajectory, Side
from perception.frame import RGBDFrame

GoalProgress = tuple[GoalStatus, float, str]
"""(status, progress in [0, 1], message) of an arm's latest goal of one kind."""


class RigBackend(Protocol):
    """What the device server needs from a rig. Every `side` is "left" or "right"."""

    # --- clock and lifecycle --------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """The rig's clock [s]: 0 at construction and after `reset`, advanced by `step`. Every
        ArmState, frame and goal stamp is on this clock."""
        ...

    def step(self, dt_s: float) -> None:
        """Advance the rig by `dt_s` seconds of its clock (0 <= dt_s; the server passes 0.005):
        physics (sim), trajectory tracking, gripper drives, goal statuses. A hardware backend
        runs one control cycle (read the servos, write the set points) and advances `time_s`."""
        ...

    def reset(self, scenario: object) -> None:
        """Start over: rebuild the world for `scenario`, arms at home, grippers open, no goals,
        no faults, e-stop released, `time_s` back to 0. The server has aborted its goals first.
        `scenario` is opaque to the server: what its `parse_scenario` returned for the SPEC of a
        sim/reset request (a devices.rig.scenario_spec.Scenario for the SimRig; the SPEC string
        itself for the FakeRig). Raise InputError for one this rig cannot take."""
        ...

    def close(self) -> None:
        """Release what the rig holds (renderers' GL contexts, serial ports, USB devices). Called
        once, from the sim thread once its loop stopped (so a GL context is freed on the thread
        that rendered with it), or from the main thread when the sim thread never ran; the rig
        is not used afterwards. Raising makes the device process exit 1."""
        ...

    # --- arms -----------------------------------------------------------------------------
    def arm_state(self, side: Side) -> ArmState:
        """The arm's state now, stamped `time_s`: joint positions q_rad (6,) [rad], velocities
        qd_rad_s (6,) [rad/s], servo torques effort_Nm (6,) [N m], the gripper's opening between
        the finger pads [m] and squeeze gripper_effort_N [N], and whether the e-stop is
        engaged. Published every 10 ms of rig time per arm: cheap, never blocks."""
        ...

    def start_trajectory(self, side: Side, trajectory: JointTrajectory) -> str | None:
        """Start tracking `trajectory` on one arm; None when accepted, else why it was refused
        (e.g. "e-stop is engaged"). trajectory.t_s (M,) [s] counts from now (acceptance),
        strictly increasing, t_s[0] >= 0; trajectory.q_rad (M, 6) [rad]. Positions are
        interpolated linearly in time, from the current position when t_s[0] > 0. An accepted
        goal preempts the arm's running trajectory (which ends CANCELED). The server has
        checked shapes, finiteness, joint limits, the velocity limit and the gap to the current
        position (devices.protocol.messages.trajectory_arrays, GoalBook._check_start)."""
        ...

    def trajectory_status(self, side: Side) -> GoalProgress:
        """The arm's latest trajectory goal: ACTIVE while it runs; SUCCEEDED once the last
        point's time has passed and the joints reached it; ABORTED (tracking error, e-stop,
        timeout) or CANCELED with the reason in the message. Before any goal: a terminal status.
        Polled after every step; a goal ends when this is terminal at a time_s later than its
        acceptance (a terminal status left over from the previous goal is ignored until then)."""
        ...

    def cancel_trajectory(self, side: Side) -> None:
        """Stop the running trajectory goal (status CANCELED) and hold the current position;
        nothing when none runs."""
        ...

    def start_gripper(self, side: Side, command: GripperAction,
                      max_force_N: float) -> str | None:
        """Drive the gripper; None when accepted, else why it was refused. "open": open fully;
        "close": close until the squeeze reaches max_force_N [N] (0 < max_force_N <=
        devices.protocol.messages.MAX_GRIPPER_FORCE_N, checked by the server) or the fingers
        meet. Preempts the arm's running gripper goal."""
        ...

    def gripper_status(self, side: Side) -> GoalProgress:
        """The arm's latest gripper goal, as `trajectory_status`: SUCCEEDED when the fingers
        stopped (opened fully, or squeezing at max_force_N / closed)."""
        ...

    def gripper_result(self, side: Side) -> dict[str, float | bool]:
        """Extra fields of the last gripper goal's result, merged into GoalResult.result next to
        q_rad, gripper_opening_m and gripper_effort_N (SimRig: opening_m [m], effort_N [N],
        grasped: something stopped the fingers); may be empty."""
        ...

    def cancel_gripper(self, side: Side) -> None:
        """Stop the running gripper goal (status CANCELED); the fingers hold as they are."""
        ...

    def estop(self, on: bool) -> None:
        """Engage (True) or release the e-stop. Engaged: every running goal on both arms stops
        (the server reports them ABORTED, "e-stop"), the arms hold where they are, `start_*`
        refuse new goals and ArmState.estop is True. Released: goals are accepted again."""
        ...

    # --- camera ---------------------------------------------------------------------------
    def capture(self) -> RGBDFrame:
        """One colour + depth pair, stamped `time_s`: rgb (H, W, 3) uint8 RGB; depth_mm
        (H_d, W_d) uint16 [mm], 0 = no depth; pinhole intrinsics K_rgb, K_depth [px];
        T_rgb_depth (4, 4): depth-sensor points -> RGB-sensor frame [m]; T_world_rgb (4, 4):
        RGB-sensor points -> world frame [m]. Raise WireclearError (e.g. CameraFault) when no
        frame could be taken: that capture is aborted with the message. The D435i at full
        resolution (1920x1080 RGB, 1280x720 depth) should take under 300 ms."""
        ...

    # --- world model and the sim-only keys ------------------------------------------------
    def world_model(self) -> dict[str, object]:
        """What a robot may know of the fixed scene: the scene-file object (models/geometry/
        scene.py schema: version, units "m", panel, floor, obstacles, target, end_effector), in
        the world frame [m]. A "wire" entry, if present, is removed before it is served."""
        ...

    def ground_truth(self) -> dict[str, object]:
        """Sim-only truth for evaluation, world frame [m]: rod_points_m (N, 3),
        marker_points_m, target_pose, contacts, max_strain, verdict, ... Values are builtins,
        numpy arrays and scalars, or dataclasses (the server turns them into msgpack)."""
        ...

    def set_fault(self, name: str, params: dict[str, object]) -> dict[str, object]:
        """Sim-only fault injection; returns what was applied. SimRig: the table in
        devices/rig/faults.py (camera_drop, depth_corrupt, rgb_blackout, gripper_slip, arm_hung,
        estop, clear); FakeRig: freeze, raise, stall. Raise InputError naming the field for an
        unknown fault or bad params."""
        ...


@runtime_checkable
class HoldingRig(Protocol):
    """A rig that holds its arms when the executive goes (its liveliness token lost): the real
    rig's drivers. The sim does not: a test's executive may pause under load, and the sim's arms
    cannot hurt anyone."""

    def hold(self, reason: str) -> None:
        """Stop every goal (ABORTED with `reason`) and hold where the arms are."""
        ...

