"""Collision checks of both arms against the environment, the wire and each other.

Link shapes come from the URDF's collision elements: each cylinder becomes a capsule of the same
radius and length (the caps add a margin of one radius at the ends), each box stays a box. The
environment is the scene's FCL group (`models.geometry.collision.environment_from_scene`: panel,
floor, target, obstacles); the wire, when given, is one sphere of the wire radius per node. The
bases are not checked against the environment (they stand on the floor by construction).

Allowed contacts: a side's gripper and fingers may touch the wire when that side holds it
(`holding_wire`) and the target when it grasps it (`grasping_target`).

A configuration also needs placo's collision pairs (`collisions.json`: arm-arm and arm-self, on
the URDF's own cylinders and boxes) at distance >= 0, and the arm-arm ones at
>= `ARM_ARM_CLEARANCE_M`.

A path is checked at joint-space steps small enough that no point of the arm moves more than
`max_step_m` (1 cm) between checks, from a conservative bound on the distance of any arm point
from each joint axis.

How (issue 20; `models.motion.reference` keeps the checker this replaced, placo FK, one
python-fcl broadphase call and two placo distance calls per sample, ~1 ms a configuration):
every shape (and the carried box) is wrapped in a bounding capsule; the samples of a path are
placed in batches by a numpy FK of the URDF chain (`models.motion.arm_geometry`); each test (a
pair of shapes, a shape and an object, a shape and a run of wire spheres) is first bounded
over runs of consecutive samples (gap between axis-aligned boxes), then, where that does not
clear it, per sample (distance between the bounding capsules, or capsule and box or sphere);
only a test whose bound comes within `PREFILTER_SLACK_M` of its threshold runs exactly. The
exact tests are the reference's: python-fcl `collide` on the same FCL objects for contacts,
coal `distance` on placo's own geometry objects (what placo's `distances()` runs) for the
pairs. Tests that do not involve the moving arm run once per pose of the other arm. So every
sample gets the reference's verdict (tested on seeded random configurations, on paths, and
within nanometres of contact); a test is skipped only when a bound proves it clear.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import coal
import fcl
import numpy as np
import numpy.typing as npt

from models.errors import InputError
from models.geometry.collision import CollisionGroup
from models.motion.arm_geometry import (
    ArmChainFK,
    bounding_capsule,
    point_segment_distance,
    rpy_matrix,
    segment_box_lower_bound,
    segment_segment_distance,
)
from models.robot.arm_side import SIDES, Side
from models.robot.kinematics import FINGERS, DualArmKinematics

# upper bound of the distance of any point of the arm distal to joint i from its axis [m]
REACH_BOUND_M = np.array([0.85, 0.85, 0.55, 0.25, 0.25, 0.15])
WireNodes = npt.NDArray[np.float64] | Sequence[npt.NDArray[np.float64]]
GRIPPER_LINKS = ("gripper_link", "left_finger_link", "right_finger_link")
NOT_VS_ENV = ("base_link",)
# A pair whose distance lower bound is this far beyond its threshold skips the exact test [m]:
# far more than the rounding of the bounds (~1e-15 m) and the exact tests' own tolerances
# (GJK ~1e-6 m), so a pair the exact test could call in contact is never skipped.
PREFILTER_SLACK_M = 1e-4
CHUNK_SAMPLES = 8  # consecutive path samples bounded together first (see _first_failure)
FIRST_BATCH = 16  # path samples placed in the first batch; each next batch twice as many
SPHERES_PER_CHUNK = 8  # consecutive wire spheres bounded by one sphere in the prefilter


@dataclass(frozen=True)
class LinkShape:
    link: str  # full URDF link name, e.g. "left_wrist_link"
    geometry: fcl.CollisionGeometry
    T_link_shape: npt.NDArray[np.float64]


def link_shapes(urdf_path: str) -> list[LinkShape]:
    out: list[LinkShape] = []
    for link in ET.parse(urdf_path).getroot().iter("link"):
        for col in link.iter("collision"):
            org = col.find("origin")
            xyz = [float(v) for v in (org.get("xyz", "0 0 0") if org is not None
                                      else "0 0 0").split()]
            rpy = [float(v) for v in (org.get("rpy", "0 0 0") if org is not None
                                      else "0 0 0").split()]
            T = np.eye(4)
            T[:3, :3] = rpy_matrix(*rpy)
            T[:3, 3] = xyz
            geo = col.find("geometry")
            if geo is None:
                continue
            box, cyl = geo.find("box"), geo.find("cylinder")
            g: fcl.CollisionGeometry
            if box is not None:
                g = fcl.Box(*[float(v) for v in box.get("size", "0 0 0").split()])
            elif cyl is not None:
                g = fcl.Capsule(float(cyl.get("radius", "0")), float(cyl.get("length", "0")))
            else:
                continue
            out.append(LinkShape(str(link.get("name")), g, T))
    return out


def _fcl_dims(g: fcl.CollisionGeometry) -> tuple[str, tuple[float, ...]]:
    if isinstance(g, fcl.Capsule):
        return "capsule", (float(g.radius), float(g.lz))
    if isinstance(g, fcl.Box):
        return "box", tuple(float(v) for v in g.side)
    if isinstance(g, fcl.Sphere):
        return "sphere", (float(g.radius),)
    return "other", ()


# The arms keep this far apart [m]: the checked shapes are the rig's own, and the servos track
# within a few mm (rig tests: tool point within 3 mm), so touching-but-not-penetrating plans
# became arm-arm contacts on the rig.
ARM_ARM_CLEARANCE_M = 0.01


@dataclass(frozen=True)
class CollisionResult:
    ok: bool
    hits: tuple[tuple[str, str], ...]  # (link, object) pairs in contact, sorted
    min_pair_distance_m: float  # placo collision pairs (arm-arm and arm-self)
    min_arm_arm_distance_m: float = math.inf  # the pairs that join the two arms


def path_samples(q_path: npt.ArrayLike, max_step_m: float = 0.01
                 ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.intp]]:
    """The configurations a path is checked at, (N, 6), and the waypoint index each belongs
    to: the first waypoint, then each segment subdivided so that no arm point moves more than
    max_step_m between samples (bound: sum |dq_i| x REACH_BOUND_M[i]), its end included.
    The samples are the reference's to the bit (`models.motion.reference`)."""
    path = np.asarray(q_path, dtype=np.float64)
    if path.ndim != 2 or path.shape[1] != 6:
        raise InputError("q_path", path.shape, "(K, 6) joint waypoints [rad]")
    if path.shape[0] == 0:
        return np.zeros((0, 6)), np.zeros(0, dtype=np.intp)
    # per segment the reference's dot of the same numbers (so the same rounding)
    steps = np.abs(path[1:] - path[:-1])
    n = np.array([max(math.ceil(float(d @ REACH_BOUND_M) / max_step_m), 1) for d in steps],
                 dtype=np.intp)
    seg = np.repeat(np.arange(1, path.shape[0]), n)
    k = np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n) + 1  # 1..n in each segment
    prev = path[seg - 1]
    frac = k / n[seg - 1]
    out = prev + (path[seg] - prev) * frac[:, None]
    return np.concatenate([path[:1], out]), np.concatenate([[0], seg]).astype(np.intp)


@dataclass(frozen=True)
class _Shape:
    """One arm collision shape, the `index`-th of all (left first, then right)."""
    index: int
    side: Side
    link: str
    link_index: int  # in the side's ArmChainFK.links
    R_link_shape: npt.NDArray[np.float64]
    p_link_shape_m: npt.NDArray[np.float64]
    cap_link_m: npt.NDArray[np.float64]  # (2, 3) ends of the bounding capsule's segment
    cap_radius_m: float
    vs_env: bool
    gripper: bool
    kind: str  # of the FCL geometry: "capsule" (radius, length) or "box" (size)
    dims: tuple[float, ...]


@dataclass(frozen=True)
class _Objects:
    """Static FCL objects (environment or wire) with what the prefilter needs."""
    objects: tuple[fcl.CollisionObject, ...]
    names: tuple[str, ...]
    box_index: npt.NDArray[np.intp]  # objects that are boxes ...
    box_R: npt.NDArray[np.float64]  # (B, 3, 3)
    box_c_m: npt.NDArray[np.float64]  # (B, 3)
    box_half_m: npt.NDArray[np.float64]  # (B, 3)
    sphere_index: npt.NDArray[np.intp]  # ... spheres ...
    sphere_c_m: npt.NDArray[np.float64]  # (S, 3)
    sphere_r_m: npt.NDArray[np.float64]  # (S,)
    other_index: npt.NDArray[np.intp]  # ... and anything else (always tested exactly)
    # the spheres in chunks of SPHERES_PER_CHUNK (in order): each chunk's bounding sphere
    chunk_c_m: npt.NDArray[np.float64]  # (C, 3)
    chunk_r_m: npt.NDArray[np.float64]  # (C,)


def _objects_table(objects: Sequence[fcl.CollisionObject], names: Sequence[str],
                   geometries: Sequence[fcl.CollisionGeometry | None]) -> _Objects:
    box_i, box_R, box_c, box_h, sph_i, sph_c, sph_r, oth = [], [], [], [], [], [], [], []
    for i, (o, g) in enumerate(zip(objects, geometries, strict=True)):
        kind, dims = _fcl_dims(g) if g is not None else ("other", ())
        if kind == "box":
            box_i.append(i)
            box_R.append(np.asarray(o.getRotation(), dtype=np.float64))
            box_c.append(np.asarray(o.getTranslation(), dtype=np.float64))
            box_h.append(0.5 * np.asarray(dims))
        elif kind == "sphere":
            sph_i.append(i)
            sph_c.append(np.asarray(o.getTranslation(), dtype=np.float64))
            sph_r.append(dims[0])
        else:
            oth.append(i)
    sc = np.asarray(sph_c, dtype=np.float64).reshape(-1, 3)
    sr = np.asarray(sph_r, dtype=np.float64)
    cc, cr = [], []
    for a in range(0, len(sph_i), SPHERES_PER_CHUNK):
        c = sc[a:a + SPHERES_PER_CHUNK].mean(axis=0)
        cc.append(c)
        cr.append(float((np.linalg.norm(sc[a:a + SPHERES_PER_CHUNK] - c, axis=1)
                         + sr[a:a + SPHERES_PER_CHUNK]).max()))
    return _Objects(tuple(objects), tuple(names), np.asarray(box_i, dtype=np.intp),
                    np.asarray(box_R, dtype=np.float64).reshape(-1, 3, 3),
                    np.asarray(box_c, dtype=np.float64).reshape(-1, 3),
                    np.asarray(box_h, dtype=np.float64).reshape(-1, 3),
                    np.asarray(sph_i, dtype=np.intp), sc, sr, np.asarray(oth, dtype=np.intp),
                    np.asarray(cc, dtype=np.float64).reshape(-1, 3),
                    np.asarray(cr, dtype=np.float64))


def _group_table(group: CollisionGroup) -> _Objects:
    """The group's objects in name order. The group keeps its geometries to itself; each
    object's is read back through a contact with a tiny probe sphere at the object's origin
    (inside every box and sphere the group can make), which is also how contacts name
    objects (`CollisionGroup.index_of_geometry`)."""
    names = group.names
    objects: list[fcl.CollisionObject | None] = [None] * len(names)
    geometries: list[fcl.CollisionGeometry | None] = [None] * len(names)
    request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
    probe_geometry = fcl.Sphere(1e-9)
    for o in group.manager().getObjects():
        probe = fcl.CollisionObject(probe_geometry, fcl.Transform(o.getTranslation()))
        res = fcl.CollisionResult()
        idx = None
        if fcl.collide(o, probe, request, res) and res.contacts:
            c = res.contacts[0]
            g = c.o1 if c.o1 is not probe_geometry else c.o2
            idx = group.index_of_geometry(g)
            if idx is not None:
                objects[idx], geometries[idx] = o, g
        if idx is None:
            raise InputError("collision group object", o.getTranslation(),
                             "a box or sphere containing its own origin")
    if any(o is None for o in objects):
        raise InputError("collision group", names, "one manager object per name")
    return _objects_table([o for o in objects if o is not None], names, geometries)


@dataclass(frozen=True)
class _Carried:
    side: Side
    obj: fcl.CollisionObject
    T_tool_object: npt.NDArray[np.float64]
    cap_tool_m: npt.NDArray[np.float64]  # (2, 3) bounding capsule segment in the tool frame
    cap_radius_m: float

    @property
    def cap_tool_h(self) -> npt.NDArray[np.float64]:
        """The segment's ends as homogeneous columns (4, 2)."""
        return np.vstack([self.cap_tool_m.T, np.ones((1, 2))])


# kinds of test: what a pair's second member j is, and which exact test settles it
ARM_ARM = 0  # another mover; FCL contact
PLACO = 1  # another mover; coal distance on placo's geometry against the threshold
ENV_BOX = 2  # row of the environment's boxes; FCL contact
ENV_SPHERE = 3  # row of the environment's spheres; FCL contact
WIRE_CHUNK = 4  # chunk of SPHERES_PER_CHUNK wire spheres (a bound only: its spheres follow)
ENV_OTHER = 5  # environment object of another kind (no bound: always the exact test)
WIRE = 6  # row of the wire's spheres; FCL contact
_CATEGORY = np.array([0, 0, 1, 2, 2, 3, 2])  # capsule pair, box, point, unbounded


@dataclass(frozen=True)
class _Tests:
    """The pair tests of one kind of check, mover i (an arm shape, or the carried box: index
    `n_arm`) against j (see the kinds), failing below thr_m; sorted into the capsule-pair,
    box, point and unbounded ones, with what their bounds need."""
    kind: npt.NDArray[np.intp]
    i: npt.NDArray[np.intp]
    j: npt.NDArray[np.intp]
    thr_m: npt.NDArray[np.float64]
    n_mm: int
    n_box: int
    n_pt: int
    mm_pair: npt.NDArray[np.intp]  # per capsule-pair test, its row in (ui, uj)
    ui: npt.NDArray[np.intp]  # the distinct mover pairs (an FCL and a placo test may share)
    uj: npt.NDArray[np.intp]
    box_R: npt.NDArray[np.float64]  # (3, 3, n_box) rotation, rows first
    box_c_m: npt.NDArray[np.float64]  # (3, n_box)
    box_half_m: npt.NDArray[np.float64]  # (3, n_box)
    pt_c_m: npt.NDArray[np.float64]  # (3, n_pt) sphere centre
    pt_r_m: npt.NDArray[np.float64]  # (n_pt,) sphere radius
    lo_m: npt.NDArray[np.float64]  # (3, n_box + n_pt) world AABB of each box and point test
    hi_m: npt.NDArray[np.float64]


@dataclass(frozen=True)
class _Placed:
    """Every mover placed at K samples (or one pose for all K: `varies` False)."""
    links: dict[Side, npt.NDArray[np.float64]]  # (K, L, 4, 4) T_world_link per side
    a0: npt.NDArray[np.float64]  # (3, K, movers) bounding capsule segment ends, world
    a1: npt.NDArray[np.float64]
    rho: npt.NDArray[np.float64]  # (movers,) bounding capsule radii
    varies: npt.NDArray[np.bool_]  # (movers,)

    def row(self, k: int) -> _Placed:
        return _Placed({s: T[k:k + 1] if T.shape[0] > 1 else T for s, T in self.links.items()},
                       self.a0[:, k:k + 1], self.a1[:, k:k + 1], self.rho, self.varies)


@dataclass(frozen=True)
class _Open:
    """Tests left to the exact stage: sample row k, kind, mover i, other j, threshold."""
    k: npt.NDArray[np.intp]
    kind: npt.NDArray[np.intp]
    i: npt.NDArray[np.intp]
    j: npt.NDArray[np.intp]
    thr_m: npt.NDArray[np.float64]


class ArmCollisionChecker:
    def __init__(self, kinematics: DualArmKinematics, env: CollisionGroup) -> None:
        self.kin = kinematics
        self.env = env
        urdf = str(kinematics.urdf_path)
        all_shapes = link_shapes(urdf)
        self._shapes = {s: [sh for sh in all_shapes if sh.link.startswith(f"{s}_")]
                        for s in SIDES}
        self._objs = {s: [fcl.CollisionObject(sh.geometry, fcl.Transform())
                          for sh in self._shapes[s]] for s in SIDES}
        fixed = {f"{s}_{f}": float(kinematics.robot.get_joint(f"{s}_{f}"))
                 for s in SIDES for f in FINGERS}
        self._fk = {s: ArmChainFK(urdf, s, fixed) for s in SIDES}
        self._table: list[_Shape] = []
        self._fcl_objects: list[fcl.CollisionObject] = []
        for s in SIDES:
            for sh, obj in zip(self._shapes[s], self._objs[s], strict=True):
                kind, dims = _fcl_dims(sh.geometry)
                axis, half, rho = bounding_capsule(kind, dims)
                R, p = sh.T_link_shape[:3, :3], sh.T_link_shape[:3, 3]
                cap = np.stack([p - R[:, axis] * half, p + R[:, axis] * half])
                suffix = sh.link.split("_", 1)[1]
                self._table.append(_Shape(len(self._table), s, sh.link,
                                          self._fk[s].index[sh.link], R.copy(), p.copy(), cap,
                                          rho, suffix not in NOT_VS_ENV,
                                          suffix in GRIPPER_LINKS, kind, dims))
                self._fcl_objects.append(obj)
        self._n_arm = len(self._table)
        self._T_link_shape = [np.vstack([np.hstack([t.R_link_shape, t.p_link_shape_m[:, None]]),
                                         [[0.0, 0.0, 0.0, 1.0]]]) for t in self._table]
        self._by_side = {s: np.array([t.index for t in self._table if t.side == s],
                                     dtype=np.intp) for s in SIDES}
        self._link_of = {s: np.array([self._table[i].link_index for i in self._by_side[s]],
                                     dtype=np.intp) for s in SIDES}
        # per side, the bounding capsules' segment ends in their links, homogeneous: (n_s, 4, 2)
        self._cap = {s: np.stack([np.vstack([self._table[i].cap_link_m.T, np.ones((1, 2))])
                                  for i in self._by_side[s]]) for s in SIDES}
        self._rho = np.array([t.cap_radius_m for t in self._table] + [0.0])
        # each side's shapes are consecutive (left first): their columns among the movers
        self._cols = {s: slice(int(self._by_side[s][0]), int(self._by_side[s][-1]) + 1)
                      for s in SIDES}
        if any(not np.array_equal(self._by_side[s], np.arange(self._cols[s].start,
                                                              self._cols[s].stop))
               for s in SIDES):
            raise InputError("URDF link order", [t.link for t in self._table],
                             "each side's links together")
        # which movers have a pose per sample, by (left moves, right moves)
        self._varies = {(lm, rm): np.array([(t.side == "left" and lm) or (t.side == "right"
                                                                         and rm)
                                            for t in self._table] + [False])
                        for lm in (False, True) for rm in (False, True)}
        self._placo_pairs = self._placo_geometry(kinematics)
        self._request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
        self._dreq = coal.DistanceRequest()
        self._dres = coal.DistanceResult()
        self._wire_key: bytes = b""
        self._wire_table: _Objects | None = None
        self.wire_nodes: WireNodes | None = None
        self.wire_radius_m = 0.0
        self._carried: _Carried | None = None
        self._env_mgr: fcl.DynamicAABBTreeCollisionManager | None = None
        self._env_table = _objects_table([], [], [])
        self._tests: dict[tuple[Side | None, Side | None, Side | None, str], _Tests] = {}
        # verdict of the tests that do not involve the moving arm, per (moving, holding,
        # grasping, pose of the arm standing still): the same at every sample of its paths
        self._still_ok: dict[tuple[Side, Side | None, Side | None, bytes], bool] = {}
        self._still: dict[Side, tuple[bytes, npt.NDArray[np.float64],
                                      npt.NDArray[np.float64]]] = {}

    def _placo_geometry(self, kinematics: DualArmKinematics
                        ) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp],
                                   npt.NDArray[np.float64]]:
        """placo's collision pairs as (shape a, shape b, threshold). Its geometry objects are
        named `<link>_<n>`, the n-th collision element of the link: our shape of the same link
        and rank. We keep placo's own coal geometry for the exact distances (so they are the
        ones placo computes) and check that it is the cylinder our capsule was made from (the
        capsule contains it) or the same box."""
        geoms = kinematics.robot.collision_model.geometryObjects
        rank: dict[str, list[int]] = {}
        for t in self._table:
            rank.setdefault(t.link, []).append(t.index)
        self._coal_geometry: dict[int, coal.CollisionGeometry] = {}
        shape_of: dict[int, int] = {}
        for gi, go in enumerate(geoms):
            link, _, n = str(go.name).rpartition("_")
            if link not in rank or not n.isdigit() or int(n) >= len(rank[link]):
                continue
            si = rank[link][int(n)]
            g = go.geometry
            kind, dims = self._table[si].kind, self._table[si].dims
            fits = (isinstance(g, coal.Cylinder) and kind == "capsule"
                    and abs(g.radius - dims[0]) < 1e-9
                    and abs(2 * g.halfLength - dims[1]) < 1e-9) \
                or (isinstance(g, coal.Box) and kind == "box"
                    and bool(np.allclose(2 * np.asarray(g.halfSide), dims, atol=1e-9)))
            if not fits:
                raise InputError(f"placo geometry {go.name}", type(g).__name__,
                                 "the URDF's cylinder or box of that link")
            self._coal_geometry[si] = g
            shape_of[gi] = si
        a, b, thr = [], [], []
        for d in kinematics.robot.distances():
            if d.objA not in shape_of or d.objB not in shape_of:
                raise InputError("placo collision pair", (d.objA, d.objB),
                                 "pairs of the URDF's link shapes")
            sa, sb = shape_of[d.objA], shape_of[d.objB]
            a.append(sa)
            b.append(sb)
            cross = self._table[sa].side != self._table[sb].side
            thr.append(ARM_ARM_CLEARANCE_M if cross else 0.0)
        return (np.asarray(a, dtype=np.intp), np.asarray(b, dtype=np.intp),
                np.asarray(thr, dtype=np.float64))

    # ---- scene -------------------------------------------------------------------------
    def _forget(self) -> None:
        """The scene, the wire or the carried box changed: cached tests and verdicts go."""
        self._tests.clear()
        self._still_ok.clear()

    def carry(self, side: Side | None, size_m: npt.ArrayLike | None = None,
              T_tool_object: npt.ArrayLike | None = None, shrink_m: float = 0.002) -> None:
        """Attach a box (the extracted target) to `side`'s tool; None detaches. The box is
        shrunk by `shrink_m` so that the faces it starts in contact with (the panel) do not
        count; it is checked against the environment (except "target"), the wire and the
        other arm."""
        self._forget()
        if side is None or size_m is None or T_tool_object is None:
            self._carried = None
            return
        size = np.maximum(np.asarray(size_m, dtype=np.float64) - shrink_m, 1e-4)
        geo = fcl.Box(*size.tolist())
        obj = fcl.CollisionObject(geo, fcl.Transform())
        T_to = np.asarray(T_tool_object, dtype=np.float64)
        axis, half, rho = bounding_capsule("box", tuple(size.tolist()))
        R, p = T_to[:3, :3], T_to[:3, 3]
        cap = np.stack([p - R[:, axis] * half, p + R[:, axis] * half])
        self._carried = _Carried(side, obj, T_to, cap, rho)

    def set_wire(self, nodes: WireNodes | None, radius_m: float) -> None:
        """The wire as spheres of `radius_m`: one chain (N, 3), or several chains (e.g. the
        latest estimate, which may miss a part hidden by the gripper, and the planner's
        prediction). None: no wire."""
        if nodes is None:
            self.wire_nodes, self.wire_radius_m = None, float(radius_m)
            self._wire_table, self._wire_key = None, b""
            self._forget()
            return
        arr0 = nodes if isinstance(nodes, np.ndarray) else None
        if arr0 is not None and arr0.ndim == 2:
            chains = [np.asarray(arr0, dtype=np.float64)]
        else:
            chains = [np.asarray(c, dtype=np.float64) for c in nodes]
        for c in chains:
            if c.ndim != 2 or c.shape[1] != 3 or c.shape[0] < 2 or not np.all(np.isfinite(c)):
                raise InputError("wire nodes", c.shape, "finite (N, 3) chains with N >= 2")
        self.wire_nodes = chains[0].copy() if len(chains) == 1 else [c.copy() for c in chains]
        self.wire_radius_m = float(radius_m)
        key = b"|".join(c.tobytes() for c in chains) + np.float64(radius_m).tobytes()
        if key == self._wire_key:
            return
        objects, names, geometries = [], [], []
        # spheres at most one radius apart along each segment, so the wire has no gaps; the
        # end nodes of each chain (glands on the panel, or where the wire enters the gripper)
        # are left out
        for j, pts in enumerate(chains):
            for i in range(pts.shape[0] - 1):
                seg = pts[i + 1] - pts[i]
                n = max(int(np.ceil(float(np.linalg.norm(seg)) / max(radius_m, 1e-4))), 1)
                for k in range(n):
                    if i == 0 and k == 0:
                        continue
                    g = fcl.Sphere(float(radius_m))
                    objects.append(fcl.CollisionObject(
                        g, fcl.Transform(np.asarray(pts[i] + seg * (k / n), dtype=float))))
                    names.append(f"wire{j}_{i}" if j else f"wire_{i}")
                    geometries.append(g)
        self._wire_table, self._wire_key = _objects_table(objects, names, geometries), key
        self._forget()

    def _env(self) -> _Objects:
        mgr = self.env.manager()  # a new manager once objects were added to the group
        if mgr is not self._env_mgr:
            self._env_table = _group_table(self.env)
            self._env_mgr = mgr
            self._forget()
        return self._env_table

    def _test_table(self, moving: Side | None, hw: Side | None, gt: Side | None,
                    part: str = "all") -> _Tests:
        """The tests of `check(moving=...)`: part "all"; "moving" only those involving the
        moving arm or what it carries; "still" only the others (the same at every sample of
        a path of the moving arm)."""
        key = (moving, hw, gt, part)
        cached = self._tests.get(key)
        if cached is not None:
            return cached
        env, wire, car = self._env_table, self._wire_table, self._carried
        carried = self._n_arm
        rows: list[tuple[int, int, int, float]] = []
        # arm against arm, the bases left out as in the reference's broadphase managers
        for a in self._table:
            for b in self._table:
                if a.side == "left" and b.side == "right" and a.vs_env and b.vs_env:
                    rows.append((ARM_ARM, a.index, b.index, 0.0))
        pa, pb, pthr = self._placo_pairs
        rows += [(PLACO, int(x), int(y), float(t)) for x, y, t in zip(pa, pb, pthr, strict=True)]
        if car is not None:
            rows += [(ARM_ARM, carried, b.index, 0.0) for b in self._table
                     if b.side != car.side and b.vs_env]
        active = [t for t in self._table if t.vs_env and (moving is None or t.side == moving)]
        movers = [(t.index, t.side == gt and t.gripper) for t in active]
        if car is not None:
            movers.append((carried, True))  # the carried box may touch its own target
        for i, skip_target in movers:
            for kind, idx in ((ENV_BOX, env.box_index), (ENV_SPHERE, env.sphere_index)):
                rows += [(kind, i, r, 0.0) for r, o in enumerate(idx)
                         if not (skip_target and env.names[int(o)] == "target")]
            rows += [(ENV_OTHER, i, int(o), 0.0) for o in env.other_index
                     if not (skip_target and env.names[int(o)] == "target")]
        if wire is not None:
            on_wire = [t.index for t in active if not (t.side == hw and t.gripper)]
            if car is not None:
                on_wire.append(carried)
            rows += [(WIRE_CHUNK, i, c, 0.0) for i in on_wire
                     for c in range(wire.chunk_r_m.size)]
        if part != "all" and moving is not None:
            moves = [t.side == moving for t in self._table] + \
                [car is not None and car.side == moving]
            rows = [r for r in rows if (moves[r[1]] or (r[0] <= PLACO and moves[r[2]]))
                    == (part == "moving")]
        tests = self._tests_of(rows)
        self._tests[key] = tests
        return tests

    def _tests_of(self, rows: list[tuple[int, int, int, float]]) -> _Tests:
        a = np.array(rows, dtype=np.float64).reshape(-1, 4)
        kind = a[:, 0].astype(np.intp)
        order = np.argsort(_CATEGORY[kind], kind="stable")
        a, kind = a[order], kind[order]
        i, j, thr = a[:, 1].astype(np.intp), a[:, 2].astype(np.intp), a[:, 3].copy()
        cat = _CATEGORY[kind]
        n_mm, n_box, n_pt = (int((cat == c).sum()) for c in (0, 1, 2))
        pairs = np.stack([i[:n_mm], j[:n_mm]], axis=1)
        uniq, mm_pair = np.unique(pairs, axis=0, return_inverse=True) if n_mm else \
            (np.zeros((0, 2), dtype=np.intp), np.zeros(0, dtype=np.intp))
        env, wire = self._env_table, self._wire_table
        b = j[n_mm:n_mm + n_box]
        box_R = np.transpose(env.box_R[b], (1, 2, 0))
        box_c, box_h = env.box_c_m[b].T, env.box_half_m[b].T
        pts = slice(n_mm + n_box, n_mm + n_box + n_pt)
        pt_c = np.zeros((n_pt, 3))
        pt_r = np.zeros(n_pt)
        for kind_, table in ((ENV_SPHERE, env), (WIRE_CHUNK, wire)):
            m = kind[pts] == kind_
            if m.any() and table is not None:
                c, r = ((table.chunk_c_m, table.chunk_r_m) if kind_ == WIRE_CHUNK
                        else (table.sphere_c_m, table.sphere_r_m))
                pt_c[m], pt_r[m] = c[j[pts][m]], r[j[pts][m]]
        # world AABB of a box: centre +- sum_j |R_ij| h_j
        box_ext = (np.abs(box_R) * box_h[None]).sum(axis=1)
        lo = np.concatenate([box_c - box_ext, pt_c.T - pt_r], axis=1)
        hi = np.concatenate([box_c + box_ext, pt_c.T + pt_r], axis=1)
        return _Tests(kind, i, j, thr, n_mm, n_box, n_pt, np.asarray(mm_pair).ravel(),
                      uniq[:, 0].astype(np.intp), uniq[:, 1].astype(np.intp),
                      np.ascontiguousarray(box_R), np.ascontiguousarray(box_c),
                      np.ascontiguousarray(box_h), np.ascontiguousarray(pt_c.T), pt_r,
                      np.ascontiguousarray(lo), np.ascontiguousarray(hi))

    # ---- placing -----------------------------------------------------------------------
    def _side(self, side: Side, q: npt.NDArray[np.float64]
              ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """T_world_link (K, L, 4, 4) of one side's links for q (K, 6), or (6,) for a pose that
        stays (K = 1, cached: the arm standing still is the same for a whole plan), and its
        movers' bounding capsule segment ends (2, 3, K, n_side)."""
        key = q.tobytes() if q.ndim == 1 else b""
        if key:
            hit = self._still.get(side)
            if hit is not None and hit[0] == key:
                return hit[1], hit[2]
        T = self._fk[side].transforms(q.reshape(-1, 6))
        ends = (T[:, self._link_of[side], :3, :] @ self._cap[side]).transpose(3, 2, 0, 1)
        if key:
            self._still[side] = (key, T, ends)
        return T, ends

    def _place(self, q: dict[Side, npt.NDArray[np.float64]]) -> _Placed:
        """Every mover for q[side] of shape (K, 6), or (6,): one pose for all K."""
        sides = {s: self._side(s, q[s]) for s in SIDES}
        links = {s: sides[s][0] for s in SIDES}
        k = max(links[s].shape[0] for s in SIDES)
        n = self._n_arm + 1
        a0 = np.empty((3, k, n))
        a1 = np.empty((3, k, n))
        varies = self._varies[tuple(links[s].shape[0] > 1 for s in SIDES)]
        for s in SIDES:
            ends = sides[s][1]
            cols = self._cols[s]
            a0[:, :, cols] = ends[0]
            a1[:, :, cols] = ends[1]
        car = self._carried
        rho = self._rho
        if car is None:
            a0[:, :, -1] = a1[:, :, -1] = 1e9  # far from everything; no test uses it
        else:
            rho = rho.copy()
            T = links[car.side][:, self._fk[car.side].index[f"{car.side}_ee_pinch"]]
            ends = T[:, :3, :] @ car.cap_tool_h  # (K, 3, 2)
            a0[:, :, -1], a1[:, :, -1] = ends[:, :, 0].T, ends[:, :, 1].T
            rho[-1] = car.cap_radius_m
            varies = varies.copy()
            varies[-1] = T.shape[0] > 1
        return _Placed(links, a0, a1, rho, varies)

    def _pose(self, placed: _Placed, mover: int, k: int) -> npt.NDArray[np.float64]:
        """T_world_shape (4, 4) of a mover at sample k."""
        if mover == self._n_arm:
            car = self._carried
            if car is None:
                raise InputError("mover", mover, "an arm shape (nothing is carried)")
            T = placed.links[car.side]
            return T[k if T.shape[0] > 1 else 0, self._fk[car.side].index[
                f"{car.side}_ee_pinch"]] @ car.T_tool_object
        t = self._table[mover]
        T = placed.links[t.side]
        return T[k if T.shape[0] > 1 else 0, t.link_index] @ self._T_link_shape[mover]

    # ---- bounds ------------------------------------------------------------------------
    def _run_bounds(self, placed: _Placed, starts: npt.NDArray[np.intp], t: _Tests
                    ) -> npt.NDArray[np.float64]:
        """(runs, T) lower bound of every test's distance over each run of samples (from
        starts[r] to the next start): the gap between the axis-aligned boxes around the two
        members over the run (a mover's: around its bounding capsule at every sample of the
        run). Distances are never below the gap along any one axis."""
        a0, a1, rho = placed.a0, placed.a1, placed.rho
        lo = np.minimum.reduceat(np.minimum(a0, a1), starts, axis=1) - rho
        hi = np.maximum.reduceat(np.maximum(a0, a1), starts, axis=1) + rho
        lb = np.empty((starts.size, t.kind.size))
        e_pt = t.n_mm + t.n_box + t.n_pt
        if t.n_mm:
            ui, uj = t.ui, t.uj
            gap = np.maximum(lo[:, :, uj] - hi[:, :, ui], lo[:, :, ui] - hi[:, :, uj]).max(axis=0)
            lb[:, :t.n_mm] = gap[:, t.mm_pair]
        if e_pt > t.n_mm:
            i = t.i[t.n_mm:e_pt]
            lb[:, t.n_mm:e_pt] = np.maximum(t.lo_m[:, None] - hi[:, :, i],
                                            lo[:, :, i] - t.hi_m[:, None]).max(axis=0)
        lb[:, e_pt:] = -np.inf
        return lb

    def _bounds_at(self, placed: _Placed, k: npt.NDArray[np.intp], n: npt.NDArray[np.intp],
                   t: _Tests) -> npt.NDArray[np.float64]:
        """Lower bound of test n at sample row k (1-D arrays of the same length)."""
        a0, a1, rho = placed.a0, placed.a1, placed.rho
        lb = np.full(k.size, -np.inf)
        i = t.i[n]
        e_box, e_pt = t.n_mm + t.n_box, t.n_mm + t.n_box + t.n_pt
        m = n < t.n_mm
        if m.any():
            kk, ii, jj = k[m], i[m], t.j[n[m]]
            lb[m] = segment_segment_distance(a0[:, kk, ii], a1[:, kk, ii], a0[:, kk, jj],
                                             a1[:, kk, jj]) - rho[ii] - rho[jj]
        m = (n >= t.n_mm) & (n < e_box)
        if m.any():
            kk, ii, b = k[m], i[m], n[m] - t.n_mm
            lb[m] = segment_box_lower_bound(a0[:, kk, ii], a1[:, kk, ii], t.box_R[:, :, b],
                                            t.box_c_m[:, b], t.box_half_m[:, b]) - rho[ii]
        m = (n >= e_box) & (n < e_pt)
        if m.any():
            kk, ii, q = k[m], i[m], n[m] - e_box
            lb[m] = point_segment_distance(t.pt_c_m[:, q], a0[:, kk, ii], a1[:, kk, ii]) \
                - rho[ii] - t.pt_r_m[q]
        return lb

    def _open(self, placed: _Placed, k: npt.NDArray[np.intp], n: npt.NDArray[np.intp],
              t: _Tests) -> _Open:
        """Tests n at rows k whose bound is open, for the exact stage: wire chunks replaced
        by those of their spheres whose own bound is open too."""
        kind = t.kind[n]
        chunk = kind == WIRE_CHUNK
        wire = self._wire_table
        out = _Open(k[~chunk], kind[~chunk], t.i[n[~chunk]], t.j[n[~chunk]],
                    t.thr_m[n[~chunk]])
        if not chunk.any() or wire is None:
            return out
        kc, ic, cc = k[chunk], t.i[n[chunk]], t.j[n[chunk]]
        s = (cc[:, None] * SPHERES_PER_CHUNK + np.arange(SPHERES_PER_CHUNK)).ravel()
        rep = np.repeat(np.arange(kc.size), SPHERES_PER_CHUNK)
        inside = s < wire.sphere_index.size
        s, kk, ii = s[inside], kc[rep[inside]], ic[rep[inside]]
        a0, a1, rho = placed.a0, placed.a1, placed.rho
        lb = point_segment_distance(wire.sphere_c_m[s].T, a0[:, kk, ii], a1[:, kk, ii]) \
            - rho[ii] - wire.sphere_r_m[s]
        near = lb < PREFILTER_SLACK_M
        return _Open(np.concatenate([out.k, kk[near]]),
                     np.concatenate([out.kind, np.full(int(near.sum()), WIRE, dtype=np.intp)]),
                     np.concatenate([out.i, ii[near]]), np.concatenate([out.j, s[near]]),
                     np.concatenate([out.thr_m, np.zeros(int(near.sum()))]))

    # ---- exact tests -------------------------------------------------------------------
    def _exact(self, placed: _Placed, o: _Open, collect: bool
               ) -> tuple[int, set[tuple[str, str]]]:
        """Run the exact tests in order of sample: (first failing row or -1, and with
        collect=True every hit, running all). PLACO tests compare coal's distance with the
        threshold (the reported distances are `_distances`')."""
        env, wire = self._env_table, self._wire_table
        varies = placed.varies
        placed_at: dict[int, int] = {}
        coal_tf: dict[tuple[int, int], coal.Transform3s] = {}
        hits: set[tuple[str, str]] = set()
        first = -1

        def fcl_obj(mover: int, kk: int) -> fcl.CollisionObject:
            car = self._carried
            obj = car.obj if mover == self._n_arm and car is not None \
                else self._fcl_objects[mover]
            kk = kk if varies[mover] else 0
            if placed_at.get(mover) != kk:
                T = self._pose(placed, mover, kk)
                obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
                placed_at[mover] = kk
            return obj

        def coal_pose(mover: int, kk: int) -> coal.Transform3s:
            kk = kk if varies[mover] else 0
            tf = coal_tf.get((mover, kk))
            if tf is None:
                T = self._pose(placed, mover, kk)
                tf = coal_tf[(mover, kk)] = coal.Transform3s(T[:3, :3], T[:3, 3])
            return tf

        for n in np.argsort(o.k, kind="stable"):
            kk, kind, mi, j = int(o.k[n]), int(o.kind[n]), int(o.i[n]), int(o.j[n])
            hit: tuple[str, str] | None = None
            if kind == PLACO:
                self._dres.clear()
                d = coal.distance(self._coal_geometry[mi], coal_pose(mi, kk),
                                  self._coal_geometry[j], coal_pose(j, kk), self._dreq,
                                  self._dres)
                failed = bool(d < o.thr_m[n])
            else:
                if kind == ARM_ARM:
                    other, name = fcl_obj(j, kk), self._name(j)
                elif kind == WIRE and wire is not None:
                    other, name = wire.objects[j], wire.names[j]
                else:
                    ob = (int(env.box_index[j]) if kind == ENV_BOX else
                          int(env.sphere_index[j]) if kind == ENV_SPHERE else j)
                    other, name = env.objects[ob], env.names[ob]
                res = fcl.CollisionResult()
                failed = bool(fcl.collide(fcl_obj(mi, kk), other, self._request, res)
                              and res.contacts)
                a = self._name(mi)
                hit = (a, name) if kind != ARM_ARM or a <= name else (name, a)
            if failed:
                if not collect:
                    return kk, hits
                first = kk if first < 0 else first
                if hit is not None:
                    hits.add(hit)
        return first, hits

    def _distances(self, placed: _Placed, t: _Tests, lb: npt.NDArray[np.float64]
                   ) -> tuple[float, float]:
        """Exact smallest distance over placo's pairs, and over its arm-arm pairs, at sample 0:
        pairs in order of their lower bound, until the bound passes the best found."""
        m = t.kind == PLACO
        i, j, thr, lb = t.i[m], t.j[m], t.thr_m[m], lb[m]
        exact: dict[int, float] = {}

        def dist(n: int) -> float:
            if n not in exact:
                self._dres.clear()
                T1 = self._pose(placed, int(i[n]), 0)
                T2 = self._pose(placed, int(j[n]), 0)
                exact[n] = float(coal.distance(
                    self._coal_geometry[int(i[n])], coal.Transform3s(T1[:3, :3], T1[:3, 3]),
                    self._coal_geometry[int(j[n])], coal.Transform3s(T2[:3, :3], T2[:3, 3]),
                    self._dreq, self._dres))
            return exact[n]

        def smallest(members: npt.NDArray[np.intp]) -> float:
            best = math.inf
            for n in members[np.argsort(lb[members], kind="stable")]:
                if lb[n] > best:
                    break
                best = min(best, dist(int(n)))
            return best

        return smallest(np.arange(i.size)), smallest(np.nonzero(thr > 0.0)[0])

    def _name(self, mover: int) -> str:
        if mover == self._n_arm and self._carried is not None:
            return f"{self._carried.side}_carried_target"
        return self._table[mover].link

    # ---- the checks --------------------------------------------------------------------
    def _result(self, placed: _Placed, moving: Side | None, hw: Side | None,
                gt: Side | None) -> CollisionResult:
        """The full result at sample 0 of `placed`: every hit, exact distances."""
        self._env()
        t = self._test_table(moving, hw, gt)
        n = np.arange(t.kind.size)
        lb = self._bounds_at(placed, np.zeros(n.size, dtype=np.intp), n, t)
        d, d_arms = self._distances(placed, t, lb)
        # the PLACO tests are settled by the distances; contacts go to the exact stage
        n = np.flatnonzero((lb < t.thr_m + PREFILTER_SLACK_M) & (t.kind != PLACO))
        _, hits = self._exact(placed, self._open(placed, np.zeros(n.size, dtype=np.intp), n,
                                                 t), collect=True)
        ok = not hits and d >= 0.0 and d_arms >= ARM_ARM_CLEARANCE_M
        return CollisionResult(ok, tuple(sorted(hits)), d, d_arms)

    def check(self, q: dict[Side, npt.NDArray[np.float64]], holding_wire: Side | None = None,
              grasping_target: Side | None = None,
              moving: Side | None = None) -> CollisionResult:
        """`moving`: only that arm's contacts with the scene and the wire count (and arm-arm,
        and the carried target's): the other arm stands still, so a contact of its own (open
        fingers still around a released wire) is the same at every sample and says nothing
        about the moving arm's path (docs/decisions.md, "Go home after a release")."""
        qq = {s: self._joints(f"q[{s}]", q[s])[None] for s in SIDES}
        return self._result(self._place(qq), moving, holding_wire, grasping_target)

    @staticmethod
    def _joints(name: str, q: object) -> npt.NDArray[np.float64]:
        arr = np.asarray(q, dtype=np.float64)
        if arr.shape != (6,) or not np.all(np.isfinite(arr)):
            raise InputError(name, q, "a finite (6,) joint vector [rad] in ARM_JOINTS order")
        return arr

    def _first_failure(self, side: Side, samples: npt.NDArray[np.float64],
                       q_other: npt.ArrayLike, hw: Side | None, gt: Side | None
                       ) -> tuple[int, _Placed | None, int]:
        """(first failing sample or -1, the placement of the samples, and that row of it).

        1. The tests that do not involve the moving arm are the same at every sample: run
           once per pose of the arm standing still (cached).
        2. The samples placed in batches (FIRST_BATCH, then twice as many each time, until one
           fails); in runs of CHUNK_SAMPLES consecutive samples of a batch, every
           test bounded over the whole run (`_run_bounds`): most are clear of their threshold
           for the run and done.
        3. The others at each sample of their run: the bound of the two bounding capsules,
           then, if that is not clear either, the exact test, in order of sample.
        A sample fails exactly when a test the reference runs there fails: no test is
        skipped unless a bound proves it clear."""
        other: Side = "right" if side == "left" else "left"
        qo = self._joints("q_other", q_other)
        if not np.all(np.isfinite(samples)):
            raise InputError("q_path", "non-finite", "finite joint waypoints [rad]")
        if samples.shape[0] == 0:
            return -1, None, -1
        self._env()
        key = (side, hw, gt, qo.tobytes())
        still_ok = self._still_ok.get(key)
        if still_ok is None:
            placed = self._place({side: samples[:1], other: qo})
            t = self._test_table(side, hw, gt, "still")
            n = np.arange(t.kind.size)
            k = np.zeros(n.size, dtype=np.intp)
            near = self._bounds_at(placed, k, n, t) < t.thr_m + PREFILTER_SLACK_M
            first, _ = self._exact(placed, self._open(placed, k[near], n[near], t),
                                   collect=False)
            still_ok = self._still_ok[key] = first < 0
        if not still_ok:
            return 0, self._place({side: samples[:1], other: qo}), 0
        t = self._test_table(side, hw, gt, "moving")
        if t.kind.size == 0:
            return -1, None, -1
        # batches of growing size: a path that collides mostly does so early (an extension
        # into an obstacle), and a free one is done in a few batches
        start, size = 0, FIRST_BATCH
        while start < samples.shape[0]:
            placed = self._place({side: samples[start:start + size], other: qo})
            row = self._batch_failure(placed, t)
            if row >= 0:
                return start + row, placed, row
            start, size = start + size, 2 * size
        return -1, None, -1

    def _batch_failure(self, placed: _Placed, t: _Tests) -> int:
        """Steps 2 and 3 of `_first_failure` on one batch: its first failing row or -1."""
        count = placed.a0.shape[1]
        starts = np.arange(0, count, CHUNK_SAMPLES)
        c, n = np.nonzero(self._run_bounds(placed, starts, t) < t.thr_m + PREFILTER_SLACK_M)
        if c.size == 0:
            return -1
        # each open (run, test) at every sample of its run
        size = np.minimum(starts[c] + CHUNK_SAMPLES, count) - starts[c]
        rep = np.repeat(np.arange(c.size), size)
        k = starts[c][rep] + (np.arange(rep.size) - np.repeat(np.cumsum(size) - size, size))
        n = n[rep]
        near = self._bounds_at(placed, k, n, t) < t.thr_m[n] + PREFILTER_SLACK_M
        row, _ = self._exact(placed, self._open(placed, k[near], n[near], t), collect=False)
        return row

    def first_blocked(self, side: Side, q_path: npt.ArrayLike, q_other: npt.ArrayLike,
                      holding_wire: Side | None = None, grasping_target: Side | None = None,
                      max_step_m: float = 0.01) -> int:
        """`check_path(...)[1]` without building the colliding sample's result: the index of
        the first waypoint whose segment (or, 0, the start) collides, -1 when all is free."""
        samples, seg = path_samples(q_path, max_step_m)
        first, _, _ = self._first_failure(side, samples, q_other, holding_wire,
                                          grasping_target)
        return int(seg[first]) if first >= 0 else -1

    def path_free(self, side: Side, q_path: npt.ArrayLike, q_other: npt.ArrayLike,
                  holding_wire: Side | None = None, grasping_target: Side | None = None,
                  max_step_m: float = 0.01) -> bool:
        """`check_path(...)[0]` without building the colliding sample's result (the planner's
        edge test)."""
        return self.first_blocked(side, q_path, q_other, holding_wire, grasping_target,
                                  max_step_m) < 0

    def check_path(self, side: Side, q_path: npt.NDArray[np.float64],
                   q_other: npt.NDArray[np.float64], holding_wire: Side | None = None,
                   grasping_target: Side | None = None,
                   max_step_m: float = 0.01) -> tuple[bool, int, CollisionResult | None]:
        """(ok, index of the first colliding sample or -1, that sample's result), for `side`
        moving along `q_path` while the other arm stands at `q_other` (`check(moving=side)`).

        Consecutive samples are subdivided so no arm point moves more than max_step_m."""
        samples, seg = path_samples(q_path, max_step_m)
        first, placed, row = self._first_failure(side, samples, q_other, holding_wire,
                                                 grasping_target)
        if first < 0 or placed is None:
            return True, -1, None
        return False, int(seg[first]), self._result(placed.row(row), side, holding_wire,
                                                    grasping_target)
