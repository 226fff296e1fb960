"""The runner skips finished trials and retries the rest; counted by launches (workers here
are tiny real subprocesses that write a trial file, standing in for a mission)."""

from __future__ import annotations

import io
import json
import pathlib
import subprocess
import sys

import pytest

from executive.evaluation.plan import TrialSpec, plan_trials
from executive.evaluation.runner import Progress, is_done, run_trials, trial_path

WRITER = """
import json, sys
from executive.runtime.record import write_json_atomic
spec = json.loads(sys.argv[1])
write_json_atomic(__import__('pathlib').Path(sys.argv[2]),
                  {"spec": spec, "outcome": "success", "success": True, "wall_s": 0.1})
"""


class CountingLauncher:
    def __init__(self) -> None:
        self.launched: list[str] = []

    def __call__(self, spec: TrialSpec, path: pathlib.Path, runs_root: pathlib.Path
                 ) -> subprocess.Popen[bytes]:
        self.launched.append(spec.trial_id)
        return subprocess.Popen([sys.executable, "-c", WRITER, json.dumps(spec.to_dict()),
                                 str(path)])


def test_resume_skips_finished_trials_and_retries_the_rest(tmp_path: pathlib.Path):
    specs = plan_trials(3, (0.25, 0.5), ("horizontal", "vertical"), 5, "thesis")
    first = CountingLauncher()
    out = io.StringIO()
    stats = run_trials(specs[:4], tmp_path, workers=2, launcher=first,
                       progress=Progress(4, out=out, tty=False))
    assert (stats.launched, stats.skipped, stats.finished) == (4, 0, 4)
    assert len(first.launched) == 4 and all(is_done(tmp_path, s) for s in specs[:4])
    assert out.getvalue().count("\n") == 4 and "trial 4/4" in out.getvalue()

    # spoil three: a torn file, a harness error, a file for another configuration
    trial_path(tmp_path, specs[0]).write_text('{"spec": ')
    trial_path(tmp_path, specs[1]).write_text(json.dumps(
        {"spec": specs[1].to_dict(), "harness_error": "sim did not start"}))
    other = {**specs[2].to_dict(), "scenario": "seed=1,thickness=0.25in,layout=vertical"}
    trial_path(tmp_path, specs[2]).write_text(json.dumps({"spec": other, "outcome": "success"}))
    again = CountingLauncher()
    stats = run_trials(specs, tmp_path, workers=2, launcher=again)
    assert stats.skipped == 1  # only specs[3] was intact
    assert sorted(again.launched) == sorted(s.trial_id for s in specs if s != specs[3])
    assert stats.launched == len(specs) - 1

    third = CountingLauncher()
    stats = run_trials(specs, tmp_path, workers=2, launcher=third)
    assert third.launched == [] and stats.launched == 0 and stats.skipped == len(specs)


def test_tty_progress_redraws_one_line():
    specs = plan_trials(2, (0.5,), ("horizontal",), 0, "robust")
    out = io.StringIO()
    bar = Progress(2, out=out, tty=True)
    bar.update(specs[0], {"outcome": "success", "wall_s": 1.0})
    bar.update(specs[1], {"harness_error": "x"})
    text = out.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n") and text.count("\n") == 1
    assert "2/2" in text and "error 1" in text and "success 1" in text


def test_resuming_adds_the_clearability_bound_to_trials_recorded_without_it(
        tmp_path: pathlib.Path):
    from executive.evaluation.evaluate import evaluate

    ev = evaluate(tmp_path, trials=1, thicknesses_in=(0.5,), layouts=("horizontal",), seed=3,
                  method="robust", launcher=CountingLauncher(), progress=None)
    (spec_path,) = sorted(tmp_path.glob("trials/*.json"))
    rec = json.loads(spec_path.read_text())["clearability"]
    # the bound of the trial's own scenario: a route at least as long as the straight line
    assert rec["geodesic_m"] >= rec["straight_m"] > 0.1
    assert rec["clearable"] == (rec["geodesic_m"] <= rec["wire_length_m"])
    assert rec["length_needed"] == pytest.approx(
        (rec["geodesic_m"] + rec["pin_loss_m"]) / rec["wire_length_m"], rel=1e-12)
    assert 0.002 < rec["pin_loss_m"] < 0.02  # both glands tilted 51 deg out of the panel
    # one grasp's two straight spans are never shorter than the geodesic (1 um: the geodesic
    # runs on the area's edge, the spans 0.1 um off it)
    assert rec["single_grasp_m"] >= rec["geodesic_m"] - 1e-6
    assert rec["single_grasp_needed"] == pytest.approx(
        (rec["single_grasp_m"] + rec["pin_loss_m"]) / rec["wire_length_m"], rel=1e-12)
    row = ev.summary["thickness"]["0.5in"]
    assert row["unclearable"] == (0 if rec["clearable"] else 1)
    assert row["beyond_taut_single"] == int(rec["single_grasp_needed"] > 0.92)
    # a trial recorded before the one-grasp route gets it on resume; its geodesic is kept
    old = {k: v for k, v in rec.items() if not k.startswith("single_grasp")}
    trial = json.loads(spec_path.read_text())
    spec_path.write_text(json.dumps({**trial, "clearability": old}))
    evaluate(tmp_path, trials=1, thicknesses_in=(0.5,), layouts=("horizontal",), seed=3,
             method="robust", launcher=CountingLauncher(), progress=None)
    again = json.loads(spec_path.read_text())["clearability"]
    assert again["single_grasp_m"] == pytest.approx(rec["single_grasp_m"], rel=1e-12)
    assert again["geodesic_m"] == pytest.approx(rec["geodesic_m"], rel=1e-12)


def test_a_snapshot_run_launches_trials_in_an_archive_of_head(tmp_path: pathlib.Path):
    """--snapshot: trials start in DIR/code/<commit>, a git archive of HEAD with its commit
    recorded, so they import that code and not the working tree's."""
    from executive.evaluation.code import PACKAGE_ROOT, code_identity, snapshot_head

    if not (PACKAGE_ROOT / ".git").exists():
        pytest.fail("the tests run from a git checkout (CI clones the repository)")
    code = snapshot_head(tmp_path / "code")
    ident = code_identity(code)
    head = subprocess.run(["git", "-C", str(PACKAGE_ROOT), "rev-parse", "HEAD"],
                          capture_output=True, text=True, check=True).stdout.strip()
    assert ident == {"root": str(code), "commit": head, "dirty": False, "snapshot": True}
    assert (code / "executive" / "evaluation" / "trial.py").is_file()
    assert snapshot_head(tmp_path / "code") == code  # reused, not archived again
    probe = subprocess.run([sys.executable, "-c", "import executive; print(executive.__file__)"],
                           cwd=code, capture_output=True, text=True, check=True).stdout
    assert pathlib.Path(probe.strip()).resolve().is_relative_to(code.resolve())


def test_mixed_code_is_flagged():
    from executive.evaluation.code import mixed_code

    one = {"commit": "a", "dirty": False}
    assert not mixed_code([one, dict(one)])
    assert mixed_code([one, {"commit": "b", "dirty": False}])
    assert mixed_code([one, {"commit": "a", "dirty": True}])
