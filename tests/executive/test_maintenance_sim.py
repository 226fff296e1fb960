"""`wireclear mission run maintenance` on the embedded sim with two parts in the rack, as a user
runs it (in lockstep: one mission for the seed): one JSON object with each part's outcome and the
sim's verdict on it, and the exit code of the mission's outcome."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest

from executive.runtime.outcome import EXIT_CODES, OUTCOMES

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

SPEC = "seed=9,thickness=0.375in,layout=horizontal,targets=2"  # part 1 blocked, part 2 not
PART_OUTCOMES = (*OUTCOMES, "not tried")


@pytest.mark.timeout(600)
def test_maintenance_on_the_sim_reports_every_part_with_the_sim_verdict(tmp_path: pathlib.Path):
    proc = subprocess.run([sys.executable, "-m", "executive.cli.main", "mission", "run",
                           "maintenance", "--scenario", SPEC, "--json", "--lockstep", "--runs",
                           str(tmp_path)],
                          capture_output=True, text=True, timeout=590)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    # lockstep: the seed gives one mission, and in it both parts come out
    assert out["outcome"] == "success" and proc.returncode == EXIT_CODES["success"], \
        (out.get("reason"), proc.stderr[-2000:])
    assert [p["outcome"] for p in out["parts"]] == ["success", "success"], out["parts"]
    assert out["verdict"]["success"] is True, out["verdict"]["failed"]
    parts = out["parts"]
    assert [(p["index"], p["name"]) for p in parts] == [(0, "part_1"), (1, "part_2")]
    assert all(p["outcome"] in PART_OUTCOMES for p in parts)
    verdicts = out["verdict"]["targets"]
    assert [v["index"] for v in verdicts] == [0, 1]
    assert verdicts[0]["blocked_at_start"] is True and verdicts[1]["blocked_at_start"] is False
    for p, v in zip(parts, verdicts, strict=True):
        assert p["verdict"] == v
        if p["outcome"] == "success":  # the mission never says a part is out that is not
            assert v["extracted"], p
        if p["outcome"] in ("refused", "not tried"):
            assert v["extraction_m"] < 0.01, p
    # the mission as a whole: success only with every part taken
    assert (out["outcome"] == "success") == all(p["outcome"] == "success" for p in parts)
    assert not out["verdict"]["events"]["arm_arm"]
    saved = json.loads((pathlib.Path(out["record"]) / "result.json").read_text())
    assert saved["parts"] == parts
