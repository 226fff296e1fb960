"""survey: sense, estimate and plan, without moving anything (checks the perception and planner
chain on a rig; the plan and frames land in the mission record)."""

from __future__ import annotations

import py_trees
from py_trees.composites import Selector, Sequence

from skills.context import SkillContext
from skills.path_clear import PathClear
from skills.simulate import Simulate
from trees.common import guarded, perceive

DOC = "sense, estimate, plan the clearing action; no motion"


def build(ctx: SkillContext) -> py_trees.behaviour.Behaviour:
    body = Sequence("Survey", memory=True, children=[
        perceive(ctx),
        Selector("Path clear or plan", memory=True, children=[
            PathClear(ctx, name="Already clear?"),
            Simulate(ctx),
        ]),
    ])
    return guarded(ctx, "survey", body)
