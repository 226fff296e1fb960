"""`wireclear bench`: discovery, --only, --json (the planner benchmark, quick)."""

from __future__ import annotations

import json
import sys

import pytest

from executive.cli import main as cli
from executive.cli.bench import discover


def run_cli(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
            *args: str) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["wireclear", *args])
    try:
        cli.main()
        code = 0
    except SystemExit as exc:
        code = 0 if exc.code is None else int(exc.code)
    out, err = capsys.readouterr()
    return code, out, err


def test_discover_finds_the_planner_benchmark() -> None:
    found = discover()
    assert "planner" in found and not isinstance(found["planner"], str)


def test_unknown_benchmark_is_bad_input(monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(monkeypatch, capsys, "bench", "--only", "nope")
    assert code == 2 and err.startswith("error: --only: got 'nope'") and "planner" in err


def test_planner_benchmark_quick_json(monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(monkeypatch, capsys, "bench", "--only", "planner", "--quick", "--json")
    assert code == 0
    result = json.loads(out)["planner"]
    for case in ("planner_8", "planner_48", "dynamic_8", "dynamic_48", "planner_8_reused",
                 "reference_8"):
        stats = result["cases"][case]
        assert 0 < stats["median_ms"] <= stats["p95_ms"]
    # the literal reference and the batched planner chose the same push, verdict for verdict
    assert result["same_answer_as_reference"] is True
    assert set(result["speedup"]) == {"reference_over_planner_8", "reference_over_dynamic_8"}
    assert len(result["answers"]["planner_48"]["verdicts_c_n_x"]) == 48
    assert result["answers"]["planner_48"] == result["answers"]["dynamic_48"]
