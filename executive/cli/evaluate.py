"""`wireclear evaluate [--trials N] [--thickness LIST] [--layout LIST] [--seed S]
[--workers W] [--method thesis|robust] [--gate auto|mission|none] [--sensing PROFILE]
[--slack LO-HI] [--snapshot] [--json] [--out DIR]`."""

from __future__ import annotations

import json
import pathlib
import shlex

import click

from models.errors import WireclearError


@click.command("evaluate")
@click.option("--trials", type=click.IntRange(min=1), default=30, show_default=True,
              help="Random wire configurations per thickness (the thesis ran 30).")
@click.option("--thickness", "thickness", default="0.25in,0.375in,0.5in", show_default=True,
              help="Comma-separated wire thicknesses, each with a unit.")
@click.option("--layout", "layout", default="horizontal,vertical", show_default=True,
              help="Layouts, alternated over the trials of each thickness.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Evaluation seed; every trial's scenario seed derives from it.")
@click.option("--workers", type=click.IntRange(min=1, max=16), default=1, show_default=True,
              help="Trials run at once (each its own process and sim port).")
@click.option("--method", type=click.Choice(["thesis", "robust"]), default="robust",
              show_default=True, help="Perception method.")
@click.option("--gate", type=click.Choice(["auto", "mission", "none"]), default="auto",
              show_default=True,
              help="Estimate-quality gate: mission = the mission's (re-sense, give up on a poor "
                   "estimate); none = act on every estimate, as the thesis did; auto = none "
                   "for --method thesis, mission for robust.")
@click.option("--snapshot", is_flag=True,
              help="Run every trial from a git archive of HEAD (DIR/code/COMMIT), so edits to "
                   "the working tree during the run cannot leak into it (uncommitted changes "
                   "are not measured). Each trial records the code it ran either way.")
@click.option("--sensing", default="realistic", show_default=True,
              help="The sim's sensing profile for every trial: realistic, ideal (the rig as "
                   "first built), or effects joined by '+' (camera, cad, depth, rgb, "
                   "distractors) to measure one alone.")
@click.option("--slack", default=None,
              help="Draw every trial's wire slack (extra length over the gland-to-gland "
                   "distance) from LO-HI, e.g. 0.15-0.35 for looser wires with service loops; "
                   "the SPEC key slack=LO-HI. Default: the scenario generator's range.")
@click.option("--clock", type=click.Choice(["lockstep", "free"]), default="lockstep",
              show_default=True,
              help="lockstep: the sim advances with the executive's ticks, so a seed gives one "
                   "mission (docs/lockstep.md); free: the sim runs on while the executive "
                   "thinks, as the live demo does.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as one JSON object.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=pathlib.Path),
              default=None, help="Trial files and report [default: out/eval-METHOD].")
def evaluate(trials: int, thickness: str, layout: str, seed: int, workers: int, method: str,
             gate: str, snapshot: bool, as_json: bool, out_dir: pathlib.Path | None,
             sensing: str = "realistic", slack: str | None = None,
             clock: str = "lockstep") -> None:
    """Run the thesis's experiment in simulation: N missions per wire thickness, failures
    classed as vision or planning, vision accuracy tables, DIR/report.md with charts.

    Resumable: trials already in DIR are skipped. Exit 0 when done, 2 on bad input."""
    import signal  # noqa: PLC0415

    from executive.evaluation.evaluate import evaluate as run_evaluation  # noqa: PLC0415
    from executive.evaluation.plan import parse_layouts, parse_thicknesses  # noqa: PLC0415
    from executive.evaluation.runner import Progress  # noqa: PLC0415

    def _stop(signum: int, _frame: object) -> None:  # SIGTERM: stop the workers, then exit
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _stop)
    try:
        from devices.rig.scenario_spec import (  # noqa: PLC0415
            parse_sensing,
            parse_slack_range,
            sensing_name,
            slack_range_name,
        )

        sensing = sensing_name(parse_sensing(sensing))
        # checked here, before any trial is planned: bad input exits 2 with one line
        slack = None if slack is None else slack_range_name(parse_slack_range(slack, "slack"))
        thicknesses = parse_thicknesses(thickness)
        layouts = parse_layouts(layout)
        out = out_dir or pathlib.Path("out") / f"eval-{method}"
        command = "wireclear evaluate " + shlex.join(
            [f"--trials={trials}", f"--thickness={thickness}", f"--layout={layout}",
             f"--seed={seed}", f"--workers={workers}", f"--method={method}", f"--gate={gate}",
             f"--sensing={sensing}", *([f"--slack={slack}"] if slack else []),
             f"--clock={clock}",
             *(["--snapshot"] if snapshot else []), f"--out={out}"])
        from executive.evaluation.plan import plan_trials  # noqa: PLC0415

        total = len(plan_trials(trials, thicknesses, layouts, seed, method))
        result = run_evaluation(out, trials=trials, thicknesses_in=thicknesses,
                                layouts=layouts, seed=seed, workers=workers, method=method,
                                gate=gate, snapshot=snapshot, sensing=sensing, slack=slack,
                                command=command.strip(), progress=Progress(total),
                                clock=clock)
    except WireclearError as exc:  # bad input: one line, exit 2
        click.echo(f"error: {exc}", err=True)
        raise click.exceptions.Exit(2) from None
    if as_json:
        click.echo(json.dumps(result.summary))
        return
    s = result.summary
    click.echo(f"evaluate {method} (gate {s['gate']}, sim sensing {sensing}"
               + (f", slack {slack}" if slack else "") + f"): {s['trials_done']}/"
               f"{s['trials_planned']} trials "
               f"({result.stats.launched} run now, {result.stats.skipped} already done)")
    for key, v in s["thickness"].items():
        rate = "-" if v["success_rate"] is None else f"{100 * v['success_rate']:.1f} %"
        click.echo(f"  {key}: {rate} success of {v['trials']}; failures vision "
                   f"{v['failures']['vision']}, planning {v['failures']['planning']}")
        click.echo("    " + band_line(s["bands"]["thickness"][key]))
    click.echo("  all: " + band_line(s["bands"]["overall"]))
    d, w = s["timing"]["decision_s"], s["timing"]["non_success_wall_s"]
    c = s["timing"].get("decision_cpu_s") or {"median_s": None}
    click.echo(f"  decision time: median {_sec(d['median_s'])}, p95 {_sec(d['p95_s'])} "
               f"({d['n']} trials; CPU median {_sec(c['median_s'])}); "
               f"not successes' wall time: median {_sec(w['median_s'])}, "
               f"p95 {_sec(w['p95_s'])}, max {_sec(w['max_s'])} ({w['n']} trials)")
    click.echo(f"report: {result.report}")


def _sec(x: float | None) -> str:
    return "-" if x is None else f"{x:.1f} s"


def band_line(table: dict[str, object]) -> str:
    """One line of a thickness's bands (executive.evaluation.bands.band_table)."""
    def of(b: str, key: str) -> str:
        row = table[b]
        if not isinstance(row, dict) or not row["n"]:
            return "-"
        k = row[key]
        if k is None:  # outcomes not recorded (older trials): at least the successes
            return f">= {row['success']}/{row['n']} ({row['outcome_unknown']} outcomes unknown)"
        return f"{k}/{row['n']}"

    return (f"within: success {of('within', 'success')}; beyond: success "
            f"{of('beyond', 'success')}, refused {of('beyond', 'refused')}; infeasible: success "
            f"or correct refusal {of('infeasible', 'good')}; false successes "
            f"{of('all', 'false_success')}, unsafe {of('all', 'unsafe')}")


if __name__ == "__main__":
    evaluate(prog_name="wireclear evaluate")
