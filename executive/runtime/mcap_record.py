"""The mission's MCAP record, runs/<time>-<scenario>/mission.mcap, and the live view's messages.

`MissionStream` is a tick observer beside `MissionRecord` (executive.runtime.record): it reads what
the record reads (the tree, the blackboard's typed entries, the arms' states) and writes Foxglove
messages to its sinks: `McapSink` (the file, with the `mcap` package) and, with `wireclear
mission run --live`, `executive.runtime.live.LiveServer` (the same bytes over Foxglove's
WebSocket protocol). The channels (`CHANNELS`) and their JSON schemas
(executive.runtime.foxglove_schemas):

- the camera: every capture's colour image (JPEG) and depth (16UC1, mm) with their calibrations,
  and image annotations (the estimate's nodes and the chosen push on the capture they came from);
- `/tf`: world -> every link of both arms (forward kinematics of the joint states on the URDF,
  models.robot.kinematics), world -> the camera's optical frame (the calibrated pose the mission
  uses, from each frame), colour -> depth sensor;
- the scene: the world model, the arms' URDF boxes and cylinders on their link frames, the
  wire's point cloud and the 20-node estimate, the candidate pushes and the chosen one, the tool
  paths the allocation planned and the ones the arms took;
- joint states of both arms (positions, velocities, efforts, gripper opening and squeeze), every
  planned motion (the blackboard's plans) and every trajectory sent to an arm;
- the behaviour tree: `/bt/status` carries the trace's tick lines one for one (the same content),
  `/bt/tree` the tree's active nodes on every tick that changed one, `/events` the trace's event
  lines, `/log` both as readable lines.

Timestamps are the rig's clock, never the wall clock: a message's log time is the sim (device)
time of the tick it was made on (the `sim_s` the trace's lines carry, as rounded there); the
message's own `timestamp` is the device stamp of what it shows (the capture, the joint state).
Messages made between ticks (the record's start line, a trajectory sent inside a tick, the
events after the last tick) take the next tick's time, or the last one's, so the record spans
exactly the trace's first to last tick line.

The trace, the PNGs and result.json stay the mission's authority: nothing here raises into the
tick loop. A sink that fails (a disk error, say) is dropped with a warning and the mission goes
on; a message that cannot be made is skipped with a warning (once per kind). A mission killed
mid-way leaves an MCAP without its summary, which Foxglove and `mcap recover` still read up to
the last chunk (chunks are kept small for that).
"""

from __future__ import annotations

import base64
import json
import logging
import math
import os
import pathlib
import xml.etree.ElementTree as ET  # noqa: N817 - the stdlib's own idiom
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import IO, Protocol

import cv2
import numpy as np
import numpy.typing as npt
import py_trees
from mcap.writer import CompressionType, Writer
from py_trees.common import Status

from devices.client.interfaces import ARM_JOINTS, SIDES, ArmState, JointTrajectory, Side
from executive.runtime.disk import RecordDisk
from executive.runtime.foxglove_schemas import schema_bytes
from executive.runtime.record import behaviour_path, to_jsonable
from models.geometry.scene import Box, Scene, Sphere, quat_to_matrix
from models.planning.candidate import Candidate
from models.robot.kinematics import DEFAULT_URDF, DualArmKinematics
from perception.frame import Intrinsics, RGBDFrame
from skills.blackboard import (
    CANDIDATE,
    ESTIMATE,
    FRAME,
    MOTIONS,
    PLAN,
    TARGET_WAY,
    AllocatedMotions,
    CandidateChoice,
    CapturedFrame,
    PlanEntry,
    TargetWay,
    WireEstimateEntry,
)
from skills.context import Rig
from skills.services import PlannedMotion, TargetGraspChoice

log = logging.getLogger(__name__)

F64 = npt.NDArray[np.float64]
Json = dict[str, object]
MCAP_NAME = "mission.mcap"
CHUNK_BYTES = 256 * 1024  # a killed mission loses at most the chunk being filled
TF_KEYFRAME_S = 0.5  # /tf again after this much device time even when nothing moved
PATH_STEP_M = 0.005  # an executed tool path gains a point every 5 mm the tool moves
PLANNED_PATH_POINTS = 60  # a planned motion's tool path is drawn through at most this many
JPEG_QUALITY = 90
WORLD = "world"
COLOR_FRAME = "camera_color_optical"
DEPTH_FRAME = "camera_depth_optical"


@dataclass(frozen=True)
class ChannelSpec:
    topic: str
    schema: str  # executive.runtime.foxglove_schemas.SCHEMAS key
    doc: str
    latched: bool = False  # published once: the live view re-sends it to a late subscriber


CHANNELS: tuple[ChannelSpec, ...] = (
    ChannelSpec("/camera/color/compressed", "foxglove.CompressedImage",
                "every capture's colour image (JPEG)"),
    ChannelSpec("/camera/color/calibration", "foxglove.CameraCalibration",
                "the colour sensor's intrinsics", latched=True),
    ChannelSpec("/camera/color/annotations", "foxglove.ImageAnnotations",
                "the wire estimate's nodes and the chosen push on the capture they came from"),
    ChannelSpec("/camera/depth/image", "foxglove.RawImage",
                "every capture's depth image (16UC1, millimetres, 0 = no depth)"),
    ChannelSpec("/camera/depth/calibration", "foxglove.CameraCalibration",
                "the depth sensor's intrinsics", latched=True),
    ChannelSpec("/tf", "foxglove.FrameTransforms",
                "world -> every arm link (FK of the joint states), world -> camera optical "
                "frame (the calibrated pose the mission uses), colour -> depth sensor"),
    ChannelSpec("/world/scene", "foxglove.SceneUpdate",
                "the world model: panel, obstacles, target, floor", latched=True),
    ChannelSpec("/robot/model", "foxglove.SceneUpdate",
                "the arms' URDF visuals (boxes, cylinders) on their link frames", latched=True),
    ChannelSpec("/arms/left/joint_state", "wireclear.ArmJointState",
                "the left arm's state: joints, efforts, gripper opening and squeeze"),
    ChannelSpec("/arms/right/joint_state", "wireclear.ArmJointState",
                "the right arm's state: joints, efforts, gripper opening and squeeze"),
    ChannelSpec("/arms/executed", "foxglove.SceneUpdate",
                "the tool paths the arms took (FK of the joint states), segment by segment"),
    ChannelSpec("/arms/trajectory_goals", "wireclear.TrajectoryGoal",
                "every joint trajectory sent to an arm"),
    ChannelSpec("/wire/cloud", "foxglove.PointCloud",
                "the wire's point cloud (world) behind each estimate"),
    ChannelSpec("/wire/estimate", "foxglove.SceneUpdate",
                "the wire's estimated nodes (20), green when judged good"),
    ChannelSpec("/plan/candidates", "foxglove.SceneUpdate",
                "every ranked clearing candidate: push arrow and predicted wire, by verdict"),
    ChannelSpec("/plan/chosen", "foxglove.SceneUpdate",
                "the candidate being tried: push arrow and predicted wire"),
    ChannelSpec("/plan/motions", "wireclear.PlannedMotions",
                "the motions planned on the blackboard (allocation, a target way), joint space"),
    ChannelSpec("/plan/tool_paths", "foxglove.SceneUpdate",
                "the planned motions' tool paths (FK)"),
    ChannelSpec("/bt/status", "wireclear.BehaviourStatus",
                "trace.jsonl's tick lines, one message each: a behaviour's status change"),
    ChannelSpec("/bt/tree", "wireclear.BehaviourTree",
                "the tree's active (not INVALID) nodes, on every tick that changed a status"),
    ChannelSpec("/events", "wireclear.MissionEvent", "trace.jsonl's event lines"),
    ChannelSpec("/log", "foxglove.Log",
                "the mission's log: leaves starting, succeeding and failing; events"),
)
TOPICS = tuple(c.topic for c in CHANNELS)

Latest = Callable[[str], tuple[int, bytes] | None]


class Sink(Protocol):
    """Where a MissionStream's messages go: `begin` once, `write` per message, `end` once.
    Any of them may raise: the stream then drops the sink."""

    name: str

    def begin(self, channels: Sequence[ChannelSpec], latest: Latest) -> None: ...

    def write(self, topic: str, log_time_ns: int, publish_time_ns: int,
              data: bytes) -> None: ...

    def end(self) -> None: ...


def _open_new(path: pathlib.Path) -> IO[bytes]:
    return open(path, "xb")  # noqa: SIM115 - kept open for the mission; never over a record


class McapSink:
    """mission.mcap: JSON messages with jsonschema schemas, zstd chunks, a `mission` metadata
    record (the trace's start line as strings), fsync'd when the mission ends."""

    name = MCAP_NAME

    def __init__(self, path: pathlib.Path, metadata: Mapping[str, str] | None = None,
                 opener: Callable[[pathlib.Path], IO[bytes]] | None = None) -> None:
        self.path = path
        self._metadata = dict(metadata or {})
        self._opener = opener
        self._fh: IO[bytes] | None = None
        self._writer: Writer | None = None
        self._ids: dict[str, int] = {}
        self._seq: dict[str, int] = {}

    def begin(self, channels: Sequence[ChannelSpec], latest: Latest) -> None:
        self._fh = (self._opener or _open_new)(self.path)
        writer = Writer(self._fh, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
        self._writer = writer
        writer.start(profile="", library="wireclear")
        schema_ids: dict[str, int] = {}
        for spec in channels:
            if spec.schema not in schema_ids:
                schema_ids[spec.schema] = writer.register_schema(
                    name=spec.schema, encoding="jsonschema", data=schema_bytes(spec.schema))
            self._ids[spec.topic] = writer.register_channel(
                topic=spec.topic, message_encoding="json", schema_id=schema_ids[spec.schema],
                metadata={"doc": spec.doc})
        if self._metadata:
            writer.add_metadata("mission", self._metadata)

    def write(self, topic: str, log_time_ns: int, publish_time_ns: int, data: bytes) -> None:
        if self._writer is None:
            raise RuntimeError("mission.mcap: not begun")
        seq = self._seq.get(topic, 0)
        self._seq[topic] = seq + 1
        self._writer.add_message(channel_id=self._ids[topic], log_time=log_time_ns, data=data,
                                 publish_time=publish_time_ns, sequence=seq)

    def end(self) -> None:
        if self._writer is None or self._fh is None:
            return
        self._writer.finish()
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()

    def abandon(self) -> None:
        """After a failure: close the file as it is (what was written stays), add nothing."""
        if self._fh is not None and not self._fh.closed:
            self._fh.close()


# ---- the observer -----------------------------------------------------------------------------
@dataclass
class _Pending:
    topic: str
    msg: object  # the message, or a function of the log time [ns] that makes it
    publish_ns: int | None = None


@dataclass(eq=False)
class MissionStream:
    """A tick observer (and MissionRecord line tap, and MotionLog listener) writing the mission's
    Foxglove channels to its sinks. Never raises out of its public methods."""

    sinks: list[Sink]
    rig: Rig | None = None
    clock: Callable[[], float] | None = None
    channels: Sequence[ChannelSpec] = CHANNELS
    urdf: pathlib.Path | None = None  # None: models.robot.kinematics.DEFAULT_URDF
    counts: dict[str, int] = field(default_factory=dict)  # messages written, by topic
    failures: list[str] = field(default_factory=list)  # what was dropped or skipped, and why

    def __post_init__(self) -> None:
        self._latched = {c.topic for c in self.channels if c.latched}
        self._latest: dict[str, tuple[int, bytes]] = {}
        self._pending: list[_Pending] = []
        self._now_ns: int | None = None
        self._tick_changed = False
        self._broken: set[str] = set()
        self._closed = False
        self._frame: CapturedFrame | None = None
        self._estimate: WireEstimateEntry | None = None
        self._plan: PlanEntry | None = None
        self._choice: CandidateChoice | None = None
        self._motions: AllocatedMotions | None = None
        self._way: TargetWay | None = None
        self._paths: dict[str, Json] = {}  # /plan/tool_paths entities by id
        self._state_stamp: dict[Side, float] = {}
        self._last_q: dict[Side, F64] | None = None
        self._last_tf_s: float | None = None
        self._trail: dict[Side, list[F64]] = {s: [] for s in SIDES}
        self._segments: dict[Side, int] = {s: 0 for s in SIDES}
        self._links: list[str] = []
        self._kin: _Kinematics | None = None
        for sink in list(self.sinks):
            try:
                sink.begin(self.channels, self.latest)
            except Exception as exc:  # noqa: BLE001 - a record that cannot open is no mission stop
                self._drop(sink, exc)
        if self.rig is not None:
            self._guarded("robot model", self._start_robot)
            self._guarded("world", self._start_world)

    # ---- taps -------------------------------------------------------------------------
    def latest(self, topic: str) -> tuple[int, bytes] | None:
        """The latest message of a latched channel: (log time [ns], JSON bytes)."""
        return self._latest.get(topic)

    def trace_line(self, line: Mapping[str, object]) -> None:
        """MissionRecord's tap: every trace.jsonl line, as it was written."""
        self._guarded("trace lines", lambda: self._trace_line(line))

    def trajectory_sent(self, side: Side, trajectory: JointTrajectory) -> None:
        """MotionLog's listener: a trajectory goal sent to an arm (inside a tick)."""
        self._guarded("trajectory goals", lambda: self._trajectory_sent(side, trajectory))

    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None:
        if not self.sinks or self._closed:
            return
        ns = _ns(sim_s)
        self._now_ns = ns
        self._guarded("pending", lambda: self._flush(ns))
        if self._tick_changed:
            self._tick_changed = False
            self._guarded("tree", lambda: self._tree(tick, root, sim_s, ns))
        self._guarded("joint states", lambda: self._joints(ns))
        self._guarded("camera", lambda: self._camera(ns))
        self._guarded("estimate", lambda: self._wire(ns))
        self._guarded("plan", lambda: self._plans(ns))
        self._guarded("motions", lambda: self._planned_motions(ns))

    def close(self) -> None:
        """After MissionRecord.finish: the last events, then each sink ends (the file's
        summary and footer, fsync'd)."""
        if self._closed:
            return
        self._closed = True
        self._guarded("pending", lambda: self._flush(
            self._now_ns if self._now_ns is not None else _ns(self._clock())))
        for sink in list(self.sinks):
            try:
                sink.end()
            except Exception as exc:  # noqa: BLE001 - the trace and result.json are written
                self._drop(sink, exc)

    # ---- plumbing ---------------------------------------------------------------------
    def _clock(self) -> float:
        return 0.0 if self.clock is None else float(self.clock())

    def _guarded(self, what: str, fn: Callable[[], None]) -> None:
        try:
            fn()
        except Exception as exc:  # noqa: BLE001 - a record message never stops a mission
            if what not in self._broken:
                self._broken.add(what)
                self.failures.append(f"{what}: {type(exc).__name__}: {exc}")
                log.warning("%s: %s messages skipped: %s: %s", MCAP_NAME, what,
                            type(exc).__name__, exc)

    def _drop(self, sink: Sink, exc: BaseException) -> None:
        if sink in self.sinks:
            self.sinks.remove(sink)
        self.failures.append(f"{sink.name}: {type(exc).__name__}: {exc}")
        log.warning("%s failed and is closed; the mission goes on (trace.jsonl and result.json "
                    "are the record): %s: %s", sink.name, type(exc).__name__, exc)
        abandon = getattr(sink, "abandon", None)
        if callable(abandon):
            try:
                abandon()
            except Exception as again:  # noqa: BLE001 - already failed and reported
                log.warning("%s: closing after the failure failed too: %s", sink.name, again)

    def _emit(self, topic: str, msg: object, log_ns: int, publish_ns: int | None = None) -> None:
        data = _encode(msg)
        if topic in self._latched:
            self._latest[topic] = (log_ns, data)
        for sink in list(self.sinks):
            try:
                sink.write(topic, log_ns, log_ns if publish_ns is None else publish_ns, data)
            except Exception as exc:  # noqa: BLE001 - see the module docstring
                self._drop(sink, exc)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def _post(self, topic: str, msg: object, publish_ns: int | None = None) -> None:
        """A message made between ticks: it goes out with the next tick (or at the close)."""
        self._pending.append(_Pending(topic, msg, publish_ns))

    def _flush(self, ns: int) -> None:
        pending, self._pending = self._pending, []
        for p in pending:
            self._emit(p.topic, p.msg(ns) if callable(p.msg) else p.msg, ns, p.publish_ns)

    @staticmethod
    def _get(name: str) -> object:
        # read-only, straight from the blackboard's storage: a py_trees Client's get costs
        # ten times as much, on every tick (the skills write through skills.blackboard.BB)
        value: object = py_trees.blackboard.Blackboard.storage.get(name)
        return value

    # ---- the behaviour tree, events and log ----------------------------------------------
    def _trace_line(self, line: Mapping[str, object]) -> None:
        if not self.sinks:
            return
        clean = to_jsonable(dict(line))
        if "tick" in line:
            sim_s = line.get("sim_s")
            ns = _ns(float(sim_s)) if isinstance(sim_s, int | float) else (self._now_ns or 0)
            self._emit("/bt/status", clean, ns)
            self._tick_changed = True
            entry = _status_log(line)
            if entry is not None:
                self._emit("/log", {"timestamp": _stamp_ns(ns), **entry}, ns)
        elif "event" in line:
            entry = _event_log(line)
            self._post("/events", clean)
            self._post("/log", lambda ns: {"timestamp": _stamp_ns(ns), **entry})

    def _tree(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
              ns: int) -> None:
        nodes = [{"path": behaviour_path(n), "kind": type(n).__name__, "status": n.status.name,
                  "message": str(n.feedback_message)}
                 for n in root.iterate() if n.status != Status.INVALID]
        self._emit("/bt/tree", {"timestamp": _stamp_ns(ns), "tick": tick,
                                "sim_s": round(sim_s, 6), "status": root.status.name,
                                "nodes": nodes}, ns)

    # ---- arms -------------------------------------------------------------------------
    def _kinematics(self) -> _Kinematics:
        if self._kin is None:
            self._kin = _Kinematics.load(self.urdf)
            self._links = self._kin.links
        return self._kin

    def _trajectory_sent(self, side: Side, trajectory: JointTrajectory) -> None:
        if not self.sinks:
            return
        sent = self._clock()
        self._post("/arms/trajectory_goals", {
            "timestamp": _stamp(sent), "side": side, "sent_s": round(sent, 6),
            "joint_names": list(ARM_JOINTS), "t_s": _floats(trajectory.t_s),
            "q_rad": [_floats(q) for q in np.asarray(trajectory.q_rad, dtype=float)]},
            _ns(sent))

    def _joints(self, ns: int) -> None:
        if self.rig is None:
            return
        states: dict[Side, ArmState] = {}
        for side in SIDES:
            state = self.rig.arm(side).read_state()
            if state is None:
                continue
            states[side] = state
            if self._state_stamp.get(side) != state.stamp_s:
                self._state_stamp[side] = state.stamp_s
                self._emit(f"/arms/{side}/joint_state", _joint_state(side, state), ns,
                           _ns(state.stamp_s))
        if len(states) == len(SIDES):
            self._guarded("transforms", lambda: self._transforms(states, ns))

    def _transforms(self, states: Mapping[Side, ArmState], ns: int) -> None:
        q = {s: np.asarray(states[s].q_rad, dtype=float) for s in SIDES}
        stamp_s = max(float(states[s].stamp_s) for s in SIDES)
        moved = self._last_q is None or any(
            float(np.max(np.abs(q[s] - self._last_q[s]))) > 1e-5 for s in SIDES)
        if not moved and self._last_tf_s is not None \
                and stamp_s - self._last_tf_s < TF_KEYFRAME_S:
            return
        kin = self._kinematics()
        self._last_q, self._last_tf_s = q, stamp_s
        poses = kin.poses(q)
        stamp = _stamp(stamp_s)
        self._emit("/tf", {"transforms": [_transform(WORLD, link, T, stamp)
                                          for link, T in poses.items()]}, ns, _ns(stamp_s))
        for side in SIDES:
            self._trail_point(side, poses[f"{side}_ee_pinch"][:3, 3], stamp, ns)

    def _trail_point(self, side: Side, p: F64, stamp: Json, ns: int) -> None:
        trail = self._trail[side]
        if trail and float(np.linalg.norm(p - trail[-1])) < PATH_STEP_M:
            return
        trail.append(p.copy())
        if len(trail) < 2:
            return
        k = self._segments[side]
        self._segments[side] = k + 1
        color = _ARM_COLOR[side]
        line = _line([trail[-2], trail[-1]], color, 0.004)
        self._emit("/arms/executed", _update([_entity(f"{side}/{k}", stamp, lines=[line])]), ns)

    def _start_robot(self) -> None:
        kin = self._kinematics()
        entities = []
        for link, visuals in kin.visuals.items():
            side = "left" if link.startswith("left") else "right"
            color = _ARM_COLOR[side] if side in _ARM_COLOR else _GREY
            cubes = [_cube(T, size, _rgba(*color[:3], 0.55)) for kind, T, size in visuals
                     if kind == "box"]
            cylinders = [_cylinder(T, size, _rgba(*color[:3], 0.55)) for kind, T, size in visuals
                         if kind == "cylinder"]
            entities.append(_entity(link, _stamp(0.0), frame_id=link, frame_locked=True,
                                    cubes=cubes, cylinders=cylinders))
        self._post("/robot/model", _update(entities))

    # ---- the world --------------------------------------------------------------------
    def _start_world(self) -> None:
        if self.rig is None:
            return
        world = self.rig.world_model
        self._post("/world/scene", _update(_scene_entities(world.scene)))
        if world.camera is not None:  # the mission's camera pose, before the first capture
            stamp = _stamp(0.0)
            self._post("/tf", {"transforms": [_transform(WORLD, COLOR_FRAME,
                                                         world.camera.T_world_rgb, stamp)]})

    def _camera(self, ns: int) -> None:
        frame = self._get(FRAME.name)
        if not isinstance(frame, CapturedFrame) or frame is self._frame:
            return
        self._frame = frame
        f = frame.frame
        stamp = _stamp(frame.stamp_s)
        pub = _ns(frame.stamp_s)
        ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(f.rgb, cv2.COLOR_RGB2BGR),
                                [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        if not ok:
            raise ValueError(f"frame {frame.index}: JPEG encoding failed")
        self._emit("/tf", {"transforms": [
            _transform(WORLD, COLOR_FRAME, f.T_world_rgb, stamp),
            _transform(COLOR_FRAME, DEPTH_FRAME, f.T_rgb_depth, stamp)]}, ns, pub)
        self._emit("/camera/color/calibration", _calibration(f.K_rgb, COLOR_FRAME, stamp), ns,
                   pub)
        self._emit("/camera/depth/calibration", _calibration(f.K_depth, DEPTH_FRAME, stamp), ns,
                   pub)
        self._emit("/camera/color/compressed", {
            "timestamp": stamp, "frame_id": COLOR_FRAME, "format": "jpeg",
            "data": base64.b64encode(jpeg.tobytes()).decode("ascii")}, ns, pub)
        depth = np.ascontiguousarray(f.depth_mm, dtype="<u2")
        self._emit("/camera/depth/image", {
            "timestamp": stamp, "frame_id": DEPTH_FRAME, "width": int(depth.shape[1]),
            "height": int(depth.shape[0]), "encoding": "16UC1", "step": int(depth.shape[1]) * 2,
            "data": base64.b64encode(depth.tobytes()).decode("ascii")}, ns, pub)
        # a new capture: the last one's drawings go (the estimate on it comes later)
        self._guarded("annotations", lambda: self._emit(
            "/camera/color/annotations", _annotations(frame, None, None), ns, pub))

    # ---- the wire, the plan -----------------------------------------------------------
    def _wire(self, ns: int) -> None:
        est = self._get(ESTIMATE.name)
        if not isinstance(est, WireEstimateEntry) or est is self._estimate:
            return
        self._estimate = est
        stamp = _stamp_ns(ns)
        nodes = np.asarray(est.nodes, dtype=float).reshape(-1, 3)
        color = _GOOD if est.good else _POOR
        label = (f"estimate {est.index}: {'good' if est.good else 'poor'}"
                 + (" (completed through the gripper)" if est.completed else ""))
        entity = _entity("estimate", stamp, spheres=[_sphere(p, 0.012, color) for p in nodes],
                         lines=[_line(nodes, color, 0.005)],
                         texts=[_text(nodes[0] + [0.0, 0.0, 0.04], label, color)] if len(nodes)
                         else [],
                         metadata={"index": str(est.index), "frame_index": str(est.frame_index),
                                   "confidence": f"{est.confidence:.3f}",
                                   "quality": est.quality})
        self._emit("/wire/estimate", _update([entity], delete_all=True), ns)
        debug = getattr(est.estimate, "debug", None)
        cloud = debug.get("cloud") if isinstance(debug, Mapping) else None
        if cloud is not None:
            self._emit("/wire/cloud", _point_cloud(np.asarray(cloud, dtype=float), stamp), ns)
        self._annotate(ns)

    def _plans(self, ns: int) -> None:
        plan = self._get(PLAN.name)
        if isinstance(plan, PlanEntry) and plan is not self._plan:
            self._plan = plan
            stamp = _stamp_ns(ns)
            entities = [_candidate_entity(f"candidate/{i}", c, stamp, chosen=False,
                                          label=f"#{i} {getattr(c, 'verdict', '')}")
                        for i, c in enumerate(getattr(plan.result, "candidates", ()))]
            self._emit("/plan/candidates", _update(entities, delete_all=True), ns)
        choice = self._get(CANDIDATE.name)
        if isinstance(choice, CandidateChoice) and choice is not self._choice:
            self._choice = choice
            entity = _candidate_entity("chosen", choice.candidate, _stamp_ns(ns), chosen=True,
                                       label=f"candidate {choice.index} "
                                             f"(attempt {choice.attempt + 1})")
            self._emit("/plan/chosen", _update([entity], delete_all=True), ns)
            self._annotate(ns)

    def _annotate(self, ns: int) -> None:
        self._guarded("annotations", lambda: self._annotations(ns))

    def _annotations(self, ns: int) -> None:
        frame, est = self._frame, self._estimate
        if frame is None or est is None or est.frame_index != frame.index:
            return
        choice = self._choice
        plan = self._plan
        chosen = choice.candidate if (choice is not None and plan is not None
                                      and plan.estimate_index == est.index) else None
        self._emit("/camera/color/annotations", _annotations(frame, est, chosen), ns,
                   _ns(frame.stamp_s))

    def _planned_motions(self, ns: int) -> None:
        motions = self._get(MOTIONS.name)
        if isinstance(motions, AllocatedMotions) and motions is not self._motions:
            self._motions = motions
            named: list[tuple[str, Side, PlannedMotion]] = [
                ("to pre-grasp", motions.wire_arm, motions.to_pregrasp),
                ("approach", motions.wire_arm, motions.approach),
                ("carry", motions.wire_arm, motions.carry)]
            if motions.target is not None:
                named += _target_motions(motions.target_arm, motions.target)
            self._paths = {}
            self._publish_motions("allocation", motions.estimate_index, motions.wire_arm,
                                  motions.target_arm, named, ns)
        way = self._get(TARGET_WAY.name)
        if isinstance(way, TargetWay) and way is not self._way:
            self._way = way
            self._paths = {k: v for k, v in self._paths.items()
                           if not k.startswith("target way/")}
            self._publish_motions("target way", way.estimate_index, "", way.side,
                                  _target_motions(way.side, way.choice), ns)

    def _publish_motions(self, source: str, estimate_index: int, wire_arm: str,
                         target_arm: str, named: Sequence[tuple[str, Side, PlannedMotion]],
                         ns: int) -> None:
        stamp = _stamp_ns(ns)
        self._emit("/plan/motions", {
            "timestamp": stamp, "source": source, "estimate_index": int(estimate_index),
            "wire_arm": wire_arm, "target_arm": target_arm,
            "motions": [_trajectory(name, side, plan) for name, side, plan in named]}, ns)
        kin = self._kinematics()
        for name, side, plan in named:
            q = np.asarray(plan.q_rad, dtype=float).reshape(-1, 6)
            if len(q) == 0:
                continue
            pick = np.unique(np.linspace(0, len(q) - 1, min(len(q), PLANNED_PATH_POINTS))
                             .round().astype(int))
            points = [kin.tool(side, q[i]) for i in pick]
            color = _MOTION_COLOR if bool(plan.ok) else _BAD
            eid = f"{source}/{name}"
            self._paths[eid] = _entity(eid, stamp, lines=[_line(points, color, 0.003)],
                                       texts=[_text(points[-1] + [0.0, 0.0, 0.02],
                                                    f"{side} {name}", color)])
        self._emit("/plan/tool_paths", _update(list(self._paths.values()), delete_all=True), ns)


# ---- kinematics --------------------------------------------------------------------------
class _Kinematics:
    """Forward kinematics of every URDF link at both arms' joints, and the links' visuals."""

    def __init__(self, fk: DualArmKinematics, links: list[str],
                 visuals: dict[str, list[tuple[str, F64, tuple[float, float, float]]]]) -> None:
        self._fk = fk
        self.links = links
        self.visuals = visuals

    @classmethod
    def load(cls, urdf: pathlib.Path | None) -> _Kinematics:
        path = urdf or DEFAULT_URDF
        links, visuals = _urdf_links(path)
        return cls(DualArmKinematics(path), links, visuals)

    def poses(self, q: Mapping[Side, F64]) -> dict[str, F64]:
        self._fk.set_configuration({s: q[s] for s in SIDES})
        return {link: self._fk.frame_pose(link) for link in self.links}

    def tool(self, side: Side, q: F64) -> F64:
        out: F64 = self._fk.fk(side, q)[:3, 3]
        return out


def _urdf_links(path: pathlib.Path
                ) -> tuple[list[str], dict[str, list[tuple[str, F64, tuple[float, float, float]]]]]:
    """Every link but `world`, and each link's box and cylinder visuals: (kind, T_link_visual,
    size (x, y, z) [m]; a cylinder's z is its axis)."""
    root = ET.parse(path).getroot()  # noqa: S314 - the repository's own URDF
    links: list[str] = []
    visuals: dict[str, list[tuple[str, F64, tuple[float, float, float]]]] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        if not name or name == WORLD:
            continue
        links.append(name)
        for visual in link.findall("visual"):
            origin = visual.find("origin")
            T = _origin(origin.get("xyz", "0 0 0") if origin is not None else "0 0 0",
                        origin.get("rpy", "0 0 0") if origin is not None else "0 0 0")
            box = visual.find("geometry/box")
            cyl = visual.find("geometry/cylinder")
            if box is not None:
                x, y, z = (float(v) for v in box.get("size", "0 0 0").split())
                visuals.setdefault(name, []).append(("box", T, (x, y, z)))
            elif cyl is not None:
                r, h = float(cyl.get("radius", "0")), float(cyl.get("length", "0"))
                visuals.setdefault(name, []).append(("cylinder", T, (2 * r, 2 * r, h)))
    return links, visuals


def _origin(xyz: str, rpy: str) -> F64:
    x, y, z = (float(v) for v in xyz.split())
    r, p, w = (float(v) for v in rpy.split())
    cr, sr, cp, sp, cw, sw = math.cos(r), math.sin(r), math.cos(p), math.sin(p), \
        math.cos(w), math.sin(w)
    # URDF: fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)
    R = np.array([[cw * cp, cw * sp * sr - sw * cr, cw * sp * cr + sw * sr],
                  [sw * cp, sw * sp * sr + cw * cr, sw * sp * cr - cw * sr],
                  [-sp, cp * sr, cp * cr]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [x, y, z]
    return T


# ---- message builders ----------------------------------------------------------------------
_GOOD = (0.2, 0.85, 0.3, 1.0)
_POOR = (1.0, 0.6, 0.1, 1.0)
_BAD = (0.9, 0.15, 0.15, 1.0)
_CHOSEN = (0.15, 0.5, 1.0, 1.0)
_MOTION_COLOR = (0.7, 0.3, 0.95, 1.0)
_GREY = (0.6, 0.6, 0.6, 1.0)
_ARM_COLOR: dict[str, tuple[float, float, float, float]] = {
    "left": (0.95, 0.75, 0.1, 1.0), "right": (0.1, 0.8, 0.9, 1.0)}
_VERDICT_COLOR = {"clears": _GOOD, "collides": _BAD, "not_contained": _POOR}


def _ns(t_s: float) -> int:
    """Seconds as integer nanoseconds, rounded as the trace rounds sim_s (6 decimals)."""
    return max(0, int(round(round(float(t_s), 6) * 1e9)))


def _stamp_ns(ns: int) -> Json:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _stamp(t_s: float) -> Json:
    return _stamp_ns(max(0, int(round(float(t_s) * 1e9))))


def _floats(values: npt.ArrayLike, digits: int = 6) -> list[float]:
    out: list[float] = np.round(np.asarray(values, dtype=float).ravel(), digits).tolist()
    return out


def _finite(value: object) -> object:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def _encode(msg: object) -> bytes:
    """JSON without NaN or Infinity (Foxglove's JSON parser refuses them: they become null)."""
    try:
        text = json.dumps(msg, separators=(",", ":"), allow_nan=False)
    except ValueError:
        text = json.dumps(_finite(msg), separators=(",", ":"), allow_nan=False)
    return text.encode("utf-8")


def _rgba(r: float, g: float, b: float, a: float = 1.0) -> Json:
    return {"r": r, "g": g, "b": b, "a": a}


def _color(c: tuple[float, float, float, float]) -> Json:
    return _rgba(*c)


def _vec(p: npt.ArrayLike) -> Json:
    x, y, z = _floats(p)[:3]
    return {"x": x, "y": y, "z": z}


def _quat(R: npt.ArrayLike) -> Json:
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method)."""
    m = np.asarray(R, dtype=float)[:3, :3]
    t = float(np.trace(m))
    if t > 0.0:
        s = 2.0 * math.sqrt(t + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, \
            (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + m[0, 0] - m[1, 1] - m[2, 2], 1e-12))
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, \
            (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + m[1, 1] - m[0, 0] - m[2, 2], 1e-12))
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, \
            (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(max(1.0 + m[2, 2] - m[0, 0] - m[1, 1], 1e-12))
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, \
            (m[1, 2] + m[2, 1]) / s, 0.25 * s
    n = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    return {"x": round(x / n, 7), "y": round(y / n, 7), "z": round(z / n, 7),
            "w": round(w / n, 7)}


_IDENTITY_Q: Json = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


def _pose(T: npt.ArrayLike) -> Json:
    M = np.asarray(T, dtype=float)
    return {"position": _vec(M[:3, 3]), "orientation": _quat(M[:3, :3])}


def _pose_at(p: npt.ArrayLike, orientation: Json | None = None) -> Json:
    return {"position": _vec(p), "orientation": orientation or dict(_IDENTITY_Q)}


def _toward(d: npt.ArrayLike) -> Json:
    """The orientation turning +x (a Foxglove arrow's axis) onto direction d."""
    v = np.asarray(d, dtype=float)
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        return dict(_IDENTITY_Q)
    v = v / n
    c = float(v[0])  # dot(x, v)
    if c < -0.999999:
        return {"x": 0.0, "y": 0.0, "z": 1.0, "w": 0.0}  # half a turn about z
    axis = np.cross([1.0, 0.0, 0.0], v)
    q = np.array([axis[0], axis[1], axis[2], 1.0 + c])
    q /= np.linalg.norm(q)
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def _transform(parent: str, child: str, T: npt.ArrayLike, stamp: Json) -> Json:
    M = np.asarray(T, dtype=float)
    return {"timestamp": stamp, "parent_frame_id": parent, "child_frame_id": child,
            "translation": _vec(M[:3, 3]), "rotation": _quat(M[:3, :3])}


def _entity(eid: str, stamp: Json, *, frame_id: str = WORLD, frame_locked: bool = False,
            arrows: Sequence[Json] = (), cubes: Sequence[Json] = (),
            spheres: Sequence[Json] = (), cylinders: Sequence[Json] = (),
            lines: Sequence[Json] = (), texts: Sequence[Json] = (),
            metadata: Mapping[str, str] | None = None) -> Json:
    return {"timestamp": stamp, "frame_id": frame_id, "id": eid,
            "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": frame_locked,
            "metadata": [{"key": k, "value": v} for k, v in (metadata or {}).items()],
            "arrows": list(arrows), "cubes": list(cubes), "spheres": list(spheres),
            "cylinders": list(cylinders), "lines": list(lines), "triangles": [],
            "texts": list(texts), "models": []}


def _update(entities: Sequence[Json], delete_all: bool = False) -> Json:
    deletions = [{"timestamp": entities[0]["timestamp"] if entities else _stamp(0.0),
                  "type": 1, "id": ""}] if delete_all else []
    return {"deletions": deletions, "entities": list(entities)}


def _line(points: Sequence[npt.ArrayLike] | F64, color: tuple[float, float, float, float],
          thickness: float) -> Json:
    return {"type": 0, "pose": _pose_at([0.0, 0.0, 0.0]), "thickness": thickness,
            "scale_invariant": False, "points": [_vec(p) for p in points],
            "color": _color(color), "colors": [], "indices": []}


def _sphere(p: npt.ArrayLike, diameter: float,
            color: tuple[float, float, float, float]) -> Json:
    return {"pose": _pose_at(p), "size": _vec([diameter] * 3), "color": _color(color)}


def _cube(T: npt.ArrayLike, size: Sequence[float], color: Json) -> Json:
    return {"pose": _pose(T), "size": _vec(size), "color": color}


def _cylinder(T: npt.ArrayLike, size: Sequence[float], color: Json) -> Json:
    return {"pose": _pose(T), "size": _vec(size), "bottom_scale": 1.0, "top_scale": 1.0,
            "color": color}


def _text(p: npt.ArrayLike, text: str, color: tuple[float, float, float, float]) -> Json:
    return {"pose": _pose_at(p), "billboard": True, "font_size": 12.0, "scale_invariant": True,
            "color": _color(color), "text": text}


def _arrow(tail: npt.ArrayLike, direction: npt.ArrayLike, length: float,
           color: tuple[float, float, float, float], diameter: float) -> Json:
    head = min(0.3 * length, 0.03)
    return {"pose": _pose_at(tail, _toward(direction)), "shaft_length": max(length - head, 1e-3),
            "shaft_diameter": diameter, "head_length": head, "head_diameter": 2.5 * diameter,
            "color": _color(color)}


def _candidate_entity(eid: str, c: Candidate, stamp: Json, *, chosen: bool,
                      label: str) -> Json:
    grasp = np.asarray(c.grasp_point, dtype=float)
    push = np.asarray(c.push_vector, dtype=float)
    final = np.asarray(c.final_nodes, dtype=float).reshape(-1, 3)
    index = int(c.grasp_index)
    move = float(np.linalg.norm(final[index] - grasp)) if 0 <= index < len(final) else 0.1
    verdict = str(c.verdict)
    color = _CHOSEN if chosen else _VERDICT_COLOR.get(verdict, _GREY)
    faint = (color[0], color[1], color[2], 0.9 if chosen else 0.35)
    lines = [_line(final, faint, 0.004 if chosen else 0.002)] if len(final) >= 2 else []
    return _entity(eid, stamp, lines=lines,
                   arrows=[_arrow(grasp, push, max(move, 0.03), color,
                                  0.008 if chosen else 0.004)],
                   texts=[_text(grasp + 0.02 * push, label, color)],
                   metadata={"verdict": verdict, "margin_m": f"{float(c.margin_m):.4f}",
                             "grasp_index": str(index), "move_m": f"{move:.3f}"})


def _scene_entities(scene: Scene) -> list[Json]:
    stamp = _stamp(0.0)

    def box(eid: str, b: Box, color: tuple[float, float, float, float]) -> Json:
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(np.asarray(b.quat_wxyz, dtype=float))
        T[:3, 3] = b.center_m
        return _entity(eid, stamp, cubes=[_cube(T, _floats(b.size_m), _color(color))])

    out = [box("panel", scene.panel, (0.55, 0.55, 0.6, 0.35))]
    for ob in scene.obstacles:
        if isinstance(ob, Box):
            out.append(box(f"obstacle/{ob.name}", ob, (0.45, 0.45, 0.5, 0.8)))
        elif isinstance(ob, Sphere):
            out.append(_entity(f"obstacle/{ob.name}", stamp,
                               spheres=[_sphere(ob.center_m, 2 * ob.radius_m,
                                                (0.45, 0.45, 0.5, 0.8))]))
    target = scene.target
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(np.asarray(target.quat_wxyz, dtype=float))
    T[:3, 3] = target.position_m
    out.append(_entity("target", stamp,
                       cubes=[_cube(T, _floats(target.size_m), _color((1.0, 0.45, 0.1, 0.9)))],
                       arrows=[_arrow(target.position_m, target.grasp_axis_world, 0.08,
                                      (1.0, 0.45, 0.1, 1.0), 0.004)],
                       texts=[_text(np.asarray(target.position_m) + [0.0, 0.0, 0.05], "target",
                                    (1.0, 0.45, 0.1, 1.0))]))
    floor = np.eye(4)
    floor[:3, 3] = [0.4, 0.0, scene.floor_z_m - 0.005]
    out.append(_entity("floor", stamp, cubes=[_cube(floor, [1.6, 1.6, 0.01],
                                                    _rgba(0.3, 0.3, 0.3, 0.25))]))
    return out


def _calibration(K: Intrinsics, frame_id: str, stamp: Json) -> Json:
    return {"timestamp": stamp, "frame_id": frame_id, "width": int(K.width),
            "height": int(K.height), "distortion_model": "plumb_bob",
            "D": [0.0, 0.0, 0.0, 0.0, 0.0],
            "K": [K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0],
            "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            "P": [K.fx, 0.0, K.cx, 0.0, 0.0, K.fy, K.cy, 0.0, 0.0, 0.0, 1.0, 0.0]}


def _point_cloud(points: F64, stamp: Json) -> Json:
    pts = points.reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)].astype("<f4")
    return {"timestamp": stamp, "frame_id": WORLD, "pose": _pose(np.eye(4)), "point_stride": 12,
            "fields": [{"name": "x", "offset": 0, "type": 7}, {"name": "y", "offset": 4, "type": 7},
                       {"name": "z", "offset": 8, "type": 7}],
            "data": base64.b64encode(np.ascontiguousarray(pts).tobytes()).decode("ascii")}


def _project(frame: RGBDFrame, points: F64) -> list[dict[str, float]]:
    """World points as pixels of the colour image (those in front of the camera)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    T = np.linalg.inv(np.asarray(frame.T_world_rgb, dtype=float))
    cam = pts @ T[:3, :3].T + T[:3, 3]
    K = frame.K_rgb
    out: list[dict[str, float]] = []
    for x, y, z in cam:
        if z > 1e-3:
            out.append({"x": round(K.fx * x / z + K.cx, 2), "y": round(K.fy * y / z + K.cy, 2)})
    return out


def _annotations(frame: CapturedFrame, est: WireEstimateEntry | None,
                 chosen: Candidate | None) -> Json:
    stamp = _stamp(frame.stamp_s)
    points: list[Json] = []
    texts: list[Json] = []
    if est is not None:
        color = _color(_GOOD if est.good else _POOR)
        uv = _project(frame.frame, est.nodes)
        points.append({"timestamp": stamp, "type": 3, "points": uv, "outline_color": color,
                       "outline_colors": [], "fill_color": color, "thickness": 3.0})
        points.append({"timestamp": stamp, "type": 1, "points": uv, "outline_color": color,
                       "outline_colors": [], "fill_color": color, "thickness": 9.0})
        texts.append({"timestamp": stamp, "position": {"x": 16.0, "y": 36.0},
                      "text": f"estimate {est.index} ({'good' if est.good else 'poor'}): "
                              f"{est.quality}", "font_size": 24.0, "text_color": color,
                      "background_color": _rgba(0.0, 0.0, 0.0, 0.6)})
    if chosen is not None:
        grasp = np.asarray(chosen.grasp_point, dtype=float)
        push = np.asarray(chosen.push_vector, dtype=float)
        final = np.asarray(chosen.final_nodes, dtype=float).reshape(-1, 3)
        blue = _color(_CHOSEN)
        arrow = _project(frame.frame, np.stack([grasp, grasp + 0.1 * push]))
        if len(arrow) == 2:
            points.append({"timestamp": stamp, "type": 4, "points": arrow, "outline_color": blue,
                           "outline_colors": [], "fill_color": blue, "thickness": 5.0})
        if len(final) >= 2:
            points.append({"timestamp": stamp, "type": 3, "points": _project(frame.frame, final),
                           "outline_color": _rgba(0.15, 0.5, 1.0, 0.7), "outline_colors": [],
                           "fill_color": blue, "thickness": 2.0})
    return {"circles": [], "points": points, "texts": texts}


def _joint_state(side: Side, state: ArmState) -> Json:
    return {"timestamp": _stamp(state.stamp_s), "side": side,
            "stamp_s": round(float(state.stamp_s), 6), "name": list(ARM_JOINTS),
            "position": _floats(state.q_rad), "velocity": _floats(state.qd_rad_s),
            "effort": _floats(state.effort_Nm),
            "gripper_opening_m": round(float(state.gripper_opening_m), 6),
            "gripper_effort_N": round(float(state.gripper_effort_N), 4),
            "estop": bool(state.estop)}


def _trajectory(name: str, side: Side, plan: PlannedMotion) -> Json:
    q = np.asarray(plan.q_rad, dtype=float).reshape(-1, 6)
    return {"name": name, "side": side, "ok": bool(plan.ok), "reason": str(plan.reason),
            "joint_names": list(ARM_JOINTS),
            "t_s": _floats(plan.t_s), "q_rad": [_floats(row) for row in q]}


def _target_motions(side: Side, choice: TargetGraspChoice
                    ) -> list[tuple[str, Side, PlannedMotion]]:
    parts = (("approach", choice.approach), ("reach", choice.reach),
             ("extract", choice.extract))
    return [(f"target {part} ({choice.name})", side, plan) for part, plan in parts
            if plan is not None]


_LEVELS = {"DEBUG": 1, "INFO": 2, "WARNING": 3, "ERROR": 4}
_OUTCOME_LEVEL = {"success": "INFO", "refused": "WARNING", "aborted": "WARNING",
                  "failed": "ERROR"}


def _log(level: str, name: str, message: str) -> Json:
    return {"level": _LEVELS[level], "message": message, "name": name, "file": "", "line": 0}


def _status_log(line: Mapping[str, object]) -> Json | None:
    """A trace tick line as a log line: the root finishing, leaves starting, succeeding and
    failing; None for the composites' changes (their leaves say it)."""
    path = str(line.get("path", ""))
    name = path.rsplit("/", 1)[-1]
    to, message = str(line.get("to", "")), str(line.get("message", ""))
    if "/" not in path and to in ("SUCCESS", "FAILURE"):
        return _log("INFO" if to == "SUCCESS" else "ERROR", name, f"mission {to}")
    if not line.get("leaf"):
        return None
    if to == "FAILURE":
        return _log("WARNING", name, f"FAILURE: {message}" if message else "FAILURE")
    if to == "SUCCESS":
        return _log("INFO", name, f"SUCCESS: {message}" if message else "SUCCESS")
    if to == "RUNNING":
        return _log("DEBUG", name, f"RUNNING: {message}" if message else "RUNNING")
    return None


def _event_log(line: Mapping[str, object]) -> Json:
    event = str(line.get("event", ""))
    fields = {k: v for k, v in line.items() if k != "event"}
    if event == "outcome":
        outcome = str(fields.get("outcome", ""))
        reason = str(fields.get("reason", ""))
        return _log(_OUTCOME_LEVEL.get(outcome, "INFO"), "mission",
                    f"outcome {outcome}" + (f": {reason}" if reason else ""))
    text = ", ".join(f"{k}={json.dumps(to_jsonable(v))}" for k, v in fields.items())
    return _log("INFO", "mission", f"{event}: {text[:500]}" if text else event)


def open_stream(run_dir: pathlib.Path, rig: Rig | None, clock: Callable[[], float] | None,
                start: Mapping[str, object], live: Sink | None = None,
                disk: RecordDisk | None = None) -> MissionStream:
    """The mission's stream: run_dir/mission.mcap, and `live` (the live view) when given; the
    file's `mission` metadata is the trace's start line (values as strings). Never raises: a
    sink that cannot begin is dropped with a warning."""
    metadata = {str(k): v if isinstance(v, str) else json.dumps(to_jsonable(v))
                for k, v in start.items()}
    sinks: list[Sink] = [McapSink(run_dir / MCAP_NAME, metadata, opener=None if disk is None
                                  else lambda path: disk.wrap(_open_new(path)))]
    if live is not None:
        sinks.append(live)
    return MissionStream(sinks, rig=rig, clock=clock)
