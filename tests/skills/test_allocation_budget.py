"""The allocation's time budget: a candidate no arm assignment can execute stops being tried
once MissionParams.allocation_budget_s has passed on the context's compute clock, and says how
far it got; within the budget every variant is tried."""

from __future__ import annotations

import dataclasses

import pytest

from skills.allocate import Allocate
from skills.base import StepFailed
from skills.blackboard import PlanEntry
from tests.fakes import FakeMotion, FakeWorld, fake_plan, fake_services, hanging_wire


class SteppingClock:
    """Advances `step_s` every time it is read: each variant tried costs time."""

    def __init__(self, step_s: float) -> None:
        self.t_s = 0.0
        self.step_s = step_s

    def __call__(self) -> float:
        self.t_s += self.step_s
        return self.t_s


def _allocate(step_s: float) -> tuple[str, FakeMotion]:
    motion = FakeMotion(infeasible={"left:move wire", "right:move wire"})
    services, _ = fake_services(motion=motion)
    world = FakeWorld(services)
    world.ctx.compute_clock = SteppingClock(step_s)
    plan = dataclasses.replace(fake_plan(n_clear=1), other_clearance_m=0.01)
    entry = PlanEntry(result=plan, estimate_index=0, nodes=hanging_wire(), scene={})
    with pytest.raises(StepFailed) as err:
        Allocate(world.ctx)._compute(entry, plan.candidates[0])
    return str(err.value), motion


def test_a_failing_allocation_stops_at_its_budget():
    budget = FakeWorld().ctx.params.allocation_budget_s
    message, motion = _allocate(step_s=1.1 * budget)  # the second read is past the deadline
    assert message.startswith(f"no arm assignment within the {budget:g} s budget (1 of ")
    assert "cannot move the wire" in message
    assert sum(c.endswith("move wire") for c in motion.calls) == 2  # one variant, both roles


def test_within_the_budget_every_variant_is_tried():
    message, motion = _allocate(step_s=1e-6)
    assert message.startswith("no arm assignment works: ")
    tried = sum(c.endswith("move wire") for c in motion.calls)
    assert tried > 2 and tried % 2 == 0  # every variant, both roles each
