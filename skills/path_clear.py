"""path_clear: is the target's extraction path free of the wire, on the latest estimate?

An estimate completed through the gripper (the arm holding the wire hides a stretch of it, and
skills.wire_completion bridges that stretch with a straight line) is not trusted alone: such
estimates measured 0.25 - 0.86 in from the rod. The path then counts as clear only if the
planner's prediction of the moved wire (the chosen candidate's final shape, scaled to the move
actually made) keeps it clear too.
"""

from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Status

from models.errors import WireclearError
from models.planning.wire_move import grasp_displacement, scaled_prediction
from skills.blackboard import (
    BB,
    CANDIDATE,
    ESTIMATE,
    GRASP_POSES,
    PLAN,
    CandidateChoice,
    PlanEntry,
    WireGraspPoses,
)
from skills.context import SkillContext


def moved_prediction(plan: PlanEntry | None, choice: CandidateChoice | None,
                     poses: WireGraspPoses | None) -> np.ndarray | None:
    """The chosen candidate's predicted wire (blackboard PLAN, CANDIDATE), scaled to the move
    made (GRASP_POSES); None if any is unknown."""
    if plan is None or choice is None or poses is None:
        return None
    nodes = np.asarray(plan.nodes, dtype=float)
    final = np.asarray(choice.candidate.final_nodes, dtype=float)
    if final.shape != nodes.shape or np.linalg.norm(grasp_displacement(choice.candidate)) \
            < 1e-9:
        return None
    made = float(np.linalg.norm(np.asarray(poses.move_vector_m, dtype=float)))
    return scaled_prediction(nodes, choice.candidate, made)


class PathClear(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, name: str = "Path clear?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.bb = BB(self, reads=(ESTIMATE, PLAN, CANDIDATE, GRASP_POSES))
        self.checked_estimate: int | None = None  # index of the estimate last judged

    def _clear(self, nodes: np.ndarray) -> bool:
        return bool(self.ctx.services.path_clear(self.ctx.wire_scene(nodes)))

    def _predicted(self) -> np.ndarray | None:
        return moved_prediction(self.bb.get(PLAN), self.bb.get(CANDIDATE),
                                self.bb.get(GRASP_POSES))

    def update(self) -> Status:
        est = self.bb.get(ESTIMATE)
        if est is None:
            self.feedback_message = "no estimate"
            return Status.FAILURE
        try:
            clear = self._clear(est.nodes)
            note = ""
            if clear and est.completed:
                predicted = self._predicted()
                if predicted is None:
                    clear, note = False, " (completed estimate, no prediction to confirm it)"
                else:
                    clear = self._clear(predicted)
                    note = (" (completed estimate; the planner's prediction "
                            f"{'agrees' if clear else 'is blocked'})")
        except WireclearError as exc:
            self.feedback_message = f"cannot judge: {exc}"
            return Status.FAILURE
        self.checked_estimate = est.index
        self.feedback_message = f"estimate {est.index}: {'clear' if clear else 'blocked'}{note}"
        return Status.SUCCESS if clear else Status.FAILURE
