"""Run trials in parallel worker subprocesses, skip the ones already done, show progress.

A trial is done when DIR/trials/<trial_id>.json exists and parses with the same scenario,
method and estimate gate (it is
written atomically, so a killed run leaves either a whole file or none). A trial whose harness
failed (the sim did not start) is written too but not counted as done: resuming retries it.
Each worker is `python -m executive.evaluation.trial`, one process per trial, whose sim process
picks its own free loopback port.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TextIO

from executive.evaluation.plan import TrialSpec

TRIAL_TIMEOUT_S = 900.0


@dataclass(frozen=True)
class RunStats:
    launched: int
    skipped: int
    finished: int
    harness_errors: int
    wall_s: float


def trial_path(out_dir: pathlib.Path, spec: TrialSpec) -> pathlib.Path:
    return out_dir / "trials" / f"{spec.trial_id}.json"


def load_trial(path: pathlib.Path) -> dict[str, Any] | None:
    try:
        obj = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return obj if isinstance(obj, dict) else None


def is_done(out_dir: pathlib.Path, spec: TrialSpec) -> bool:
    obj = load_trial(trial_path(out_dir, spec))
    if obj is None or "harness_error" in obj:
        return False
    return spec.same_trial(obj.get("spec", {}))


class Progress:
    """A bar redrawn in place on a terminal; one plain line per finished trial otherwise."""

    def __init__(self, total: int, out: TextIO = sys.stderr, tty: bool | None = None) -> None:
        self.total, self.out = total, out
        self.tty = out.isatty() if tty is None else tty
        self.done = 0
        self.counts: dict[str, int] = {}
        self.t0 = time.monotonic()

    def update(self, spec: TrialSpec, obj: dict[str, Any]) -> None:
        self.done += 1
        outcome = "error" if "harness_error" in obj else str(obj.get("outcome", "?"))
        self.counts[outcome] = self.counts.get(outcome, 0) + 1
        elapsed = time.monotonic() - self.t0
        eta = elapsed / self.done * (self.total - self.done)
        tally = " ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))
        if self.tty:
            width = 30
            fill = int(width * self.done / max(self.total, 1))
            self.out.write(f"\r[{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} "
                           f"{tally}  eta {eta / 60:4.1f} min ")
            if self.done == self.total:
                self.out.write("\n")
        else:
            self.out.write(f"trial {self.done}/{self.total} {spec.trial_id} "
                           f"{spec.layout}: {outcome} ({obj.get('wall_s', 0):.1f} s; {tally}; "
                           f"eta {eta / 60:.1f} min)\n")
        self.out.flush()


Launcher = Callable[[TrialSpec, pathlib.Path, pathlib.Path], "subprocess.Popen[bytes]"]


def trial_launcher(code_root: pathlib.Path | None = None) -> Launcher:
    """Launch each trial as `python -m executive.evaluation.trial` in `code_root` (None: the current
    directory): `python -m` runs the code of the directory it starts in
    (executive.evaluation.code)."""
    def launch(spec: TrialSpec, path: pathlib.Path, runs_root: pathlib.Path
               ) -> subprocess.Popen[bytes]:
        env = dict(os.environ)
        env.setdefault("MUJOCO_GL", "egl")
        log = path.with_suffix(".log")
        log.parent.mkdir(parents=True, exist_ok=True)
        with log.open("wb") as fh:
            return subprocess.Popen([sys.executable, "-m", "executive.evaluation.trial",
                                     json.dumps(spec.to_dict()), str(path.resolve()),
                                     str(runs_root.resolve())],
                                    stdout=fh, stderr=subprocess.STDOUT, env=env,
                                    cwd=None if code_root is None else str(code_root))
    return launch


launch_trial: Launcher = trial_launcher()


def run_trials(specs: Sequence[TrialSpec], out_dir: pathlib.Path, workers: int = 1,
               progress: Progress | None = None, launcher: Launcher = launch_trial
               ) -> RunStats:
    """Run every spec not already done in `out_dir`, at most `workers` at a time."""
    t0 = time.monotonic()
    todo = [s for s in specs if not is_done(out_dir, s)]
    skipped = len(specs) - len(todo)
    runs_root = out_dir / "runs"
    running: list[tuple[TrialSpec, subprocess.Popen[bytes], float]] = []
    launched = finished = errors = 0
    queue = list(todo)
    try:
        while queue or running:
            while queue and len(running) < max(1, workers):
                spec = queue.pop(0)
                running.append((spec, launcher(spec, trial_path(out_dir, spec), runs_root),
                                time.monotonic()))
                launched += 1
            time.sleep(0.1)
            still = []
            for spec, proc, started in running:
                if proc.poll() is None and time.monotonic() - started < TRIAL_TIMEOUT_S:
                    still.append((spec, proc, started))
                    continue
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
                obj = load_trial(trial_path(out_dir, spec))
                if obj is None or "harness_error" in obj:
                    errors += 1
                    obj = obj or {"harness_error": f"worker exit {proc.returncode}, no result"}
                finished += 1
                if progress is not None:
                    progress.update(spec, obj)
            running = still
    finally:
        for _spec, proc, _t in running:  # interrupted: leave no worker behind
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
    return RunStats(launched=launched, skipped=skipped, finished=finished,
                    harness_errors=errors, wall_s=time.monotonic() - t0)
