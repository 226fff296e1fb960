"""Small helpers the motion skills share: start a planned trajectory or a gripper command as a
pollable op, submit a planning call to the executor, read both arms' joints."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from devices.client.interfaces import ArmState, JointTrajectory, Side
from models.geometry.scene import Scene
from skills.base import StepFailed
from skills.blackboard import BB, ESTIMATE, PLAN
from skills.context import GraspCheck, SkillContext
from skills.ops import ComputeOp, DoneOp, GoalOp, Op
from skills.services import PlannedMotion


def compute(ctx: SkillContext, what: str, fn: Callable[..., Any], *args: Any,
            **kwargs: Any) -> Op:
    return ComputeOp(what, ctx.executor.submit(fn, *args, **kwargs))


def joints(ctx: SkillContext) -> dict[Side, npt.NDArray[np.float64]]:
    q = ctx.rig.joint_state()
    if q is None:
        raise StepFailed("no joint state from the arms yet")
    return q


def arm_state(ctx: SkillContext, side: Side) -> ArmState:
    state = ctx.rig.arm(side).read_state()
    if state is None:
        raise StepFailed(f"no state from the {side} arm")
    return state


BLEND_SPEED_RAD_S = 0.5  # joining a plan that starts away from where the arm is
START_TOLERANCE_RAD = 2e-3


def run_plan(ctx: SkillContext, side: Side, plan: PlannedMotion, what: str,
             slowdown: float = 1.0) -> Op:
    """Send a planned motion; an infeasible plan fails the step with the planner's reason.

    A plan starting where the arm is not (it was planned from the end of the previous plan, and
    the arm stopped within its goal tolerance) is delayed by a short blend, so the controller
    interpolates from the measured position instead of jumping to the first point. `slowdown`
    stretches the timing (same path, lower speeds) for moves that drag the wire."""
    if not plan.ok:
        raise StepFailed(f"{what}: no feasible {side} motion: {plan.reason}")
    t = np.asarray(plan.t_s, dtype=float) * max(1.0, slowdown)  # same path, slower
    q = np.asarray(plan.q_rad, dtype=float)
    if t.size == 0:
        return DoneOp()
    now = arm_state(ctx, side).q_rad
    gap = float(np.max(np.abs(q[0] - np.asarray(now, dtype=float))))
    if t[0] <= 0.0 and gap > START_TOLERANCE_RAD:
        t = t + max(0.1, gap / BLEND_SPEED_RAD_S)
    if t.size == 1 and gap <= START_TOLERANCE_RAD:
        return DoneOp()  # already there
    arm = ctx.rig.arm(side)
    return GoalOp(f"{side} {what}", arm.send_trajectory(JointTrajectory(t_s=t, q_rad=q)),
                  arm.cancel)


def gripper(ctx: SkillContext, side: Side, command: str, force_N: float) -> Op:
    arm = ctx.rig.arm(side)
    if command not in ("open", "close"):
        raise StepFailed(f"gripper command {command!r}")
    handle = arm.send_gripper("open" if command == "open" else "close", force_N)
    return GoalOp(f"{side} gripper {command}", handle, arm.cancel)


def check_grip(ctx: SkillContext, side: Side, check: GraspCheck, force_N: float,
               what: str) -> tuple[float, float]:
    """(opening, effort) if the closed gripper holds something, else StepFailed saying why."""
    state = arm_state(ctx, side)
    opening, effort = state.gripper_opening_m, state.gripper_effort_N
    if opening < check.min_opening_m:
        raise StepFailed(f"{what}: {side} fingers closed to {1e3 * opening:.1f} mm: "
                         "nothing between them")
    if opening > check.max_opening_m:
        raise StepFailed(f"{what}: {side} gripper stopped at {1e3 * opening:.1f} mm: "
                         "did not close on it")
    if effort < check.min_effort_fraction * force_N:
        raise StepFailed(f"{what}: {side} squeeze {effort:.2f} N below "
                         f"{check.min_effort_fraction * force_N:.2f} N")
    return opening, effort


def motion_scene(ctx: SkillContext, bb: BB) -> Scene | None:
    """The scene motion plans against: the world model with the latest wire estimate."""
    est = bb.get(ESTIMATE)
    if est is None:
        plan = bb.get(PLAN)
        return None if plan is None else plan.scene
    return ctx.wire_scene(est.nodes)


def starts_here(ctx: SkillContext, q_start_rad: Mapping[Side, npt.NDArray[np.float64]]) -> bool:
    """Are both arms where a plan made earlier starts (every joint within
    MissionParams.plan_reuse_tolerance_rad)? Then it is executed as planned."""
    q = ctx.rig.joint_state()
    if q is None:
        return False
    tol = ctx.params.plan_reuse_tolerance_rad
    return all(float(np.max(np.abs(np.asarray(q[s], dtype=float)
                                   - np.asarray(q_start_rad[s], dtype=float)))) <= tol
               for s in q_start_rad)
