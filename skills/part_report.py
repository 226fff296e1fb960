"""part_report: the bookkeeping of a maintenance mission (trees/maintenance.py), one part at a time.

`PartReport(ctx, part, when)`, for the part at index `part` of the world model's parts:
- `begin`: forget what the last part knew of its own target and of the arms' roles
  (skills.blackboard.PART_KEYS; the wire's frames, estimates and anchors stay: it is the same
  wire; the next part begins only on a rig where no arm holds it), and show the skills
  the world for this part: `ctx.rig`'s world model becomes `WorldModel.for_part`, this part the
  scene's target (along the mission file's grasp axis, if it gives one) and every other part
  an obstacle, where it is seated or where it was let go after its extraction (LET_GO). The
  part is then `running` in the report (PARTS; every part of the mission is listed from the
  first `begin`, `not tried` until its turn);
- `success`: the part's mission succeeded (its last step confirms it: clear_wire's);
- `aborting`: the part's mission failed and its safe abort is about to run: a refusal (the
  clearability bound, or no clearing move on enough looks in a row: skills.refused) with
  nothing to undo (no arm holds the wire, both at their start) is kept;
- `aborted`: its safe abort ran: `refused` when the refusal was kept, else `aborted` (why is in
  the record: the runtime takes the last leaf that failed in the part's subtree, as it does for
  a whole mission; executive.runtime.outcome.parts_report);
- `safe`: before the next part: both arms answer, neither holds the wire, both are at their
  start. Else FAILURE (the mission stops: the next part is tried only on a rig made safe) and a
  part that was not taken is `failed`, with what is not safe.
Every mode but `safe` succeeds. `PartsTaken` ends the mission: SUCCESS when every part was
taken, else FAILURE saying which were not.
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import py_trees
from py_trees.common import Status

from devices.client.interfaces import SIDES
from models.mission_file import Part, resolve_parts
from skills.blackboard import (
    BB,
    CLEARABILITY,
    HELD_WIRE,
    LET_GO,
    PARTS,
    RELEASED,
    SEARCH,
    PartEntry,
    PartsReport,
    reset_part_keys,
    wire_holder,
)
from skills.context import SkillContext
from skills.refused import refusal_reason, something_to_undo

When = Literal["begin", "success", "aborting", "aborted", "safe"]


class PartReport(py_trees.behaviour.Behaviour):
    def __init__(self, ctx: SkillContext, part: int = 0, when: When = "begin",
                 name: str | None = None) -> None:
        super().__init__(name=name or f"Part {part + 1}: {when}")
        self.ctx = ctx
        self.part = part
        self.when = when
        self.bb = BB(self, reads=(CLEARABILITY, SEARCH, HELD_WIRE, RELEASED, LET_GO, PARTS),
                     writes=(PARTS,))

    # -- the parts and this one ---------------------------------------------------------------
    def _parts(self) -> tuple[Part, ...]:
        return resolve_parts(self.ctx.mission, self.ctx.rig.world_model)

    def _report(self) -> PartsReport:
        report = self.bb.get(PARTS)
        if report is None:
            report = PartsReport(tuple(PartEntry(p.index, p.name, "not tried")
                                       for p in self._parts()))
        if report.entry(self.part) is None:  # a part outside the mission file: listed last
            name = self.ctx.rig.world_model.target_names[self.part]
            report = PartsReport((*report.parts, PartEntry(self.part, name, "not tried")))
        return report

    def _set(self, report: PartsReport, outcome: str, reason: str = "",
             refusal: str | None = None) -> PartEntry:
        old = report.entry(self.part)
        if old is None:
            raise LookupError(f"part {self.part} is not in the report")
        entry = dataclasses.replace(old, outcome=outcome, reason=reason,
                                    refusal=old.refusal if refusal is None else refusal)
        self.bb.set(PARTS, report.with_entry(entry))
        return entry

    # -- py_trees ------------------------------------------------------------------------------
    def update(self) -> Status:
        if self.when == "begin":
            return self._begin()
        report = self._report()
        entry = report.entry(self.part)
        name = entry.name if entry is not None else str(self.part)
        if self.when == "success":
            self._set(report, "success")
            self.feedback_message = f"{name}: taken"
        elif self.when == "aborting":
            why = self._refusal()
            kept = why if why and not self._something_to_undo() else ""
            self._set(report, "running", f"refused: {kept}" if kept else "", refusal=kept)
            self.feedback_message = f"{name}: safe abort" + (f" (refused: {kept})"
                                                              if kept else "")
        elif self.when == "aborted":
            refusal = entry.refusal if entry is not None else ""
            self._set(report, "refused" if refusal else "aborted",
                      f"refused: {refusal}" if refusal else "")
            self.feedback_message = f"{name}: {'refused' if refusal else 'aborted'}"
        else:
            unsafe = self._unsafe()
            if unsafe:
                outcome = entry.outcome if entry is not None else "failed"
                if outcome != "success":
                    before = entry.reason if entry is not None else ""
                    self._set(report, "failed", f"{before}; rig not safe: {unsafe}"
                              if before else f"rig not safe: {unsafe}")
                # what is not safe is in the part's reason; the mission's outcome says it too
                self.feedback_message = f"the rig is not safe to go on after {name}"
                return Status.FAILURE
            self.feedback_message = f"after {name}: rig safe"
        return Status.SUCCESS

    def _begin(self) -> Status:
        reset_part_keys()
        world = self.ctx.rig.world_model
        axis = next((p.grasp_axis_local for p in self._parts() if p.index == self.part), None)
        let_go = self.bb.get(LET_GO)
        view = world.for_part(self.part, axis, let_go.as_mapping() if let_go else None)
        # the skills of this part read the target from the context's world model; the parts
        # run one after the other, so one context, switched here, serves them all
        self.ctx.rig = dataclasses.replace(self.ctx.rig, world_model=view)
        report = self._report()
        old = report.entry(self.part)
        if old is not None and self.parent is not None:
            report = report.with_entry(dataclasses.replace(old, subtree=self.parent.name))
        entry = self._set(report, "running")
        self.feedback_message = f"{entry.name}: begun"
        return Status.SUCCESS

    # -- judgements ----------------------------------------------------------------------------
    def _refusal(self) -> str:
        return refusal_reason(self.ctx, self.bb.get(CLEARABILITY), self.bb.get(SEARCH)) or ""

    def _something_to_undo(self) -> str:
        return something_to_undo(self.ctx, self.bb)

    def _unsafe(self) -> str:
        """What makes the rig unsafe for the next part, from its own readings; "" if nothing."""
        dead = [s for s in SIDES if not self.ctx.rig.arm(s).alive()]
        if dead:
            return f"no answer from the {' and '.join(dead)} arm"
        holder = wire_holder(self.bb)
        if holder is not None:
            return f"the {holder} arm still holds the wire"
        away = self.ctx.away_from_home()
        if away is None:
            return "the arms' positions are unknown"
        if away:
            arms = ", ".join(f"{s} {d:.2f} rad" for s, d in away.items())
            return (f"arms away from their start pose ({arms}; tolerance "
                    f"{self.ctx.params.loaded_tolerance_rad:g} rad)")
        return ""


class PartsTaken(py_trees.behaviour.Behaviour):
    """SUCCESS when every part of the maintenance mission was taken, else FAILURE saying which
    were not and why."""

    def __init__(self, ctx: SkillContext, name: str = "Every part taken?") -> None:
        super().__init__(name=name)
        self.ctx = ctx
        self.bb = BB(self, reads=(PARTS,))

    def update(self) -> Status:
        report = self.bb.get(PARTS)
        if report is None or not report.parts:
            self.feedback_message = "no part was tried"
            return Status.FAILURE
        taken = [p for p in report.parts if p.outcome == "success"]
        if len(taken) == len(report.parts):
            self.feedback_message = f"all {len(taken)} parts taken"
            return Status.SUCCESS
        missed = "; ".join(f"{p.name} {p.outcome}" + (f" ({p.reason})" if p.reason else "")
                           for p in report.parts if p.outcome != "success")
        self.feedback_message = f"{len(taken)} of {len(report.parts)} parts taken: {missed}"
        return Status.FAILURE
