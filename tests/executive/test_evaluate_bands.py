"""Evaluation bands (executive.evaluation.bands) from synthetic trial objects, no sim: the band at
and around the taut limit, counts per band (old trials without a mission outcome included),
false successes, unsafe outcomes, decision and give-up times, the JSON shape, the report's
table, and the `--slack` range carried into every trial's SPEC."""

from __future__ import annotations

import json
import math
import pathlib
import subprocess
import sys

import pytest

from executive.evaluation.bands import (
    BANDS,
    UNSAFE_CHECKS,
    band_counts,
    band_of,
    is_false_success,
    is_unsafe,
    mission_taut_fraction,
    timing,
)
from executive.evaluation.plan import TrialSpec, plan_trials
from executive.evaluation.report import bands_section, timing_section, write_report
from executive.evaluation.summary import summarize
from models.errors import InputError

TAUT = 0.92
EPS = 1e-9
OK_CHECKS = {k: True for k in (*UNSAFE_CHECKS, "target_extracted", "wire_clear_of_target")}


def bound(needed: float, single: float | None) -> dict:
    c = {"clearable": needed <= 1.0, "length_needed": needed}
    if single is not None:
        c["single_grasp_needed"] = single
    return c


@pytest.mark.parametrize(("needed", "single", "band"), [
    (0.80, 0.85, "within"),
    (0.90, TAUT, "within"),  # the limit itself: a single grasp reaches within it
    (0.90, TAUT + EPS, "beyond"),
    (TAUT, TAUT + 0.05, "beyond"),  # the geodesic at the limit still fits
    (TAUT, math.inf, "beyond"),
    (TAUT + EPS, TAUT + 0.05, "infeasible"),
    (1.2, 1.3, "infeasible"),  # unclearable: shorter than the geodesic
    (math.inf, math.inf, "infeasible"),
    (0.95, None, "infeasible"),  # an old bound without the one-grasp route: still told
    (0.90, None, None),  # ... but within or beyond cannot be told without it
    (math.nan, 0.9, None),
    (0.9, math.nan, None),
])
def test_band_at_and_around_the_limit(needed: float, single: float | None,
                                      band: str | None) -> None:
    assert band_of(bound(needed, single), TAUT) == band


def test_no_bound_is_no_band() -> None:
    assert band_of(None, TAUT) is None
    assert band_of({}, TAUT) is None
    assert band_of({"error": "ScenarioError: x"}, TAUT) is None
    assert band_of({"length_needed": "x", "single_grasp_needed": 0.5}, TAUT) is None


def test_the_limit_is_the_missions() -> None:
    from skills.context import MissionParams

    assert mission_taut_fraction() == MissionParams().taut_fraction
    s = summarize([trial(0.5, bound(0.8, 0.85), True)], "robust", planned=1)
    assert s["bands"]["taut_fraction"] == MissionParams().taut_fraction


def trial(t_in: float, clearability: dict | None, success: bool, *,
          mission_success: bool | None = None, mission_outcome: str | None = "absent",
          checks: dict | None = None, decision_s: float | None | str = "absent",
          wall_s: float = 10.0, decision_cpu_s: float | None = None) -> dict:
    """A finished trial's object, as executive.evaluation.trial writes it; "absent": a key an
    old trial file does not have."""
    out: dict = {"spec": {"thickness_in": t_in, "layout": "horizontal"},
                 "success": success,
                 "mission_success": success if mission_success is None else mission_success,
                 "outcome": "success" if success else "planning", "reason": "",
                 "verdict": {"success": success, "checks": {**OK_CHECKS, **(checks or {})}},
                 "wall_s": wall_s + 5.0, "mission_wall_s": wall_s}
    if clearability is not None:
        out["clearability"] = clearability
    if mission_outcome != "absent":
        out["mission_outcome"] = mission_outcome
    if decision_s != "absent":
        out["decision_s"] = decision_s
    if decision_cpu_s is not None:
        out["decision_cpu_s"] = decision_cpu_s
    return out


WITHIN, BEYOND, INFEASIBLE = bound(0.85, 0.88), bound(0.90, 0.95), bound(0.97, 1.02)


def test_false_success_and_unsafe() -> None:
    said_ok = trial(0.5, WITHIN, False, mission_success=True, mission_outcome="success",
                    checks={"strain_ok": False, "wire_clear_of_target": False})
    assert is_false_success(said_ok) and is_unsafe(said_ok)
    assert not is_false_success(trial(0.5, WITHIN, True, mission_outcome="success"))
    assert not is_false_success(trial(0.5, WITHIN, False, mission_outcome="aborted"))
    # a target not extracted or the wire brushing it is no danger; each UNSAFE_CHECK is
    assert not is_unsafe(trial(0.5, WITHIN, False, mission_outcome="aborted",
                               checks={"target_extracted": False,
                                       "wire_clear_of_target": False}))
    for check in UNSAFE_CHECKS:
        assert is_unsafe(trial(0.5, WITHIN, False, mission_outcome="aborted",
                               checks={check: False}))
    # the mission's own word: failed leaves the rig unsafe, whatever the verdict saw
    assert is_unsafe(trial(0.5, WITHIN, False, mission_outcome="failed"))
    no_verdict = {**trial(0.5, WITHIN, False), "verdict": {"error": "ground truth unavailable"}}
    assert not is_unsafe(no_verdict)


def test_counts_per_band_with_old_trials() -> None:
    trials = [
        # within: a success, a wrong refusal, a false success that was also unsafe
        trial(0.5, WITHIN, True, mission_outcome="success", decision_s=4.0, decision_cpu_s=1.0),
        trial(0.5, WITHIN, False, mission_outcome="refused", decision_s=None, wall_s=3.0),
        trial(0.5, WITHIN, False, mission_success=True, mission_outcome="success",
              checks={"no_arm_arm_collision": False}, decision_s=6.0, wall_s=50.0),
        # beyond: a success and a refusal (shown, not good)
        trial(0.5, BEYOND, True, mission_outcome="success", decision_s=8.0, decision_cpu_s=3.0),
        trial(0.5, BEYOND, False, mission_outcome="refused", decision_s=None, wall_s=4.0),
        # infeasible: a correct refusal, an abort, a failure
        trial(0.5, INFEASIBLE, False, mission_outcome="refused", decision_s=None, wall_s=5.0),
        trial(0.5, INFEASIBLE, False, mission_outcome="aborted", decision_s=10.0, wall_s=60.0),
        trial(0.5, INFEASIBLE, False, mission_outcome="failed", decision_s=12.0, wall_s=70.0),
        # another wire: an old trial (no mission outcome, no decision time), and no bound
        trial(0.25, INFEASIBLE, False, wall_s=80.0),
        trial(0.25, None, True),
    ]
    s = summarize(trials, "robust", planned=10, taut_fraction=TAUT)
    half = s["bands"]["thickness"]["0.5in"]
    assert set(half) == {*BANDS, "unbanded", "all"}
    w, b, i = half["within"], half["beyond"], half["infeasible"]
    assert (w["n"], w["success"], w["refused"], w["correct_refusal"], w["good"]) == \
        (3, 1, 1, 0, 1)
    assert (w["false_success"], w["unsafe"]) == (1, 1)
    assert w["rates"]["success"] == pytest.approx(1 / 3)
    assert w["rates"]["refused"] == pytest.approx(1 / 3)
    assert (b["n"], b["success"], b["refused"], b["correct_refusal"], b["good"]) == \
        (2, 1, 1, 0, 1)
    assert (i["n"], i["success"], i["refused"], i["correct_refusal"], i["aborted"],
            i["failed"], i["good"], i["unsafe"]) == (3, 0, 1, 1, 1, 1, 1, 1)
    assert i["rates"]["good"] == pytest.approx(1 / 3)
    assert half["all"]["good"] == 1 + 1 + 1 and half["all"]["n"] == 8
    assert half["unbanded"]["n"] == 0

    thin = s["bands"]["thickness"]["0.25in"]
    old = thin["infeasible"]
    # no mission outcome: unknown, never a refusal; so whether it did well is unknown too
    assert (old["n"], old["refused"], old["outcome_known"], old["outcome_unknown"]) == \
        (1, 0, 0, 1)
    assert old["good"] is None and old["rates"]["good"] is None
    assert old["rates"]["refused"] is None  # over the trials that recorded an outcome
    assert thin["unbanded"]["n"] == 1 and thin["unbanded"]["success"] == 1
    assert thin["unbanded"]["good"] == 1  # outside `infeasible` a refusal is never good

    overall = s["bands"]["overall"]
    assert overall["all"]["n"] == 10 and overall["all"]["outcome_unknown"] == 2
    assert overall["within"] == w  # only the 0.5 in wire has within trials
    assert overall["infeasible"]["n"] == 4 and overall["infeasible"]["good"] is None
    assert overall["all"]["false_success"] == 1 and overall["all"]["unsafe"] == 2
    json.dumps(s, allow_nan=False)  # the summary is plain JSON

    t = s["timing"]
    assert t["decision_s"]["n"] == 5 and t["decision_s"]["median_s"] == pytest.approx(8.0)
    assert t["decision_s"]["p95_s"] == pytest.approx(11.6)
    assert t["decision_s"]["no_motion"] == 3 and t["decision_s"]["unrecorded"] == 2
    # the CPU time only where a trial recorded it (two here)
    assert t["decision_cpu_s"]["n"] == 2 and t["decision_cpu_s"]["median_s"] == pytest.approx(2.0)
    give_up = t["non_success_wall_s"]
    assert give_up["n"] == 7  # every trial the verdict failed, the false success included
    assert give_up["median_s"] == pytest.approx(50.0) and give_up["max_s"] == 80.0
    assert s["thickness"]["0.5in"]["timing"]["non_success_wall_s"]["max_s"] == 70.0
    rows = {line.split(" | ")[0]: line for line in bands_section(s) if line.startswith("| 0.")}
    assert "| 3 | 1/3 (33 %) |" in rows["| 0.5in"]  # infeasible: the correct refusal
    assert "| 1 | ? (0/1 successes, 1 outcomes unknown) |" in rows["| 0.25in"]


def test_a_summary_builds_from_old_trials_alone() -> None:
    """A trial file from before bands and mission outcomes (as under /work/evals): no
    mission_outcome, no decision_s, a bound without the one-grasp route."""
    old = {"spec": {"thickness_in": 0.375, "layout": "vertical"}, "success": False,
           "mission_success": False, "outcome": "planning", "reason": "x", "wall_s": 30.0,
           "mission_wall_s": 20.0, "verdict": {"success": False, "failed": ["target_extracted"],
                                               "checks": {"target_extracted": False}},
           "clearability": {"clearable": True, "length_needed": 0.9}}
    s = summarize([old], "robust", planned=1, taut_fraction=TAUT)
    row = s["bands"]["overall"]
    assert row["unbanded"]["n"] == 1 and row["all"]["outcome_unknown"] == 1
    assert row["all"]["refused"] == 0 and row["all"]["unsafe"] == 0
    assert s["timing"]["decision_s"] == {"n": 0, "median_s": None, "p95_s": None,
                                         "no_motion": 0, "unrecorded": 1}
    assert "1 trial(s) recorded no mission outcome" in "\n".join(bands_section(s))
    assert "| all | 0 | - | - | - | - | 0 | 1 | 1 | 20.0 | 20.0 | 20.0 |" in timing_section(s)


def test_band_counts_of_nothing() -> None:
    empty = band_counts([], "within")
    assert empty["n"] == 0 and empty["good"] == 0
    assert all(v is None for v in empty["rates"].values())
    assert timing([])["non_success_wall_s"] == {"n": 0, "median_s": None, "p95_s": None,
                                                 "max_s": None}


def test_the_report_renders_the_band_table(tmp_path: pathlib.Path) -> None:
    trials = [trial(0.5, WITHIN, True, mission_outcome="success", decision_s=2.0),
              trial(0.5, WITHIN, True, mission_outcome="success", decision_s=3.0),
              trial(0.5, BEYOND, False, mission_outcome="refused", decision_s=None),
              trial(0.5, INFEASIBLE, False, mission_outcome="refused", decision_s=None),
              trial(0.5, INFEASIBLE, False, mission_success=True, mission_outcome="success",
                    checks={"strain_ok": False}, decision_s=5.0, wall_s=40.0)]
    s = summarize(trials, "robust", planned=5, taut_fraction=TAUT)
    text = write_report(s, tmp_path, "wireclear evaluate").read_text()
    assert "## Success by clearability band" in text
    assert ("| 0.5in | 2 | 2/2 (100 %) | 1 | 0/1 (0 %) | 1/1 (100 %) | 2 | 1/2 (50 %) "
            "| 1/5 (20 %) | 1/5 (20 %) | 2/5 (40 %) | 86.7 % |") in text
    assert "| all | 2 | 2/2 (100 %) |" in text
    assert "(92 % of the wire per span)" in text
    assert "## Decision time and time to give up" in text
    assert "| 0.5in | 3 | 3.0 | 4.8 | - | - | 2 | 0 | 3 | 10.0 | 37.0 | 40.0 |" in text
    assert "recorded no mission outcome" not in text


def test_slack_is_carried_into_every_trials_spec() -> None:
    plain = plan_trials(2, (0.5,), ("horizontal",), 3, "robust")
    loose = plan_trials(2, (0.5,), ("horizontal",), 3, "robust", slack_range="0.15-0.35")
    assert [p.seed for p in plain] == [q.seed for q in loose]  # the same seeds, looser wires
    assert plain[0].scenario_spec.endswith(",sensing=realistic")  # unchanged without it
    assert loose[0].scenario_spec == plain[0].scenario_spec + ",slack=0.15-0.35"
    again = TrialSpec.from_dict(json.loads(json.dumps(loose[0].to_dict())))
    assert again == loose[0] and again.same_trial(loose[0].to_dict())
    assert not plain[0].same_trial(loose[0].to_dict())  # a looser trial file is not reused
    old = {k: v for k, v in plain[0].to_dict().items() if k != "slack_range"}
    assert TrialSpec.from_dict(old) == plain[0]  # a trial file from before the key
    from devices.rig.scenario_spec import parse_scenario_spec

    assert parse_scenario_spec(loose[1].scenario_spec).slack_range == (0.15, 0.35)


def test_evaluate_checks_the_slack_before_running_anything(tmp_path: pathlib.Path) -> None:
    from executive.evaluation.evaluate import evaluate

    def no_launch(*_args: object) -> None:
        raise RuntimeError("no trial may be launched")

    with pytest.raises(InputError) as err:
        evaluate(tmp_path, trials=1, slack="0.4-0.2", launcher=no_launch)  # type: ignore[arg-type]
    assert err.value.field == "slack"
    assert not (tmp_path / "trials").exists()


def test_bad_slack_exits_2_with_one_line(tmp_path: pathlib.Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "executive.cli.evaluate", "--slack", "0.35-0.15",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: slack: got '0.35-0.15'; accepted: LO-HI, two fractions with 0 < LO < HI < 1 "
        "(e.g. 0.15-0.35)"]
    assert not (tmp_path / "trials").exists()


class _Proc:
    endpoint = "tcp/127.0.0.1:0"

    def stop(self) -> None:
        pass


class _Devices:
    sim = None  # no sim control: no verdict, the trial keeps the mission's own result

    def close(self) -> None:
        pass


@pytest.mark.parametrize(("extra", "outcome", "decision"), [
    ({"outcome": "refused", "decision_s": None, "decision_cpu_s": None}, "refused", None),
    ({"outcome": "aborted", "decision_s": 3.14159, "decision_cpu_s": 3.14159}, "aborted", 3.142),
])
def test_the_trial_records_the_missions_outcome_and_decision_time(
        tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch, extra: dict,
        outcome: str | None, decision: float | None) -> None:
    import types

    from executive.evaluation import trial as T

    result = types.SimpleNamespace(success=False, reason="x", verdict=None, record=tmp_path,
                                   wall_s=12.0, sim_s=30.0, ticks=5,
                                   extra={"decision_digest": "0123456789abcdef"}, **extra)
    launched: list[dict] = []
    monkeypatch.setattr(T.launch, "start_sim",
                        lambda _spec, **k: launched.append(k) or _Proc())
    monkeypatch.setattr(T.launch, "connect", lambda *_a, **k: launched.append(k) or _Devices())
    monkeypatch.setattr(T, "run_on_devices", lambda *_a, **_k: result)
    monkeypatch.setattr(T, "trial_clearability", lambda _out: {"length_needed": 0.9})
    monkeypatch.setattr(T, "code_identity", lambda: {})
    spec = plan_trials(1, (0.5,), ("vertical",), 0, "robust", sensing="ideal")[0]
    out = T.run_trial(spec, tmp_path)
    assert "harness_error" not in out, out
    assert out["mission_outcome"] == outcome and out["decision_s"] == decision
    assert out["decision_cpu_s"] == decision
    assert out["outcome"] == "vision"  # the evaluation's own class, kept beside it
    # a trial runs in lockstep by default: the rig started and connected so, and recorded
    assert [k.get("lockstep") for k in launched] == [True, True]
    assert out["clock"] == "lockstep" and out["decision_digest"] == "0123456789abcdef"
