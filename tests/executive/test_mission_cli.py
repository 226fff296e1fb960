"""`wireclear mission show|run` and `wireclear report` as a user runs them (subprocesses)."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest

from executive.cli.report import render
from executive.runtime.mission import run_mission
from executive.runtime.outcome import EXIT_CODES
from tests.fakes import FakeWorld


def wireclear(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "executive.cli.main", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_show_prints_the_tree_and_writes_dot_and_png(tmp_path: pathlib.Path):
    proc = wireclear("mission", "show", "clear_wire", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    for leaf in ("Sense wire", "Simulate pushes", "Grasp wire (swapped arm)", "Safe abort",
                 "Devices alive?", "No e-stop?", "Target grasp retries"):
        assert leaf in proc.stdout
    dot = (tmp_path / "clear_wire.dot").read_text()
    assert dot.startswith('digraph "clear_wire"') and dot.count("->") >= 50
    assert (tmp_path / "clear_wire.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, words", [
    (("mission", "show", "nope"), "tree: got 'nope'; accepted: clear_wire | maintenance | survey"),
    (("mission", "run", "nope"), "accepted: clear_wire | maintenance | survey"),
    (("mission", "run", "--scenario", "seed=x"), "scenario.seed: got 'x'"),
    (("mission", "run", "--scenario", "seed=1,thickness=3in"), "scenario.thickness"),
    (("report", "/nonexistent/run"), "does not exist"),
])
def test_bad_input_exits_2_with_one_line(args, words):
    proc = wireclear(*args)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    err = proc.stderr.strip()
    assert words in err and "Traceback" not in err


def test_report_renders_a_record(tmp_path: pathlib.Path):
    world = FakeWorld()
    result = run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="fake",
                         before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                         max_ticks=20000)
    text = render(result.record)
    assert text.startswith("# Mission clear_wire: SUCCESS")
    assert "| Move wire | ok |" in text and "![frame_000_plan.png](frame_000_plan.png)" in text
    proc = wireclear("report", str(result.record))
    assert proc.returncode == 0 and (result.record / "report.md").read_text() == text


@pytest.mark.sim
@pytest.mark.timeout(150)
def test_run_on_the_embedded_sim_prints_json_and_exits_by_the_outcome(tmp_path: pathlib.Path):
    """In lockstep (docs/lockstep.md) the seed gives one mission: on this one (calibrated
    first, under the default realistic sensing) the mission says success and exits 0, with the
    sim's verdict beside it. (The verdict finds the wire pulled past its tension limit by the
    released hand's park here: issue 20's park drag, which the mission cannot sense; the
    mission's quality is asserted against the verdict in test_mission_sim.py.)"""
    proc = wireclear("mission", "run", "clear_wire", "--scenario",
                     "seed=4,thickness=0.5in,layout=horizontal", "--json", "--lockstep",
                     "--runs", str(tmp_path), timeout=140.0)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["outcome"] == "success" and proc.returncode == EXIT_CODES["success"] == 0, \
        (out.get("reason"), proc.stderr[-2000:])
    assert {"success", "record", "wall_s", "verdict", "decision_digest"} <= set(out)
    assert out["verdict"]["checks"]["target_extracted"] is True, out["verdict"]
    assert len(out["decision_digest"]) == 16 and out["camera"]["source"] == "calibrated"
    record = pathlib.Path(out["record"])
    assert record.parent == tmp_path and (record / "result.json").is_file()
    saved = json.loads((record / "result.json").read_text())
    assert saved["success"] is True and saved["decision_digest"] == out["decision_digest"]
    assert saved["verdict"] == out["verdict"]


@pytest.mark.parametrize("flag", ["--realtime", "--via-drivers"])
def test_lockstep_is_refused_with_a_wall_clock_rig(flag: str):
    proc = wireclear("mission", "run", "--lockstep", flag)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert f"--lockstep with {flag}; accepted: --lockstep on the embedded sim only" \
        in proc.stderr and "Traceback" not in proc.stderr
