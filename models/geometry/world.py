"""The rig's world model, parsed once: what the robot knows of its rack before it sees the wire.

A rig serves its world model as a scene-file object without `wire` (docs/contracts.md, "Scene
file"; the sim's `world` key, a real rig's world file). `parse_world_model` validates it into a
`WorldModel` at connect; skills then get a `Scene` with the estimated wire added
(`scene_with_wire`), never one rebuilt from a dict. All SI, world frame.
"""

from __future__ import annotations

import dataclasses
import pathlib
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.geometry.scene import (
    SCENE_VERSION,
    Box,
    Scene,
    Target,
    parse_scene,
    parse_wire,
    read_json_file,
)

F64 = npt.NDArray[np.float64]
FIXTURE_PREFIX = "gland"  # obstacles named gland*: the boxes that hold the wire's ends


@dataclass(frozen=True)
class WorldModel:
    scene: Scene  # the world model's scene, with no wire
    source: Mapping[str, object]  # the object it was parsed from (read-only), as served

    @property
    def target(self) -> Target:
        return self.scene.target

    @property
    def target_position_m(self) -> F64:
        """(3,) the target frame's origin (the cube's centre), world [m]."""
        return np.asarray(self.scene.target.position_m, dtype=float)

    @property
    def grasp_axis_world(self) -> F64:
        """(3,) unit, the target's removal direction (out of the panel)."""
        return np.asarray(self.scene.target.grasp_axis_world, dtype=float)

    @property
    def panel(self) -> Box:
        return self.scene.panel

    def fixture_boxes_m(self) -> F64:
        """(k, 2, 3) lower and upper corners of the wire's end fixtures (world-aligned boxes
        named `gland*`)."""
        out = [np.stack([ob.center_m - ob.size_m / 2.0, ob.center_m + ob.size_m / 2.0])
               for ob in self.scene.obstacles
               if isinstance(ob, Box) and ob.name.startswith(FIXTURE_PREFIX)]
        return np.asarray(out, dtype=np.float64).reshape(-1, 2, 3)

    def scene_with_wire(self, nodes_m: npt.ArrayLike, radius_m: float) -> Scene:
        """The scene planners and checkers take: this world with the wire (N, 3) [m] in it,
        validated as a scene file's wire is (at least 3 nodes, no zero-length segment)."""
        nodes = np.asarray(nodes_m, dtype=float).tolist()
        wire = parse_wire({"nodes": nodes, "radius": radius_m}, 1.0)
        return dataclasses.replace(self.scene, wire=wire)


def load_world_model(path: pathlib.Path | str) -> WorldModel:
    """Read and validate a world file (docs/world-model.md). A missing file or bad JSON is an
    InputError naming `world` too."""
    return parse_world_model(read_json_file(path, "world"))


def parse_world_model(obj: object) -> WorldModel:
    """Validate a rig's world model (the scene-file schema; a `wire`, if any, is dropped: the
    wire is what the robot senses). An InputError names the field, the value and what is
    accepted."""
    if not isinstance(obj, Mapping):
        raise InputError("world_model", type(obj).__name__, "a scene-file object (a mapping)")
    raw = {str(k): v for k, v in obj.items() if k != "wire"}
    raw.setdefault("version", SCENE_VERSION)
    scene = parse_scene(raw)
    return WorldModel(scene=scene, source=MappingProxyType(dict(obj)))
