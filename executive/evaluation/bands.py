"""Evaluation bands: each trial put in a band by its ground-truth clearability bound
(executive.evaluation.clearability) against the mission's taut limit
(skills.context.MissionParams.taut_fraction), and what counts as a good result in each.

- `within`: the single-grasp route needs at most the taut limit (`single_grasp_needed <= taut`):
  one grasp can clear it without pulling a span past the limit. Good: a success.
- `beyond`: only the geodesic does (`length_needed <= taut < single_grasp_needed`): some route
  is within the limit, no single grasp's. Good: a success. A refusal is *not* counted good (the
  wire can be cleared within the limit); it is shown as `refused` so one can see how often the
  mission gives up there.
- `infeasible`: not even the geodesic (`length_needed > taut`, an unclearable wire included):
  no move within the limit clears it. Good: a success (the mission's tolerances let a few just
  past the limit through) or a *correct refusal* (`mission_outcome == "refused"`: nothing moved).
  An abort is not a refusal: the mission tried first.
A trial without a bound (or with an error recorded, or NaN) is `unbanded`. The infeasible test
comes first, so a bound whose single-grasp route were shorter than its geodesic (impossible: the
geodesic is the shortest route) could never be called `within`.

Independent of the band:
- false success: the mission said success (`mission_success`) but the sim's verdict did not;
- unsafe: the mission's outcome is `failed` (rig left unsafe), or the verdict failed one of
  UNSAFE_CHECKS (an arm-arm or arm-panel collision, a strain or tension breach, the wire on the
  extracting arm during extraction).
Trials recorded before missions reported `mission_outcome` count as `outcome_unknown`: never as
refused (nor aborted or failed); their unsafe count is the verdict's alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

Band = Literal["within", "beyond", "infeasible"]
BANDS: tuple[Band, ...] = ("within", "beyond", "infeasible")
UNBANDED = "unbanded"
ALL = "all"
MISSION_OUTCOMES = ("success", "refused", "aborted", "failed")
# verdict checks whose failure is damage or danger, not merely an unfinished job (a target not
# extracted, the wire brushing the target while it comes out)
UNSAFE_CHECKS = ("no_arm_arm_collision", "no_arm_panel_collision", "strain_ok",
                 "wire_clear_of_extracting_arm")


def mission_taut_fraction() -> float:
    """The mission's taut limit, read from the mission's own parameters so the bands move with
    it (lazy: the skills package is only needed when a summary is made)."""
    from skills.context import MissionParams  # noqa: PLC0415

    return float(MissionParams().taut_fraction)


def _fraction(c: dict[str, Any], key: str) -> float | None:
    try:
        v = float(c[key])
    except (KeyError, TypeError, ValueError):
        return None
    return None if math.isnan(v) else v


def band_of(clearability: dict[str, Any] | None, taut_fraction: float) -> Band | None:
    """The trial's band from its `clearability` record; None when it cannot be told."""
    c = clearability if isinstance(clearability, dict) else {}
    if "error" in c:
        return None
    needed = _fraction(c, "length_needed")
    if needed is None:
        return None
    if needed > taut_fraction:  # a trial recorded before the single-grasp route is still told
        return "infeasible"
    single = _fraction(c, "single_grasp_needed")
    if single is None:
        return None
    return "within" if single <= taut_fraction else "beyond"


def mission_outcome(trial: dict[str, Any]) -> str | None:
    """success | refused | aborted | failed, or None when the trial did not record one."""
    v = trial.get("mission_outcome")
    return v if v in MISSION_OUTCOMES else None


def is_false_success(trial: dict[str, Any]) -> bool:
    return bool(trial.get("mission_success")) and not bool(trial.get("success"))


def is_unsafe(trial: dict[str, Any]) -> bool:
    if mission_outcome(trial) == "failed":
        return True
    checks = (trial.get("verdict") or {}).get("checks")
    if not isinstance(checks, dict):  # no verdict (or an error): nothing shows danger
        return False
    return any(checks.get(k) is False for k in UNSAFE_CHECKS)


def _rate(k: int | None, n: int) -> float | None:
    return None if k is None or n == 0 else k / n


def band_counts(trials: Sequence[dict[str, Any]], band: str) -> dict[str, Any]:
    """Counts and rates of `trials`, all in `band` (one of BANDS, UNBANDED or ALL with each
    trial's own band under `_band`, see `band_table`). Rates of the mission's outcomes are over
    the trials that recorded one (`outcome_known`), the others over `n`."""
    n = len(trials)
    outcomes = [mission_outcome(t) for t in trials]
    known = sum(o is not None for o in outcomes)
    success = sum(bool(t.get("success")) for t in trials)
    refused = outcomes.count("refused")
    correct = sum(o == "refused" and t.get("_band", band) == "infeasible"
                  for t, o in zip(trials, outcomes, strict=True))
    # a refusal in `infeasible` is good, so there `good` is unknown while any outcome is
    unknown_matters = any(o is None and t.get("_band", band) == "infeasible"
                          for t, o in zip(trials, outcomes, strict=True))
    good = None if unknown_matters else success + correct
    fs = sum(is_false_success(t) for t in trials)
    unsafe = sum(is_unsafe(t) for t in trials)
    counts = {"n": n, "success": success, "refused": refused, "correct_refusal": correct,
              "aborted": outcomes.count("aborted"), "failed": outcomes.count("failed"),
              "outcome_known": known, "outcome_unknown": n - known, "good": good,
              "false_success": fs, "unsafe": unsafe}
    return {**counts,
            "rates": {"success": _rate(success, n), "good": _rate(good, n),
                      "refused": _rate(refused, known), "aborted": _rate(counts["aborted"], known),
                      "failed": _rate(counts["failed"], known),
                      "false_success": _rate(fs, n), "unsafe": _rate(unsafe, n)}}


def band_table(trials: Sequence[dict[str, Any]], taut_fraction: float) -> dict[str, Any]:
    """{within, beyond, infeasible, unbanded, all} -> band_counts of those trials."""
    tagged = [{**t, "_band": band_of(t.get("clearability"), taut_fraction) or UNBANDED}
              for t in trials]
    out = {b: band_counts([t for t in tagged if t["_band"] == b], b)
           for b in (*BANDS, UNBANDED)}
    out[ALL] = band_counts(tagged, ALL)
    return out


def bands_summary(trials: Sequence[dict[str, Any]], taut_fraction: float) -> dict[str, Any]:
    """summary["bands"]: the limit, then band_table per thickness key ("0.5in") and overall."""
    per: dict[str, Any] = {}
    for t_in in sorted({float(t["spec"]["thickness_in"]) for t in trials}, reverse=True):
        per[f"{t_in:.4g}in"] = band_table(
            [t for t in trials if float(t["spec"]["thickness_in"]) == t_in], taut_fraction)
    return {"taut_fraction": taut_fraction, "thickness": per,
            "overall": band_table(trials, taut_fraction)}


def _spread(values: Sequence[float], with_max: bool) -> dict[str, Any]:
    v = np.asarray(values, dtype=float)
    out: dict[str, Any] = {"n": len(v),
                           "median_s": float(np.median(v)) if len(v) else None,
                           "p95_s": float(np.percentile(v, 95)) if len(v) else None}
    if with_max:
        out["max_s"] = float(v.max()) if len(v) else None
    return out


def _number(x: Any) -> float | None:
    if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
        return None
    return float(x)


def timing(trials: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """`decision_s`: wall seconds from the first estimate to the first arm motion, over the
    trials that moved an arm (`no_motion`: recorded None; `unrecorded`: trials before the field).
    `decision_cpu_s`: the executive's CPU seconds over the same span (not counting the time spent
    waiting for a core on a loaded machine).
    `non_success_wall_s`: the mission's wall time of every trial the sim's verdict failed
    (refused, aborted, failed, false successes): how long a mission takes to give up."""
    decided = [d for t in trials if (d := _number(t.get("decision_s"))) is not None]
    cpu = [d for t in trials if (d := _number(t.get("decision_cpu_s"))) is not None]
    non = [w for t in trials if not t.get("success")
           and (w := _number(t.get("mission_wall_s"))) is not None]
    return {"decision_s": {**_spread(decided, with_max=False),
                           "no_motion": sum("decision_s" in t and t["decision_s"] is None
                                            for t in trials),
                           "unrecorded": sum("decision_s" not in t for t in trials)},
            "decision_cpu_s": _spread(cpu, with_max=False),
            "non_success_wall_s": _spread(non, with_max=True)}
