"""Plan once, execute what was planned: Allocate's wire grasp and wire move are executed by
GraspWire and MoveWire while both arms stand where the plans start (within
MissionParams.plan_reuse_tolerance_rad), and planned again when an arm has moved off that
start. Counted on the fake motion service's calls, whole missions on the fake rig."""

from __future__ import annotations

import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np
import py_trees
import pytest

from devices.client.interfaces import Side
from executive.runtime.mission import run_mission
from skills.blackboard import ALLOCATION, MOTIONS, AllocatedMotions
from skills.services import TargetGraspChoice
from tests.fakes import FakeMotion, FakeWorld, fake_services


def _run(world: FakeWorld, tmp_path: pathlib.Path) -> None:
    result = run_mission("clear_wire", world.ctx, runs_root=tmp_path, scenario="fake",
                         before_tick=world.step, period_s=0.0, stall_timeout_s=None,
                         max_ticks=20000)
    assert result.success, result.reason


def _calls(world: FakeWorld, what: str) -> list[str]:
    return [c for c in world.services.motion.calls if c.endswith(what)]  # type: ignore[attr-defined]


def test_a_mission_plans_the_wire_grasp_and_the_move_once(tmp_path: pathlib.Path) -> None:
    world = FakeWorld()
    _run(world, tmp_path)
    motions = py_trees.blackboard.Blackboard.storage[MOTIONS.name]
    assert isinstance(motions, AllocatedMotions)
    wire_arm = py_trees.blackboard.Blackboard.storage[ALLOCATION.name].wire_arm
    assert motions.wire_arm == wire_arm
    # one candidate, one allocation: its plans are the only ones made of the wire grasp
    assert _calls(world, ":pre-grasp") == [f"{wire_arm}:pre-grasp"]
    assert _calls(world, ":approach") == [f"{wire_arm}:approach"]
    assert _calls(world, ":move wire") == [f"{wire_arm}:move wire"]


class NudgingMotion(FakeMotion):
    """Moves the standing arm by `nudge_rad` on every joint once Allocate has checked the
    roles (its target grasp after the wire move): between the plans and their execution."""

    def __init__(self, world: list[FakeWorld], nudge_rad: float) -> None:
        super().__init__()
        self.world, self.nudge_rad, self.nudged = world, nudge_rad, 0

    def target_grasp(self, side: Side, q: Mapping[Side, np.ndarray], skip: int, scene: Any,
                     moved_wire_nodes: np.ndarray | None) -> TargetGraspChoice | None:
        choice = super().target_grasp(side, q, skip, scene, moved_wire_nodes)
        if not self.nudged and any(c.endswith(":move wire") for c in self.calls):
            arm = self.world[0].arms[side]
            arm.q = arm.q + self.nudge_rad
            self.nudged += 1
        return choice


@pytest.mark.parametrize(("nudge_rad", "planned"), [(0.005, 1), (0.05, 2)])
def test_the_wire_grasp_is_planned_again_only_when_an_arm_left_its_start(
        tmp_path: pathlib.Path, nudge_rad: float, planned: int) -> None:
    """The standing arm nudged between Allocate and GraspWire: within the 0.01 rad tolerance
    the plan is executed; beyond it, planned again from where the arms are."""
    holder: list[FakeWorld] = []
    motion = NudgingMotion(holder, nudge_rad)
    services, _ = fake_services(motion=motion)
    world = FakeWorld(services)
    holder.append(world)
    _run(world, tmp_path)
    assert motion.nudged == 1
    assert world.ctx.params.plan_reuse_tolerance_rad == pytest.approx(0.01)
    assert len(_calls(world, ":pre-grasp")) == planned
