"""Fault specs, the schedule's triggers, the executive-side wrappers and the matrix classifier
(unit tests: no sim; the rows against the real sim are in test_faults_sim.py)."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import py_trees
import pytest
from hypothesis import given
from hypothesis import strategies as st
from py_trees.common import Status

from devices.client.interfaces import GoalHandle, GoalStatus, JointTrajectory
from executive.faults.matrix import classify, safe_abort_ran
from executive.faults.spec import FAULTS, FaultSchedule, FaultSpec, parse_fault_spec
from executive.faults.wrappers import (
    FaultArmClient,
    ServiceFaults,
    faulty_services,
    unreachable_world,
)
from models.errors import InputError
from models.geometry.world import parse_world_model
from tests.fakes import WORLD


def test_defaults_and_trigger() -> None:
    s = parse_fault_spec("gripper_slip")
    assert (s.name, s.at, s.params["side"]) == ("gripper_slip", "MoveWire", "active")
    e = parse_fault_spec("estop")
    assert (e.at, e.delay_s) == ("MoveWire", 0.3)
    d = parse_fault_spec("depth_corrupt:mode=stripes,count=2,at=capture1")
    assert d.params == {"mode": "stripes", "count": 2} and d.at == "capture1"
    assert parse_fault_spec(d.text()) == d  # text() round-trips


@pytest.mark.parametrize(("spec", "field", "listed"), [
    ("nope", "fault", "camera_drop"),
    ("estop:on=true", "fault estop.on", "delay_s"),
    ("depth_corrupt:mode=wavy", "fault depth_corrupt.mode", "stripes"),
    ("camera_drop:count=0", "fault camera_drop.count", "positive integer"),
    ("missed_grasp:offset_mm=x", "fault missed_grasp.offset_mm", "[-500, 500]"),
    ("gripper_slip:side=middle", "fault gripper_slip.side", "left | right"),
    ("camera_drop:at=soon", "fault camera_drop.at", "capture<N>"),
    ("camera_drop:count", "fault camera_drop", "k=v"),
    ("camera_drop:count=1,count=2", "fault camera_drop.count", "once"),
])
def test_bad_specs_name_the_field(spec: str, field: str, listed: str) -> None:
    with pytest.raises(InputError) as err:
        parse_fault_spec(spec)
    assert err.value.field == field
    assert listed in str(err.value)


@given(st.text(max_size=40))
def test_any_text_parses_or_is_input_error(text: str) -> None:
    try:
        spec = parse_fault_spec(text)
    except InputError:
        return
    assert spec.name in FAULTS


class _Leaf(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, side: str | None = None) -> None:
        super().__init__(name)
        self.side = side

    def update(self) -> Status:
        return self.status


class MoveWire(_Leaf):
    pass


class SenseWire(_Leaf):
    pass


def test_schedule_fires_on_skill_start_after_delay_and_on_captures() -> None:
    move, sense = MoveWire("m", side="left"), SenseWire("s")
    root = py_trees.composites.Sequence("r", memory=True, children=[sense, move])
    fired: list[tuple[str, str | None]] = []
    specs = [parse_fault_spec("estop:delay_s=0.5"), parse_fault_spec("rgb_blackout:at=capture2"),
             parse_fault_spec("camera_drop")]
    sched = FaultSchedule(specs, lambda s, side: fired.append((s.name, side)) or {})
    sched.on_tick(1, root, 0.0, 0.0)
    assert fired == [("camera_drop", None)]
    for i, (s_status, m_status, t) in enumerate([(Status.SUCCESS, Status.RUNNING, 1.0),
                                                 (Status.SUCCESS, Status.RUNNING, 1.4),
                                                 (Status.SUCCESS, Status.RUNNING, 1.5)]):
        sense.status, move.status = s_status, m_status
        sched.on_tick(2 + i, root, t, 0.0)
    assert fired[1:] == [("estop", "left")]  # 0.5 s after the move started at 1.0 s
    sense.status = Status.RUNNING
    sched.on_tick(9, root, 2.0, 0.0)
    sense.status = Status.SUCCESS
    sched.on_tick(10, root, 2.1, 0.0)
    assert fired[-1] == ("rgb_blackout", None)
    assert len(sched.report()) == 3


@dataclass
class _Grasp:
    approach_world: np.ndarray
    T_world_pregrasp: np.ndarray
    T_world_grasp: np.ndarray
    T_world_postgrasp: np.ndarray


@dataclass
class _Est:
    nodes: np.ndarray
    curve: np.ndarray


def test_missed_grasp_and_estimate_off_wrappers() -> None:
    from skills.services import Services

    grasp = _Grasp(np.array([0.0, 0.0, 1.0]), np.eye(4), np.eye(4), np.eye(4))
    nodes = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    base = Services(estimate=lambda f: _Est(nodes, nodes), plan=None,
                    path_clear=None, allocate=None,
                    wire_grasp=lambda *a: grasp, motion=None)  # type: ignore[arg-type]
    sf = ServiceFaults(grasp_offset_m=0.02, grasp_left=1, estimate_offset_m=0.08,
                       estimate_rot_deg=90.0, estimate_left=1)
    svc = faulty_services(base, sf)
    g = svc.wire_grasp(None, 0, None, 0.1)
    np.testing.assert_allclose(g.T_world_grasp[:3, 3], [0, 0, -0.02])  # 20 mm back
    assert svc.wire_grasp(None, 0, None, 0.1) is grasp  # count used up
    est = svc.estimate(None)
    np.testing.assert_allclose(est.nodes, [[0.58, -0.5, 0.0], [0.58, 0.5, 0.0]], atol=1e-12)
    assert svc.estimate(None).nodes is nodes
    world = parse_world_model(WORLD)
    moved = unreachable_world(world, 1.5)
    np.testing.assert_allclose(moved.target_position_m, [0.53 + 1.5, 0.0, 0.36], atol=1e-12)
    np.testing.assert_allclose(world.target_position_m, [0.53, 0.0, 0.36])  # untouched


class _Inner:
    side = "left"

    def __init__(self) -> None:
        self.canceled: list[GoalHandle] = []

    def connect(self) -> None: ...
    def disconnect(self) -> None: ...
    def alive(self) -> bool:
        return True

    def read_state(self) -> None:
        return None

    def send_trajectory(self, trajectory: JointTrajectory) -> GoalHandle:
        h = GoalHandle("g")
        h.update(GoalStatus.ACTIVE)
        return h

    def send_gripper(self, command: str, max_force_N: float) -> GoalHandle:
        return self.send_trajectory(None)  # type: ignore[arg-type]

    def cancel(self, handle: GoalHandle) -> None:
        self.canceled.append(handle)


def test_fault_arm_rejects_then_dies_and_comes_back() -> None:
    now = [0.0]
    inner = _Inner()
    arm = FaultArmClient(inner, lambda: now[0])  # type: ignore[arg-type]
    traj = JointTrajectory(np.array([0.0]), np.zeros((1, 6)))
    arm.reject_left = 1
    assert arm.send_trajectory(traj).snapshot().status == GoalStatus.REJECTED
    running = arm.send_trajectory(traj)
    assert running.snapshot().status == GoalStatus.ACTIVE
    arm.kill(1.0)
    assert running.snapshot().status == GoalStatus.LOST and inner.canceled == [running]
    assert not arm.alive()
    assert arm.send_gripper("open", 5.0).snapshot().status == GoalStatus.LOST
    now[0] = 1.0
    assert arm.alive()
    assert arm.send_trajectory(traj).snapshot().status == GoalStatus.ACTIVE


def _trace(tmp_path, lines: list[dict]) -> str:  # type: ignore[no-untyped-def]
    (tmp_path / "trace.jsonl").write_text("".join(json.dumps(ln) + "\n" for ln in lines))
    (tmp_path / "result.json").write_text("{}")
    return str(tmp_path)


ABORT = [{"path": f"clear_wire/Mission or safe abort/Safe abort/{n}", "to": t}
         for n, t in (("Best effort: wire", "SUCCESS"), ("Best effort: home", "SUCCESS"),
                      ("Mission aborted", "FAILURE"))] + [{"event": "end"}]


SAFE = {"success": False, "failed": ["target_extracted"],
        "checks": {"target_extracted": False, "strain_ok": True, "no_arm_arm_collision": True,
                   "no_arm_panel_collision": True, "wire_clear_of_extracting_arm": True}}
PASSED = {"success": True, "failed": [], "checks": {k: True for k in SAFE["checks"]}}


def test_classify(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rec = _trace(tmp_path, ABORT)
    assert safe_abort_ran(ABORT) and not safe_abort_ran(ABORT[1:])
    aborted = {"success": False, "record": rec, "reason": "x", "verdict": SAFE}
    assert classify(4, aborted, False)[0] == "safely aborted"
    assert classify(0, {"success": True, "record": rec, "verdict": PASSED}, False)[0] == \
        "recovered"
    # judged by the verdict: a success it does not confirm, an abort it calls unsafe, or no
    # verdict at all is not an outcome to count on
    claimed = classify(0, {"success": True, "record": rec, "verdict": SAFE}, False)
    assert claimed == ("crashed", "success claimed, the verdict failed ['target_extracted']")
    collided = {**aborted, "verdict": {**SAFE, "checks": {**SAFE["checks"],
                                                          "no_arm_arm_collision": False}}}
    assert classify(4, collided, False)[0] == "crashed"
    assert "no_arm_arm_collision" in classify(4, collided, False)[1]
    assert classify(4, {**aborted, "verdict": None}, False)[0] == "crashed"
    assert classify(None, None, True) == ("crashed", "hung past the wall limit")
    # exit 1 is a mission that could not run, not an outcome
    assert classify(1, aborted, False) == ("crashed", "exit 1")
    assert classify(4, {**aborted, "error": "Traceback"}, False)[0] == "crashed"
    (tmp_path / "trace.jsonl").write_text('{"event": "start"}\n{"tick": 1, "pa')
    assert classify(4, aborted, False)[0] == "crashed"
    _trace(tmp_path, [{"event": "end"}])
    assert classify(4, {**aborted, "reason": "halted: estop"}, False)[0] == "safely aborted"
    assert classify(4, {**aborted, "reason": "Grasp: x"}, False)[0] == "crashed"
    assert FaultSpec("estop", {}).rig
