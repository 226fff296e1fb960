"""Every fault row against the real sim over Zenoh: each mission is `wireclear mission run
--lockstep --fault ...` as its own process with a fresh sim (executive.faults.matrix.run_row),
on a scenario where the clean mission succeeds. Rows that do not interfere share a mission. Each
test asserts the fault fired, the trace shows it was detected the way docs/faults.md says, and
the outcome its seed gives, judged by the sim's verdict (lockstep: one mission per seed).

The hung-arm row is not here: it waits out the 60 s motion timeout and then ends crashed by the
verdict (a known defect: after the arm is back, the part arm's way home touches the wire arm;
docs/faults.md), which `wireclear faults --only arm_hung` shows; the timeout itself is tested
on the fake rig (tests/trees/test_faults_tree.py). About 5 minutes."""

from __future__ import annotations

import pathlib

import pytest

from executive.faults.matrix import SCENARIO, Row, read_trace, run_row, safe_abort_ran

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

WALL_LIMIT_S = 200.0


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    """The matrix's scenario is realistic: calibrate once, as `wireclear faults` does, and let
    every row run on that world file."""
    import json

    from executive.runtime.calibration import calibrate_on_sim

    cal = calibrate_on_sim(SCENARIO, lockstep=True)
    assert cal.error is None, cal.error
    path = tmp_path_factory.mktemp("faults") / "world-calibrated.json"
    path.write_text(json.dumps(dict(cal.world.source)), encoding="utf-8")
    return path


def leaf_failures(record: str, kind: str | None = None) -> list[str]:
    lines, bad = read_trace(pathlib.Path(record) / "trace.jsonl")
    assert not bad, bad
    return [ln["message"] for ln in lines if ln.get("to") == "FAILURE" and ln.get("leaf")
            and (kind is None or ln.get("kind") == kind)]


def run(tmp_path: pathlib.Path, world: pathlib.Path, *specs: str) -> dict:
    res = run_row(Row("test", specs, ""), SCENARIO, tmp_path, WALL_LIMIT_S, world, lockstep=True)
    fired = res["fired"] or []
    assert all(f.get("fired", True) for f in fired), fired  # every scheduled fault fired
    return res


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_camera_drop_zeroed_depth_and_rejected_goal(tmp_path: pathlib.Path,
        world: pathlib.Path) -> None:
    res = run(tmp_path, world, "camera_drop", "depth_corrupt:mode=zeros",
              "goal_rejected:at=GraspTarget")
    msgs = leaf_failures(res["record"])
    assert any("injected fault camera_drop" in m for m in msgs)  # re-sensed after the drop
    poor = leaf_failures(res["record"], "EstimateGood") + leaf_failures(res["record"], "Estimate")
    assert len(poor) >= 1, poor  # the zeroed depth never backs an estimate
    assert any("injected fault goal_rejected" in m for m in msgs)  # retried
    assert (res["outcome"], res["why"]) == ("recovered", "mission succeeded, the verdict too")


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_rgb_blackout_and_invalid_depth(tmp_path: pathlib.Path,
        world: pathlib.Path) -> None:
    res = run(tmp_path, world, "rgb_blackout", "depth_corrupt:mode=invalid,at=capture2")
    sense = leaf_failures(res["record"], "Estimate")
    assert any("no pixel of the image" in m for m in sense), sense  # the black frame: re-sensed
    # (before the release's yield, the park then dragged the wire to 22 N: a false success)
    assert (res["outcome"], res["why"]) == ("recovered", "mission succeeded, the verdict too")


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_missed_grasp_is_detected_from_opening_and_effort(tmp_path: pathlib.Path,
        world: pathlib.Path) -> None:
    res = run(tmp_path, world, "missed_grasp:offset_mm=50")
    grasp = leaf_failures(res["record"], "GraspWire")
    assert any("nothing between them" in m or "did not close" in m or "squeeze" in m
               for m in grasp), grasp
    assert (res["outcome"], res["why"]) == ("recovered", "mission succeeded, the verdict too")


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_slip_during_the_move_is_detected(tmp_path: pathlib.Path,
        world: pathlib.Path) -> None:
    res = run(tmp_path, world, "gripper_slip")
    move = leaf_failures(res["record"], "MoveWire")
    assert any("slip during the move" in m or "slip?" in m for m in move), move
    # put back; the next estimate shows a wire too short to go around: refused, made safe
    assert res["outcome"] == "safely aborted", res["why"]
    assert res["why"].startswith("refused after moving: the wire needs"), res["why"]
    assert res["verdict_failed"] == ["target_extracted"]


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_estop_mid_motion_halts(tmp_path: pathlib.Path,
        world: pathlib.Path) -> None:
    res = run(tmp_path, world, "estop")
    assert res["outcome"] == "safely aborted" and "halted: e-stop engaged" in res["why"], res
    assert res["verdict_failed"] == ["target_extracted"]


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_arm_process_restart_halts_then_aborts_safely(tmp_path: pathlib.Path,
        world: pathlib.Path) -> None:
    res = run(tmp_path, world, "arm_restart")
    assert (res["outcome"], res["why"]) == ("safely aborted", "halted: liveliness lost: right")
    lines, _ = read_trace(pathlib.Path(res["record"]) / "trace.jsonl")
    assert safe_abort_ran(lines)  # released and homed once the arm was back
    assert res["verdict_failed"] == ["target_extracted"]


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_ik_infeasible_target_aborts_safely_striped_depth_no_crash(
        tmp_path: pathlib.Path, world: pathlib.Path) -> None:
    # striped depth on the first capture: re-sensed or tolerated, never acted on blindly; then
    # the unreachable target aborts the mission before anything moves
    res = run(tmp_path, world, "ik_infeasible", "depth_corrupt:mode=stripes")
    assert res["outcome"] == "safely aborted", res
    assert res["why"].startswith("Allocate arms: failed: allocate: no arm can take the target"), \
        res["why"]
    assert res["verdict_failed"] == ["target_extracted"]


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_far_off_estimate_is_judged_poor(tmp_path: pathlib.Path,
        world: pathlib.Path) -> None:
    res = run(tmp_path, world, "estimate_off:offset_mm=80,skip=1")
    poor = leaf_failures(res["record"], "EstimateGood")
    assert any("fixtures" in m or "poor" in m for m in poor), poor
    assert (res["outcome"], res["why"]) == ("recovered", "mission succeeded, the verdict too")


@pytest.mark.timeout(WALL_LIMIT_S + 30)
def test_a_full_disk_costs_the_record_not_the_mission(tmp_path: pathlib.Path,
        world: pathlib.Path) -> None:
    res = run(tmp_path, world, "disk_full:at=MoveWire,bytes=200")
    assert (res["outcome"], res["why"]) == ("recovered", "mission succeeded, the verdict too")
    lost = res["record_lost"]
    assert lost["trace_lines"] > 0 and "No space left on device" in lost["error"], lost
    lines, bad = read_trace(pathlib.Path(res["record"]) / "trace.jsonl")
    assert not bad and lines[0]["event"] == "start"  # what was written before stays whole
    assert lines[-1].get("event") != "end"  # the rest was lost, and said so in the result
    assert not (pathlib.Path(res["record"]) / "result.json").exists()
