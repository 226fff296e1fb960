"""The literal thesis pipeline (loops) and the batched planner give the same answer."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from models.geometry.scene import load_scene
from models.planning.planner import PlannerParams, plan_clearing
from models.planning.reference import plan_reference
from models.wire.dynamics import simulate_batch
from tests.paths import EXAMPLE_SCENES as EXAMPLES


@pytest.mark.parametrize("name", ["horizontal_blocking", "vertical_blocking", "already_clear"])
@pytest.mark.parametrize("params", [PlannerParams(), PlannerParams(grasp_nodes=2, directions=12),
                                    PlannerParams(method="thesis"),
                                    PlannerParams(criterion="both")])
def test_loops_and_batch_agree(name: str, params: PlannerParams) -> None:
    scene = load_scene(EXAMPLES / f"{name}.json")
    params = dataclasses.replace(params, solver="dynamic")
    batched = plan_clearing(scene, params)
    # same simulator for both: this compares the projection, collision and polygon stages
    literal = plan_reference(scene, params, simulate=simulate_batch)
    assert batched.already_clear == literal.already_clear
    assert batched.current_clearance_m == pytest.approx(literal.current_clearance_m, abs=1e-12)
    assert [c.order for c in batched.candidates] == [c.order for c in literal.candidates]
    for a, b in zip(batched.candidates, literal.candidates, strict=True):
        assert (a.verdict, a.collides_with, a.contained) == (b.verdict, b.collides_with,
                                                             b.contained)
        assert a.margin_m == pytest.approx(b.margin_m, abs=1e-12)
        assert a.wire_clearance_m == pytest.approx(b.wire_clearance_m, abs=1e-12)
        np.testing.assert_allclose(a.free_space_uv, b.free_space_uv, atol=1e-12)
    assert (batched.action is None) == (literal.action is None)
    if batched.action is not None:
        assert batched.action.order == literal.action.order


def test_reference_with_the_literal_algorithm_2_gives_the_same_answer() -> None:
    """Default reference: simulate_thesis (Algorithm 2 loops) against the batched dynamics."""
    scene = load_scene(EXAMPLES / "horizontal_blocking.json")
    params = PlannerParams(solver="dynamic")
    batched = plan_clearing(scene, params)
    literal = plan_reference(scene, params)
    assert literal.action is not None and batched.action is not None
    assert literal.action.order == batched.action.order
    for a, b in zip(batched.candidates, literal.candidates, strict=True):
        assert (a.order, a.verdict, a.collides_with) == (b.order, b.verdict, b.collides_with)
        np.testing.assert_allclose(a.final_nodes, b.final_nodes, atol=1e-4)  # 0.1 mm
