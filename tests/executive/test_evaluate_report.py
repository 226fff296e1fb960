"""report.md, the two charts and docs/results.md from synthetic trial results (no sim)."""

from __future__ import annotations

import json
import pathlib

import matplotlib.image as mpimg

from executive.evaluation.report import FAILURES_PNG, SUCCESS_PNG, write_report
from executive.evaluation.results import write_results
from executive.evaluation.summary import summarize


def _trial(t_in: float, layout: str, outcome: str, err: float) -> dict:
    e = {"mean_3d_in": err, "var_3d_in2": 1e-3, "mean_2d_in": err / 3, "var_2d_in2": 1e-4,
         "max_3d_in": 2 * err}
    return {"spec": {"thickness_in": t_in, "layout": layout}, "outcome": outcome,
            "success": outcome == "success", "mission_success": outcome == "success",
            "reason": "" if outcome == "success" else "Grasp wire: slipped after 3 tries",
            "wall_s": 12.0, "estimates": [{"rod": e, "markers": e}],
            "stages": {"Simulate": {"wall_s": 0.4, "sim_s": 0.4, "runs": 1}}}


def test_report_and_results(tmp_path: pathlib.Path):
    trials = ([_trial(0.5, "horizontal", "success", 0.05)] * 3
              + [_trial(0.25, "vertical", "vision", 0.8), _trial(0.25, "horizontal",
                                                                 "planning", 0.1)])
    summary = summarize(trials, "thesis", planned=6)
    summary["run"] = {"command": "wireclear evaluate --trials=3"}
    d = tmp_path / "eval-thesis"
    d.mkdir()
    (d / "summary.json").write_text(json.dumps(summary))
    report = write_report(summary, d, "wireclear evaluate --trials=3").read_text()
    assert "Trials finished: 5 of 6 planned" in report
    assert "| 0.5in | 3 | 100.0 % (3/3) | 86.7 % | 0 | 0 | 4 (1 / 3) |" in report
    assert "| 0.25in | 2 | 0.0 % (0/2) | 56.7 % | 1 | 1 | 13 (? / ?) |" in report
    assert "| 0.25 in | vertical | 1 | 0.267 (0.669) |" in report
    assert "| Grasp wire: slipped after N tries | 1 | 1 |" in report
    assert "0.5 in: 0, 0.25 in: 1 -> reproduced" in report
    for name in (SUCCESS_PNG, FAILURES_PNG):
        img = mpimg.imread(d / name)
        assert img.shape[1] > 800 and img[..., :3].std() > 0.05

    md = tmp_path / "docs" / "results.md"
    md.parent.mkdir()
    write_results([d], md, md.parent / "results", "abc1234", "Notes here.")
    text = md.read_text()
    assert "commit `abc1234`" in text and "Notes here." in text
    assert "Trials finished: **5 of 6**" in text
    assert f"](results/thesis_{SUCCESS_PNG})" in text
    assert (md.parent / "results" / f"thesis_{FAILURES_PNG}").is_file()


def test_a_flat_vision_failure_count_is_no_trend():
    from executive.evaluation.report import targets_section

    flat = summarize([_trial(0.5, "vertical", "vision", 0.8),
                      _trial(0.25, "vertical", "vision", 0.8)], "thesis", planned=2)
    assert targets_section(flat) == [
        "- thinner wires bring more vision failures: 0.5 in: 1, 0.25 in: 1 -> NOT reproduced"]
