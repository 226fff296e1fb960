"""`wireclear demo`: the README's demo command. It runs the clear-wire mission on the simulated
rig (started as its own device process and stopped afterwards) and prints where the record is.
With `--plans` it also plans the shipped example scenes and writes their pictures."""

from __future__ import annotations

import pathlib
import sys
import time

import click

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "scenes"


@click.command()
@click.option("--scenario", "scenario_spec", default=None,
              help="Scenario SPEC for the sim [default: the mission's demo scenario].")
@click.option("--runs", "runs_root", type=click.Path(file_okay=False, path_type=pathlib.Path),
              default=pathlib.Path("runs"), show_default=True, help="Where records go.")
@click.option("--plans/--no-plans", default=True, show_default=True,
              help="Also plan the example scenes and write their pictures.")
def demo(scenario_spec: str | None, runs_root: pathlib.Path, plans: bool) -> None:
    """Run the clear-wire mission on the simulated rig and print where its record is."""
    from executive.cli.mission import (  # noqa: PLC0415
        DEFAULT_SCENARIO,
        DEFAULT_TREE,
        exit_code,
        run_on_rig,
        summary,
    )

    if plans:
        from executive.cli.plan import run_plan  # noqa: PLC0415 (lazy: heavy imports)

        out = runs_root / "demo-plans"
        out.mkdir(parents=True, exist_ok=True)
        for scene in sorted(EXAMPLES.glob("*.json")):
            run_plan(scene, as_json=False, picture=out / f"{scene.stem}.png")
        click.echo("")
    spec = DEFAULT_SCENARIO if scenario_spec is None else scenario_spec  # "": run_on_rig refuses
    click.echo(f"mission {DEFAULT_TREE} on the simulated rig, scenario {spec} ...")
    t0 = time.monotonic()
    result = run_on_rig(DEFAULT_TREE, spec, None, realtime=False, method="robust",
                        runs_root=runs_root, max_wall_s=600.0, live=sys.stdout.isatty())
    result["wall_s"] = round(time.monotonic() - t0, 3)
    click.echo(summary(result))
    click.echo(f"report: wireclear report {result['record']}")
    raise click.exceptions.Exit(exit_code(result))
