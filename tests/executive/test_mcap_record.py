"""The mission's MCAP record (executive/runtime/mcap_record.py), its live view
(executive/runtime/live.py), the terminal's status (LiveStatus) and the Foxglove layout: on fake
missions (tests/fakes.py, no MuJoCo), and one real record from the sim."""

from __future__ import annotations

import asyncio
import base64
import dataclasses
import errno
import io
import json
import logging
import pathlib
import struct
import subprocess
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader

import executive.runtime.mcap_record as mr
import executive.runtime.mission as mission_module
from executive.runtime.foxglove_schemas import SCHEMAS
from executive.runtime.mission import LiveStatus, MissionResult, run_mission
from models.robot.kinematics import DEFAULT_URDF
from tests.fakes import FakeConfidence, FakeWorld, fake_services
from tests.paths import ROOT

LAYOUT = ROOT / "docs" / "foxglove-layout.json"


# ---- helpers ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class CloudEstimate:
    """tests.fakes.FakeEstimate plus what perception's estimate carries for pictures: the wire's
    point cloud (world) in `debug`."""

    nodes: np.ndarray
    length_m: float
    confidence: FakeConfidence
    radius_m: float | None
    debug: dict[str, Any]


def fake_world() -> FakeWorld:
    services, _ = fake_services()
    inner = services.estimate
    rng = np.random.default_rng(3)

    def estimate(frame: Any) -> CloudEstimate:
        e = inner(frame)
        cloud = np.repeat(e.nodes, 10, axis=0) + rng.normal(0.0, 0.002, (10 * len(e.nodes), 3))
        return CloudEstimate(e.nodes, e.length_m, e.confidence, e.radius_m, {"cloud": cloud})

    return FakeWorld(dataclasses.replace(services, estimate=estimate))


def run_fake(world: FakeWorld, tmp_path: pathlib.Path, **kw: Any) -> MissionResult:
    return run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="fake",
                       before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                       max_ticks=20000, **kw)


@dataclass
class Record:
    channels: dict[str, str]  # topic -> schema name
    schemas: dict[str, dict[str, Any]]  # schema name -> the schema, as stored
    messages: list[tuple[str, int, dict[str, Any]]]  # (topic, log time [ns], message)
    start_ns: int
    end_ns: int
    counts: dict[str, int]
    metadata: dict[str, dict[str, str]]

    def of(self, topic: str) -> list[dict[str, Any]]:
        return [m for t, _, m in self.messages if t == topic]


def read_record(path: pathlib.Path) -> Record:
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        stats = summary.statistics
        channels = {ch.topic: summary.schemas[ch.schema_id].name
                    for ch in summary.channels.values()}
        schemas = {s.name: json.loads(s.data) for s in summary.schemas.values()}
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        assert {ch.message_encoding for ch in summary.channels.values()} == {"json"}
        counts = {summary.channels[cid].topic: n
                  for cid, n in stats.channel_message_counts.items()}
        messages = [(channel.topic, message.log_time, json.loads(message.data))
                    for _, channel, message in reader.iter_messages(log_time_order=True)]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return Record(channels, schemas, messages, stats.message_start_time,
                  stats.message_end_time, counts, metadata)


def trace(run_dir: pathlib.Path) -> list[dict[str, Any]]:
    return [json.loads(x) for x in (run_dir / "trace.jsonl").read_text().splitlines()]


def ns(t_s: float) -> int:
    return int(round(t_s * 1e9))


def conforms(value: Any, schema: dict[str, Any], where: str = "") -> Iterator[str]:
    """What in `value` breaks `schema` (the subset of JSON Schema the record's schemas use)."""
    if "oneOf" in schema and value not in [o["const"] for o in schema["oneOf"]]:
        yield f"{where}: {value!r} not one of {schema['title']}"
    if "enum" in schema and value not in schema["enum"]:
        yield f"{where}: {value!r} not in {schema['enum']}"
    kinds = schema.get("type")
    kinds = [kinds] if isinstance(kinds, str) else (kinds or [])
    checks = {"object": lambda v: isinstance(v, dict), "array": lambda v: isinstance(v, list),
              "string": lambda v: isinstance(v, str), "boolean": lambda v: isinstance(v, bool),
              "null": lambda v: v is None,
              "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
              "number": lambda v: isinstance(v, int | float) and not isinstance(v, bool)}
    if kinds and not any(checks[k](value) for k in kinds):
        yield f"{where}: {type(value).__name__} is not {kinds}"
        return
    if isinstance(value, dict):
        for key in schema.get("required", []):
            if key not in value:
                yield f"{where}.{key}: missing"
        for key, sub in schema.get("properties", {}).items():
            if key in value:
                yield from conforms(value[key], sub, f"{where}.{key}")
    if isinstance(value, list) and "items" in schema:
        for i, item in enumerate(value):
            yield from conforms(item, schema["items"], f"{where}[{i}]")
    if isinstance(value, list):
        if len(value) < schema.get("minItems", 0) or len(value) > schema.get("maxItems", 1e9):
            yield f"{where}: {len(value)} items"
    if schema.get("contentEncoding") == "base64" and isinstance(value, str):
        base64.b64decode(value, validate=True)


def comparable(lines: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Trace lines without what differs between two runs of the same fake mission."""
    drop = {"wall_s", "wall_clock_utc", "decision_s"}
    return [{k: v for k, v in line.items() if k not in drop} for line in lines]


# ---- the record of a fake mission ------------------------------------------------------------
@pytest.fixture(scope="module")
def fake_record(tmp_path_factory: pytest.TempPathFactory
                ) -> tuple[MissionResult, FakeWorld, Record]:
    world = fake_world()
    result = run_fake(world, tmp_path_factory.mktemp("mcap"))
    assert result.success, result.reason
    return result, world, read_record(result.record / "mission.mcap")


def test_every_channel_is_there_with_its_schema_and_messages(fake_record):
    result, _, rec = fake_record
    assert rec.channels == {c.topic: c.schema for c in mr.CHANNELS}
    for spec in mr.CHANNELS:
        assert rec.counts.get(spec.topic, 0) >= 1, f"no message on {spec.topic}"
        assert rec.schemas[spec.schema]["title"] == spec.schema
    for name in ("foxglove.CompressedImage", "foxglove.RawImage", "foxglove.CameraCalibration",
                 "foxglove.PointCloud", "foxglove.SceneUpdate", "foxglove.FrameTransforms",
                 "foxglove.Log", "wireclear.ArmJointState", "wireclear.BehaviourStatus"):
        assert name in rec.schemas
    assert rec.metadata["mission"]["tree"] == "clear_wire"
    assert rec.metadata["mission"]["scenario"] == "fake"
    # the record beside it is as it was: result.json lists the same files as before
    saved = json.loads((result.record / "result.json").read_text())
    assert "mission.mcap" not in saved["files"] and saved["success"] is True


def test_every_message_conforms_to_its_channels_schema(fake_record):
    _, _, rec = fake_record
    bad = [problem for topic, _, msg in rec.messages
           for problem in conforms(msg, SCHEMAS[rec.channels[topic]], topic)]
    assert not bad, bad[:10]


def test_bt_status_and_events_are_the_traces_lines_and_the_span_is_the_traces(fake_record):
    result, _, rec = fake_record
    lines = trace(result.record)
    ticks = [x for x in lines if "tick" in x]
    events = [x for x in lines if "event" in x]
    assert rec.of("/bt/status") == ticks  # one for one, the same content
    assert rec.of("/events") == events
    assert [e["event"] for e in events][:1] == ["start"] and events[-1]["event"] == "end"
    assert len(rec.of("/bt/tree")) == len({x["tick"] for x in ticks})
    # the rig's clock, not the wall clock: the first to the last tick line's sim_s
    assert rec.start_ns == ns(ticks[0]["sim_s"]) and rec.end_ns == ns(ticks[-1]["sim_s"])
    assert all(rec.start_ns <= t <= rec.end_ns for _, t, _ in rec.messages)
    by_status = [t for topic, t, _ in rec.messages if topic == "/bt/status"]
    assert by_status == [ns(x["sim_s"]) for x in ticks]
    log = rec.of("/log")
    assert any(m["level"] == 2 and m["message"] == "mission SUCCESS" for m in log)
    assert any(m["message"].startswith("outcome success") for m in log)


def test_joint_states_transforms_and_trajectories(fake_record):
    result, world, rec = fake_record
    for side in ("left", "right"):
        states = rec.of(f"/arms/{side}/joint_state")
        assert len(states) == result.ticks  # a fake arm's state is new every tick
        assert all(len(s["position"]) == 6 and s["side"] == side for s in states)
        assert any(s["gripper_effort_N"] > 0 for s in states)  # it held the wire or the part
    links = {x.split('"')[1] for x in DEFAULT_URDF.read_text().split("<link name=")[1:]}
    children = {t["child_frame_id"] for m in rec.of("/tf") for t in m["transforms"]}
    assert links - {"world"} <= children
    assert {"camera_color_optical", "camera_depth_optical"} <= children
    sent = sum(1 for arm in world.arms.values() for kind, _ in arm.sent if kind == "trajectory")
    assert len(rec.of("/arms/trajectory_goals")) == sent
    planned = rec.of("/plan/motions")
    names = {m["name"] for p in planned for m in p["motions"]}
    assert {"to pre-grasp", "approach", "carry"} <= names
    assert rec.of("/arms/executed")  # the tools moved


def test_camera_cloud_estimate_and_candidates(fake_record):
    _, world, rec = fake_record
    images = rec.of("/camera/color/compressed")
    assert images and all(m["format"] == "jpeg" for m in images)
    rgb = cv2.imdecode(np.frombuffer(base64.b64decode(images[0]["data"]), np.uint8),
                       cv2.IMREAD_COLOR)
    assert rgb.shape == (6, 8, 3)  # tests.fakes.tiny_frame
    depth = rec.of("/camera/depth/image")[0]
    assert depth["encoding"] == "16UC1" and depth["step"] == 2 * depth["width"]
    assert len(base64.b64decode(depth["data"])) == depth["height"] * depth["step"]
    cal = rec.of("/camera/color/calibration")[0]
    assert cal["K"][0] == 10.0 and cal["frame_id"] == "camera_color_optical"
    cloud = rec.of("/wire/cloud")[0]
    assert len(base64.b64decode(cloud["data"])) == 200 * cloud["point_stride"]
    estimate = rec.of("/wire/estimate")[0]["entities"][0]
    assert len(estimate["spheres"]) == 20  # the 20 nodes
    candidates = rec.of("/plan/candidates")[-1]
    assert len(candidates["entities"]) == 4 and all(e["arrows"] for e in candidates["entities"])
    chosen = rec.of("/plan/chosen")[-1]["entities"][0]
    assert chosen["id"] == "chosen" and chosen["arrows"] and chosen["lines"]
    drawn = [m for m in rec.of("/camera/color/annotations") if m["points"]]
    assert drawn and len(drawn[0]["points"][0]["points"]) == 20


def test_a_message_that_cannot_be_made_is_skipped_not_the_mission(tmp_path, monkeypatch,
                                                                  caplog):
    def broken(*args: Any) -> dict[str, Any]:
        raise ValueError("no overlay today")

    monkeypatch.setattr(mr, "_annotations", broken)
    with caplog.at_level(logging.WARNING, logger=mr.__name__):
        result = run_fake(fake_world(), tmp_path)
    assert result.success
    rec = read_record(result.record / "mission.mcap")
    assert rec.counts.get("/camera/color/annotations", 0) == 0
    assert rec.counts["/bt/status"] == sum(1 for x in trace(result.record) if "tick" in x)
    warned = [r for r in caplog.records if "no overlay today" in r.getMessage()]
    assert len(warned) == 1  # once per kind, not once per tick


# ---- a failing writer -----------------------------------------------------------------------
class FailingFile(io.FileIO):
    """A file on a disk that fills up after `budget` bytes, or whose fsync fails."""

    def __init__(self, path: pathlib.Path, budget: int | None, fail_sync: bool = False) -> None:
        super().__init__(path, "xb")
        self.budget = budget
        self.fail_sync = fail_sync

    def write(self, data: Any) -> int:
        n = len(memoryview(data).cast("B"))
        if self.budget is not None:
            if n > self.budget:
                raise OSError(errno.ENOSPC, "No space left on device")
            self.budget -= n
        return super().write(data)

    def fileno(self) -> int:
        if self.fail_sync:
            raise OSError(errno.EIO, "Input/output error")
        return super().fileno()


@pytest.fixture(scope="module")
def baseline(tmp_path_factory: pytest.TempPathFactory) -> MissionResult:
    return run_fake(fake_world(), tmp_path_factory.mktemp("baseline"))


@pytest.mark.parametrize("failure", ["at open", "mid-mission", "at the end"])
def test_a_failing_mcap_writer_leaves_the_record_and_the_outcome_intact(
        failure, baseline, tmp_path, monkeypatch, caplog):
    def opener(path: pathlib.Path) -> io.FileIO:
        if failure == "at open":
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return FailingFile(path, 20_000 if failure == "mid-mission" else None,
                           fail_sync=failure == "at the end")

    monkeypatch.setattr(mr, "_open_new", opener)
    monkeypatch.setattr(mr, "CHUNK_BYTES", 4096)  # chunks go to the disk during the mission
    with caplog.at_level(logging.WARNING, logger=mr.__name__):
        result = run_fake(fake_world(), tmp_path)
    assert result.outcome == baseline.outcome and result.success == baseline.success
    assert result.reason == baseline.reason and result.ticks == baseline.ticks
    assert comparable(trace(result.record)) == comparable(trace(baseline.record))
    saved = json.loads((result.record / "result.json").read_text())
    expected = json.loads((baseline.record / "result.json").read_text())
    keep = ("success", "outcome", "reason", "tree", "ticks", "sim_s", "files")
    assert {k: saved[k] for k in keep} == {k: expected[k] for k in keep}
    assert [f["path"] for f in saved["failures"]] == [f["path"] for f in expected["failures"]]
    failed = [r.getMessage() for r in caplog.records if "mission.mcap failed" in r.getMessage()]
    assert len(failed) == 1, caplog.text
    if failure == "mid-mission":
        assert 0 < (result.record / "mission.mcap").stat().st_size <= 20_000


# ---- the live view ------------------------------------------------------------------------
async def _watch(url: str, topics: set[str], timeout_s: float) -> tuple[dict[str, str],
                                                                       dict[str, dict]]:
    """Connect, wait for every record channel to be advertised (one advertisement each, as they
    are made), subscribe to `topics`, and return the advertisements (topic -> schema name) and
    the first message received on each of `topics`."""
    from websockets.asyncio.client import connect

    async def recv(ws: Any) -> Any:
        return await asyncio.wait_for(ws.recv(), timeout_s)

    advertised: dict[str, dict[str, Any]] = {}
    async with asyncio.timeout(3 * timeout_s):
        async with connect(url, subprotocols=["foxglove.sdk.v1"],
                           max_size=64 * 2**20) as ws:
            while not set(mr.TOPICS) <= set(advertised):
                msg = await recv(ws)
                if isinstance(msg, str) and json.loads(msg)["op"] == "advertise":
                    for ch in json.loads(msg)["channels"]:
                        advertised[ch["topic"]] = ch
            subs = {i: advertised[t] for i, t in enumerate(sorted(topics), start=1)}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": i, "channelId": ch["id"]} for i, ch in subs.items()]}))
            got: dict[str, dict[str, Any]] = {}
            while set(got) != topics:
                msg = await recv(ws)
                if isinstance(msg, bytes) and msg[0] == 0x01:  # message data
                    sub_id, _log_time = struct.unpack_from("<IQ", msg, 1)
                    got.setdefault(subs[sub_id]["topic"], json.loads(msg[13:]))
            return {t: ch["schemaName"] for t, ch in advertised.items()}, got


def test_the_live_view_serves_the_records_channels(tmp_path):
    from executive.runtime.live import LiveServer

    server = LiveServer.start(port=0)  # any free port
    world = fake_world()
    step = world.step
    first = threading.Event()

    def before_tick() -> None:
        if not first.is_set():  # hold the mission until the viewer has subscribed (bounded)
            first.set()
            for topic in ("/bt/status", "/world/scene"):
                server.wait_for_subscriber(topic, timeout_s=30.0)
        step()

    out: dict[str, Any] = {}
    mission = threading.Thread(target=lambda: out.setdefault("result", run_mission(
        "clear_wire", world.ctx, runs_root=tmp_path, scenario="fake", before_tick=before_tick,
        period_s=0.0, stall_timeout_s=None, max_ticks=20000, live_server=server)))
    try:
        mission.start()
        schemas, got = asyncio.run(_watch(server.url, {"/bt/status", "/world/scene"}, 20.0))
    finally:
        mission.join(timeout=60.0)
        server.stop()
    assert not mission.is_alive()
    assert schemas == {c.topic: c.schema for c in mr.CHANNELS}
    assert got["/bt/status"]["tick"] == 1 and "path" in got["/bt/status"]
    assert any(e["id"] == "target" for e in got["/world/scene"]["entities"])
    assert out["result"].success


def test_a_late_viewer_gets_the_latched_channels(tmp_path):
    """The world and the robot model are published once, at the start: a viewer that
    subscribes after the mission is over still gets them."""
    from executive.runtime.live import LiveServer

    server = LiveServer.start(port=0)
    try:
        result = run_fake(fake_world(), tmp_path, live_server=server)
        _, got = asyncio.run(_watch(server.url, {"/world/scene", "/robot/model"}, 20.0))
    finally:
        server.stop()
    assert result.success
    assert len(got["/robot/model"]["entities"]) >= 18  # the URDF's links with visuals


def test_a_taken_port_is_one_line_and_exit_2(tmp_path):
    from executive.runtime.live import LiveServer

    server = LiveServer.start(port=0)
    try:
        proc = subprocess.run([sys.executable, "-m", "executive.cli.main", "mission", "run",
                               "--live", "--live-port", str(server.port), "--runs",
                               str(tmp_path)], capture_output=True, text=True, timeout=120)
    finally:
        server.stop()
    assert proc.returncode == 2, proc.stderr
    assert "--live-port" in proc.stderr and "Traceback" not in proc.stderr
    assert not list(tmp_path.iterdir())  # nothing started


# ---- the terminal's status -------------------------------------------------------------------
def test_status_is_a_plain_log_when_stdout_is_not_a_terminal(tmp_path, capsys):
    result = run_fake(fake_world(), tmp_path, live=True)
    out = capsys.readouterr().out
    assert "\x1b[" not in out
    lines = out.splitlines()
    assert any("Grasp wire" in x and "SUCCESS" in x for x in lines)
    assert lines[-1].endswith("mission SUCCESS") and result.success
    leaf_changes = [x for x in trace(result.record) if "tick" in x and x["leaf"]
                    and x["to"] in ("RUNNING", "SUCCESS", "FAILURE")]
    assert len(lines) == len(leaf_changes) + 1  # and the root's end


def test_status_on_a_terminal_is_compact_and_redrawn_in_place(tmp_path, monkeypatch):
    screen = io.StringIO()
    monkeypatch.setattr(mission_module, "LiveStatus",
                        lambda: LiveStatus(out=screen, every_s=0.0, tty=True))
    result = run_fake(fake_world(), tmp_path, live=True)
    text = screen.getvalue()
    frames = text.split("\x1b[J")[1:]
    assert len(frames) >= result.ticks  # every tick (every_s = 0), and once more at the end
    assert max(len(f.splitlines()) for f in frames) <= 1 + 5 + 4  # clocks, running, recent
    assert "\x1b[2J" not in text  # no clearing of the screen
    assert all(f"\x1b[{len(a.splitlines())}F" in text for a in frames[:3])  # back up, redraw
    assert frames[-1].startswith("tick") and "SUCCESS" in frames[-1].splitlines()[0]


# ---- the layout ---------------------------------------------------------------------------
def _layout_panels(node: Any) -> Iterator[str]:
    if isinstance(node, str):
        yield node
    else:
        yield from _layout_panels(node["first"])
        yield from _layout_panels(node["second"])


def test_the_foxglove_layout_shows_only_what_the_record_has():
    layout = json.loads(LAYOUT.read_text())
    panels = list(_layout_panels(layout["layout"]))
    assert sorted(panels) == sorted(layout["configById"])
    kinds = {p.split("!")[0] for p in panels}
    assert {"Image", "3D", "Plot", "RawMessages", "RosOut"} <= kinds
    topics = {c.topic: c.schema for c in mr.CHANNELS}
    config = layout["configById"]
    named: list[str] = []
    for cfg in config.values():
        mode = cfg.get("imageMode", {})
        named += [t for t in (mode.get("imageTopic"), mode.get("calibrationTopic")) if t]
        named += list(mode.get("annotations", {}))
        named += [t for t, s in cfg.get("topics", {}).items() if s.get("visible")]
        named += [x for x in (cfg.get("topicPath"), cfg.get("topicToRender")) if x]
        for series in cfg.get("paths", []):
            topic, _, field = series["value"].partition(".")
            named.append(topic)
            name = field.split("[")[0]
            assert name in SCHEMAS[topics[topic]]["properties"], series["value"]
    assert set(named) <= set(topics), set(named) - set(topics)
    image = config["Image!wireclear-color"]["imageMode"]
    assert image["imageTopic"] == "/camera/color/compressed"
    assert "/camera/color/annotations" in image["annotations"]
    visible = set(config["3D!wireclear-scene"]["topics"])
    assert {"/wire/cloud", "/wire/estimate", "/plan/candidates", "/plan/chosen"} <= visible


# ---- the real record ------------------------------------------------------------------------
@pytest.mark.sim
@pytest.mark.timeout(200)
def test_a_sim_mission_writes_mission_mcap_matching_its_trace(tmp_path: pathlib.Path):
    proc = subprocess.run([sys.executable, "-m", "executive.cli.main", "mission", "run",
                           "--scenario", "seed=9,thickness=0.375in,layout=horizontal", "--json",
                           "--runs", str(tmp_path), "--live", "--live-port", "0"],
                          capture_output=True, text=True, timeout=190)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["outcome"] is not None, proc.stderr
    assert "live view: ws://127.0.0.1:" in proc.stderr
    run_dir = pathlib.Path(out["record"])
    rec = read_record(run_dir / "mission.mcap")
    assert rec.channels == {c.topic: c.schema for c in mr.CHANNELS}
    lines = trace(run_dir)
    ticks = [x for x in lines if "tick" in x]
    assert rec.counts["/bt/status"] == len(ticks)
    assert rec.of("/bt/status") == ticks
    assert rec.of("/events") == [x for x in lines if "event" in x]
    assert rec.start_ns == ns(ticks[0]["sim_s"]) and rec.end_ns == ns(ticks[-1]["sim_s"])
    assert abs(ticks[-1]["sim_s"] - out["sim_s"]) < 1.0  # the sim's clock, not the wall's
    for topic in ("/camera/color/compressed", "/camera/depth/image", "/camera/color/calibration",
                  "/tf", "/arms/left/joint_state", "/arms/right/joint_state", "/wire/cloud",
                  "/wire/estimate", "/world/scene", "/robot/model", "/log", "/bt/tree"):
        assert rec.counts.get(topic, 0) >= 1, topic
    if any(x["kind"] == "Simulate" and x["to"] == "SUCCESS" for x in ticks):
        for topic in ("/plan/candidates", "/plan/chosen"):
            assert rec.counts.get(topic, 0) >= 1, topic
    if out["outcome"] != "refused":
        assert rec.counts.get("/arms/trajectory_goals", 0) == \
            next(x for x in lines if x.get("event") == "outcome")["trajectory_goals"]
    frames = sorted(run_dir.glob("frame_???.png"))
    assert rec.counts["/camera/color/compressed"] == len(frames)
    image = rec.of("/camera/color/compressed")[0]
    rgb = cv2.imdecode(np.frombuffer(base64.b64decode(image["data"]), np.uint8),
                       cv2.IMREAD_COLOR)
    assert rgb.shape == (1080, 1920, 3)
    depth = rec.of("/camera/depth/image")[0]
    assert (depth["width"], depth["height"]) == (1280, 720)
    calibrated = rec.of("/tf")
    camera = [t for m in calibrated for t in m["transforms"]
              if t["child_frame_id"] == "camera_color_optical"]
    assert camera
