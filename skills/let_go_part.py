"""let_go_part: between the parts of a maintenance mission, the arm holding an extracted part lets
go of it where it is, backs off and goes home, so both arms are free for the next part.

Why there: a part comes out only along its axis, on its guide (the rig's parts run on slides,
docs/rig.md), and stays where it was pulled when let go; carrying it elsewhere would need a
drop pose the world model does not have. Where it was let go is recorded (LET_GO): its seated
centre moved along its grasp axis as far as the hand holding it moved along that axis since the
grasp (the repository grasp it was taken with, models.motion.target_grasp), and the next parts'
worlds have it there as an obstacle (skills.part_report). With no extracted part (the part was
not taken, or the safe abort has already opened the grippers) it does nothing.

Steps: open the gripper, record the part, back off along the approach axis (best effort: the
open fingers leave the part along it), plan home with the part where it was let go as an
obstacle and go home.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence

import numpy as np

from devices.client.interfaces import Side
from models.geometry.scene import Scene
from models.geometry.world import part_box
from models.motion.target_grasp import grasp_candidates
from skills.arm_ops import arm_state, compute, gripper, joints, motion_scene, run_plan
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    BB,
    ESTIMATE,
    EXTRACTED,
    HELD_WIRE,
    LET_GO,
    PLAN,
    RELEASED,
    HeldTarget,
    LetGoParts,
    wire_holder,
)
from skills.context import SkillContext
from skills.ops import BestEffortOp, DoneOp, NearGoalOp, Op
from skills.release import back_off_line
from skills.services import PlannedMotion

Vec3 = tuple[float, float, float]


class LetGoOfPart(Skill):
    def __init__(self, ctx: SkillContext, name: str = "Let go of the part") -> None:
        super().__init__(name, ctx)
        self.bb = BB(self, reads=(EXTRACTED, ESTIMATE, PLAN, HELD_WIRE, RELEASED, LET_GO),
                     writes=(LET_GO,))
        self._centre: Vec3 | None = None

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        out = self.bb.get(EXTRACTED)
        self._centre = None
        if out is None or not out.extracted:
            return [("no extracted part", DoneOp)]
        side = out.side
        return [
            ("where", lambda: DoneOp(self._where(out))),
            ("open", lambda: gripper(self.ctx, side, "open", self.ctx.params.gripper_force_N)),
            ("record", lambda: DoneOp(self._record())),
            ("plan back off", lambda: compute(self.ctx, "plan back off", self._plan_back_off,
                                              side)),
            ("back off", functools.partial(self._back_off_op, side)),
            ("plan home", lambda: compute(self.ctx, "plan home", self._plan_home, side)),
            ("home", lambda: run_plan(self.ctx, side, self.results["plan home"], "home")),
        ]

    def _where(self, held: HeldTarget) -> Vec3:
        """The part's centre now [m]: seated, moved along its axis as far as the hand moved along
        it since the grasp (the part runs on its guide); without the grasp in the repository,
        the full extraction."""
        world = self.ctx.rig.world_model
        part = world.target
        axis = world.grasp_axis_world
        seated = np.asarray(part.position_m, dtype=float)
        grasp = next((c for c in grasp_candidates(part) if c.name == held.grasp_name), None)
        if grasp is None:
            travel = self.ctx.params.extract_m
        else:
            T_now = np.asarray(self.ctx.services.motion.tool_pose(held.side, joints(self.ctx)),
                               dtype=float)
            travel = float(axis @ (T_now[:3, 3] - grasp.T_world_grasp[:3, 3]))
            # on its guide it moves only outward, never past how far it was pulled
            travel = min(max(travel, 0.0), self.ctx.params.extract_m
                         + self.ctx.params.extract_short_m)
        c = seated + travel * axis
        self._centre = (float(c[0]), float(c[1]), float(c[2]))
        return self._centre

    def _record(self) -> str:
        if self._centre is None:
            raise StepFailed("the part's position was not worked out")
        previous = self.bb.get(LET_GO)
        known = dict(previous.centres_m) if previous is not None else {}
        known[self.ctx.rig.world_model.part] = self._centre
        self.bb.set(LET_GO, LetGoParts(tuple(sorted(known.items()))))
        return f"let go at {', '.join(f'{v:.3f}' for v in self._centre)} m"

    def _scene_with_part(self) -> Scene | None:
        """The motion scene with the part let go as an obstacle where it is."""
        scene = motion_scene(self.ctx, self.bb)
        if scene is None or self._centre is None:
            return scene
        world = self.ctx.rig.world_model
        box = part_box(world.target_name, world.target, self._centre)
        return dataclasses.replace(scene, obstacles=(*scene.obstacles, box))

    def _plan_back_off(self, side: Side) -> PlannedMotion:
        # the open fingers are still around the part: they leave it along the approach axis,
        # so the back-off is planned without it
        return back_off_line(self.ctx, side, joints(self.ctx), motion_scene(self.ctx, self.bb))

    def _back_off_op(self, side: Side) -> Op:
        plan = self.results["plan back off"]

        def near() -> bool:
            q_goal = np.asarray(plan.q_rad, dtype=float)[-1]
            q_now = np.asarray(arm_state(self.ctx, side).q_rad, dtype=float)
            return float(np.max(np.abs(q_now - q_goal))) <= self.ctx.params.loaded_tolerance_rad

        return BestEffortOp(lambda: NearGoalOp(run_plan(self.ctx, side, plan, "back off"), near))

    def _plan_home(self, side: Side) -> PlannedMotion:
        if not self.ctx.home_q:
            raise StepFailed("no home pose: the arms' start pose was never read")
        return self.ctx.services.motion.joint_move(
            side, joints(self.ctx), self.ctx.home_q[side], self._scene_with_part(),
            holding_wire=wire_holder(self.bb))

    def finish(self) -> None:
        self.feedback_message = "nothing to let go" if self._centre is None else \
            f"{self.results.get('record', 'let go')}; home"
