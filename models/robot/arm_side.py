"""Arm sides, shared by the motion modules (kept apart so allocation needs no placo import)."""

from __future__ import annotations

from typing import Literal

from models.errors import InputError

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")


def check_side(value: object, field: str = "side") -> Side:
    if value == "left":
        return "left"
    if value == "right":
        return "right"
    raise InputError(field, value, "'left' or 'right'")


def other_side(side: Side) -> Side:
    return "left" if side == "right" else "right"
