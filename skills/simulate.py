"""simulate: plan the clearing action on the latest estimate (plan_clearing on the executor), keep
every ranked candidate on the blackboard, and choose the candidate to try.

Each run chooses the best clearing candidate of its fresh plan that is unlike every candidate
already tried in this mission (same grasp node +-1 and a hand goal within 20 mm counts as the
same), widening the search (models.planning.ladder) while there is none, or while none leaves the
hand holding the wire clear of the target and clears on the stiff-wire limit too
(skills/candidate_checks.py; then the best-ranked of the lowest level is taken): after a failed
attempt the tree re-senses, re-plans and takes the next-best action.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from models.geometry.scene import Scene
from models.planning.candidate import Candidate
from models.planning.planner import PlanResult
from models.planning.wire_move import executed_clearance
from skills.arm_ops import compute
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    BB,
    CANDIDATE,
    ESTIMATE,
    PLAN,
    SEARCH,
    CandidateChoice,
    PlanEntry,
    SearchEntry,
)
from skills.candidate_checks import hand_clear, is_stiff, planned_hand, straight_spans
from skills.context import SkillContext
from skills.ops import Op

# [m] a candidate whose wire hand ends this near a tried one's (grasping within one node of
# it) counts as tried: about twice the tent prediction's mean node error (11.2 mm,
# models.wire.reach), so the planner cannot tell the two moves apart. The push direction is not
# the rule: a move the same way going farther is a different action (docs/decisions.md,
# "Tried candidates").
SAME_HAND_M = 0.02


def same_action(node: int, hand: np.ndarray, tried: tuple[int, np.ndarray]) -> bool:
    """Is grasping node `node` and moving it to `hand` [m] the tried (node, hand) again?"""
    index, tried_hand = tried
    if abs(int(node) - index) > 1:
        return False
    return float(np.linalg.norm(np.asarray(hand, dtype=float) - tried_hand)) < SAME_HAND_M


class Simulate(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Simulate pushes") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(ESTIMATE, SEARCH), writes=(PLAN, CANDIDATE, SEARCH))
        self.tried: list[tuple[int, np.ndarray]] = []  # (grasp node, hand goal) tried
        self._scene: Scene | None = None
        self._estimate_index = -1
        self._nodes = np.zeros((0, 3))
        self._radius_m: float | None = None
        self._exhausted_tried = -1  # len(tried) when the last search found nothing new

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        est = self.bb.require(ESTIMATE)
        search = self.bb.get(SEARCH)
        if (search is not None and search.reason and search.estimate_index == est.index
                and self._exhausted_tried == len(self.tried)):
            # searched on this very estimate with these candidates tried: the search is
            # deterministic, so it would find nothing again (a retry on the same estimate)
            raise StepFailed(f"{search.reason} (estimate {est.index} already searched)")
        return [("plan", self._plan)]

    def _plan(self) -> Op:
        est = self.bb.require(ESTIMATE)
        self._estimate_index = est.index
        self._nodes = est.nodes
        self._radius_m = getattr(est.estimate, "radius_m", None)  # perception's, if it has one
        self._scene = self.ctx.wire_scene(est.nodes)
        return compute(self.ctx, "plan_clearing", self._search, self._scene)

    def _search(self, scene: Scene) -> tuple[PlanResult | None, int | None, int, int]:
        """The best clearing candidate unlike every one tried: (plan, candidate index or None,
        levels searched, clearing candidates passed over as not executable). Levels of the
        search are planned in turn and the first candidate of the best rank (`_rank`) is
        taken: at once if it has the top rank, else after every level was looked at. A
        candidate that leaves the hand next to the target (rank 0) is only offered while no
        clearing candidate of the search, tried or not, keeps the hand clear: once such
        candidates exist and are used up, the arms' conflict at the target is what failed,
        and trying the hand-near ones (30-60 s of allocation each, measured to fail) only
        delays the safe abort."""
        best: tuple[int, PlanResult, int, int] | None = None
        unexecutable = 0  # clearing candidates whose move as made would not clear
        any_clear_hand = False
        last, level = None, 0
        while True:
            result = self.ctx.services.plan(scene, level)
            if result is None:
                break
            last, level = result, level + 1
            for i, c in enumerate(result.candidates):
                if c.verdict != "clears":
                    continue
                hand = planned_hand(self._nodes, c, self.ctx.params, self._scene)
                tried = any(same_action(c.grasp_index, hand, t) for t in self.tried)
                rank = self._rank(result, c, hand, stiff=not tried)
                if rank < 0:
                    unexecutable += 1
                    continue
                any_clear_hand = any_clear_hand or rank > 0
                if tried:
                    continue
                if rank == 2:
                    return result, i, level, unexecutable
                if best is None or rank > best[0]:
                    best = (rank, result, i, level)
        if best is None or (best[0] == 0 and any_clear_hand):
            return last, None, level, unexecutable
        return (*best[1:], unexecutable)

    def _rank(self, result: PlanResult, cand: Candidate, hand: np.ndarray,
              stiff: bool = True) -> int:
        """-1: the move as Allocate will make it (capped, never taut, within the bending
        budget) is too short or its scaled prediction clears by less than
        MissionParams.executed_clearance_m: never offered
        (models.planning.wire_move.executed_clearance);
        2: the wire hand ends clear of the target and, for a stiff wire (perception's radius
        estimate), the stiff limit of the moved wire (straight spans) clears too; 1: the hand
        is clear (or `stiff` is False: not asked); 0: neither (skills/candidate_checks.py).
        `hand`: where the wire hand ends (`planned_hand`)."""
        world, p = self.ctx.rig.world_model, self.ctx.params
        made = float(np.linalg.norm(hand - np.asarray(cand.grasp_point, dtype=float)))
        if made < p.min_move_m:
            return -1
        clearance = executed_clearance(result, self._nodes, cand, made, p.wire_radius_m)
        if clearance < p.executed_clearance_m:
            return -1
        if not hand_clear(world, hand, self._scene):
            return 0
        if not stiff:  # the caller only asks whether the hand is clear
            return 1
        if not is_stiff(self._radius_m):
            return 2  # a thin wire sags the way the planner's model does
        limit = self.ctx.wire_scene(straight_spans(self._nodes, hand))
        return 2 if self.ctx.services.path_clear(limit) else 1

    def finish(self) -> None:
        result, index, levels, unexecutable = self.results["plan"]
        if result is None or self._scene is None:
            raise StepFailed("the planner returned no plan")
        self.bb.set(PLAN, PlanEntry(result=result, estimate_index=self._estimate_index,
                                    nodes=self._nodes, scene=self._scene))
        clearing = sum(1 for c in result.candidates if c.verdict == "clears")
        before = self.bb.get(SEARCH)
        if index is None:
            reason = (f"no clearing candidate left: {len(self.tried)} tried, none new "
                      f"in {levels} search level(s) ({clearing} of "
                      f"{len(result.candidates)} clear in the last; "
                      f"{unexecutable} in all clear only with more move than the "
                      f"wire allows)")
            in_row = 1 if before is None else before.exhausted_in_row + (
                before.estimate_index != self._estimate_index or not before.reason)
            self.bb.set(SEARCH, SearchEntry(self._estimate_index, in_row, reason))
            self._exhausted_tried = len(self.tried)
            raise StepFailed(reason)
        self.bb.set(SEARCH, SearchEntry(self._estimate_index, 0, ""))
        cand = result.candidates[index]
        self.bb.set(CANDIDATE, CandidateChoice(index=index, attempt=len(self.tried),
                                               candidate=cand))
        self.feedback_message = (f"attempt {len(self.tried)}: candidate {index} of "
                                 f"{len(result.candidates)} ({clearing} clear, search level "
                                 f"{levels - 1})")
        self.tried.append((int(cand.grasp_index),
                           planned_hand(self._nodes, cand, self.ctx.params, self._scene)))
