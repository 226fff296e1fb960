"""executive.evaluation.moves: which moves a mission trace made, and the agreement figures."""

from __future__ import annotations

import pytest

from executive.evaluation.moves import executed_moves, summarize_moves


def leaf(kind: str, to: str, message: str) -> dict:
    return {"leaf": True, "kind": kind, "to": to, "message": message}


def test_a_move_is_paired_with_the_next_fresh_estimate():
    trace = [
        leaf("PathClear", "FAILURE", "estimate 0: blocked"),
        leaf("Simulate", "SUCCESS", "attempt 0: candidate 7 of 48 (19 clear, search level 1)"),
        leaf("Allocate", "FAILURE", "no arm assignment works"),  # not sized: no move
        leaf("Simulate", "SUCCESS", "attempt 1: candidate 2 of 504 (4 clear, search level 4)"),
        leaf("Allocate", "SUCCESS", "wire: left (moves it 150 mm), target: right"),
        {"leaf": False, "kind": "Sequence", "to": "SUCCESS", "message": "estimate 9"},
        leaf("PathClear", "SUCCESS", "estimate 1: clear"),
        leaf("PathClear", "FAILURE", "estimate 2: blocked"),  # no move before it
        leaf("Simulate", "SUCCESS", "attempt 2: candidate 0 of 80 (3 clear, search level 2)"),
        leaf("Allocate", "SUCCESS", "wire: right (moves it 42 mm), target: left"),
        leaf("PathClear", "FAILURE", "estimate 2: blocked"),  # same estimate: not seen after
    ]
    assert list(executed_moves(trace)) == [(0, 4, 2, 0.150, 1)]


def test_agreement_counts_clear_and_blocked_alike():
    rows = [
        {"seen_mm": 5.0, "scaled_mm": 2.0, "tent_mm": -1.0, "scaled_node_err_mm": 10.0,
         "tent_node_err_mm": 4.0},
        {"seen_mm": -3.0, "scaled_mm": 1.0, "tent_mm": -6.0, "scaled_node_err_mm": 20.0,
         "tent_node_err_mm": 6.0},
    ]
    s = summarize_moves(rows, skipped=1)
    assert s["moves"] == 2 and s["skipped"] == 1
    assert s["scaled"]["agree_clear_blocked"] == 1  # the second: predicted clear, seen blocked
    assert s["scaled"]["predicted_clear_seen_blocked"] == 1
    assert s["tent"]["agree_clear_blocked"] == 1  # the first: predicted blocked, seen clear
    assert s["tent"]["predicted_clear_seen_blocked"] == 0
    assert s["tent"]["median_abs_clearance_err_mm"] == pytest.approx(4.5)
    assert s["tent"]["median_seen_minus_predicted_mm"] == pytest.approx(4.5)
    assert s["scaled"]["mean_node_err_mm"] == pytest.approx(15.0)
    assert summarize_moves([], 0) == {"moves": 0, "skipped": 0}
