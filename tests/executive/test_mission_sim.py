"""The real mission against the real sim process over Zenoh (executive.runtime.launch.start_sim):
a few
seeds of each thickness, checked against the sim's own verdict, and a rig killed mid-mission."""

from __future__ import annotations

import json
import pathlib
from concurrent.futures import ThreadPoolExecutor

import pytest

from executive.evaluation.verdict import sim_verdict, with_verdict
from executive.runtime.assembly import wait_for_state
from executive.runtime.launch import connect, start_sim
from executive.runtime.mission import MissionResult, run_mission
from executive.runtime.tick import DeviceClock
from models.geometry.world import parse_world_model
from skills.bindings import default_services
from skills.context import Rig, SkillContext
from skills.grasp_wire import GraspWire

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

CASES = [  # one per thickness, both layouts
    "seed=20,thickness=0.5in,layout=horizontal",
    "seed=27,thickness=0.375in,layout=vertical",
    "seed=24,thickness=0.25in,layout=horizontal",
]


def mission(spec: str, runs: pathlib.Path, observers=()) -> tuple[MissionResult, dict]:  # noqa: ANN001
    with start_sim(spec, timeout_s=90.0) as sim, connect(sim.endpoint) as dev:
        rig = Rig(arms=dev.arms, camera=dev.camera,
                  world_model=parse_world_model(dev.world_model))
        wait_for_state(rig)
        with ThreadPoolExecutor(max_workers=1) as pool:
            ctx = SkillContext(rig=rig, services=default_services("robust"),
                               clock=DeviceClock(rig), executor=pool)
            obs = [o(sim) for o in observers]
            result = run_mission("clear_wire", ctx, runs_root=runs, scenario=spec,
                                 observers=obs, stall_timeout_s=10.0, max_wall_s=120.0)
            if not observers:  # the evaluation side reads the sim's verdict afterwards
                result = with_verdict(result, sim_verdict(dev.sim, required=True))
    return result, json.loads((result.record / "result.json").read_text())


def trace(result: MissionResult) -> list[dict]:
    return [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]


OUTCOMES: dict[str, dict] = {}  # spec -> saved result.json, shared with the last test


@pytest.mark.timeout(120)
@pytest.mark.parametrize("spec", CASES)
def test_mission_on_the_sim_agrees_with_the_sim_verdict(spec: str, tmp_path: pathlib.Path):
    result, saved = mission(spec, tmp_path)
    OUTCOMES[spec] = saved
    verdict = saved["verdict"]
    checks = verdict["checks"]
    # the executive never claims a success the sim does not see: the target came out
    if result.success:
        assert checks["target_extracted"] is True, verdict
        assert verdict["extraction_m"] >= verdict["extraction_needed_m"]
    else:  # and a failure is a safe abort or a guard halt, with its cause
        assert saved["reason"], saved
        lines = trace(result)
        aborted = any(x.get("path", "").endswith("Safe abort") and x["to"] == "FAILURE"
                      for x in lines)
        assert aborted or saved["reason"].startswith("halted:"), saved["reason"]
    # allocation keeps the arms on their own sides: they never touch
    assert checks["no_arm_arm_collision"] is True, verdict
    lines = trace(result)
    assert lines[0]["event"] == "start" and lines[-1]["event"] == "end"
    perceived = [x for x in lines if x.get("kind") == "Estimate" and x["to"] == "SUCCESS"]
    assert perceived, "the wire was never estimated"
    assert "frame_000_estimate.png" in saved["files"]


@pytest.mark.timeout(240)
def test_the_sim_judges_at_least_one_mission_a_full_success(tmp_path: pathlib.Path):
    """The sim's full verdict (target out, the wire never on the target or the extracting arm,
    no damage, no arm-arm or arm-panel contact) on the seeds above. A single run is a trial, not
    a fixed outcome: the sim runs free of the executive's ticks and captures are noisy, so the
    floor asserted here is one full success of three (each succeeded in most runs here)."""
    for spec in CASES:
        if spec not in OUTCOMES:  # run on its own, or in another order
            OUTCOMES[spec] = mission(spec, tmp_path)[1]
    verdicts = {spec: saved["verdict"] for spec, saved in OUTCOMES.items() if spec in CASES}
    assert any(v["success"] for v in verdicts.values()), verdicts


class KillAtGrasp:
    """Kills the rig (SIGKILL) the first tick a wire grasp is running."""

    def __init__(self, sim) -> None:  # noqa: ANN001
        self.sim = sim
        self.killed_at: int | None = None

    def on_tick(self, tick, root, sim_s, wall_s) -> None:  # noqa: ANN001
        if self.killed_at is None and any(
                isinstance(n, GraspWire) and n.status.name == "RUNNING"
                for n in root.iterate()):
            self.sim.kill()
            self.killed_at = tick


@pytest.mark.timeout(120)
def test_rig_killed_mid_mission_ends_with_a_clear_failure_and_an_intact_trace(tmp_path):
    killers: list[KillAtGrasp] = []

    def make(sim):  # noqa: ANN001, ANN202
        killers.append(KillAtGrasp(sim))
        return killers[-1]
    result, saved = mission(CASES[1], tmp_path, observers=[make])
    assert not result.success
    assert result.reason.startswith("halted: liveliness lost"), result.reason
    assert saved["success"] is False and saved["reason"] == result.reason
    lines = trace(result)  # every line parses
    assert lines[-1] == {"event": "end", "success": False}
    halted_at = min(x["tick"] for x in lines if x.get("kind") == "DeviceAlive"
                    and x["to"] == "FAILURE")
    # nothing of the mission ran after the halt, and what ran was preempted, not left running
    assert not [x for x in lines if x.get("tick", 0) > halted_at and x["to"] == "RUNNING"
                and "/Guarded mission/Mission or safe abort/" in x["path"]]
    if killers and killers[0].killed_at is not None:  # (a loaded machine can drop the
        grasp = [x for x in lines if x.get("kind") == "GraspWire"]  # tokens before the kill)
        assert grasp[0]["to"] == "RUNNING" and grasp[-1]["to"] == "INVALID"
        assert halted_at >= killers[0].killed_at
