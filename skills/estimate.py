"""estimate: run perception on the latest capture (on the executor, off the tick) and publish the
wire estimate with its scalar confidence."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from devices.client.interfaces import Side
from perception.frame import RGBDFrame
from skills.arm_ops import compute
from skills.base import Skill, StepFailed, StepFn
from skills.blackboard import (
    ANCHORS,
    BB,
    ESTIMATE,
    FRAME,
    HELD_WIRE,
    RELEASED,
    WireAnchors,
    WireEstimateEntry,
    released_by,
    wire_holder,
)
from skills.context import MissionParams, SkillContext
from skills.ops import Op
from skills.services import EstimateResult, scalar_confidence
from skills.wire_completion import complete


def judge(confidence: Any, params: MissionParams, held: bool = False) -> tuple[bool, str]:
    """Is an estimate good enough to act on? perception's Confidence (depth fraction, largest
    gap, residual) is judged field by field (`params.held_quality` while an arm holds the wire
    and hides part of it); a bare number against min_confidence."""
    if all(hasattr(confidence, f) for f in ("depth_fraction", "largest_gap_m", "residual_m")):
        q = params.held_quality if held else params.quality
        problems = []
        if confidence.depth_fraction < q.min_depth_fraction:
            problems.append(f"depth covers {confidence.depth_fraction:.0%} "
                            f"< {q.min_depth_fraction:.0%}")
        if confidence.largest_gap_m > q.max_gap_m:
            problems.append(f"gap {1e3 * confidence.largest_gap_m:.0f} mm "
                            f"> {1e3 * q.max_gap_m:.0f} mm")
        if confidence.residual_m > q.max_residual_m:
            problems.append(f"residual {1e3 * confidence.residual_m:.1f} mm "
                            f"> {1e3 * q.max_residual_m:.1f} mm")
        summary = (f"depth {confidence.depth_fraction:.0%}, gap "
                   f"{1e3 * confidence.largest_gap_m:.0f} mm, residual "
                   f"{1e3 * confidence.residual_m:.1f} mm")
        return (not problems, summary if not problems else "poor: " + "; ".join(problems))
    value = scalar_confidence(confidence)
    ok = value >= params.min_confidence
    return ok, f"confidence {value:.2f} {'>=' if ok else '<'} {params.min_confidence:.2f}"


class Estimate(Skill):
    """Perception on the executor; then, once the wire's anchors are known, the estimate must
    reach them: while an arm holds the wire a half hidden by the arm is completed through the
    gripper (skills.wire_completion); an estimate that reaches no anchor is poor."""

    def __init__(self, ctx: SkillContext, name: str = "Estimate wire",
                 after_release: bool = False, keep_good: bool = False) -> None:
        """`after_release`: the look at a wire just let go of. The open hand still hides the
        stretch it held, so the estimate is completed through its gripper as if it held it,
        and a poor estimate does not replace a good one (the moves that follow plan on the
        last good estimate; the poor one is reported). `keep_good` alone: a poor estimate does
        not replace a good one, and nothing is completed through a gripper (the final look,
        after the park: the hand that let go is home, nowhere near the wire)."""
        super().__init__(name, ctx)
        self.after_release = after_release
        self.keep_good = keep_good or after_release
        self.bb = BB(self, reads=(FRAME, ESTIMATE, ANCHORS, HELD_WIRE, RELEASED),
                     writes=(ESTIMATE, ANCHORS))
        self._frame_index = -1
        self._holder: Side | None = None  # the arm the estimate is completed through

    def steps(self) -> Sequence[tuple[str, StepFn]]:
        return [("estimate", self._estimate)]

    def _through(self) -> Side | None:
        """The arm the estimate is completed through: the holder, or after a release the arm
        that let go."""
        holder = wire_holder(self.bb)
        if holder is not None or not self.after_release:
            return holder
        return released_by(self.bb)

    def _estimate(self) -> Op:
        captured = self.bb.require(FRAME)
        self._frame_index = captured.index
        holder = self._holder = self._through()
        q = self.ctx.rig.joint_state() if holder is not None else None
        return compute(self.ctx, "estimate", self._run, captured.frame, holder, q)

    def _run(self, frame: RGBDFrame, holder: Side | None,
             q: dict[Side, np.ndarray] | None) -> tuple[EstimateResult, np.ndarray | None]:
        est = self.ctx.services.estimate(frame)
        grip = None
        if holder is not None and q is not None:
            grip = np.asarray(self.ctx.services.motion.tool_pose(holder, q), dtype=float)[:3, 3]
        return est, grip

    def finish(self) -> None:
        est, grip = self.results["estimate"]
        nodes = np.array(est.nodes, dtype=float)
        if nodes.ndim != 2 or nodes.shape[1] != 3 or nodes.shape[0] < 3:
            raise StepFailed(f"estimate returned nodes of shape {nodes.shape}, need (N>=3, 3)")
        if not np.all(np.isfinite(nodes)):
            raise StepFailed("estimate returned non-finite nodes")
        anchors = self.bb.get(ANCHORS)
        holder = self._holder
        good, quality = judge(est.confidence, self.ctx.params, held=holder is not None)
        previous = self.bb.get(ESTIMATE)
        index = 0 if previous is None else previous.index + 1
        completed = False
        if anchors is not None:
            done = complete(nodes, (anchors.end_a, anchors.end_b),
                            grip if holder is not None else None)
            if done is None:
                good, quality = False, "poor: neither end at the wire's fixtures (occluded?)"
            elif done.completed and holder is None:
                good, quality = False, "poor: one end short of its fixture (occluded?)"
            else:
                nodes, completed = done.nodes, done.completed
                if completed:
                    quality += f"; {done.note}"
        elif good and holder is None:
            self.bb.set(ANCHORS, WireAnchors(end_a=nodes[0].copy(), end_b=nodes[-1].copy(),
                                             estimate_index=index))
        nodes.setflags(write=False)
        if self.keep_good and not good and previous is not None and previous.good:
            self.feedback_message = f"{quality}; kept estimate {previous.index}"
            return
        self.bb.set(ESTIMATE, WireEstimateEntry(
            estimate=est, frame_index=self._frame_index, nodes=nodes,
            confidence=scalar_confidence(est.confidence), good=good, quality=quality,
            index=index, completed=completed))
        self.feedback_message = quality
