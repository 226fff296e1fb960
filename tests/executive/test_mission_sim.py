"""The real mission against the real sim process over Zenoh (executive.runtime.launch.start_sim),
in lockstep: a seed of each thickness, checked against the sim's own verdict, a replay that
gives the same decisions, and a rig killed mid-mission."""

from __future__ import annotations

import json
import pathlib

import pytest

from executive.evaluation.verdict import sim_verdict, with_verdict
from executive.runtime.assembly import MissionOptions, run_on_devices
from executive.runtime.launch import connect, start_sim
from executive.runtime.mission import MissionResult
from skills.grasp_wire import GraspWire

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

CASES = [  # one per thickness, both layouts
    "seed=20,thickness=0.5in,layout=horizontal",
    "seed=27,thickness=0.375in,layout=vertical",
    "seed=24,thickness=0.25in,layout=horizontal",
]


def mission(spec: str, runs: pathlib.Path, observers=()) -> tuple[MissionResult, dict]:  # noqa: ANN001
    """One mission in lockstep (docs/lockstep.md): the seed gives one mission, so its outcome
    is asserted, not a floor over several."""
    with start_sim(spec, timeout_s=90.0, lockstep=True) as sim, \
            connect(sim.endpoint, lockstep=True) as dev:
        obs = tuple(o(sim) for o in observers)
        result = run_on_devices(dev, MissionOptions(tree="clear_wire", scenario=spec,
                                                    runs_root=runs, observers=obs,
                                                    max_wall_s=110.0))
        if not observers:  # the evaluation side reads the sim's verdict afterwards
            result = with_verdict(result, sim_verdict(dev.sim, required=True))
    return result, json.loads((result.record / "result.json").read_text())


def trace(result: MissionResult) -> list[dict]:
    return [json.loads(x) for x in (result.record / "trace.jsonl").read_text().splitlines()]


OUTCOMES: dict[str, dict] = {}  # spec -> saved result.json, shared with the replay test


# what each seed gives in lockstep: seed 24's released wire is hidden from every look after the
# release (behind the part held out), so the mission cannot confirm the job and aborts safely
EXPECTED = {CASES[0]: "success", CASES[1]: "success", CASES[2]: "aborted"}
UNSAFE = ("no_arm_arm_collision", "no_arm_panel_collision", "strain_ok",
          "wire_clear_of_extracting_arm")


@pytest.mark.timeout(120)
@pytest.mark.parametrize("spec", CASES)
def test_mission_on_the_sim_gives_its_seeds_outcome_and_the_sim_verdict_agrees(
        spec: str, tmp_path: pathlib.Path):
    """In lockstep each seed gives one mission. A success is confirmed by the sim's full
    verdict (target out, the wire never on the target or the extracting arm, no damage, no
    arm-arm or arm-panel contact); an abort ran the safe abort, and the verdict shows nothing
    unsafe."""
    result, saved = mission(spec, tmp_path)
    OUTCOMES[spec] = saved
    verdict = saved["verdict"]
    assert result.outcome == EXPECTED[spec], saved["reason"]
    if EXPECTED[spec] == "success":
        assert result.success and verdict["success"] is True, verdict["failed"]
        assert verdict["extraction_m"] >= verdict["extraction_needed_m"]
    else:
        assert saved["reason"].startswith("Wire seen since the release, at last?"), \
            saved["reason"]
        assert not [k for k in UNSAFE if verdict["checks"][k] is False], verdict["failed"]
    assert saved["decision_digest"] == result.extra["decision_digest"]
    lines = trace(result)
    assert lines[0]["event"] == "start" and lines[-1]["event"] == "end"
    assert lines[0]["lockstep"] is True
    perceived = [x for x in lines if x.get("kind") == "Estimate" and x["to"] == "SUCCESS"]
    assert perceived, "the wire was never estimated"
    assert "frame_000_estimate.png" in saved["files"]
    decisions = (result.record / "decisions.jsonl").read_text().splitlines()
    assert json.loads(decisions[-1])["value"]["outcome"] == EXPECTED[spec]


@pytest.mark.timeout(240)
def test_the_same_seed_gives_the_same_decisions(tmp_path: pathlib.Path):
    """A replay: the first case again, on a fresh rig process, makes the same decisions at the
    same ticks (one decision_digest), and takes as many ticks and as much sim time."""
    spec = CASES[0]
    if spec not in OUTCOMES:  # run on its own, or in another order
        OUTCOMES[spec] = mission(spec, tmp_path / "first")[1]
    again = mission(spec, tmp_path / "again")[1]
    first = OUTCOMES[spec]
    assert again["decision_digest"] == first["decision_digest"]
    assert (again["ticks"], again["sim_s"]) == (first["ticks"], first["sim_s"])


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
    # in lockstep the kill comes at the first tick of the grasp, every time
    assert killers and killers[0].killed_at is not None
    grasp = [x for x in lines if x.get("kind") == "GraspWire"]
    assert grasp[0]["to"] == "RUNNING" and grasp[-1]["to"] == "INVALID"
    assert halted_at >= killers[0].killed_at
