"""Mission trees by name. A tree factory takes the skill context and returns a fresh root."""

from __future__ import annotations

from collections.abc import Callable

import py_trees

from models.errors import InputError
from skills.context import SkillContext

TreeFactory = Callable[[SkillContext], py_trees.behaviour.Behaviour]


def _factories() -> dict[str, tuple[TreeFactory, str]]:
    from trees import clear_wire, survey  # noqa: PLC0415 (keeps `import trees` cheap)

    return {
        "clear_wire": (clear_wire.build, clear_wire.DOC),
        "survey": (survey.build, survey.DOC),
    }


def names() -> list[str]:
    return sorted(_factories())


def describe(name: str) -> str:
    return _lookup(name)[1]


def build(name: str, ctx: SkillContext) -> py_trees.behaviour.Behaviour:
    return _lookup(name)[0](ctx)


def _lookup(name: str) -> tuple[TreeFactory, str]:
    table = _factories()
    if name not in table:
        raise InputError("tree", name, " | ".join(sorted(table)))
    return table[name]
