"""simulate: plan the clearing action on the latest estimate (plan_clearing on the executor), keep
every ranked candidate on the blackboard, and choose the candidate to try.

Each run chooses the best clearing candidate of its fresh plan that is unlike every candidate
already tried in this mission (same grasp node +-1 and push within 25 degrees counts as the
same), widening the search (services.PLAN_LADDER) while there is none, or while none leaves the
hand holding the wire clear of the target (HAND_CLEAR_M; then the best of the lowest level is
taken): after a failed attempt the tree re-senses, re-plans and takes the next-best action.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from models.errors import WireclearError
from models.wire_strain import strain_limited
from skills.allocate import capped_move, target_position
from skills.arm_ops import compute
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import BB, CANDIDATE, ESTIMATE, PLAN, CandidateChoice, PlanEntry
from skills.context import SkillContext
from skills.ops import Op

SAME_DIRECTION_DEG = 25.0  # a candidate this close to a tried one counts as tried
HAND_CLEAR_M = 0.13  # [m] preferred distance of the wire hand's goal from the target's axis


def same_action(a: Any, b: tuple[int, np.ndarray]) -> bool:
    index, push = b
    if abs(int(a.grasp_index) - index) > 1:
        return False
    cos = float(np.clip(np.asarray(a.push_vector, dtype=float) @ push, -1.0, 1.0))
    return float(np.degrees(np.arccos(cos))) < SAME_DIRECTION_DEG


class Simulate(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Simulate pushes") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(ESTIMATE,), writes=(PLAN, CANDIDATE))
        self.tried: list[tuple[int, np.ndarray]] = []  # (grasp node, push) tried this mission
        self._scene: object = None
        self._estimate_index = -1
        self._nodes = np.zeros((0, 3))

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        return [("plan", self._plan)]

    def _plan(self) -> Op:
        est = self.bb.require(ESTIMATE)
        self._estimate_index = est.index
        self._nodes = est.nodes
        self._scene = self.ctx.services.make_scene(self.ctx.rig.world_model, est.nodes,
                                                   self.ctx.params.wire_radius_m)
        return compute(self.ctx, "plan_clearing", self._search, self._scene)

    def _search(self, scene: Any) -> tuple[Any, int | None, int]:
        """The best clearing candidate unlike every one tried: (plan, candidate index or None,
        levels searched). Levels of the search are planned in turn; the first candidate that
        leaves the wire hand clear of the target (`hand_clear`) is taken, else the best one of
        the lowest level that has any."""
        first: tuple[Any, int, int] | None = None
        last, level = None, 0
        while True:
            result = self.ctx.services.plan(scene, level)
            if result is None:
                break
            last, level = result, level + 1
            for i, c in enumerate(result.candidates):
                if c.verdict != "clears" or any(same_action(c, t) for t in self.tried):
                    continue
                if self._hand_clear(c):
                    return result, i, level
                if first is None:
                    first = (result, i, level)
        return first if first is not None else (last, None, level)

    def _hand_clear(self, cand: Any) -> bool:
        """Will the hand holding the wire end at least HAND_CLEAR_M from the target's axis (in
        the plane across it)? Nearer, it sits where the other arm reaches in for the target
        (measured: a hand 86 mm from the target's centre left no collision-free pre-grasp)."""
        world = self.ctx.rig.world_model
        try:
            target = target_position(world)
            axis = np.asarray(world["target"].get("grasp_axis", (1.0, 0.0, 0.0)), dtype=float)
        except (KeyError, TypeError, AttributeError, WireclearError):
            return True  # no target to keep clear of: every candidate is as good
        axis = axis / max(float(np.linalg.norm(axis)), 1e-12)
        p = self.ctx.params
        move = capped_move(self._nodes, cand, p)
        move = strain_limited(self._nodes, int(cand.grasp_index), move, p.wire_radius_m,
                              p.move_strain_budget)  # as Allocate will cut it
        d = np.asarray(cand.grasp_point, dtype=float) + move - target
        across = d - float(d @ axis) * axis
        return float(np.linalg.norm(across)) >= HAND_CLEAR_M

    def finish(self) -> None:
        result, index, levels = self.results["plan"]
        if result is None:
            raise StepFailed("the planner returned no plan")
        self.bb.set(PLAN, PlanEntry(result=result, estimate_index=self._estimate_index,
                                    nodes=self._nodes, scene=self._scene))
        clearing = sum(1 for c in result.candidates if c.verdict == "clears")
        if index is None:
            raise StepFailed(f"no clearing candidate left: {len(self.tried)} tried, none new "
                             f"in {levels} search level(s) ({clearing} of "
                             f"{len(result.candidates)} clear in the last)")
        cand = result.candidates[index]
        self.bb.set(CANDIDATE, CandidateChoice(index=index, attempt=len(self.tried),
                                               candidate=cand))
        self.feedback_message = (f"attempt {len(self.tried)}: candidate {index} of "
                                 f"{len(result.candidates)} ({clearing} clear, search level "
                                 f"{levels - 1})")
        self.tried.append((int(cand.grasp_index), np.asarray(cand.push_vector, dtype=float)))
