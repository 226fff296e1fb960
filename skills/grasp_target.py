"""grasp_target: grasp the target with the arm that does not hold the wire, using the grasp
repository (models.motion.planner): the n-th run on the same wire estimate takes the n-th feasible
repository grasp, so the tree's Retry walks the repository; once the wire has been moved and
seen again (a new estimate), the walk starts over. A failed attempt opens the gripper and backs
off."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from devices.client.interfaces import Side
from skills.arm_ops import (
    check_grip,
    compute,
    gripper,
    joints,
    motion_scene,
    run_plan,
    starts_here,
)
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    ALLOCATION,
    BB,
    ESTIMATE,
    HELD_TARGET,
    HELD_WIRE,
    PLAN,
    RELEASED,
    TARGET_WAY,
    HeldTarget,
    wire_holder,
)
from skills.context import SkillContext, other_side
from skills.drag_watch import DragWatchOp, drag_report, drag_watched
from skills.ops import DoneOp, Op
from skills.services import TargetGraspChoice


class GraspTarget(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Grasp target") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(ALLOCATION, HELD_WIRE, RELEASED, ESTIMATE, PLAN, TARGET_WAY),
                     writes=(HELD_TARGET,))
        self.attempt = 0  # repository grasps tried on the wire as it is now
        self._wire_seen: int | None = None  # the estimate those attempts were made on
        self.side: Side = "left"
        self._choice: TargetGraspChoice | None = None
        self.reused = False  # the last attempt executed TargetReachable's plan
        self._watches: list[DragWatchOp] = []  # the last attempt's moves, watched for drag

    def choose_side(self) -> Side:
        holder = wire_holder(self.bb)
        if holder is not None:
            return other_side(holder)
        alloc = self.bb.get(ALLOCATION)
        if alloc is not None:
            return alloc.target_arm
        return "left" if self.ctx.rig.world_model.target_position_m[1] >= 0.0 else "right"

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        self.side = self.choose_side()
        est = self.bb.get(ESTIMATE)
        seen = None if est is None else int(est.index)
        if seen != self._wire_seen:  # the wire was moved (and seen) again: a new situation,
            self.attempt, self._wire_seen = 0, seen  # so the repository from its first grasp
        skip = self.attempt
        self.attempt += 1
        self._watches = []
        side, force = self.side, self.ctx.params.target_force_N
        scene = motion_scene(self.ctx, self.bb)
        wire = None if est is None else est.nodes
        return [
            ("plan grasp", lambda: self._planned(skip) or compute(
                self.ctx, "plan target grasp", self.ctx.services.motion.target_grasp, side,
                joints(self.ctx), skip, scene, wire)),
            ("open", lambda: gripper(self.ctx, side, "open", force)),
            ("approach", lambda: self._watched(lambda: run_plan(
                self.ctx, side, self._chosen().approach, "approach target"), "the approach")),
            ("reach", lambda: self._reach()),
            ("close", lambda: gripper(self.ctx, side, "close", force)),
            ("check", lambda: DoneOp(check_grip(self.ctx, side, self.ctx.params.target_check,
                                                force, "target grasp"))),
        ]

    def _planned(self, skip: int) -> Op | None:
        """The grasp TargetReachable planned past the wire, on the first attempt, while the
        estimate it was planned on is the latest and both arms are where it starts; None:
        plan (Allocate's target grasp was planned on the predicted wire, not on the wire seen
        after the move, so it is never executed)."""
        self.reused = False
        way, est = self.bb.get(TARGET_WAY), self.bb.get(ESTIMATE)
        if (skip != 0 or way is None or est is None or way.side != self.side
                or way.estimate_index != est.index or not starts_here(self.ctx, way.q_start_rad)):
            return None
        self.reused = True
        return DoneOp(way.choice)

    def _chosen(self) -> TargetGraspChoice:
        choice = self.results["plan grasp"]
        if choice is None:
            raise StepFailed(f"no feasible {self.side} target grasp left in the repository "
                             f"after {self.attempt - 1} tried")
        self._choice = choice
        return choice

    def _reach(self) -> Op:
        return self._watched(lambda: run_plan(self.ctx, self.side, self._chosen().reach,
                                              "reach target"), "the reach")

    def _watched(self, start: Callable[[], Op], what: str) -> Op:
        op = drag_watched(self.ctx, wire_holder(self.bb), start, f"{self.side} {what}")
        if isinstance(op, DragWatchOp):
            self._watches.append(op)
        return op

    def recovery(self) -> Sequence[tuple[str, StepFn]]:
        side = self.side
        steps: list[tuple[str, StepFn]] = [
            ("open", lambda: gripper(self.ctx, side, "open", self.ctx.params.target_force_N))]
        if self._choice is not None and "approach" in self.results:
            T_pre = _last_pose(self.ctx, side, self._choice)
            if T_pre is not None:
                steps += [("plan back off", lambda: compute(
                              self.ctx, "plan back off", self.ctx.services.motion.line, side,
                              joints(self.ctx), T_pre, None, grasping_target=side)),
                          ("back off", lambda: run_plan(self.ctx, side,
                                                        self.results["plan back off"],
                                                        "back off"))]
        return steps

    def finish(self) -> None:
        choice = self._chosen()
        self.bb.set(HELD_TARGET, HeldTarget(side=self.side, grasp_name=str(choice.name),
                                            extracted=False))
        self.feedback_message = (f"{self.side} holds the target ({choice.name})"
                                 + (" (executed the plan found past the wire)"
                                    if self.reused else "")
                                 + drag_report(self._watches))


def _last_pose(ctx: SkillContext, side: Side, choice: TargetGraspChoice) -> np.ndarray | None:
    """The pre-grasp pose: where the approach trajectory ended (forward kinematics)."""
    q_end = np.asarray(choice.approach.q_rad, dtype=float)
    if q_end.size == 0:
        return None
    q = ctx.rig.joint_state()
    if q is None:
        return None
    q = dict(q)
    q[side] = q_end[-1]
    return np.asarray(ctx.services.motion.tool_pose(side, q), dtype=float)
