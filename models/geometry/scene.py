"""The scene file (docs/contracts.md "Scene file"): panel, floor, obstacles, target, end-effector
footprint and wire nodes, validated by hand into frozen dataclasses.

Every error is an `InputError` naming the field path (`target.grasp_axis`), the value and what
is accepted. Lengths are converted to metres on reading (`units` is "m" or "in"); everything in
a `Scene` is SI. Decisions:
- unknown keys are rejected at every level (a typo must not silently fall back to a default);
- a quaternion whose norm is within 1e-3 of 1 is normalised (rounding in hand-written files),
  anything else (including zero) is rejected;
- `grasp_axis` may have any non-zero length and is normalised;
- `floor` and `obstacles` are optional (floor at z = 0, no obstacles); `wire` is optional so the
  same schema is the rig's world model, but planning requires it.
"""

from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from models.errors import InputError
from models.geometry.scene_fields import (
    IDENTITY,
    frozen,
    mapping,
    number,
    positive,
    quat,
    require,
    vector,
)

FloatArray = NDArray[np.float64]

SCENE_VERSION = 1
UNITS = {"m": 1.0, "in": 0.0254}
RESERVED_NAMES = ("panel", "floor", "target")
_TOP_KEYS = ("version", "units", "panel", "floor", "obstacles", "target", "end_effector", "wire")


@dataclass(frozen=True)
class Box:
    name: str
    center_m: FloatArray  # (3,) world
    size_m: FloatArray  # (3,) full edge lengths in the box frame
    quat_wxyz: FloatArray  # (4,) unit, R_world_box

    @property
    def R_world_box(self) -> FloatArray:
        return quat_to_matrix(self.quat_wxyz)


@dataclass(frozen=True)
class Sphere:
    name: str
    center_m: FloatArray  # (3,)
    radius_m: float


@dataclass(frozen=True)
class Target:
    position_m: FloatArray  # (3,) origin of the target frame (cube centre), world
    quat_wxyz: FloatArray  # (4,) unit, R_world_target
    size_m: FloatArray  # (3,) edge lengths along the target's local axes
    grasp_axis_local: FloatArray  # (3,) unit, removal direction in the target frame

    @property
    def R_world_target(self) -> FloatArray:
        return quat_to_matrix(self.quat_wxyz)

    @property
    def grasp_axis_world(self) -> FloatArray:
        """Unit normal n of the target plane (eq 36), pointing out of the panel."""
        axis: FloatArray = self.R_world_target @ self.grasp_axis_local
        return axis / float(np.linalg.norm(axis))


@dataclass(frozen=True)
class EndEffector:
    width_m: float  # along the target plane's u axis
    height_m: float  # along the target plane's v axis


@dataclass(frozen=True)
class Wire:
    nodes_m: FloatArray  # (N, 3) world, N >= 3
    radius_m: float


@dataclass(frozen=True)
class Scene:
    version: int
    panel: Box
    floor_z_m: float
    obstacles: tuple[Box | Sphere, ...]
    target: Target
    end_effector: EndEffector
    wire: Wire | None


def quat_to_matrix(q_wxyz: FloatArray) -> FloatArray:
    w, x, y, z = (float(c) for c in q_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


# ---------------------------------------------------------------- reading


def read_json_file(path: pathlib.Path | str, field: str) -> object:
    """A JSON file's object; a missing file or bad JSON is an InputError naming `field`."""
    path = pathlib.Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(field, str(path), f"a readable JSON file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise InputError(field, str(path), f"a UTF-8 JSON file (byte {exc.start})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            field, str(path), f"valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
        ) from None
    except RecursionError:
        raise InputError(field, str(path), "JSON nested less deeply") from None


def load_scene(path: pathlib.Path | str) -> Scene:
    """Read and validate a scene file. Missing file or bad JSON is an InputError too."""
    return parse_scene(read_json_file(path, "scene"))


def parse_scene(obj: object) -> Scene:
    top = mapping(obj, "scene", _TOP_KEYS)
    version = require(top, "version", "scene")
    if isinstance(version, bool) or version != SCENE_VERSION:
        raise InputError("version", version, f"{SCENE_VERSION}")
    units = require(top, "units", "scene")
    if not isinstance(units, str) or units not in UNITS:
        raise InputError("units", units, " or ".join(f'"{u}"' for u in UNITS))
    scale = UNITS[units]

    panel_obj = mapping(require(top, "panel", "scene"), "panel", ("center", "size", "quat_wxyz"))
    panel = _box(panel_obj, "panel", "panel", scale)

    floor_z = 0.0
    if "floor" in top:
        floor_obj = mapping(top["floor"], "floor", ("z",))
        floor_z = number(require(floor_obj, "z", "floor"), "floor.z") * scale

    obstacles: list[Box | Sphere] = []
    raw_obstacles = top.get("obstacles", [])
    if not isinstance(raw_obstacles, list):
        raise InputError("obstacles", raw_obstacles, "a list of box or sphere objects")
    seen: set[str] = set()
    for i, raw in enumerate(raw_obstacles):
        obstacles.append(_obstacle(raw, f"obstacles[{i}]", scale, seen))

    target = _target(require(top, "target", "scene"), scale)

    ee_obj = mapping(require(top, "end_effector", "scene"), "end_effector", ("width", "height"))
    end_effector = EndEffector(
        width_m=positive(require(ee_obj, "width", "end_effector"), "end_effector.width") * scale,
        height_m=positive(require(ee_obj, "height", "end_effector"), "end_effector.height")
        * scale,
    )

    wire = parse_wire(top["wire"], scale) if "wire" in top else None
    return Scene(SCENE_VERSION, panel, floor_z, tuple(obstacles), target, end_effector, wire)


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The scene as a JSON-ready object in metres (parse_scene of it gives the scene back)."""

    def box(b: Box) -> dict[str, Any]:
        return {"center": b.center_m.tolist(), "size": b.size_m.tolist(),
                "quat_wxyz": b.quat_wxyz.tolist()}

    obstacles: list[dict[str, Any]] = []
    for ob in scene.obstacles:
        if isinstance(ob, Box):
            obstacles.append({"name": ob.name, "type": "box", **box(ob)})
        else:
            obstacles.append({"name": ob.name, "type": "sphere", "center": ob.center_m.tolist(),
                              "radius": ob.radius_m})
    t = scene.target
    out: dict[str, Any] = {
        "version": scene.version,
        "units": "m",
        "panel": box(scene.panel),
        "floor": {"z": scene.floor_z_m},
        "obstacles": obstacles,
        "target": {"position": t.position_m.tolist(), "quat_wxyz": t.quat_wxyz.tolist(),
                   "size": t.size_m.tolist(), "grasp_axis": t.grasp_axis_local.tolist()},
        "end_effector": {"width": scene.end_effector.width_m,
                         "height": scene.end_effector.height_m},
    }
    if scene.wire is not None:
        out["wire"] = {"nodes": scene.wire.nodes_m.tolist(), "radius": scene.wire.radius_m}
    return out


# ---------------------------------------------------------------- pieces


def _box(obj: dict[str, Any], name: str, path: str, scale: float) -> Box:
    center = vector(require(obj, "center", path), f"{path}.center", 3) * scale
    size = vector(require(obj, "size", path), f"{path}.size", 3) * scale
    if np.any(size <= 0):
        raise InputError(f"{path}.size", obj["size"], "three positive edge lengths")
    q = quat(obj["quat_wxyz"], f"{path}.quat_wxyz") if "quat_wxyz" in obj else IDENTITY
    return Box(name, frozen(center), frozen(size), q)


def _obstacle(raw: object, path: str, scale: float, seen: set[str]) -> Box | Sphere:
    obj = mapping(raw, path, ("name", "type", "center", "size", "radius", "quat_wxyz"))
    name = require(obj, "name", path)
    if not isinstance(name, str) or not name or name in RESERVED_NAMES or name in seen:
        raise InputError(f"{path}.name", name,
                         f"a non-empty unique string other than {', '.join(RESERVED_NAMES)}")
    seen.add(name)
    kind = require(obj, "type", path)
    if kind == "box":
        if "radius" in obj:
            raise InputError(f"{path}.radius", obj["radius"], "no radius on a box (use size)")
        return _box(obj, name, path, scale)
    if kind == "sphere":
        for key in ("size", "quat_wxyz"):
            if key in obj:
                raise InputError(f"{path}.{key}", obj[key], "only name, type, center, radius")
        center = vector(require(obj, "center", path), f"{path}.center", 3) * scale
        radius = positive(require(obj, "radius", path), f"{path}.radius") * scale
        return Sphere(name, frozen(center), radius)
    raise InputError(f"{path}.type", kind, '"box" or "sphere"')


TARGET_KEYS = ("position", "quat_wxyz", "size", "grasp_axis")


def _target(raw: object, scale: float) -> Target:
    return parse_target(raw, scale)


def parse_target(raw: object, scale: float, path: str = "target",
                 keys: tuple[str, ...] = TARGET_KEYS) -> Target:
    """A target object (`target`, or one of a world file's `targets` at `path`); `keys`: the
    keys allowed (a world file's parts may also have a `name`, read by the caller)."""
    obj = mapping(raw, path, keys)
    position = vector(require(obj, "position", path), f"{path}.position", 3) * scale
    q = quat(require(obj, "quat_wxyz", path), f"{path}.quat_wxyz")
    size = vector(require(obj, "size", path), f"{path}.size", 3) * scale
    if np.any(size <= 0):
        raise InputError(f"{path}.size", obj["size"], "three positive edge lengths")
    axis = vector(require(obj, "grasp_axis", path), f"{path}.grasp_axis", 3)
    return Target(frozen(position), q, frozen(size), unit_grasp_axis(axis, f"{path}.grasp_axis",
                                                                      obj["grasp_axis"]))


def unit_grasp_axis(axis: FloatArray, field: str, given: object) -> FloatArray:
    """A grasp axis of any non-zero length, normalised (read-only)."""
    norm = float(np.linalg.norm(axis))
    if norm < 1e-9:
        raise InputError(field, given,
                         "a non-zero 3-vector in the target frame (the removal direction)")
    return frozen(axis / norm)


def parse_wire(raw: object, scale: float) -> Wire:
    obj = mapping(raw, "wire", ("nodes", "radius"))
    nodes_raw = require(obj, "nodes", "wire")
    if not isinstance(nodes_raw, list) or len(nodes_raw) < 3:
        shown = f"{len(nodes_raw)} nodes" if isinstance(nodes_raw, list) else nodes_raw
        raise InputError("wire.nodes", shown, "a list of at least 3 [x, y, z] nodes")
    nodes = np.stack([vector(p, f"wire.nodes[{i}]", 3) for i, p in enumerate(nodes_raw)]) * scale
    seg = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    bad = np.flatnonzero(seg < 1e-9)
    if bad.size:
        i = int(bad[0])
        raise InputError(f"wire.nodes[{i + 1}]", nodes_raw[i + 1],
                         f"a node distinct from wire.nodes[{i}] (zero-length segment)")
    radius = positive(require(obj, "radius", "wire"), "wire.radius") * scale
    return Wire(frozen(nodes), radius)
