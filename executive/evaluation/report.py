"""DIR/report.md: success by thickness beside the thesis, the clearability bands, failure
classes, the vision tables (thesis Tables 1-6 format, two ground truths), the mission's decision
time, time per stage, and the two charts."""

from __future__ import annotations

import pathlib
from typing import Any

from executive.evaluation.bands import ALL, UNBANDED, UNSAFE_CHECKS, mission_taut_fraction
from executive.evaluation.classify import VISION_THRESHOLD_IN
from executive.evaluation.summary import THESIS_TRIALS

SUCCESS_PNG = "successes_vs_failures.png"
FAILURES_PNG = "failures_vision_vs_planning.png"


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _f(x: Any, fmt: str = ".3f") -> str:
    return "?" if x is None else format(x, fmt)


def _taut(summary: dict[str, Any]) -> float:
    """The limit the summary's bands used (a summary written before them: the mission's)."""
    bands = summary.get("bands") or {}
    return float(bands.get("taut_fraction", mission_taut_fraction()))


def success_section(summary: dict[str, Any]) -> list[str]:
    limit = f"{100 * _taut(summary):.4g} %"
    lines = ["| wire | trials | success (ours) | success (thesis, 30 trials) | failures: vision "
             "| failures: planning | thesis failures (vision / planning) | unclearable "
             f"| success where clearable | route > {limit} of the wire "
             f"| one-grasp route > {limit} |",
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
              f"Route > {limit}: even that shortest route needs more than {limit} of the "
              "wire's length, the mission's taut limit for a span (out of a single grasp's "
              f"reach within it). One-grasp route > {limit}: the shortest route of two straight "
              "spans, end to hand to end, with the hand 30 mm outside the area, needs more than "
              f"{limit} (models.planning.clearability.single_grasp_route): out of reach of a "
              "single grasp moved within the taut limit, up to the mission's tolerances (it "
              "accepts a wire 5 mm into the path and applies the limit to the perceived wire's "
              f"length), so a few just beyond {limit} are cleared."]
    return lines


def _of(k: int | None, n: int) -> str:
    """`k/n (rate)`; `-` for an empty band, `?` when the count is not known."""
    if n == 0:
        return "-"
    if k is None:
        return "?"
    return f"{k}/{n} ({100 * k / n:.0f} %)"


def _good(row: dict[str, Any]) -> str:
    """Success or correct refusal; while outcomes are unknown, what is known: the successes."""
    if row["good"] is not None or row["n"] == 0:
        return _of(row["good"], row["n"])
    return f"? ({row['success']}/{row['n']} successes, {row['outcome_unknown']} outcomes unknown)"


def _band_row(label: str, table: dict[str, Any], thesis: str) -> str:
    w, b, i, a = table["within"], table["beyond"], table["infeasible"], table[ALL]
    return (f"| {label} | {w['n']} | {_of(w['success'], w['n'])} | {b['n']} "
            f"| {_of(b['success'], b['n'])} | {_of(b['refused'], b['n'])} | {i['n']} "
            f"| {_good(i)} | {_of(a['false_success'], a['n'])} "
            f"| {_of(a['unsafe'], a['n'])} | {_of(a['success'], a['n'])} | {thesis} |")


def bands_section(summary: dict[str, Any]) -> list[str]:
    """Success by clearability band (executive.evaluation.bands), per wire and overall."""
    bands = summary.get("bands")
    if not bands:
        return ["No bands: this summary was written before they existed."]
    limit = f"{100 * float(bands['taut_fraction']):.4g} %"
    lines = ["| wire | within: n | within: success | beyond: n | beyond: success "
             "| beyond: refused | infeasible: n | infeasible: success or correct refusal "
             "| false successes | unsafe | success, raw (ours) | success (thesis) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, table in bands["thickness"].items():
        th = (summary["thickness"].get(key) or {}).get("thesis") or {}
        lines.append(_band_row(key, table, _pct(th.get("success_rate"))))
    overall = bands["overall"]
    lines.append(_band_row("all", overall, "-"))
    unknown = overall[ALL]["outcome_unknown"]
    unbanded = overall[UNBANDED]["n"]
    lines += ["", f"Bands by the trial's clearability bound against the mission's taut limit "
              f"({limit} of the wire per span): *within*, a single grasp's route needs at most "
              f"{limit}; *beyond*, only the shortest route (geodesic) does; *infeasible*, not "
              "even the geodesic. Success is the sim's verdict. A refusal (the mission judged "
              "the wire unclearable and moved nothing) is correct only in *infeasible*; in "
              "*beyond* it is counted as refused, not as a success. False success: the mission "
              "said success, the verdict did not. Unsafe: the mission left the rig unsafe "
              "(outcome `failed`) or the verdict failed one of " + ", ".join(UNSAFE_CHECKS)
              + ". Raw success: over every trial, as in the table above."]
    if unknown:
        lines += ["", f"{unknown} trial(s) recorded no mission outcome (run before missions "
                  "reported one): not counted as refused; `?` where that leaves a figure "
                  "unknown, and their unsafe count is the verdict's alone."]
    if unbanded:
        lines += ["", f"{unbanded} trial(s) have no clearability bound and are in no band "
                  "(counted in the raw success and the false successes / unsafe)."]
    return lines


def _s(x: float | None) -> str:
    return "-" if x is None else f"{x:.1f}"


def timing_section(summary: dict[str, Any]) -> list[str]:
    """The mission's decision time and how long its failures and refusals took."""
    rows = [(key, v.get("timing")) for key, v in summary["thickness"].items()]
    rows.append(("all", summary.get("timing")))
    if not all(t for _, t in rows):
        return ["No timing: this summary was written before it existed."]
    lines = ["| wire | decision: trials | decision median [s] | decision p95 [s] "
             "| its CPU median [s] | CPU p95 [s] "
             "| no arm moved | not recorded | not successes | their wall median [s] "
             "| p95 [s] | max [s] |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, t in rows:
        d, w = t["decision_s"], t["non_success_wall_s"]
        c = t.get("decision_cpu_s") or {"median_s": None, "p95_s": None}
        lines.append(f"| {key} | {d['n']} | {_s(d['median_s'])} | {_s(d['p95_s'])} "
                     f"| {_s(c['median_s'])} | {_s(c['p95_s'])} "
                     f"| {d['no_motion']} | {d['unrecorded']} | {w['n']} | {_s(w['median_s'])} "
                     f"| {_s(w['p95_s'])} | {_s(w['max_s'])} |")
    lines += ["", "Decision: wall seconds from the mission's first wire estimate to its first "
              "arm motion, over the trials where an arm moved; its CPU: the executive's CPU "
              "seconds over the same span (without the waits for a core on a loaded machine). "
              "Not successes: the mission's "
              "wall time of every trial the sim's verdict failed (refusals, aborts, failures, "
              "false successes)."]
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


def slack_lines(summary: dict[str, Any]) -> list[str]:
    """Which wires were drawn: a `--slack` range is a different family, not the thesis's."""
    slack = summary.get("slack")
    if not slack:
        return []
    return [f"Wire slack drawn from {slack} (SPEC `slack={slack}`), not the default range: "
            "a looser family of wires than the thesis's.", ""]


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
             *slack_lines(summary), *code_lines(summary),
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
             "## Success by clearability band", "", *bands_section(summary), "",
             f"![successes vs failures]({SUCCESS_PNG})", "",
             f"![failures due to vision vs planning]({FAILURES_PNG})", "",
             "## Targets", "", *targets_section(summary), "",
             "## Why the failures", "", *causes_section(summary), "",
             "## Vision accuracy (thesis Tables 1-6)", *vision_section(summary), "",
             "## Decision time and time to give up", "", *timing_section(summary), "",
             "## Time per stage", "",
             "Wall time the leaf was running, summed over its runs within a mission; "
             "sim time likewise.", "", *stage_section(summary), ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines))
    return path
