"""simulate: plan the clearing action on the latest estimate (plan_clearing on the executor), keep
every ranked candidate on the blackboard, and choose the candidate to try.

The n-th run in a mission chooses the n-th best clearing candidate of its fresh plan: after a
failed attempt the tree re-senses, re-plans and takes the next-best action.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skills.arm_ops import compute
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import BB, CANDIDATE, ESTIMATE, PLAN, CandidateChoice, PlanEntry
from skills.context import SkillContext
from skills.ops import Op


class Simulate(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Simulate pushes") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(ESTIMATE,), writes=(PLAN, CANDIDATE))
        self.attempt = 0  # candidates chosen so far in this mission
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
        return compute(self.ctx, "plan_clearing", self.ctx.services.plan, self._scene)

    def finish(self) -> None:
        result = self.results["plan"]
        self.bb.set(PLAN, PlanEntry(result=result, estimate_index=self._estimate_index,
                                    nodes=self._nodes, scene=self._scene))
        clearing = [i for i, c in enumerate(result.candidates) if c.verdict == "clears"]
        if self.attempt >= len(clearing):
            raise StepFailed(f"no clearing candidate left: {len(clearing)} of "
                             f"{len(result.candidates)} clear, {self.attempt} tried")
        index = clearing[self.attempt]
        self.bb.set(CANDIDATE, CandidateChoice(index=index, attempt=self.attempt,
                                               candidate=result.candidates[index]))
        self.feedback_message = (f"attempt {self.attempt}: candidate {index} of "
                                 f"{len(result.candidates)} ({len(clearing)} clear)")
        self.attempt += 1
