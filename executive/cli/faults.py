"""`wireclear faults [--json] [--only NAME] [--scenario SPEC]`: run the fault matrix (each row a
whole mission on a fresh sim) and print recovered / safely-aborted / crashed counts per fault."""

from __future__ import annotations

import json
import pathlib

import click


@click.command("faults")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--only", "only", multiple=True, metavar="NAME",
              help="Run only these rows (repeatable).")
@click.option("--scenario", "scenario_spec", default=None,
              help="Sim scenario for every row (default: one where the clean mission succeeds).")
@click.option("--runs", "runs_root", type=click.Path(file_okay=False, path_type=pathlib.Path),
              default=pathlib.Path("runs/faults"), show_default=True, help="Where records go.")
@click.option("--wall-limit", "wall_limit_s", type=click.FloatRange(min=30.0), default=240.0,
              show_default=True, help="A row running longer than this is a hang (crashed).")
@click.option("--clock", type=click.Choice(["lockstep", "free"]), default="lockstep",
              show_default=True,
              help="lockstep: every row gives the same mission each time (docs/lockstep.md); "
                   "free: the sim runs on while the executive thinks.")
def faults(as_json: bool, only: tuple[str, ...], scenario_spec: str | None,
           runs_root: pathlib.Path, wall_limit_s: float, clock: str = "lockstep") -> None:
    """Run every fault row as a mission and classify it. Exit 0 if none crashed, else 1."""
    from devices.rig.scenario_spec import parse_scenario_spec  # noqa: PLC0415
    from executive.faults import matrix as fm  # noqa: PLC0415
    from models.errors import InputError  # noqa: PLC0415

    scenario = fm.SCENARIO if scenario_spec is None else scenario_spec  # "": refused below
    parse_scenario_spec(scenario)  # bad input: exit 2 naming the field (no MuJoCo draw)
    for name in only:
        if name not in fm.row_names():
            raise InputError("--only", name, " | ".join(fm.row_names()))
    rows = [r for r in fm.ROWS if not only or r.name in only]
    lockstep = clock == "lockstep"
    world_file = _calibrated_world(scenario, runs_root, as_json, lockstep)
    results = []
    for row in rows:
        res = fm.run_row(row, scenario, runs_root, wall_limit_s, world_file, lockstep)
        results.append(res)
        if not as_json:
            click.echo(f"{res['fault']:<14} {res['outcome']:<15} {res['wall_s']:6.1f} s  "
                       f"{res['why'][:90]}")
    summary = fm.summarise(results)
    if as_json:
        click.echo(json.dumps({"scenario": scenario, "clock": clock,
                               "world": None if world_file is None else str(world_file),
                               "rows": results, **summary}))
    else:
        click.echo(f"{'fault':<14} {'recovered':>9} {'aborted':>8} {'crashed':>8}")
        for name, c in summary["per_fault"].items():
            click.echo(f"{name:<14} {c['recovered']:>9} {c['safely aborted']:>8} "
                       f"{c['crashed']:>8}")
        t = summary["total"]
        click.echo(f"{'total':<14} {t['recovered']:>9} {t['safely aborted']:>8} "
                   f"{t['crashed']:>8}")
    raise click.exceptions.Exit(0 if summary["total"]["crashed"] == 0 else 1)


def _calibrated_world(scenario: str, runs_root: pathlib.Path, quiet: bool,
                      lockstep: bool = True) -> pathlib.Path | None:
    """Under realistic sensing (the camera effect), calibrate once on a fiducial sim of the
    scenario and write the world file every row then uses; None when there is nothing to
    calibrate. A refused calibration is an error: the rows would run on a nominal camera."""
    from devices.rig.scenario_spec import parse_scenario_spec, parse_sensing  # noqa: PLC0415
    from executive.runtime.calibration import calibrate_on_sim  # noqa: PLC0415
    from models.errors import WireclearError  # noqa: PLC0415

    if "camera" not in parse_sensing(parse_scenario_spec(scenario).sensing):
        return None
    cal = calibrate_on_sim(scenario, lockstep=lockstep)
    if cal.error is not None:
        raise WireclearError(f"faults: calibration refused: {cal.error}")
    runs_root.mkdir(parents=True, exist_ok=True)
    path = runs_root / "faults-world-calibrated.json"
    path.write_text(json.dumps(dict(cal.world.source), indent=1) + "\n", encoding="utf-8")
    if not quiet:
        used = cal.run.calibration.poses_used if cal.run.calibration is not None else 0
        click.echo(f"camera calibrated on the sim ({used} poses); world file {path}")
    return path
