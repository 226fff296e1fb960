"""`wireclear soak --missions N [--scenario SPEC] [--json] [--runs DIR] [--max-wall S]
[--max-growth-mb MB] [--warmup K]`: N missions back to back against one rig process
(docs/soak.md)."""

from __future__ import annotations

import datetime as dt
import json
import os
import pathlib
import sys

import click

from executive.cli.mission import DEFAULT_SCENARIO, DEFAULT_TREE  # mission run's defaults
from models.errors import InputError


@click.command("soak")
@click.option("--missions", type=click.IntRange(min=1), default=10, show_default=True,
              help="Missions to run back to back against the one rig process.")
@click.option("--scenario", "scenario_spec", default=DEFAULT_SCENARIO, show_default=True,
              help="The scenario every mission starts from (the rig is reset to it between "
                   "missions): a JSON file or seed=N,thickness=0.25in,layout=vertical.")
@click.option("--tree", "tree", default=DEFAULT_TREE, show_default=True,
              help="The mission tree (or a tree file, FILE.xml).")
@click.option("--method", type=click.Choice(["robust", "thesis"]), default="robust",
              show_default=True, help="Perception method.")
@click.option("--runs", "runs_root", type=click.Path(file_okay=False, path_type=pathlib.Path),
              default=None, help="Where the missions' records and soak.json go "
                                 "[default: runs/soak-<UTC time>].")
@click.option("--max-wall", "max_wall_s", type=click.FloatRange(min=1.0), default=600.0,
              show_default=True, help="Halt a mission after this many wall seconds; one still "
                                      "running 120 s later is a hang (the soak stops, exit 1).")
@click.option("--max-growth-mb", "max_growth_mb", type=click.FloatRange(min=0.0), default=50.0,
              show_default=True, help="Fail when the executive's or the rig's RSS grows this "
                                      "much or more from the first mission to the last.")
@click.option("--warmup", type=click.IntRange(min=0), default=0, show_default=True,
              help="Measure growth from mission K+1 (0: from the first mission) to the last.")
@click.option("--calibrate/--no-calibrate", default=True, show_default=True,
              help="Realistic sensing: calibrate the camera once, first, on its own sim.")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (per-mission samples in per_mission); progress goes "
                   "to stderr.")
@click.option("--backend", type=click.Choice(["sim", "fake"]), default="sim", hidden=True)
def soak(missions: int, scenario_spec: str, tree: str, method: str,
         runs_root: pathlib.Path | None, max_wall_s: float, max_growth_mb: float,
         warmup: int, calibrate: bool, as_json: bool, backend: str) -> None:
    """Run N missions back to back against ONE rig process (the sim started once, reset to the
    scenario between missions) and report the outcomes and the growth of the executive's RSS,
    threads, file descriptors and child processes and of the rig's RSS.

    Exit 0: no mission hung, none raised, no process leaked, the rig exited cleanly, and RSS
    growth stayed under --max-growth-mb; else 1 with the reasons; 2 on bad input."""
    from executive.evaluation.soak import (  # noqa: PLC0415
        MissionRow,
        SoakOptions,
        progress_line,
        run_soak,
        summary,
    )
    from executive.runtime import launch  # noqa: PLC0415
    from executive.runtime.record import write_json_atomic  # noqa: PLC0415
    from trees import registry  # noqa: PLC0415

    if backend == "sim":
        from devices.rig.scenario_spec import parse_scenario_spec  # noqa: PLC0415

        parse_scenario_spec(scenario_spec)  # bad input: exit 2 naming the field
    if not registry.known(tree):
        raise InputError("tree", tree, registry.accepted())  # exit 2, one line
    if runs_root is None:
        stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%S")
        runs_root = pathlib.Path("runs") / f"soak-{stamp}"
    runs_root.mkdir(parents=True, exist_ok=True)
    options = SoakOptions(missions=missions, scenario=scenario_spec, runs_root=runs_root,
                          tree=tree, method=method, max_wall_s=max_wall_s,
                          max_growth_mb=max_growth_mb, backend=backend, calibrate=calibrate,
                          warmup=warmup)

    def progress(row: MissionRow) -> None:
        click.echo(progress_line(row, missions), err=as_json)

    try:
        report = run_soak(options, progress)
    except launch.LaunchError as exc:  # not bad input: the soak could not run (exit 1)
        if as_json:
            click.echo(json.dumps({"ok": False, "reasons": [f"rig: {exc}"], "missions": missions,
                                   "completed": 0}))
        else:
            click.echo(f"soak: FAILED (rig: {exc})", err=True)
        raise click.exceptions.Exit(1) from None
    data = report.to_json()
    write_json_atomic(runs_root / "soak.json", data)
    click.echo(json.dumps(data) if as_json else summary(report))
    if report.hung:  # a mission thread is still running: do not wait for it at exit
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(1)
    raise click.exceptions.Exit(0 if data["ok"] else 1)
