"""Subtrees the mission trees share: the safety guard, perceiving until the estimate is good,
and timeouts on the mission clock."""

from __future__ import annotations

import py_trees
from py_trees.composites import Selector, Sequence

from skills.context import SkillContext
from skills.device_alive import DeviceAlive
from skills.estimate import Estimate
from skills.estimate_good import EstimateGood
from skills.no_estop import NoEstop
from skills.sense_wire import SenseWire
from skills.settle import Settle
from skills.timeout import ClockTimeout


def timed(ctx: SkillContext, child: py_trees.behaviour.Behaviour,
          duration_s: float | None = None) -> ClockTimeout:
    budget = ctx.params.motion_timeout_s if duration_s is None else duration_s
    return ClockTimeout(f"Timeout {budget:g}s: {child.name}", child, budget, ctx.clock)


def settle_and_sense(ctx: SkillContext) -> list[py_trees.behaviour.Behaviour]:
    """Let the wire settle, then capture a frame (each under its timeout)."""
    return [timed(ctx, Settle(ctx), ctx.params.motion_timeout_s),
            timed(ctx, SenseWire(ctx), ctx.params.capture_timeout_s)]


def perceive(ctx: SkillContext, name: str = "Perceive") -> py_trees.behaviour.Behaviour:
    """Let the wire settle, sense, estimate, and re-sense while the estimate is poor (up to
    resense_attempts)."""
    once = Sequence(f"{name}: sense and estimate", memory=True,
                    children=[*settle_and_sense(ctx), Estimate(ctx), EstimateGood(ctx)])
    return py_trees.decorators.Retry(f"{name} (re-sense on poor estimate)", once,
                                     ctx.params.resense_attempts)


def look_after_release(ctx: SkillContext, name: str) -> py_trees.behaviour.Behaviour:
    """One best-effort look at the wire just let go of, so the moves that follow plan against
    where it is: the estimate they had was seen while the wire was held, before the take-back
    and the spring-back (up to the 40 mm take-back and more), and moves home planned on it
    dragged the wire or were refused (docs/decisions.md, "Go home after a release"). The
    estimate is completed through the open gripper, and kept only if good
    (skills.estimate, after_release)."""
    look = Sequence(name, memory=True, children=[
        *settle_and_sense(ctx),
        Estimate(ctx, name="Estimate the released wire", after_release=True)])
    return py_trees.decorators.FailureIsSuccess(f"Best effort: {name}", look)


def guarded(ctx: SkillContext, name: str, body: py_trees.behaviour.Behaviour) -> Sequence:
    """Halt `body` (its running skills are cancelled) the tick a device's liveliness is lost or
    an e-stop engages: the conditions are re-checked every tick (a sequence without memory)."""
    return Sequence(name, memory=False, children=[DeviceAlive(ctx), NoEstop(ctx), body])


def with_safe_abort(ctx: SkillContext, body: py_trees.behaviour.Behaviour,
                    abort: py_trees.behaviour.Behaviour) -> Selector:
    return Selector("Mission or safe abort", memory=True, children=[body, abort])
