"""Aggregate trial JSONs into the evaluation's numbers: success and failure classes per
thickness, the clearability bands (executive.evaluation.bands), the vision tables (thesis
Tables 1-6), the mission's decision time and time per stage.

Vision tables use each trial's first estimate (the pipeline on one capture of the untouched
wire, as in the thesis's vision experiment), scored two ways: against the rod's points and
against a Bezier fit through 10 marker points. Per group (thickness, layout) the mean is over
every sampled point of every trial (each trial contributes the same number), the variance is
the pooled variance of those point errors: mean(var_i + mean_i^2) - mean^2.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from executive.evaluation.bands import bands_summary, mission_taut_fraction, timing

# thesis 4.2 and Tables 1-6 (rig.md); failure split: only "one failure [of 0.5 in] was a
# result of the vision system" survives in the text, the figure with the others is lost
THESIS_SUCCESS = {0.5: 0.86667, 0.375: 0.70000, 0.25: 0.56667}
THESIS_TRIALS = 30
THESIS_VISION_FAILURES: dict[float, int | None] = {0.5: 1, 0.375: None, 0.25: None}
THESIS_VISION = {  # (thickness_in, layout): (2D mean, 2D var, 3D mean, 3D var) [in, in^2]
    (0.5, "horizontal"): (0.141, 1.57e-4, 0.381, 1.07e-3),
    (0.5, "vertical"): (0.078, 3.14e-5, 0.173, 2.1e-4),
    (0.375, "horizontal"): (0.145, 1.37e-4, 0.342, 5.9e-3),
    (0.375, "vertical"): (0.511, 2.1e-3, 1.63, 7.87e-4),
    (0.25, "horizontal"): (0.334, 4.2e-4, 0.55, 1.05e-3),
    (0.25, "vertical"): (0.669, 2.4e-2, 1.18, 4.3e-2),
}
TRUTHS = ("rod", "markers")
STAGE_ORDER = ("SenseWire", "Estimate", "Simulate", "Allocate", "GraspWire", "MoveWire",
               "Release", "GraspTarget", "ExtractTarget", "GoHome")


def thesis_failures(t_in: float) -> dict[str, int | None] | None:
    rate = THESIS_SUCCESS.get(round(t_in, 4))
    if rate is None:
        return None
    total = THESIS_TRIALS - round(rate * THESIS_TRIALS)
    vision = THESIS_VISION_FAILURES.get(round(t_in, 4))
    return {"total": total, "vision": vision,
            "planning": None if vision is None else total - vision}


def pooled(means: Sequence[float], variances: Sequence[float]) -> tuple[float, float]:
    m = np.asarray(means, dtype=float)
    v = np.asarray(variances, dtype=float)
    mean = float(m.mean())
    return mean, float((v + m * m).mean() - mean * mean)


def _first_scored(trial: dict[str, Any]) -> dict[str, Any] | None:
    ests = trial.get("estimates") or []
    return ests[0] if ests and all(t in ests[0] for t in TRUTHS) else None


def vision_tables(trials: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple[float, str], list[dict[str, Any]]] = {}
    for tr in trials:
        est = _first_scored(tr)
        if est is not None:
            key = (float(tr["spec"]["thickness_in"]), str(tr["spec"]["layout"]))
            groups.setdefault(key, []).append(est)
    rows = []
    for (t_in, layout), ests in sorted(groups.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        row: dict[str, Any] = {"thickness_in": t_in, "layout": layout, "n": len(ests)}
        for truth in TRUTHS:
            m2, v2 = pooled([e[truth]["mean_2d_in"] for e in ests],
                            [e[truth]["var_2d_in2"] for e in ests])
            m3, v3 = pooled([e[truth]["mean_3d_in"] for e in ests],
                            [e[truth]["var_3d_in2"] for e in ests])
            row[truth] = {"mean_2d_in": m2, "var_2d_in2": v2, "mean_3d_in": m3,
                          "var_3d_in2": v3,
                          "worst_3d_in": max(e[truth]["mean_3d_in"] for e in ests)}
        ref = THESIS_VISION.get((round(t_in, 4), layout))
        if ref is not None:
            row["thesis"] = dict(zip(("mean_2d_in", "var_2d_in2", "mean_3d_in", "var_3d_in2"),
                                     ref, strict=True))
        rows.append(row)
    return rows


def stage_table(trials: Iterable[dict[str, Any]]) -> dict[str, dict[str, float]]:
    per: dict[str, list[tuple[float, float]]] = {}
    for tr in trials:
        for kind, t in (tr.get("stages") or {}).items():
            per.setdefault(kind, []).append((t["wall_s"], t["sim_s"]))
    order = [k for k in STAGE_ORDER if k in per] + sorted(set(per) - set(STAGE_ORDER))
    out = {}
    for kind in order:
        w = np.array([p[0] for p in per[kind]])
        s = np.array([p[1] for p in per[kind]])
        out[kind] = {"n": len(w), "median_wall_s": float(np.median(w)),
                     "p95_wall_s": float(np.percentile(w, 95)),
                     "median_sim_s": float(np.median(s))}
    return out


def reason_key(trial: dict[str, Any]) -> str:
    """A failure's cause: the failing leaf and its message, numbers replaced by N."""
    reason = str(trial.get("reason") or "")
    if not reason:
        failed = (trial.get("verdict") or {}).get("failed") or []
        return "mission reported success; sim verdict failed: " + ",".join(failed)
    text = re.sub(r"-?\d+(\.\d+)?", "N", reason)  # group by message, not by numbers
    return text if len(text) <= 90 else text[:87] + "..."


def failure_causes(trials: Iterable[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """Per cause: how many failures, split by class (vision / planning)."""
    out: dict[str, dict[str, int]] = {}
    for t in trials:
        if t.get("outcome") in ("vision", "planning"):
            row = out.setdefault(reason_key(t), {"vision": 0, "planning": 0})
            row[t["outcome"]] += 1
    return dict(sorted(out.items(), key=lambda kv: -sum(kv[1].values())))


def _clearable(trial: dict[str, Any]) -> bool | None:
    """The trial's clearability bound (executive.evaluation.clearability): can any move of the
    wire clear the path at all? None when not recorded."""
    c = trial.get("clearability") or {}
    return bool(c["clearable"]) if "clearable" in c else None


def clearable_counts(ts: Sequence[dict[str, Any]], taut_fraction: float | None = None
                     ) -> dict[str, Any]:
    """How many trials a bound says no move of the wire can clear, and the success rate over
    the others (None while any trial has no bound recorded). `taut_fraction`: None for the
    mission's (skills.context.MissionParams)."""
    taut = mission_taut_fraction() if taut_fraction is None else taut_fraction
    flags = [_clearable(t) for t in ts]
    if not ts or any(f is None for f in flags):
        return {"unclearable": None, "success_rate_clearable": None, "beyond_taut": None,
                "beyond_taut_single": None}
    ok = [t for t, f in zip(ts, flags, strict=True) if f]
    return {"unclearable": len(ts) - len(ok),
            # even the shortest route needs more of the wire than the mission's taut limit
            # lets a span take (skills.context.MissionParams.taut_fraction)
            "beyond_taut": sum(float(t["clearability"]["length_needed"]) > taut for t in ts),
            # ... and the route of one grasp (two straight spans, the hand outside the area)
            "beyond_taut_single": (sum(float(t["clearability"]["single_grasp_needed"])
                                       > taut for t in ts)
                                   if all("single_grasp_needed" in t["clearability"]
                                          for t in ts) else None),
            "success_rate_clearable": (sum(t["outcome"] == "success" for t in ok) / len(ok)
                                       if ok else None)}


def summarize(trials: Sequence[dict[str, Any]], method: str, planned: int,
              taut_fraction: float | None = None) -> dict[str, Any]:
    """`trials`: finished trial objects (harness errors are counted apart, not as results).
    `taut_fraction`: the bands' limit, None for the mission's (skills.context.MissionParams)."""
    taut = mission_taut_fraction() if taut_fraction is None else taut_fraction
    good = [t for t in trials if "harness_error" not in t]
    per: dict[str, Any] = {}
    for t_in in sorted({float(t["spec"]["thickness_in"]) for t in good}, reverse=True):
        ts = [t for t in good if float(t["spec"]["thickness_in"]) == t_in]
        n = len(ts)
        ok = sum(t["outcome"] == "success" for t in ts)
        vis = sum(t["outcome"] == "vision" for t in ts)
        errs = [e for t in ts if (e := _first_scored(t)) is not None]
        per[f"{t_in:.4g}in"] = {
            "thickness_in": t_in, "trials": n, "successes": ok,
            "success_rate": ok / n if n else None,
            "failures": {"vision": vis, "planning": n - ok - vis, "total": n - ok},
            "layouts": {lay: sum(t["spec"]["layout"] == lay for t in ts)
                        for lay in sorted({t["spec"]["layout"] for t in ts})},
            "mean_3d_in_rod": (float(np.mean([e["rod"]["mean_3d_in"] for e in errs]))
                               if errs else None),
            **clearable_counts(ts, taut),
            "mission_disagrees": sum(bool(t.get("mission_success")) != bool(t["success"])
                                     for t in ts),
            "median_wall_s": float(np.median([t["wall_s"] for t in ts])) if ts else None,
            "timing": timing(ts),
            "thesis": ({"success_rate": THESIS_SUCCESS[round(t_in, 4)],
                        "trials": THESIS_TRIALS, "failures": thesis_failures(t_in)}
                       if round(t_in, 4) in THESIS_SUCCESS else None),
        }
    from executive.evaluation.code import mixed_code  # noqa: PLC0415

    codes = [t["code"] for t in good if isinstance(t.get("code"), dict)]
    return {"method": method, "trials_planned": planned, "trials_done": len(good),
            "code": {"commits": sorted({str(c.get("commit")) for c in codes}),
                     "trials_recorded": len(codes), "mixed": mixed_code(codes)},
            "harness_errors": len(trials) - len(good), "thickness": per,
            "bands": bands_summary(good, taut), "timing": timing(good),
            "vision_tables": vision_tables(good), "stages": stage_table(good),
            "failure_causes": failure_causes(good)}
