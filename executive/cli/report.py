"""`wireclear report RUN_DIR`: a one-page markdown summary of a mission record, with its
pictures (written to RUN_DIR/report.md and printed)."""

from __future__ import annotations

import json
import pathlib
from typing import Any

import click

SKIP_KINDS = ("DeviceAlive", "NoEstop")


def load_record(run_dir: pathlib.Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    result_path, trace_path = run_dir / "result.json", run_dir / "trace.jsonl"
    if not trace_path.is_file():
        raise click.BadParameter(f"{run_dir}: no trace.jsonl (not a mission record)",
                                 param_hint="RUN_DIR")
    lines: list[dict[str, Any]] = []
    for n, text in enumerate(trace_path.read_text().splitlines(), 1):
        try:
            lines.append(json.loads(text))
        except json.JSONDecodeError:
            lines.append({"event": "unreadable", "line": n})
    result = json.loads(result_path.read_text()) if result_path.is_file() else {
        "success": None, "reason": "no result.json: the run did not finish"}
    return result, lines


def steps_table(lines: list[dict[str, Any]]) -> list[str]:
    """One row per finished leaf run: sim time, skill, outcome, message."""
    rows = ["| sim t [s] | step | outcome | message |", "|---:|---|---|---|"]
    for x in lines:
        if "tick" not in x or not x.get("leaf") or x["kind"] in SKIP_KINDS:
            continue
        if x["to"] not in ("SUCCESS", "FAILURE") and not (x["to"] == "INVALID"
                                                          and x["from"] == "RUNNING"):
            continue
        outcome = {"SUCCESS": "ok", "FAILURE": "**failed**", "INVALID": "preempted"}[x["to"]]
        msg = str(x.get("message", "")).replace("|", "/")[:140]
        rows.append(f"| {x['sim_s']:.2f} | {x['path'].rsplit('/', 1)[-1]} | {outcome} | {msg} |")
    return rows


def plan_table(run_dir: pathlib.Path) -> list[str]:
    plans = sorted(run_dir.glob("plan_*.json"))
    if not plans:
        return ["No plan: the path was clear, or the mission stopped before planning."]
    out: list[str] = []
    for path in plans:
        plan = json.loads(path.read_text())
        cands = plan.get("candidates", [])
        clears = sum(1 for c in cands if c.get("verdict") == "clears")
        out.append(f"**{path.name}**: {len(cands)} candidates, {clears} clear "
                   f"(planning {plan.get('timing_ms', {}).get('total', float('nan')):.1f} ms)")
        out += ["", "| rank | grasp node | verdict | margin [mm] |", "|---:|---:|---|---:|"]
        for rank, c in enumerate(cands[:8]):
            margin = c.get("margin_m")
            shown = "" if margin is None else f"{1e3 * margin:.1f}"
            out.append(f"| {rank} | {c.get('grasp_index')} | {c.get('verdict')} | {shown} |")
        out.append("")
    return out


def render(run_dir: pathlib.Path) -> str:
    result, lines = load_record(run_dir)
    start = next((x for x in lines if x.get("event") == "start"), {})
    ok = result.get("success")
    title = "SUCCESS" if ok else ("FAILURE" if ok is False else "INCOMPLETE")
    md = [f"# Mission {start.get('tree', result.get('tree', '?'))}: {title}", "",
          f"- scenario: `{start.get('scenario', '?')}`, started {start.get('wall_clock_utc', '?')}",
          f"- wall {result.get('wall_s', float('nan')):.1f} s, sim {result.get('sim_s', 0):.1f} s,"
          f" {result.get('ticks', 0)} ticks"]
    if not ok:
        md.append(f"- reason: {result.get('reason', '')}")
    verdict = result.get("verdict")
    if isinstance(verdict, dict):
        failed = verdict.get("failed") or []
        md.append(f"- sim verdict: {'success' if verdict.get('success') else 'failure'}"
                  + (f" (failed: {', '.join(failed)})" if failed else ""))
    md += ["", "## Steps", "", *steps_table(lines), "", "## Plan", "", *plan_table(run_dir)]
    pictures = sorted(p.name for p in run_dir.glob("frame_*_plan.png")) or \
        sorted(p.name for p in run_dir.glob("frame_*_estimate.png"))[:2]
    if pictures:
        md += ["## Pictures", ""]
        md += [f"![{name}]({name})" for name in pictures[:4]]
    return "\n".join(md) + "\n"


@click.command("report")
@click.argument("run_dir", type=click.Path(exists=True, file_okay=False,
                                           path_type=pathlib.Path))
def report(run_dir: pathlib.Path) -> None:
    """Render the mission record RUN_DIR as a one-page markdown summary (RUN_DIR/report.md)."""
    text = render(run_dir)
    (run_dir / "report.md").write_text(text)
    click.echo(text)
    click.echo(f"written: {run_dir / 'report.md'}")
