"""Collision checking between the environment and K candidate wires (thesis 3.4.5) with FCL.

Two groups, as in the thesis: the environment (panel, floor, target, obstacles; boxes and
spheres made with `make_box` / `make_sphere`) and the wire (one sphere of the wire's radius per
node, for all K candidates at once). Each group lives in an FCL DynamicAABBTree broadphase
manager and the two managers are collided against each other in one call; a callback collects
every (environment object, candidate, node) pair. There is no pairwise Python loop over objects.

The wire manager is built once for a given (K, nodes) shape and reused: a new batch only moves
the spheres (`setTranslation`) and refits the tree (`update`).

Decisions:
- The two fixed end nodes are not checked: they sit in the cable glands, which are mounted on
  the panel, and never move. Every other node is checked against everything, panel included.
- A sphere touching an object counts as a collision: spheres are inflated by
  `contact_tolerance_m` (0.1 mm by default) so that exact contact is reported deterministically,
  while a gap of 1 mm is not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np
from numpy.typing import NDArray

from models.geometry.scene import Box, Scene, Sphere

FloatArray = NDArray[np.float64]
FLOOR_THICKNESS_M = 1.0
FLOOR_EXTENT_M = 20.0
DEFAULT_CONTACT_TOLERANCE_M = 1e-4


class CollisionGroup:
    """A named set of FCL boxes and spheres in one broadphase manager (the thesis's class)."""

    def __init__(self) -> None:
        self._objects: list[fcl.CollisionObject] = []
        self._names: list[str] = []
        self._geometry_index: dict[int, int] = {}
        self._geometries: list[fcl.CollisionGeometry] = []  # keeps ids valid
        self._manager: fcl.DynamicAABBTreeCollisionManager | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._names)

    def make_box(self, name: str, center_m: Sequence[float] | FloatArray,
                 size_m: Sequence[float] | FloatArray,
                 R_world_box: FloatArray | None = None) -> None:
        sx, sy, sz = (float(s) for s in size_m)
        rot = np.eye(3) if R_world_box is None else np.asarray(R_world_box, dtype=float)
        self._add(name, fcl.Box(sx, sy, sz), fcl.Transform(rot, np.asarray(center_m, float)))

    def make_sphere(self, name: str, center_m: Sequence[float] | FloatArray,
                    radius_m: float) -> None:
        self._add(name, fcl.Sphere(float(radius_m)),
                  fcl.Transform(np.asarray(center_m, dtype=float)))

    def _add(self, name: str, geometry: fcl.CollisionGeometry, tf: fcl.Transform) -> None:
        self._geometry_index[id(geometry)] = len(self._objects)
        self._objects.append(fcl.CollisionObject(geometry, tf))
        self._names.append(name)
        self._geometries.append(geometry)
        self._manager = None

    def index_of_geometry(self, geometry: object) -> int | None:
        return self._geometry_index.get(id(geometry))

    def manager(self) -> fcl.DynamicAABBTreeCollisionManager:
        if self._manager is None:
            manager = fcl.DynamicAABBTreeCollisionManager()
            manager.registerObjects(self._objects)
            manager.setup()
            self._manager = manager
        return self._manager


def environment_from_scene(scene: Scene) -> CollisionGroup:
    """Panel, floor (a slab under z = floor), target box and obstacles."""
    env = CollisionGroup()
    env.make_box("panel", scene.panel.center_m, scene.panel.size_m, scene.panel.R_world_box)
    env.make_box("floor", [0.0, 0.0, scene.floor_z_m - FLOOR_THICKNESS_M / 2],
                 [FLOOR_EXTENT_M, FLOOR_EXTENT_M, FLOOR_THICKNESS_M])
    t = scene.target
    env.make_box("target", t.position_m, t.size_m, t.R_world_target)
    for ob in scene.obstacles:
        if isinstance(ob, Box):
            env.make_box(ob.name, ob.center_m, ob.size_m, ob.R_world_box)
        elif isinstance(ob, Sphere):
            env.make_sphere(ob.name, ob.center_m, ob.radius_m)
    return env


@dataclass(frozen=True)
class CollisionReport:
    hits: tuple[tuple[str, ...], ...]  # per candidate: names of the objects it touches, sorted
    pairs: tuple[tuple[int, int, str], ...]  # (candidate, node index, object name), sorted

    @property
    def collides(self) -> NDArray[np.bool_]:
        return np.array([bool(h) for h in self.hits], dtype=bool)


class WireCollisionChecker:
    """Checks (K, N, 3) candidate wires against an environment group in one broadphase call."""

    def __init__(self, env: CollisionGroup, radius_m: float,
                 contact_tolerance_m: float = DEFAULT_CONTACT_TOLERANCE_M,
                 skip_end_nodes: bool = True) -> None:
        self.env = env
        self.sphere_radius_m = float(radius_m) + float(contact_tolerance_m)
        self.skip_end_nodes = skip_end_nodes
        self._shape: tuple[int, int] | None = None
        self._objects: list[fcl.CollisionObject] = []
        self._slot_of_geometry: dict[int, int] = {}
        self._geometries: list[fcl.Sphere] = []
        self._nodes: NDArray[np.intp] = np.zeros(0, dtype=np.intp)
        self._manager: fcl.DynamicAABBTreeCollisionManager | None = None
        self._request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)

    def checked_nodes(self, n_nodes: int) -> NDArray[np.intp]:
        return np.arange(1, n_nodes - 1) if self.skip_end_nodes else np.arange(n_nodes)

    def _build(self, positions: FloatArray) -> None:
        k, n, _ = positions.shape
        self._nodes = self.checked_nodes(n)
        self._objects, self._geometries, self._slot_of_geometry = [], [], {}
        for slot, p in enumerate(positions[:, self._nodes].reshape(-1, 3)):
            geometry = fcl.Sphere(self.sphere_radius_m)
            self._geometries.append(geometry)
            self._slot_of_geometry[id(geometry)] = slot
            self._objects.append(fcl.CollisionObject(geometry, fcl.Transform(p)))
        manager = fcl.DynamicAABBTreeCollisionManager()
        manager.registerObjects(self._objects)
        manager.setup()
        self._manager = manager
        self._shape = (k, n)

    def _move(self, positions: FloatArray) -> None:
        for obj, p in zip(self._objects, positions[:, self._nodes].reshape(-1, 3), strict=True):
            obj.setTranslation(p)
        if self._manager is not None:
            self._manager.update()

    def check(self, positions_m: FloatArray) -> CollisionReport:
        positions = np.ascontiguousarray(positions_m, dtype=float)
        if positions.ndim != 3 or positions.shape[2] != 3:
            raise ValueError(f"positions must be (K, N, 3), got {positions.shape}")
        k, n, _ = positions.shape
        if self._shape != (k, n):
            self._build(positions)
        else:
            self._move(positions)
        found: set[tuple[int, int]] = set()  # (wire slot, env index)
        request = self._request
        env = self.env

        def callback(o1: fcl.CollisionObject, o2: fcl.CollisionObject, _data: object) -> bool:
            result = fcl.CollisionResult()
            if fcl.collide(o1, o2, request, result) and result.contacts:
                c = result.contacts[0]
                env_i = env.index_of_geometry(c.o1)
                slot = self._slot_of_geometry.get(id(c.o2))
                if env_i is None:
                    env_i = env.index_of_geometry(c.o2)
                    slot = self._slot_of_geometry.get(id(c.o1))
                if env_i is not None and slot is not None:
                    found.add((slot, env_i))
            return False  # keep going: we want every pair

        if self._manager is not None:
            env.manager().collide(self._manager, None, callback)
        per_candidate = max(len(self._nodes), 1)
        names = env.names
        pairs = sorted(
            (slot // per_candidate, int(self._nodes[slot % per_candidate]), names[env_i])
            for slot, env_i in found
        )
        hits = [sorted({name for cand, _node, name in pairs if cand == kk}) for kk in range(k)]
        return CollisionReport(tuple(tuple(h) for h in hits), tuple(pairs))
