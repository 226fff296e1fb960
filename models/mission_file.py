"""The mission file: which parts of the rack a maintenance mission takes out, in which order, and
along which axis (docs/mission.md, "Maintenance: several parts").

JSON:

    {"version": 1,
     "parts": [{"part": "part_2"},
               {"part": 0, "grasp_axis": [1, 0, 0]}]}

`part` names one of the world model's parts (`targets` in the world file, docs/world-model.md)
by its name or by its index in that list (0 is the first, the world file's `target`);
`grasp_axis` (optional) is its removal direction in the part's own frame, any non-zero length
(default: the world file's). Each part at most once. Without a mission file every part of the
world model is taken, in the world file's order, along its own axis (`resolve_parts(None, ...)`).
Unknown keys are refused at every level; an error names the field (`mission.parts[1].part`),
the value and what is accepted. Pure: no I/O but reading the file.
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from models.errors import InputError
from models.geometry.scene import read_json_file
from models.geometry.world import WorldModel

MISSION_VERSION = 1
_TOP_KEYS = ("version", "parts")
_PART_KEYS = ("part", "grasp_axis")

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class PartRequest:
    """One entry of a mission file, before it is matched to a world model."""

    part: str | int  # a part's name, or its index in the world model's parts
    grasp_axis_local: Vec3 | None = None  # unit, in the part's frame; None: the world's


@dataclass(frozen=True)
class MissionFile:
    parts: tuple[PartRequest, ...]


@dataclass(frozen=True)
class Part:
    """A part the mission takes, matched to the world model."""

    index: int  # into WorldModel.targets
    name: str
    grasp_axis_local: Vec3 | None = None  # None: the world model's


def load_mission_file(path: pathlib.Path | str) -> MissionFile:
    """Read and validate a mission file; a missing file or bad JSON is an InputError naming
    `mission`."""
    return parse_mission_file(read_json_file(path, "mission"))


def parse_mission_file(obj: object) -> MissionFile:
    if not isinstance(obj, Mapping):
        raise InputError("mission", type(obj).__name__, "an object with keys version, parts")
    for key in obj:
        if key not in _TOP_KEYS:
            raise InputError(f"mission.{key}", obj[key],
                             f"no such key; valid keys here: {', '.join(_TOP_KEYS)}")
    version = obj.get("version", MISSION_VERSION)
    if isinstance(version, bool) or version != MISSION_VERSION:
        raise InputError("mission.version", version, str(MISSION_VERSION))
    parts = obj.get("parts")
    if not isinstance(parts, list) or not parts:
        raise InputError("mission.parts", parts, "a non-empty list of {part, grasp_axis?}")
    return MissionFile(tuple(_request(raw, f"mission.parts[{i}]") for i, raw in enumerate(parts)))


def _request(raw: object, path: str) -> PartRequest:
    if not isinstance(raw, Mapping):
        raise InputError(path, raw, "an object with keys part, grasp_axis (optional)")
    for key in raw:
        if key not in _PART_KEYS:
            raise InputError(f"{path}.{key}", raw[key],
                             f"no such key; valid keys here: {', '.join(_PART_KEYS)}")
    if "part" not in raw:
        raise InputError(f"{path}.part", None, "a required field (missing): a part's name or "
                         "index in the world model's parts")
    ref = raw["part"]
    if isinstance(ref, bool) or not (isinstance(ref, int) and ref >= 0
                                     or isinstance(ref, str) and ref.strip()):
        raise InputError(f"{path}.part", ref, "a part's name or its index (0, 1, ...) in the "
                         "world model's parts")
    axis = None
    if "grasp_axis" in raw:
        axis = _axis(raw["grasp_axis"], f"{path}.grasp_axis")
    return PartRequest(ref, axis)


def _axis(value: object, field: str) -> Vec3:
    accepted = "a non-zero 3-vector in the part's frame (its removal direction)"
    if not isinstance(value, list) or len(value) != 3 or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        raise InputError(field, value, accepted)
    a = np.asarray(value, dtype=float)
    norm = float(np.linalg.norm(a))
    if not np.all(np.isfinite(a)) or norm < 1e-9:
        raise InputError(field, value, accepted)
    x, y, z = (float(v) for v in a / norm)
    return (x, y, z)


def resolve_parts(mission: MissionFile | None, world: WorldModel) -> tuple[Part, ...]:
    """The parts to take, matched to the world model; None: every part, in order."""
    names = world.target_names
    if mission is None:
        return tuple(Part(k, n) for k, n in enumerate(names))
    accepted = (f"one of the world model's parts: {', '.join(names)} "
                f"(or its index 0 .. {len(names) - 1})")
    out: list[Part] = []
    for i, req in enumerate(mission.parts):
        field = f"mission.parts[{i}].part"
        if isinstance(req.part, int):
            if req.part >= len(names):
                raise InputError(field, req.part, accepted)
            index = req.part
        else:
            found = world.part_index(req.part)
            if found is None:
                raise InputError(field, req.part, accepted)
            index = found
        if any(p.index == index for p in out):
            raise InputError(field, req.part, f"each part once ({names[index]} is already "
                             "listed)")
        out.append(Part(index, names[index], req.grasp_axis_local))
    return tuple(out)
