"""Mission trees by name. A tree factory takes the skill context and returns a fresh root.
A NAME that ends in `.xml` and is a file is a tree file (trees/xml_tree.py, a BehaviorTree.CPP
v4 subset): it is built here too, so the runtime, the record and `mission show` treat it as any
named tree."""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import py_trees

from models.errors import InputError
from skills.context import SkillContext

TreeFactory = Callable[[SkillContext], py_trees.behaviour.Behaviour]
FILE_HINT = "FILE.xml (an existing tree file)"


def _factories() -> dict[str, tuple[TreeFactory, str]]:
    from trees import clear_wire, maintenance, survey  # noqa: PLC0415 (keeps `import trees` cheap)

    return {
        "clear_wire": (clear_wire.build, clear_wire.DOC),
        "maintenance": (maintenance.build, maintenance.DOC),
        "survey": (survey.build, survey.DOC),
    }


def names() -> list[str]:
    """The Python trees (tree files are named by their path)."""
    return sorted(_factories())


def is_tree_file(name: str) -> bool:
    return name.endswith(".xml") and pathlib.Path(name).is_file()


def known(name: str) -> bool:
    return name in _factories() or is_tree_file(name)


def accepted() -> str:
    return " | ".join([*names(), FILE_HINT])


def describe(name: str) -> str:
    if is_tree_file(name):
        return f"the tree file {name}"
    return _lookup(name)[1]


def build(name: str, ctx: SkillContext) -> py_trees.behaviour.Behaviour:
    if is_tree_file(name):
        from trees import xml_tree  # noqa: PLC0415 (the palette imports every skill)

        return xml_tree.build_file(name, ctx)
    return _lookup(name)[0](ctx)


def _lookup(name: str) -> tuple[TreeFactory, str]:
    table = _factories()
    if name not in table:
        raise InputError("tree", name, accepted())
    return table[name]
