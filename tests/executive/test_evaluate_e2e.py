"""A 2-trial evaluation on the real sim (missions, Zenoh, MuJoCo) writes every file; run again
it launches nothing."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import matplotlib.image as mpimg
import pytest

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig


def evaluate(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "executive.cli.evaluate", *args],
                          capture_output=True, text=True, timeout=240)


@pytest.mark.timeout(300)
def test_two_trials_end_to_end_then_resume(tmp_path: pathlib.Path):
    args = ("--trials", "2", "--thickness", "0.5in", "--workers", "2", "--seed", "4",
            "--method", "robust", "--sensing", "ideal", "--snapshot", "--json", "--out",
            str(tmp_path))  # ideal sensing: no calibration sim per trial (CI time)
    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                          check=True, cwd=pathlib.Path(__file__).parent).stdout.strip()
    proc = evaluate(*args)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads(proc.stdout)
    assert summary["run"]["launched"] == 2 and summary["run"]["skipped"] == 0
    assert summary["trials_done"] == 2 and summary["harness_errors"] == 0
    per = summary["thickness"]["0.5in"]
    assert per["trials"] == 2 and per["layouts"] == {"horizontal": 1, "vertical": 1}
    fails = per["failures"]
    assert fails["vision"] + fails["planning"] == fails["total"] == 2 - per["successes"]
    assert per["success_rate"] == pytest.approx(per["successes"] / 2)
    # one table row per layout, both ground truths, errors of a wire estimate: finite, small
    rows = summary["vision_tables"]
    assert {r["layout"] for r in rows} == {"horizontal", "vertical"}
    for row in rows:
        for truth in ("rod", "markers"):
            assert 0.0 < row[truth]["mean_3d_in"] < 3.0
            assert row[truth]["mean_2d_in"] <= row[truth]["mean_3d_in"] + 1e-9
            assert row[truth]["var_3d_in2"] >= 0.0
    assert "Estimate" in summary["stages"] and "SenseWire" in summary["stages"]

    trials = sorted((tmp_path / "trials").glob("*.json"))
    assert [p.name for p in trials] == ["robust-t0.5in-000.json", "robust-t0.5in-001.json"]
    for p in trials:
        t = json.loads(p.read_text())
        assert t["outcome"] in ("success", "vision", "planning")
        assert t["estimates"] and "rod" in t["estimates"][0]
        assert (pathlib.Path(t["record"]) / "trace.jsonl").is_file()
        # run from the snapshot of HEAD, and the scenario's clearability bound recorded
        assert t["code"]["commit"] == head and t["code"]["snapshot"] is True
        assert pathlib.Path(t["code"]["root"]) == tmp_path / "code" / head[:12]
        assert t["clearability"]["geodesic_m"] >= t["clearability"]["straight_m"] > 0.1
    assert summary["code"] == {"commits": [head], "trials_recorded": 2, "mixed": False}
    assert json.loads((tmp_path / "summary.json").read_text())["trials_done"] == 2
    report = (tmp_path / "report.md").read_text()
    for words in ("| 0.5in | 2 |", "86.7 %", "successes_vs_failures.png",
                  "failures_vision_vs_planning.png", "### Vision accuracy against the rod",
                  "Bezier fit through 10 marker points", "## Time per stage", "| Estimate |",
                  f"Code: commit {head[:12]} (all 2 trials)", "success where clearable"):
        assert words in report
    for name in ("successes_vs_failures.png", "failures_vision_vs_planning.png"):
        img = mpimg.imread(tmp_path / name)
        assert img.shape[0] > 300 and img.shape[1] > 800
        assert img[..., :3].std() > 0.05  # not blank

    stamps = [p.stat().st_mtime_ns for p in trials]
    proc = evaluate(*args)
    assert proc.returncode == 0, proc.stderr[-3000:]
    again = json.loads(proc.stdout)
    assert again["run"]["launched"] == 0 and again["run"]["skipped"] == 2
    assert [p.stat().st_mtime_ns for p in trials] == stamps
    assert again["thickness"] == summary["thickness"]


def test_bad_input_exits_2_with_one_line(tmp_path: pathlib.Path):
    proc = evaluate("--thickness", "0.25in,3in", "--out", str(tmp_path))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: thickness: got '3in'; accepted: 0.1in .. 0.75in (the rig's wires: 0.25in, "
        "0.375in, 0.5in)"]
    assert not (tmp_path / "trials").exists()
