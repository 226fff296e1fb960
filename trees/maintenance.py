"""maintenance: take several parts out of the rack, one after the other (docs/mission.md,
"Maintenance: several parts").

    guard (devices alive, no e-stop; checked every tick)
    maintenance
      parts or safe abort
        parts, for each part of the mission file (default: every part of the world model):
          begin: this part the target (the world seen for it: skills.part_report), forget
                 what the last part knew of its own target
          taken, or made safe:
            take it: clear_wire's mission with this part the target (look again, clear the
                     way if the wire blocks it, grasp, extract, release the wire, park the
                     wire arm, confirm), then it is `success`
            or not taken: note why (refused with nothing to undo, or the failure), clear_wire's
                     safe abort, then it is `refused` or `aborted`
          let go of the part (best effort): the arm holding it out lets go of it where it is
                 (on its guide), backs off and goes home
          safe? both arms answer, neither holds the wire, both home; else the mission stops
                 here (the part not taken is `failed`): the next part is tried only on a rig
                 made safe
        safe abort (a rig not safe after a part): clear_wire's
      every part taken? (else FAILURE: which were not, and why)
    after a halt: clear_wire's (wait for the devices, then the safe abort)

One skill context serves every part: `PartReport(begin)` switches its world model to the part's
view, so every skill of clear_wire's mission (which reads the target from the context's world
model: its position, grasp axis, size, the scene's target) works on that part unchanged.
"""

from __future__ import annotations

import dataclasses

import py_trees
from py_trees.composites import Selector, Sequence
from py_trees.decorators import FailureIsSuccess

from models.mission_file import Part, resolve_parts
from skills.context import SkillContext
from skills.let_go_part import LetGoOfPart
from skills.part_report import PartReport, PartsTaken
from trees import clear_wire
from trees.common import guarded, timed, with_safe_abort

DOC = ("several parts in turn (a mission file's, default every part of the world model): "
       "perceive, clear the way, extract, let go of the part, next; per-part outcomes")


def part_subtree(ctx: SkillContext, part: Part) -> Sequence:
    k, name = part.index, part.name
    taken = Selector(f"{name}: taken, or made safe", memory=True, children=[
        Sequence(f"Take {name}", memory=True, children=[
            clear_wire.mission(ctx),
            PartReport(ctx, k, "success", name=f"{name} taken")]),
        Sequence(f"{name} not taken", memory=True, children=[
            PartReport(ctx, k, "aborting", name=f"Why {name} was not taken"),
            FailureIsSuccess("Made safe, go on", clear_wire.safe_abort(ctx)),
            PartReport(ctx, k, "aborted", name=f"{name} not taken")]),
    ])
    return Sequence(f"Part {k + 1}: {name}", memory=True, children=[
        PartReport(ctx, k, "begin", name=f"Begin {name}"),
        taken,
        FailureIsSuccess("Best effort: let go", timed(ctx, LetGoOfPart(
            ctx, name=f"Let go of {name}"))),
        PartReport(ctx, k, "safe", name=f"Safe after {name}?"),
    ])


def build(ctx: SkillContext) -> py_trees.behaviour.Behaviour:
    # the parts' own context (its world model switched per part), so the caller's stays as
    # it was: the runtime judges the mission on it
    pctx = dataclasses.replace(ctx)
    parts = resolve_parts(ctx.mission, ctx.rig.world_model)  # bad input: InputError, at once
    each = Sequence("Parts", memory=True, children=[part_subtree(pctx, p) for p in parts])
    body = guarded(pctx, "Guarded maintenance", Sequence("Maintenance", memory=True, children=[
        with_safe_abort(pctx, each, clear_wire.safe_abort(pctx)),
        PartsTaken(pctx),
    ]))
    return Selector("maintenance", memory=True, children=[
        body, clear_wire.after_a_halt(pctx, body)])
