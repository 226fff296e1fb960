"""The wire protocol between the executive and the device processes (arms, camera, sim control).

One module defines it all: key expressions, versioned message schemas (msgspec structs, msgpack
on the wire, raw bytes for images), and `encode` / `decode` that validate. docs/protocol.md
explains the semantics (which messages are queries and which are publications, and why; the
preempt policy; error replies).

Every message is a msgpack map carrying `type` (the tag) and `version`. `decode` raises
`ProtocolError` whose `code` is one of ERROR_CODES and whose message names the problem.
"""

from __future__ import annotations

import math
import re
import struct
from typing import Any, Literal, TypedDict

import msgspec
import numpy as np

from devices.client.interfaces import ArmState
from models.errors import WireclearError
from perception.frame import Intrinsics as FrameIntrinsics
from perception.frame import RGBDFrame

PROTOCOL_VERSION = 1
DEFAULT_RIG_ID = "sim"
ARM_DEVICES: tuple[str, str] = ("left", "right")
DEVICES: tuple[str, str, str] = ("left", "right", "camera")

# ViperX 300s arm joint limits [rad] (rig.md), in ARM_JOINTS order, and the velocity limit.
JOINT_LIMITS_RAD: tuple[tuple[float, float], ...] = (
    (-3.14158, 3.14158), (-1.85005, 1.25664), (-1.76278, 1.6057),
    (-3.14158, 3.14158), (-1.8675, 2.23402), (-3.14158, 3.14158),
)
JOINT_VELOCITY_LIMIT_RAD_S = math.pi
VELOCITY_TOLERANCE = 1.05  # finite differences of a sampled trajectory may overshoot a little
MAX_TRAJECTORY_POINTS = 100_000
MAX_TRAJECTORY_DURATION_S = 600.0
MAX_GRIPPER_FORCE_N = 50.0

ERROR_CODES = (
    "malformed",  # not msgpack, truncated, or a field of the wrong type
    "version",  # a version this side does not speak
    "unknown_type",  # a type tag nobody knows, or the wrong message for this key
    "invalid",  # well-formed but out of range (NaN, limits, shapes)
    "unknown_device",  # a side / device / key that this process does not serve
    "rejected",  # the device refused a valid goal (e.g. e-stop, fault)
    "internal",  # the handler failed; the process keeps serving
    "no_reply",  # (client side) nobody answered in time
)
_RIG_ID_RE = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


class ProtocolError(WireclearError):
    """A message that cannot be accepted; `code` is one of ERROR_CODES."""

    def __init__(self, code: str, message: str) -> None:
        self.code = code
        self.detail = message
        super().__init__(f"{code}: {message}")


# --- key expressions ---------------------------------------------------------------------------
class Keys:
    """Key expressions for one rig: wireclear/<rig_id>/..."""

    def __init__(self, rig_id: str = DEFAULT_RIG_ID) -> None:
        if not _RIG_ID_RE.match(rig_id):
            raise ProtocolError("invalid", f"rig_id {rig_id!r}: accepted [A-Za-z0-9_-]{{1,64}}")
        self.rig_id = rig_id
        self.root = f"wireclear/{rig_id}"

    def arm(self, side: str, leaf: str) -> str:
        """leaf: state | goal/trajectory | goal/gripper | cancel | feedback | result | status"""
        return f"{self.root}/arm/{side}/{leaf}"

    def camera_capture(self) -> str:
        return f"{self.root}/camera/capture"

    def world(self) -> str:
        return f"{self.root}/world"

    def diagnostics(self) -> str:
        return f"{self.root}/diagnostics"

    def sim(self, leaf: str) -> str:
        """leaf: reset | ground_truth | fault | estop | log | advance"""
        return f"{self.root}/sim/{leaf}"

    def alive(self, device: str) -> str:
        return f"{self.root}/alive/{device}"

    def alive_all(self) -> str:
        return f"{self.root}/alive/*"

    def executive_alive(self) -> str:
        """The executive's liveliness token: a real rig holds its arms when it goes (only the
        executive's user may declare it: not under the read-only `alive/*`)."""
        return f"{self.root}/executive/alive"

    def everything(self) -> str:
        return f"{self.root}/**"

    def relative(self, key: str) -> str | None:
        """'wireclear/sim/camera/capture' -> 'camera/capture'; None if not under this rig."""
        prefix = self.root + "/"
        return key[len(prefix):] if key.startswith(prefix) else None

    def split_arm_key(self, key: str) -> tuple[str, str]:
        """'wireclear/sim/arm/left/goal/gripper' -> ('left', 'goal/gripper')."""
        prefix = f"{self.root}/arm/"
        if not key.startswith(prefix) or "/" not in key[len(prefix):]:
            raise ProtocolError("unknown_device", f"key {key!r} is not an arm key under {prefix}")
        side, leaf = key[len(prefix):].split("/", 1)
        return side, leaf


# --- schemas -------------------------------------------------------------------------------------
class _Msg(msgspec.Struct, tag_field="type", forbid_unknown_fields=False, kw_only=True):
    version: int = PROTOCOL_VERSION


class ArmStateMsg(_Msg, tag="arm_state"):
    side: str
    stamp_s: float
    q_rad: list[float]
    qd_rad_s: list[float]
    effort_Nm: list[float]
    gripper_opening_m: float
    gripper_effort_N: float
    estop: bool = False


class TrajectoryGoal(_Msg, tag="trajectory_goal"):
    goal_id: str
    t_s: list[float]
    q_rad: list[list[float]]


class GripperGoal(_Msg, tag="gripper_goal"):
    goal_id: str
    command: str  # "open" | "close"
    max_force_N: float


class GoalAccepted(_Msg, tag="goal_accepted"):
    goal_id: str
    stamp_s: float
    preempted: str | None = None  # goal_id of the goal this one replaced


class CancelGoal(_Msg, tag="cancel_goal"):
    goal_id: str | None = None  # None: cancel whatever runs on this arm


class CancelReply(_Msg, tag="cancel_reply"):
    canceled: list[str]


class GoalFeedback(_Msg, tag="goal_feedback"):
    goal_id: str
    kind: str  # "trajectory" | "gripper"
    stamp_s: float
    progress: float
    message: str = ""


class GoalResult(_Msg, tag="goal_result"):
    goal_id: str
    kind: str
    status: str  # a terminal devices.client.interfaces.GoalStatus value
    stamp_s: float
    message: str = ""
    result: dict[str, Any] = msgspec.field(default_factory=dict)


class StatusRequest(_Msg, tag="status_request"):
    goal_id: str


class Intrinsics(msgspec.Struct, forbid_unknown_fields=False):
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float


class CaptureRequest(_Msg, tag="capture_request"):
    request_id: str = ""


class CaptureReply(_Msg, tag="capture_reply"):
    request_id: str
    stamp_s: float
    rgb: memoryview  # (H, W, 3) uint8, C order (zero-copy on decode)
    rgb_shape: tuple[int, int, int]
    depth_mm: memoryview  # (H, W) uint16 little-endian, 0 = no depth
    depth_shape: tuple[int, int]
    K_rgb: Intrinsics
    K_depth: Intrinsics
    T_rgb_depth: list[list[float]]
    T_world_rgb: list[list[float]]


class WorldRequest(_Msg, tag="world_request"):
    pass


class WorldReply(_Msg, tag="world_reply"):
    world: dict[str, Any]


class DiagnosticsRequest(_Msg, tag="diagnostics_request"):
    pass


class DiagnosticsReply(_Msg, tag="diagnostics_reply"):
    errors: dict[str, int]
    handled: int
    sim_time_s: float
    real_time_factor: float
    realtime: bool


class ResetRequest(_Msg, tag="reset_request"):
    scenario: str


class GroundTruthRequest(_Msg, tag="ground_truth_request"):
    pass


class CommandLogRequest(_Msg, tag="command_log_request"):
    pass


class FaultRequest(_Msg, tag="fault_request"):
    name: str
    params: dict[str, Any] = msgspec.field(default_factory=dict)


class EstopRequest(_Msg, tag="estop_request"):
    on: bool


class AdvanceRequest(_Msg, tag="advance_request"):
    """Lockstep (a rig started with --lockstep): step the sim to `until_s` once `commands`
    commands from the executive's clients (goals, cancels, status queries, captures) have
    arrived, so that every command takes effect at the sim time it was sent at."""

    until_s: float
    commands: int


class AdvanceReply(_Msg, tag="advance_reply"):
    """The sim time reached, and the last sequence number the rig published on each key since
    the previous advance: the executive waits until its subscribers have seen it."""

    time_s: float
    published: dict[str, int]


_SEQ = struct.Struct("<Q")


def seq_attachment(seq: int) -> bytes:
    """A lockstep rig's message's attachment: its sequence number on its key."""
    return _SEQ.pack(seq)


def seq_from_attachment(data: bytes | None) -> int | None:
    return _SEQ.unpack(data)[0] if data is not None and len(data) == _SEQ.size else None


class SimReply(_Msg, tag="sim_reply"):
    """Reply of every sim-only key: `data` holds what the rig returned."""

    data: dict[str, Any]


class CommandLog(TypedDict):
    """`data` of the sim/log reply: every rig-changing call since the last reset, with the step
    count before it (devices/server/replay.py: RecordingRig writes it, `replay` reads it)."""

    scenario: str  # the SPEC of the last reset (or of the process start)
    dt_s: float  # the server's fixed step [s]
    steps: int  # steps taken since the reset
    truncated: bool  # the log stopped at MAX_ENTRIES: it cannot be replayed
    entries: list[dict[str, Any]]  # {"step": int, "op": str, ...the call's arguments}


class ErrorReply(_Msg, tag="error"):
    code: str
    message: str
    goal_id: str | None = None


Message = (
    ArmStateMsg | TrajectoryGoal | GripperGoal | GoalAccepted | CancelGoal | CancelReply
    | GoalFeedback
    | GoalResult | StatusRequest | CaptureRequest | CaptureReply | WorldRequest | WorldReply
    | DiagnosticsRequest | DiagnosticsReply | ResetRequest | GroundTruthRequest | FaultRequest
    | CommandLogRequest
    | EstopRequest | AdvanceRequest | AdvanceReply | SimReply | ErrorReply
)
_TYPES: dict[str, type] = {t.__struct_config__.tag: t for t in Message.__args__}  # type: ignore


class _Header(msgspec.Struct, forbid_unknown_fields=False):
    type: str
    version: int


_header_decoder = msgspec.msgpack.Decoder(_Header)
_decoders: dict[str, msgspec.msgpack.Decoder[Any]] = {
    tag: msgspec.msgpack.Decoder(t) for tag, t in _TYPES.items()}


def _enc_hook(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, (tuple, set, frozenset)):
        return list(obj)
    raise NotImplementedError(f"cannot encode {type(obj).__name__}")


_encoder = msgspec.msgpack.Encoder(enc_hook=_enc_hook)


def encode(msg: Any) -> bytes:
    """msgpack bytes of one message (numpy arrays inside dicts become lists)."""
    return _encoder.encode(msg)


def decode(data: bytes | bytearray | memoryview, expect: type | tuple[type, ...] | None = None,
           ) -> Any:
    """Decode and check version and type; `expect` names the types this key accepts."""
    try:
        head = _header_decoder.decode(data)
    except msgspec.DecodeError as exc:
        raise ProtocolError("malformed", f"not a wireclear message ({exc})") from None
    except RecursionError:  # msgspec recurses per nesting level (fuzzing: 1,000+ deep)
        raise ProtocolError("malformed", "not a wireclear message (nested too deeply)") from None
    if head.version != PROTOCOL_VERSION:
        raise ProtocolError("version", f"message version {head.version!r}; accepted: "
                            f"{PROTOCOL_VERSION}")
    decoder = _decoders.get(head.type)
    if decoder is None:
        raise ProtocolError("unknown_type", f"message type {head.type[:40]!r}; accepted: "
                            f"{', '.join(sorted(_TYPES))}")
    allowed = expect if isinstance(expect, tuple) else (expect,) if expect else ()
    if allowed and _TYPES[head.type] not in allowed:
        names = ", ".join(t.__struct_config__.tag for t in allowed)  # type: ignore[attr-defined]
        raise ProtocolError("unknown_type", f"message type {head.type!r} on this key; "
                            f"accepted: {names}")
    try:
        return decoder.decode(data)
    except msgspec.ValidationError as exc:
        raise ProtocolError("malformed", f"{head.type}: {exc}") from None
    except msgspec.DecodeError as exc:
        raise ProtocolError("malformed", f"{head.type}: {exc}") from None
    except RecursionError:
        raise ProtocolError("malformed", f"{head.type}: nested too deeply") from None


# --- validation of commands --------------------------------------------------------------------
def check_side(side: str) -> Literal["left", "right"]:
    if side not in ARM_DEVICES:
        raise ProtocolError("unknown_device", f"arm side {side[:40]!r}; accepted: left, right")
    return side  # type: ignore[return-value]


def check_goal_id(goal_id: str) -> None:
    if not 1 <= len(goal_id) <= 64:
        raise ProtocolError("invalid", f"goal_id {goal_id[:40]!r}: accepted 1..64 characters")


def trajectory_arrays(goal: TrajectoryGoal) -> tuple[np.ndarray, np.ndarray]:
    """(t_s (M,), q_rad (M, 6)) after checking shape, finiteness, timing and joint limits."""
    check_goal_id(goal.goal_id)
    m = len(goal.t_s)
    if not 1 <= m <= MAX_TRAJECTORY_POINTS:
        raise ProtocolError("invalid", f"trajectory.t_s: {m} points; accepted 1.."
                            f"{MAX_TRAJECTORY_POINTS}")
    if len(goal.q_rad) != m or any(len(row) != 6 for row in goal.q_rad):
        raise ProtocolError("invalid", f"trajectory.q_rad: accepted {m} rows of 6 joint "
                            "positions (one per t_s)")
    t = np.asarray(goal.t_s, dtype=np.float64)
    q = np.asarray(goal.q_rad, dtype=np.float64)
    if not np.all(np.isfinite(t)):
        raise ProtocolError("invalid", "trajectory.t_s: contains NaN or inf; accepted finite")
    if not np.all(np.isfinite(q)):
        i = int(np.argwhere(~np.isfinite(q))[0, 0])
        raise ProtocolError("invalid", f"trajectory.q_rad[{i}]: contains NaN or inf; "
                            "accepted finite")
    if t[0] < 0.0 or np.any(np.diff(t) <= 0.0) or t[-1] > MAX_TRAJECTORY_DURATION_S:
        raise ProtocolError("invalid", "trajectory.t_s: accepted strictly increasing, t_s[0] "
                            f">= 0, t_s[-1] <= {MAX_TRAJECTORY_DURATION_S:g} s")
    lo = np.array([a for a, _ in JOINT_LIMITS_RAD])
    hi = np.array([b for _, b in JOINT_LIMITS_RAD])
    bad = np.argwhere((q < lo) | (q > hi))
    if bad.size:
        i, j = int(bad[0, 0]), int(bad[0, 1])
        raise ProtocolError("invalid", f"trajectory.q_rad[{i}][{j}] = {q[i, j]:.4f} rad is "
                            f"outside the joint limits [{lo[j]:.4f}, {hi[j]:.4f}]")
    if m > 1:
        speed = np.abs(np.diff(q, axis=0)) / np.diff(t)[:, None]
        vmax = JOINT_VELOCITY_LIMIT_RAD_S * VELOCITY_TOLERANCE
        if np.any(speed > vmax):
            i, j = (int(v) for v in np.argwhere(speed > vmax)[0])
            raise ProtocolError("invalid", f"trajectory segment {i}->{i + 1} joint {j}: "
                                f"{speed[i, j]:.3f} rad/s exceeds the velocity limit "
                                f"{JOINT_VELOCITY_LIMIT_RAD_S:.4f} rad/s")
    return t, q


def check_gripper(goal: GripperGoal) -> None:
    check_goal_id(goal.goal_id)
    if goal.command not in ("open", "close"):
        raise ProtocolError("invalid", f"gripper.command {goal.command[:40]!r}; accepted: "
                            "open, close")
    if not (math.isfinite(goal.max_force_N) and 0.0 < goal.max_force_N <= MAX_GRIPPER_FORCE_N):
        raise ProtocolError("invalid", f"gripper.max_force_N {goal.max_force_N!r}; accepted: "
                            f"0 < force <= {MAX_GRIPPER_FORCE_N:g} N")


def matrix4(rows: list[list[float]], field: str) -> np.ndarray:
    try:
        T = np.asarray(rows, dtype=np.float64)
    except (ValueError, TypeError):  # ragged rows
        raise ProtocolError("invalid", f"{field}: ragged rows; accepted a finite 4x4") from None
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ProtocolError("invalid", f"{field}: shape {T.shape}; accepted a finite 4x4")
    return T


def error_bytes(exc: ProtocolError, goal_id: str | None = None) -> bytes:
    return encode(ErrorReply(code=exc.code, message=exc.detail, goal_id=goal_id))


def decode_error(data: bytes) -> ProtocolError:
    """An error reply's payload as a ProtocolError (a garbled one becomes 'malformed')."""
    try:
        msg = decode(data, ErrorReply)
    except ProtocolError as exc:
        return ProtocolError("malformed", f"unreadable error reply ({exc.detail})")
    return ProtocolError(msg.code, msg.message)


# --- conversions between messages and the executive's types --------------------------------------
def arm_state_msg(side: str, state: ArmState) -> ArmStateMsg:
    return ArmStateMsg(
        side=side, stamp_s=float(state.stamp_s), q_rad=np.asarray(state.q_rad, float).tolist(),
        qd_rad_s=np.asarray(state.qd_rad_s, float).tolist(),
        effort_Nm=np.asarray(state.effort_Nm, float).tolist(),
        gripper_opening_m=float(state.gripper_opening_m),
        gripper_effort_N=float(state.gripper_effort_N), estop=bool(state.estop))


def arm_state_from_msg(msg: ArmStateMsg) -> ArmState:
    vectors = [np.asarray(v, dtype=np.float64) for v in (msg.q_rad, msg.qd_rad_s, msg.effort_Nm)]
    if any(v.shape != (6,) for v in vectors):
        raise ProtocolError("invalid", "arm_state: q_rad, qd_rad_s, effort_Nm need 6 values each")
    return ArmState(float(msg.stamp_s), vectors[0], vectors[1], vectors[2],
                    float(msg.gripper_opening_m), float(msg.gripper_effort_N), bool(msg.estop))


def _intr(k: FrameIntrinsics) -> Intrinsics:
    return Intrinsics(int(k.width), int(k.height), float(k.fx), float(k.fy), float(k.cx),
                      float(k.cy))


def capture_reply(frame: RGBDFrame, request_id: str) -> CaptureReply:
    rgb = np.ascontiguousarray(frame.rgb, dtype=np.uint8)
    depth = np.ascontiguousarray(frame.depth_mm, dtype="<u2")
    return CaptureReply(
        request_id=request_id, stamp_s=float(frame.stamp_s),
        rgb=rgb.data.cast("B"), rgb_shape=(rgb.shape[0], rgb.shape[1], rgb.shape[2]),
        depth_mm=depth.data.cast("B"), depth_shape=(depth.shape[0], depth.shape[1]),
        K_rgb=_intr(frame.K_rgb), K_depth=_intr(frame.K_depth),
        T_rgb_depth=np.asarray(frame.T_rgb_depth, float).tolist(),
        T_world_rgb=np.asarray(frame.T_world_rgb, float).tolist())


def frame_from_capture(msg: CaptureReply) -> RGBDFrame:
    """Writable numpy arrays (one copy out of the message buffer), validated shapes."""
    h, w, c = msg.rgb_shape
    hd, wd = msg.depth_shape
    if min(h, w, hd, wd) <= 0 or c != 3 or len(msg.rgb) != h * w * 3 \
            or len(msg.depth_mm) != hd * wd * 2:
        raise ProtocolError("invalid", f"capture: rgb {len(msg.rgb)} bytes for {msg.rgb_shape}, "
                            f"depth {len(msg.depth_mm)} bytes for {msg.depth_shape}")
    rgb = np.frombuffer(msg.rgb, dtype=np.uint8).reshape(h, w, 3).copy()
    depth = np.frombuffer(msg.depth_mm, dtype="<u2").reshape(hd, wd).astype(np.uint16)
    k = [FrameIntrinsics(i.width, i.height, i.fx, i.fy, i.cx, i.cy)
         for i in (msg.K_rgb, msg.K_depth)]
    frame = RGBDFrame(rgb, depth, k[0], k[1], matrix4(msg.T_rgb_depth, "T_rgb_depth"),
                      matrix4(msg.T_world_rgb, "T_world_rgb"), float(msg.stamp_s))
    try:
        frame.validate()
    except WireclearError as exc:
        raise ProtocolError("invalid", f"capture: {exc}") from None
    return frame
