"""The rig's world model, parsed once: what the robot knows of its rack before it sees the wire.

A rig serves its world model as a scene-file object without `wire` (docs/contracts.md, "Scene
file"; the sim's `world` key, a real rig's world file). `parse_world_model` validates it into a
`WorldModel` at connect; skills then get a `Scene` with the estimated wire added
(`scene_with_wire`), never one rebuilt from a dict. All SI, world frame.

A rack may hold several parts (`targets` in the world file, docs/world-model.md): the model
keeps them all (`targets`, `target_names`), its scene's `target` is the first (as every world
file had it) and the others stand in the scene as obstacles the arms keep clear of.
`for_part(k)` is the same world seen for part k: that part the scene's target, every other
part an obstacle, where it is seated or where it was let go after its extraction.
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
    TARGET_KEYS,
    UNITS,
    Box,
    Scene,
    Sphere,
    Target,
    parse_scene,
    parse_target,
    parse_wire,
    quat_to_matrix,
    read_json_file,
)
from models.geometry.scene_fields import mapping, number, quat, require, vector

F64 = npt.NDArray[np.float64]
FIXTURE_PREFIX = "gland"  # obstacles named gland*: the boxes that hold the wire's ends
CAMERA_SOURCES = ("nominal", "calibrated")
_CAMERA_KEYS = ("position", "quat_wxyz", "source", "residual_px", "poses")
_TOLERANCE_KEYS = ("fixtures", "target", "camera_position", "camera_rotation_deg")
MAX_TOLERANCE_M = 0.05  # a rack built to worse than 5 cm is not a CAD model
MAX_TOLERANCE_DEG = 10.0
PART_OBSTACLE_PREFIX = "part:"  # the scene's obstacle standing for another part: part:<name>
MAX_PARTS = 16  # a world file's `targets`: more is a file that lists something else


@dataclass(frozen=True)
class CameraMount:
    """Where the colour sensor's optical frame (OpenCV axes: x right, y down, z forward) sits in
    the world: from CAD (`nominal`) or from `wireclear calibrate` (`calibrated`)."""

    T_world_rgb: F64  # (4, 4)
    source: str  # one of CAMERA_SOURCES
    residual_px: float | None = None  # calibration's RMS reprojection residual
    poses: int | None = None  # calibration poses the fiducial was seen in


@dataclass(frozen=True)
class Tolerances:
    """How far the built rack may sit off its CAD, per axis [m] and [deg] (1 sigma-ish bounds a
    user reads off the drawing; the planner and perception may use them as margins)."""

    fixtures_m: float = 0.0
    target_m: float = 0.0
    camera_position_m: float = 0.0
    camera_rotation_deg: float = 0.0


@dataclass(frozen=True)
class WorldModel:
    scene: Scene  # the world model's scene, with no wire
    source: Mapping[str, object]  # the object it was parsed from (read-only), as served
    camera: CameraMount | None = None  # None: the frames' own T_world_rgb is used
    tolerances: Tolerances = Tolerances()
    # every part in the rack, the first first (() : the scene's target alone), their names
    # (() : part_1, part_2, ...), and the obstacles that are not parts (() : the scene's)
    targets: tuple[Target, ...] = ()
    target_names: tuple[str, ...] = ()
    fixed_obstacles: tuple[Box | Sphere, ...] | None = None
    part: int = 0  # which of `targets` the scene's target is

    def __post_init__(self) -> None:
        # a model built from a scene alone has its one part (the defaults say what it has)
        if not self.targets:
            object.__setattr__(self, "targets", (self.scene.target,))
        if not self.target_names:
            object.__setattr__(self, "target_names",
                               tuple(default_part_name(k) for k in range(len(self.targets))))
        if self.fixed_obstacles is None:
            object.__setattr__(self, "fixed_obstacles", tuple(self.scene.obstacles))
        if len(self.target_names) != len(self.targets) or not 0 <= self.part < len(self.targets):
            raise InputError("world_model.targets", len(self.targets),
                             f"as many names ({len(self.target_names)}) as parts, and the "
                             f"part in view ({self.part}) one of them")

    @property
    def target(self) -> Target:
        """The part the scene is seen for (the first, but in a `for_part` view)."""
        return self.scene.target

    @property
    def target_name(self) -> str:
        return self.target_names[self.part]

    def part_index(self, name: str) -> int | None:
        """The index of the part named `name`, or None."""
        return self.target_names.index(name) if name in self.target_names else None

    def for_part(self, index: int, grasp_axis_local: npt.ArrayLike | None = None,
                 let_go: Mapping[int, npt.ArrayLike] | None = None) -> WorldModel:
        """This world seen for part `index`: that part the scene's target (with its grasp axis,
        or `grasp_axis_local` in its own frame: a mission file's), every other part an
        obstacle, seated, or centred where `let_go` says it was let go [m] (a part pulled out
        on its guide stays there). `targets` keep the parts as the world file has them."""
        if isinstance(index, bool) or not isinstance(index, int) \
                or not 0 <= index < len(self.targets):
            raise InputError("part", index, f"an index of the world model's parts, 0 .. "
                             f"{len(self.targets) - 1}")
        part = self.targets[index]
        if grasp_axis_local is not None:
            axis = np.asarray(grasp_axis_local, dtype=float)
            part = dataclasses.replace(part, grasp_axis_local=_unit_axis(axis))
        moved = dict(let_go or {})
        others: list[Box | Sphere] = []
        for k, other in enumerate(self.targets):
            if k == index:
                continue
            centre = np.asarray(moved.get(k, other.position_m), dtype=float)
            others.append(part_box(self.target_names[k], other, centre))
        scene = dataclasses.replace(self.scene, target=part,
                                    obstacles=(*(self.fixed_obstacles or ()), *others))
        return dataclasses.replace(self, scene=scene, part=index)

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


def default_part_name(index: int) -> str:
    return f"part_{index + 1}"


def part_box(name: str, part: Target, centre_m: npt.ArrayLike) -> Box:
    """Another part as the scene's obstacle: its cube, centred at `centre_m` [m]."""
    c = np.array(centre_m, dtype=np.float64)
    c.flags.writeable = False
    return Box(PART_OBSTACLE_PREFIX + name, c, part.size_m, part.quat_wxyz)


def _unit_axis(axis: F64) -> F64:
    norm = float(np.linalg.norm(axis)) if axis.shape == (3,) else 0.0
    if not np.all(np.isfinite(axis)) or norm < 1e-9:
        raise InputError("grasp_axis", axis.tolist(), "a non-zero finite 3-vector in the "
                         "part's frame (the removal direction)")
    out = axis / norm
    out.flags.writeable = False
    return out


def camera_to_dict(mount: CameraMount) -> dict[str, object]:
    """The world file's `camera` object (metres) for a mount."""
    T = np.asarray(mount.T_world_rgb, dtype=float)
    out: dict[str, object] = {"position": [float(v) for v in T[:3, 3]],
                              "quat_wxyz": [float(v) for v in matrix_to_quat(T[:3, :3])],
                              "source": mount.source}
    if mount.residual_px is not None:
        out["residual_px"] = float(mount.residual_px)
    if mount.poses is not None:
        out["poses"] = int(mount.poses)
    return out


def matrix_to_quat(R: npt.ArrayLike) -> F64:
    """(3, 3) rotation -> unit quaternion [w, x, y, z] with w >= 0 (Shepperd's method)."""
    m = np.asarray(R, dtype=float)
    tr = float(np.trace(m))
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s,
                      (m[1, 0] - m[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-300))
        q = np.zeros(4)
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q = q / np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def with_camera(world: WorldModel, mount: CameraMount) -> dict[str, object]:
    """The world file's object with `camera` replaced by `mount` (what calibrate writes)."""
    out = dict(world.source)
    out["camera"] = _scaled_camera(camera_to_dict(mount), _scale(out))
    return out


def _scale(obj: Mapping[str, object]) -> float:
    units = obj.get("units", "m")
    return UNITS[units] if isinstance(units, str) and units in UNITS else 1.0


def _scaled_camera(cam: dict[str, object], scale: float) -> dict[str, object]:
    pos = cam["position"]
    if scale != 1.0 and isinstance(pos, list):
        cam = {**cam, "position": [float(v) / scale for v in pos]}
    return cam


def _parse_camera(obj: object, scale: float) -> CameraMount:
    cam = mapping(obj, "camera", _CAMERA_KEYS)
    p = vector(require(cam, "position", "camera"), "camera.position", 3) * scale
    q = quat(require(cam, "quat_wxyz", "camera"), "camera.quat_wxyz")
    source = cam.get("source", "nominal")
    if source not in CAMERA_SOURCES:
        raise InputError("camera.source", source, " | ".join(CAMERA_SOURCES))
    residual = None
    if "residual_px" in cam:
        residual = number(cam["residual_px"], "camera.residual_px")
        if residual < 0:
            raise InputError("camera.residual_px", cam["residual_px"], "a number >= 0")
    poses = cam.get("poses")
    if poses is not None and (isinstance(poses, bool) or not isinstance(poses, int)
                              or poses < 1):
        raise InputError("camera.poses", poses, "a positive integer")
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(q)
    T[:3, 3] = p
    T.flags.writeable = False
    return CameraMount(T, str(source), residual, poses)


def _parse_tolerances(obj: object, scale: float) -> Tolerances:
    tol = mapping(obj, "tolerances", _TOLERANCE_KEYS)
    values: dict[str, float] = {}
    for key in _TOLERANCE_KEYS:
        if key not in tol:
            continue
        v = number(tol[key], f"tolerances.{key}")
        is_deg = key.endswith("_deg")
        limit = MAX_TOLERANCE_DEG if is_deg else MAX_TOLERANCE_M
        v_si = v if is_deg else v * scale
        if not 0.0 <= v_si <= limit:
            accepted = f"0 .. {limit:g} deg" if is_deg else \
                f"0 .. {limit / scale:g} (in the file's units)"
            raise InputError(f"tolerances.{key}", tol[key], accepted)
        values[key] = v_si
    return Tolerances(fixtures_m=values.get("fixtures", 0.0), target_m=values.get("target", 0.0),
                      camera_position_m=values.get("camera_position", 0.0),
                      camera_rotation_deg=values.get("camera_rotation_deg", 0.0))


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
    raw = {str(k): v for k, v in obj.items()
           if k not in ("wire", "camera", "tolerances", "targets")}
    raw.setdefault("version", SCENE_VERSION)
    listed = obj.get("targets")
    if listed is not None and "target" not in raw and isinstance(listed, list) and listed \
            and isinstance(listed[0], Mapping):
        # `targets` alone: the first part is the scene's target, as `target` would say
        raw["target"] = {k: v for k, v in listed[0].items() if k != "name"}
    scene = parse_scene(raw)
    scale = _scale(raw)
    camera = _parse_camera(obj["camera"], scale) if "camera" in obj else None
    tolerances = _parse_tolerances(obj["tolerances"], scale) if "tolerances" in obj \
        else Tolerances()
    source = MappingProxyType(dict(obj))
    if listed is None:
        return WorldModel(scene=scene, source=source, camera=camera, tolerances=tolerances)
    targets, names = _parse_targets(listed, scale, scene.target)
    fixed = tuple(scene.obstacles)
    taken = {ob.name for ob in fixed}
    for name in names:
        if PART_OBSTACLE_PREFIX + name in taken:
            raise InputError("obstacles", PART_OBSTACLE_PREFIX + name,
                             f"no obstacle named {PART_OBSTACLE_PREFIX}<a part's name> (the "
                             "name the other parts take as obstacles)")
    others = tuple(part_box(n, t, t.position_m) for n, t in zip(names[1:], targets[1:],
                                                                 strict=True))
    scene = dataclasses.replace(scene, obstacles=(*fixed, *others))
    return WorldModel(scene=scene, source=source, camera=camera, tolerances=tolerances,
                      targets=targets, target_names=names, fixed_obstacles=fixed)


def _parse_targets(listed: object, scale: float, first: Target,
                   ) -> tuple[tuple[Target, ...], tuple[str, ...]]:
    """A world file's `targets`: every part, the first the same as `target` (when both are
    given). Names default to part_1, part_2, ...; they are unique non-empty strings."""
    if not isinstance(listed, list) or not 1 <= len(listed) <= MAX_PARTS:
        raise InputError("targets", listed, f"a list of 1 .. {MAX_PARTS} parts, each "
                         "{name?, position, quat_wxyz, size, grasp_axis} (the first is `target`)")
    targets: list[Target] = []
    names: list[str] = []
    for i, raw in enumerate(listed):
        path = f"targets[{i}]"
        targets.append(parse_target(raw, scale, path, ("name", *TARGET_KEYS)))
        name = raw.get("name", default_part_name(i)) if isinstance(raw, Mapping) else None
        if not isinstance(name, str) or not name.strip() or name in names:
            raise InputError(f"{path}.name", name, "a non-empty name no other part has")
        names.append(name)
    t0 = targets[0]
    same = all(np.allclose(a, b, rtol=0.0, atol=1e-9) for a, b in (
        (t0.position_m, first.position_m), (t0.quat_wxyz, first.quat_wxyz),
        (t0.size_m, first.size_m), (t0.grasp_axis_local, first.grasp_axis_local)))
    if not same:
        raise InputError("targets[0]", listed[0], "the same part as `target` (the first part; "
                         "or leave `target` out)")
    return tuple(targets), tuple(names)
