"""Evaluation logic without a sim: classification, trial plan, pooled statistics, stage times,
summary counts."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from executive.evaluation.classify import VISION_THRESHOLD_IN, classify, trial_success, worst_error
from executive.evaluation.plan import parse_layouts, parse_thicknesses, plan_trials, trial_seed
from executive.evaluation.summary import pooled, summarize, thesis_failures
from executive.evaluation.trial import stage_times
from models.errors import InputError


@pytest.mark.parametrize("success, err, expected", [
    (True, 3.0, "success"),  # a success is a success whatever the estimate
    (True, None, "success"),
    (False, None, "vision"),  # no estimate at all
    (False, math.inf, "vision"),
    (False, math.nan, "vision"),
    (False, VISION_THRESHOLD_IN + 1e-6, "vision"),
    (False, VISION_THRESHOLD_IN, "planning"),  # threshold itself: not above it
    (False, 0.02, "planning"),
])
def test_classify(success, err, expected):
    assert classify(success, err) == expected


def test_classify_threshold_is_a_parameter_and_checked():
    assert classify(False, 0.3, threshold_in=0.25) == "vision"
    assert classify(False, 0.3, threshold_in=0.35) == "planning"
    with pytest.raises(InputError, match="vision_threshold"):
        classify(False, 0.3, threshold_in=0.0)


def test_the_sims_verdict_decides_success():
    assert trial_success(True, {"success": False}) is False
    assert trial_success(False, {"success": True}) is True
    assert trial_success(True, None) is True  # no verdict: the mission's own result
    assert trial_success(False, {"error": "ground truth unavailable"}) is False
    assert worst_error([]) is None
    assert worst_error([0.1, 0.7, 0.2]) == 0.7


def test_plan_alternates_layouts_and_is_deterministic():
    specs = plan_trials(30, (0.25, 0.375, 0.5), ("horizontal", "vertical"), 7, "robust")
    assert len(specs) == 90
    for t in (0.25, 0.375, 0.5):
        mine = [s for s in specs if s.thickness_in == t]
        assert [s.index for s in mine] == list(range(30))
        assert sum(s.layout == "horizontal" for s in mine) == 15
        assert all(s.layout == ("horizontal", "vertical")[s.index % 2] for s in mine)
    again = plan_trials(30, (0.25, 0.375, 0.5), ("horizontal", "vertical"), 7, "thesis")
    # both methods see the same wires; another evaluation seed sees other ones
    assert [s.seed for s in specs] == [s.seed for s in again]
    other = plan_trials(30, (0.25, 0.375, 0.5), ("horizontal", "vertical"), 8, "robust")
    assert sum(a.seed == b.seed for a, b in zip(specs, other, strict=True)) <= 1
    assert len({s.seed for s in specs}) == 90
    assert len({s.trial_id for s in specs}) == 90
    # index-major order: a run cut short has covered every thickness evenly
    assert [s.thickness_in for s in specs[:3]] == [0.25, 0.375, 0.5]


def test_trial_seed_is_stable():
    assert trial_seed(0, 0.5, "horizontal", 0) == trial_seed(0, 0.5000001, "horizontal", 0)
    assert trial_seed(0, 0.5, "horizontal", 0) != trial_seed(0, 0.5, "vertical", 0)
    assert 0 <= trial_seed(123, 0.25, "vertical", 29) < 2**31


@pytest.mark.parametrize("fn, text, field", [
    (parse_thicknesses, "0.25", "thickness"),  # no unit
    (parse_thicknesses, "2in", "thickness"),
    (parse_thicknesses, ",", "thickness"),
    (parse_layouts, "diagonal", "layout"),
    (parse_layouts, "", "layout"),
])
def test_bad_lists_name_the_field(fn, text, field):
    with pytest.raises(InputError, match=field):
        fn(text)


def test_parse_lists():
    assert parse_thicknesses("0.25in, 9.525mm,0.5in,0.5in") == (0.25, 0.375, 0.5)
    assert parse_layouts("vertical,horizontal") == ("vertical", "horizontal")
    with pytest.raises(InputError, match="trials"):
        plan_trials(0, (0.5,), ("horizontal",), 0, "robust")
    with pytest.raises(InputError, match="method"):
        plan_trials(1, (0.5,), ("horizontal",), 0, "magic")


@given(st.lists(st.lists(st.floats(0, 10), min_size=5, max_size=5), min_size=1, max_size=6))
def test_pooled_equals_statistics_of_all_points(groups):
    """Equal-size groups: pooled mean/variance are those of the concatenated points."""
    arr = np.asarray(groups)
    mean, var = pooled(arr.mean(axis=1), arr.var(axis=1))
    assert mean == pytest.approx(arr.mean(), abs=1e-9)
    assert var == pytest.approx(arr.var(), abs=1e-7)


def test_thesis_failures():
    assert thesis_failures(0.5) == {"total": 4, "vision": 1, "planning": 3}
    assert thesis_failures(0.25) == {"total": 13, "vision": None, "planning": None}
    assert thesis_failures(0.3) is None


def test_stage_times_from_a_trace(tmp_path: pathlib.Path):
    events = [
        {"event": "start"},
        {"tick": 1, "sim_s": 1.0, "wall_s": 0.0, "path": "r/a", "kind": "Estimate",
         "to": "RUNNING", "leaf": True},
        {"tick": 1, "sim_s": 1.0, "wall_s": 0.0, "path": "r", "kind": "Sequence",
         "to": "RUNNING", "leaf": False},
        {"tick": 9, "sim_s": 1.5, "wall_s": 0.25, "path": "r/a", "kind": "Estimate",
         "to": "SUCCESS", "leaf": True},
        {"tick": 10, "sim_s": 2.0, "wall_s": 1.0, "path": "r/b/a", "kind": "Estimate",
         "to": "RUNNING", "leaf": True},
        {"tick": 12, "sim_s": 2.5, "wall_s": 1.5, "path": "r/b/a", "kind": "Estimate",
         "to": "FAILURE", "leaf": True},
        {"tick": 13, "sim_s": 3.0, "wall_s": 2.0, "path": "r/c", "kind": "GraspWire",
         "to": "RUNNING", "leaf": True},  # never finished: not counted
    ]
    trace = tmp_path / "trace.jsonl"
    trace.write_text("\n".join(json.dumps(e) for e in events) + "\nnot json\n")
    got = stage_times(trace)
    assert got == {"Estimate": {"wall_s": 0.75, "sim_s": 1.0, "runs": 2}}
    assert stage_times(tmp_path / "missing.jsonl") == {}


def _trial(t_in: float, layout: str, outcome: str, err: float, index: int) -> dict:
    errs = {"mean_3d_in": err, "var_3d_in2": 0.01, "mean_2d_in": err / 2, "var_2d_in2": 0.0,
            "max_3d_in": err}
    return {"spec": {"thickness_in": t_in, "layout": layout, "index": index},
            "outcome": outcome, "success": outcome == "success",
            "mission_success": outcome != "planning", "wall_s": 10.0 + index,
            "estimates": [{"rod": errs, "markers": errs}],
            "stages": {"Estimate": {"wall_s": 0.5 + index, "sim_s": 0.2, "runs": 1}}}


def test_summary_counts_and_tables():
    trials = [_trial(0.5, "horizontal", "success", 0.1, 0),
              _trial(0.5, "vertical", "planning", 0.3, 1),
              _trial(0.5, "horizontal", "vision", 0.9, 2),
              _trial(0.25, "vertical", "success", 0.2, 0),
              {"spec": {"thickness_in": 0.25, "layout": "horizontal"}, "harness_error": "x"}]
    s = summarize(trials, "robust", planned=6)
    assert s["trials_done"] == 4 and s["harness_errors"] == 1
    half = s["thickness"]["0.5in"]
    assert half["trials"] == 3 and half["successes"] == 1
    assert half["success_rate"] == pytest.approx(1 / 3)
    assert half["failures"] == {"vision": 1, "planning": 1, "total": 2}
    assert half["mission_disagrees"] == 1  # the planning one: mission said success
    assert half["mean_3d_in_rod"] == pytest.approx((0.1 + 0.3 + 0.9) / 3)
    assert half["thesis"]["success_rate"] == pytest.approx(0.86667)
    rows = {(r["thickness_in"], r["layout"]): r for r in s["vision_tables"]}
    hz = rows[(0.5, "horizontal")]
    assert hz["n"] == 2 and hz["rod"]["mean_3d_in"] == pytest.approx(0.5)
    # pooled: mean(var + mean^2) - mean^2 = 0.01 + (0.01 + 0.81) / 2 - 0.25
    assert hz["rod"]["var_3d_in2"] == pytest.approx(0.01 + 0.41 - 0.25)
    assert hz["thesis"]["mean_3d_in"] == 0.381
    assert s["stages"]["Estimate"]["n"] == 4
    assert s["stages"]["Estimate"]["median_wall_s"] == pytest.approx(1.0)


def test_failure_causes_group_by_message_not_numbers():
    from executive.evaluation.summary import failure_causes, reason_key

    a = {"outcome": "planning", "reason": "Simulate pushes: failed: 0 of 48 clear, 1 tried"}
    b = {"outcome": "vision", "reason": "Simulate pushes: failed: 3 of 48 clear, 2 tried"}
    c = {"outcome": "planning", "reason": "", "verdict": {"failed": ["strain_ok", "x"]}}
    ok = {"outcome": "success", "reason": ""}
    assert reason_key(a) == reason_key(b) == "Simulate pushes: failed: N of N clear, N tried"
    assert reason_key(c) == "mission reported success; sim verdict failed: strain_ok,x"
    causes = failure_causes([a, b, c, ok])
    assert list(causes.values())[0] == {"vision": 1, "planning": 1}
    assert sum(sum(v.values()) for v in causes.values()) == 3


def test_gate_auto_runs_the_thesis_method_as_the_thesis_did():
    from executive.evaluation.plan import resolve_gate

    assert resolve_gate("auto", "thesis") == "none"
    assert resolve_gate("auto", "robust") == "mission"
    assert resolve_gate("mission", "thesis") == "mission"
    with pytest.raises(InputError, match="gate"):
        resolve_gate("off", "robust")
    spec = plan_trials(1, (0.5,), ("vertical",), 0, "thesis", "auto")[0]
    assert spec.gate == "none" and spec.same_trial(spec.to_dict())
    assert not spec.same_trial({**spec.to_dict(), "gate": "mission"})
    assert not spec.same_trial({**spec.to_dict(), "method": "robust"})


def test_success_where_clearable_leaves_out_only_unclearable_trials():
    from executive.evaluation.summary import clearable_counts

    def trial(outcome: str, clearable: bool | None, needed: float = 0.9,
              single: float | None = 0.9) -> dict:
        t: dict = {"outcome": outcome}
        if clearable is not None:
            t["clearability"] = {"clearable": clearable, "length_needed": needed}
            if single is not None:
                t["clearability"]["single_grasp_needed"] = single
        return t

    # the second's geodesic is within the taut limit, its one-grasp route is not
    ts = [trial("success", True), trial("planning", True, 0.91, 0.95),
          trial("planning", False, 1.1, 1.2), trial("success", True)]
    assert clearable_counts(ts) == {"unclearable": 1, "success_rate_clearable": 2 / 3,
                                    "beyond_taut": 1, "beyond_taut_single": 2}
    # a trial recorded before the one-grasp route: the other counts stand, that one is unknown
    old = clearable_counts([*ts, trial("success", True, 0.95, None)])
    assert old["beyond_taut"] == 2 and old["beyond_taut_single"] is None
    # one trial without a bound (or with an error recorded): no figure rather than a wrong one
    assert clearable_counts([*ts, trial("success", None)])["success_rate_clearable"] is None
    assert clearable_counts([{"outcome": "success", "clearability": {"error": "x"}}]) == \
        {"unclearable": None, "success_rate_clearable": None, "beyond_taut": None,
         "beyond_taut_single": None}


def test_the_reports_taut_fraction_is_the_missions():
    from executive.evaluation.summary import clearable_counts
    from skills.context import MissionParams

    limit = MissionParams().taut_fraction
    at, past = ({"outcome": "success", "clearability": {
        "clearable": True, "length_needed": v, "single_grasp_needed": v}}
        for v in (limit, limit + 1e-9))
    assert clearable_counts([at, past])["beyond_taut"] == 1  # read from the mission's params
    assert clearable_counts([at, past], taut_fraction=limit + 1e-6)["beyond_taut"] == 0
