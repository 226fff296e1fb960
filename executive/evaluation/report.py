"""DIR/report.md: success by thickness beside the thesis, failure classes, the vision tables
(thesis Tables 1-6 format, two ground truths), time per stage, and the two charts."""

from __future__ import annotations

import pathlib
from typing import Any

from executive.evaluation.classify import VISION_THRESHOLD_IN
from executive.evaluation.summary import THESIS_TRIALS

SUCCESS_PNG = "successes_vs_failures.png"
FAILURES_PNG = "failures_vision_vs_planning.png"


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _f(x: Any, fmt: str = ".3f") -> str:
    return "?" if x is None else format(x, fmt)


def success_section(summary: dict[str, Any]) -> list[str]:
    lines = ["| wire | trials | success (ours) | success (thesis, 30 trials) | failures: vision "
             "| failures: planning | thesis failures (vision / planning) | unclearable "
             "| success where clearable | route > 92 % of the wire "
             "| one-grasp route > 92 % |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, v in summary["thickness"].items():
        th = v.get("thesis") or {}
        tf = th.get("failures") or {}
        split = (f"{tf.get('total', '-')} ({_f(tf.get('vision'), 'd')} / "
                 f"{_f(tf.get('planning'), 'd')})") if tf else "-"
        lines.append(f"| {key} | {v['trials']} | {_pct(v['success_rate'])} "
                     f"({v['successes']}/{v['trials']}) | {_pct(th.get('success_rate'))} "
                     f"| {v['failures']['vision']} | {v['failures']['planning']} | {split} "
                     f"| {_f(v.get('unclearable'), 'd')} "
                     f"| {_pct(v.get('success_rate_clearable'))} "
                     f"| {_f(v.get('beyond_taut'), 'd')} "
                     f"| {_f(v.get('beyond_taut_single'), 'd')} |")
    lines += ["", "Unclearable: the scenario's wire is shorter than the shortest route from "
              "gland to gland around the target's swept area (models.planning.clearability), so no "
              "move of any kind can clear the path; ? where a trial has no bound recorded. "
              "Route > 92 %: even that shortest route needs more than 92 % of the wire's "
              "length, the mission's taut limit for a span (out of a single grasp's reach "
              "within it). One-grasp route > 92 %: the shortest route of two straight spans, "
              "end to hand to end, with the hand 30 mm outside the area, needs more than 92 % "
              "(models.planning.clearability.single_grasp_route): out of reach of a single "
              "grasp moved within the taut limit, up to the mission's tolerances (it accepts a "
              "wire 5 mm into the path and applies the limit to the perceived wire's length), "
              "so a few just beyond 92 % are cleared."]
    return lines


def vision_section(summary: dict[str, Any]) -> list[str]:
    out: list[str] = []
    for truth, title in (("rod", "against the rod's points (exact centreline)"),
                         ("markers", "against a Bezier fit through 10 marker points "
                          "(the thesis's AprilTag method)")):
        out += ["", f"### Vision accuracy {title}", "",
                "Inches; per wire and layout, mean and pooled variance of the point errors of "
                "each trial's first estimate; thesis values in brackets.", "",
                "| wire | layout | n | 2D mean | 2D variance | 3D mean | 3D variance "
                "| worst trial 3D mean |", "|---|---|---|---|---|---|---|---|"]
        for row in summary["vision_tables"]:
            r, th = row[truth], row.get("thesis")

            def cell(k: str, fmt: str, r: dict[str, Any] = r,
                     th: dict[str, Any] | None = th) -> str:
                return _f(r[k], fmt) + (f" ({_f(th[k], fmt)})" if th else "")

            out.append(f"| {row['thickness_in']:g} in | {row['layout']} | {row['n']} "
                       f"| {cell('mean_2d_in', '.3f')} | {cell('var_2d_in2', '.2e')} "
                       f"| {cell('mean_3d_in', '.3f')} | {cell('var_3d_in2', '.2e')} "
                       f"| {_f(r['worst_3d_in'])} |")
    return out


def stage_section(summary: dict[str, Any]) -> list[str]:
    lines = ["| stage (leaf) | trials | median wall [s] | p95 wall [s] | median sim [s] |",
             "|---|---|---|---|---|"]
    for kind, s in summary["stages"].items():
        lines.append(f"| {kind} | {s['n']} | {s['median_wall_s']:.2f} | {s['p95_wall_s']:.2f} "
                     f"| {s['median_sim_s']:.2f} |")
    return lines


def causes_section(summary: dict[str, Any]) -> list[str]:
    causes = summary.get("failure_causes") or {}
    if not causes:
        return ["No failures."]
    lines = ["| cause (failing leaf: message) | vision | planning |", "|---|---|---|"]
    for cause, n in causes.items():
        lines.append(f"| {cause.replace('|', '/')} | {n['vision']} | {n['planning']} |")
    return lines


def targets_section(summary: dict[str, Any]) -> list[str]:
    per = summary["thickness"]
    lines = []
    if summary["method"] == "robust":
        for key, v in per.items():
            goal = 0.15 if abs(v["thickness_in"] - 0.25) < 1e-6 else 0.10
            ok_s = v["success_rate"] is not None and v["success_rate"] >= 0.97
            err = v["mean_3d_in_rod"]
            ok_e = err is not None and err <= goal
            lines.append(f"- {key}: success {_pct(v['success_rate'])} (target >= 97 %: "
                         f"{'met' if ok_s else 'NOT met'}); mean 3D error {_f(err)} in "
                         f"(target <= {goal:.2f} in: {'met' if ok_e else 'NOT met'})")
    else:
        vis = [(v["thickness_in"], v["failures"]["vision"]) for v in per.values()]
        vis.sort(reverse=True)
        # thickest first: never fewer vision failures on a thinner wire, and more in the end
        trend = (len(vis) > 1 and vis[-1][1] > vis[0][1]
                 and all(a[1] <= b[1] for a, b in zip(vis, vis[1:], strict=False)))
        lines.append("- thinner wires bring more vision failures: "
                     + ", ".join(f"{t:g} in: {n}" for t, n in vis)
                     + f" -> {'reproduced' if trend else 'NOT reproduced'}")
    return lines


def code_lines(summary: dict[str, Any]) -> list[str]:
    """Which code the trials ran (executive.evaluation.code), flagged when it was not one commit."""
    code = summary.get("code") or {}
    if not code.get("trials_recorded"):
        return ["Code: not recorded by these trials (run before trials recorded it).", ""]
    commits = ", ".join(c[:12] for c in code.get("commits", []))
    if code.get("mixed"):
        return [f"Code: **mixed** (commits {commits}, or a working tree with uncommitted "
                "changes): these trials did not all run the same code.", ""]
    return [f"Code: commit {commits} (all {code['trials_recorded']} trials).", ""]


def write_report(summary: dict[str, Any], out_dir: pathlib.Path, command: str) -> pathlib.Path:
    from executive.evaluation.charts import failures_chart, successes_chart  # noqa: PLC0415

    successes_chart(summary, out_dir / SUCCESS_PNG)
    failures_chart(summary, out_dir / FAILURES_PNG)
    done, planned = summary["trials_done"], summary["trials_planned"]
    gate = summary.get("gate", "mission")
    lines = [f"# Evaluation: method `{summary['method']}`, estimate gate `{gate}`", "",
             "Gate `mission`: the mission re-senses a poor estimate and gives up after "
             "3 poor ones; gate `none`: it acts on every estimate, as the thesis did.", "",
             f"Command: `{command}`", "",
             *code_lines(summary),
             f"Trials finished: {done} of {planned} planned"
             + (f" ({summary['harness_errors']} could not run: the sim did not start; a "
                "resumed run retries them)" if summary["harness_errors"] else "") + ".", "",
             "Each trial is one whole `clear_wire` mission on a fresh simulated rig with a "
             "random wire configuration. Success is the sim's ground-truth verdict (target "
             "extracted, wire clear, no damage, no collisions). A failure is due to *vision* "
             f"when the estimate planned on has a mean 3D error above {VISION_THRESHOLD_IN} in "
             "against the rod (or no estimate was made), otherwise due to *planning*. Thesis: "
             f"hardware, {THESIS_TRIALS} trials per wire (4.2).", "",
             "## Success by wire thickness", "", *success_section(summary), "",
             f"![successes vs failures]({SUCCESS_PNG})", "",
             f"![failures due to vision vs planning]({FAILURES_PNG})", "",
             "## Targets", "", *targets_section(summary), "",
             "## Why the failures", "", *causes_section(summary), "",
             "## Vision accuracy (thesis Tables 1-6)", *vision_section(summary), "",
             "## Time per stage", "",
             "Wall time the leaf was running, summed over its runs within a mission; "
             "sim time likewise.", "", *stage_section(summary), ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines))
    return path
