"""`wireclear evaluate`: the thesis's experiment (4.1, 4.2) in simulation. Plans the trials,
runs the ones not yet in DIR in worker processes, then writes DIR/summary.json, DIR/report.md
and the two charts from every trial file in DIR."""

from __future__ import annotations

import pathlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from executive.evaluation.clearability import trial_clearability
from executive.evaluation.code import code_identity, snapshot_head
from executive.evaluation.plan import plan_trials
from executive.evaluation.report import write_report
from executive.evaluation.runner import (
    Launcher,
    Progress,
    RunStats,
    launch_trial,
    load_trial,
    run_trials,
    trial_launcher,
    trial_path,
)
from executive.evaluation.summary import summarize
from executive.runtime.record import write_json_atomic
from models.errors import InputError


@dataclass(frozen=True)
class Evaluation:
    summary: dict[str, Any]
    stats: RunStats
    report: pathlib.Path
    out_dir: pathlib.Path


def evaluate(out_dir: pathlib.Path, *, trials: int = 30,
             thicknesses_in: Sequence[float] = (0.25, 0.375, 0.5),
             layouts: Sequence[str] = ("horizontal", "vertical"), seed: int = 0,
             workers: int = 1, method: str = "robust", gate: str = "auto",
             command: str = "wireclear evaluate",
             progress: Progress | None = None, launcher: Launcher | None = None,
             snapshot: bool = False, sensing: str = "realistic",
             slack: str | None = None, clock: str = "lockstep") -> Evaluation:
    """`snapshot`: run every trial from a `git archive` of HEAD in DIR/code/<commit>
    (executive.evaluation.code), not from the working tree. `slack`: `LO-HI`, every trial's
    SPEC gets `slack=LO-HI` (None: the default range). `clock`: lockstep (one mission per seed)
    or free (executive.evaluation.plan.CLOCKS)."""
    from devices.rig.scenario_spec import parse_slack_range, slack_range_name  # noqa: PLC0415

    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("workers", workers, "an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError("seed", seed, "a non-negative integer")
    slack_range = None if slack is None else slack_range_name(parse_slack_range(slack, "slack"))
    specs = plan_trials(trials, thicknesses_in, layouts, seed, method, gate, sensing,
                        slack_range, clock)
    out_dir.mkdir(parents=True, exist_ok=True)
    code_root = snapshot_head(out_dir / "code") if snapshot else None
    if launcher is None:
        launcher = trial_launcher(code_root) if code_root is not None else launch_trial
    stats = run_trials(specs, out_dir, workers=workers, progress=progress, launcher=launcher)
    found = [(trial_path(out_dir, s), obj) for s in specs
             if (obj := load_trial(trial_path(out_dir, s))) is not None]
    for path, obj in found:
        bound = obj.get("clearability") or {}
        if "harness_error" not in obj and "error" not in bound \
                and "single_grasp_needed" not in bound:
            # a trial recorded before the bound (or its single-grasp route) existed gets it
            # now (from its spec; no sim)
            obj["clearability"] = trial_clearability(obj)
            write_json_atomic(path, obj, indent=1, allow_nan=True)  # as the trial wrote it
    results = [obj for _, obj in found]
    summary = summarize(results, method, planned=len(specs))
    summary["gate"] = specs[0].gate
    summary["sensing"] = sensing
    summary["slack"] = slack_range
    summary["run"] = {"launched": stats.launched, "skipped": stats.skipped,
                      "wall_s": round(stats.wall_s, 1), "workers": workers, "seed": seed,
                      "command": command,
                      "code": code_identity(code_root) if code_root else code_identity()}
    write_json_atomic(out_dir / "summary.json", summary, indent=1, allow_nan=True)
    report = write_report(summary, out_dir, command)
    return Evaluation(summary=summary, stats=stats, report=report, out_dir=out_dir)
