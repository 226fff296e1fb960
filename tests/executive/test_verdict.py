"""The sim's verdict is read by the evaluation side after a mission (executive.evaluation
.verdict), never by the runtime: what it reads, what it writes into the record."""

from __future__ import annotations

import json
import pathlib

from executive.evaluation.verdict import sim_verdict, with_verdict
from executive.runtime.mission import MissionResult


class Sim:
    def __init__(self, truth: dict[str, object] | Exception) -> None:
        self.truth = truth

    def ground_truth(self) -> dict[str, object]:
        if isinstance(self.truth, Exception):
            raise self.truth
        return self.truth


def test_the_verdict_is_the_ground_truths_and_a_dead_sim_is_an_error_only_when_required() -> None:
    assert sim_verdict(None, required=True) is None  # no sim control: a real rig
    ok = {"success": True, "checks": {"target_extracted": True}}
    assert sim_verdict(Sim({"verdict": ok}), required=True) == ok  # type: ignore[arg-type]
    dead = Sim(TimeoutError("no reply"))
    got = sim_verdict(dead, required=True)  # type: ignore[arg-type]
    assert got == {"error": "ground truth unavailable: no reply"}
    assert sim_verdict(dead, required=False) is None  # type: ignore[arg-type]


def test_the_verdict_goes_into_the_result_and_its_record(tmp_path: pathlib.Path) -> None:
    (tmp_path / "result.json").write_text(json.dumps({"success": True, "ticks": 3}))
    result = MissionResult(success=True, tree="clear_wire", reason="", record=tmp_path,
                           wall_s=1.0, sim_s=2.0, ticks=3, failures=())
    assert with_verdict(result, None) is result
    out = with_verdict(result, {"success": False, "failed": ["wire_clear_of_target"]})
    assert out.verdict == {"success": False, "failed": ["wire_clear_of_target"]}
    assert result.verdict is None  # a new result; the old one is unchanged
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved == {"success": True, "ticks": 3, "verdict": out.verdict}
