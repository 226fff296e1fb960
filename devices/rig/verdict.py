"""The rig's judge: watches contacts, wire strain and the target while the sim steps.

Success (docs/rig.md, "Verdict") needs all of:
- the target came out along its grasp axis by its full depth plus EXTRACT_MARGIN;
- the wire never touched the target or the extracting arm during extraction (from the moment
  the target first moves EXTRACTION_START_M until the end);
- the wire was never damaged: its tension never passed TENSION_LIMIT_N and its bending strain
  never passed BEND_STRAIN_LIMIT (minimum bend radius four diameters). The rod is inextensible
  (edge equality constraints), so its geometric stretch (reported as `max_strain`) is solver
  compliance, not material strain; the tension the constraint carries is the physical measure
  (docs/rig.md, "Verdict");
- no arm-arm and no arm-panel contact at any time.
The extracting arm is the one whose fingers touched the target while it moved.

With more than one part (`targets=N`) every part is judged so on its own (`targets`: extracted
or not, the wire on it during its extraction or not, its extracting arm and the wire on that
arm, whether the wire blocked its path at the start); the top-level checks and `success` stay
those of the first part, as every verdict had them. With more than one part a part's extraction
ends once it is out and its extracting arm has let go of it (no contact for RELEASED_S), or when
another part first moves: the wire later touching the part let go on its slide, or its
extracting arm then holding the wire for the next part, is not this part's extraction
(measured: seed 9 with three parts, the arm that took part 1 held the wire for part 3, 95 s
later; seed 20, the arm that took part 2 held it for part 3, before part 3 moved). With one
part nothing ends it: the verdict is the one it always was.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from devices.rig import layout as L
from devices.rig.scenario_spec import MAX_TARGETS
from devices.rig.wire_rod import BEND_STRAIN_LIMIT, TENSION_LIMIT_N, bend_strain, edge_strain

EXTRACTION_START_M = 0.002
STRAIN_EVERY = 3  # updates (one per servo tick, 4 ms) between strain samples; contacts: every
# update
CATEGORIES = ("other", "left", "right", "panel", "target", "table")
_PANEL_PREFIX = ("panel", "track_", "gland_", "socket_")
_EQ = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
SCENARIO_MAX_PARTS = MAX_TARGETS
RELEASED_S = 0.5  # [s] a held part's pads touch it at every update: this long without, let go
_PART_BODIES = tuple(L.target_body(k) for k in range(SCENARIO_MAX_PARTS))


def _geom_categories(model: mujoco.MjModel) -> np.ndarray:
    cat = np.zeros(model.ngeom, dtype=np.int8)
    for g in range(model.ngeom):
        body = model.body(model.geom_bodyid[g]).name
        name = model.geom(g).name
        if body.startswith("left_"):
            cat[g] = 1
        elif body.startswith("right_"):
            cat[g] = 2
        elif name.startswith(_PANEL_PREFIX):
            cat[g] = 3
        elif body in _PART_BODIES:
            cat[g] = 4
        elif name == "table":
            cat[g] = 5
    return cat


@dataclass
class PartTrack:
    """One part's extraction and the wire's contacts with it and with its extracting arm."""

    qadr: int  # its slide's qpos address
    max_extraction_m: float = 0.0
    extracting: bool = False  # it moved EXTRACTION_START_M: contacts count from here on
    done: bool = False  # let go of, or another part has moved since: its extraction is over
    extracting_arm: str | None = None
    arm_touch_s: float | None = None  # the last time its extracting arm touched it

    @property
    def watched(self) -> bool:
        """Its extraction is under way: contacts count against it."""
        return self.extracting and not self.done
    events: dict[str, float | None] = field(default_factory=lambda: {
        "wire_target": None, "wire_target_during_extraction": None,
        "wire_extracting_arm": None})

    def mark(self, key: str, t: float) -> None:
        if self.events[key] is None:
            self.events[key] = t

    def report(self, index: int, blocked: bool | None) -> dict[str, Any]:
        needed = L.CUBE_SIZE + L.EXTRACT_MARGIN
        extracted = self.max_extraction_m >= needed
        wire_clear = self.events["wire_target_during_extraction"] is None
        arm_clear = self.events["wire_extracting_arm"] is None
        return {"index": index, "body": L.target_body(index), "extracted": extracted,
                "extraction_m": self.max_extraction_m,
                "wire_clear_of_target": wire_clear, "wire_clear_of_extracting_arm": arm_clear,
                "success": extracted and wire_clear and arm_clear,
                "extracting_arm": self.extracting_arm, "blocked_at_start": blocked,
                "events": dict(self.events)}


class VerdictTracker:
    def __init__(self, model: mujoco.MjModel, rest_lengths: np.ndarray, radius_m: float,
                 blocked: Sequence[bool] = ()) -> None:
        """`blocked`: per part, whether the settled wire lay in its path at the start (the
        report says so; the checks do not use it)."""
        self.model = model
        self.cat = _geom_categories(model)
        self.part_of_geom = _part_of_geom(model)
        self.rest_lengths = rest_lengths
        self.radius_m = radius_m
        self.blocked = tuple(bool(b) for b in blocked)
        self.part_qadr = _part_slides(model)
        self.target_qadr = self.part_qadr[0] if self.part_qadr else -1
        flex_eq = np.flatnonzero(model.eq_type == mujoco.mjtEq.mjEQ_FLEX)
        self.wire_eq = int(flex_eq[0]) if len(flex_eq) else -1
        self.reset()

    def _wire_rows(self, data: mujoco.MjData) -> np.ndarray:
        """Constraint rows of the wire's edge-length equality: their force is the tension."""
        n = data.nefc
        return np.flatnonzero((data.efc_type[:n] == _EQ) & (data.efc_id[:n] == self.wire_eq))

    def reset(self) -> None:
        self.max_tension_N = 0.0
        self.max_axial_strain = 0.0
        self.max_bend_strain = 0.0
        self.worst: dict[str, dict[str, float] | None] = {"bend": None, "tension": None}
        self.parts = [PartTrack(q) for q in self.part_qadr]
        self.events: dict[str, float | None] = {  # first sim time each happened
            "arm_arm": None, "arm_panel": None, "wire_target": None,
            "wire_target_during_extraction": None, "wire_extracting_arm": None}
        self.pairs: dict[str, int] = {}
        self._wire_touch = {"left": False, "right": False}
        self._steps = 0

    # the first part's, as the verdict always had them
    @property
    def max_extraction_m(self) -> float:
        return self.parts[0].max_extraction_m if self.parts else 0.0

    @property
    def extracting(self) -> bool:
        return bool(self.parts) and self.parts[0].extracting

    @property
    def extracting_arm(self) -> str | None:
        return self.parts[0].extracting_arm if self.parts else None

    def _mark(self, key: str, t: float) -> None:
        if self.events[key] is None:
            self.events[key] = t

    def _mark_part(self, part: int, key: str, t: float) -> None:
        if 0 <= part < len(self.parts):
            self.parts[part].mark(key, t)
            if part == 0:
                self._mark(key, t)

    def update(self, data: mujoco.MjData, t: float, rod: np.ndarray) -> None:
        self._steps += 1
        for k, part in enumerate(self.parts):
            disp = float(data.qpos[part.qadr])
            part.max_extraction_m = max(part.max_extraction_m, disp)
            if disp > EXTRACTION_START_M and not part.extracting:
                part.extracting = True
                for before in self.parts[:k] + self.parts[k + 1:]:
                    before.done = before.done or before.extracting
        if self._steps % STRAIN_EVERY == 0:
            rows = self._wire_rows(data)
            if len(rows):
                # negative force = tension (the edge pulls its ends together); an arch's
                # compression (positive) is no damage
                tension = float(-data.efc_force[rows].min())
                if tension > self.max_tension_N:
                    self.max_tension_N = tension
                    self.worst["tension"] = {"t_s": t, "value": tension}
            strain = edge_strain(rod, self.rest_lengths)
            self.max_axial_strain = max(self.max_axial_strain, float(np.abs(strain).max()))
            bend = bend_strain(rod, self.radius_m)
            k = int(np.argmax(bend))
            if float(bend[k]) > self.max_bend_strain:
                self.max_bend_strain = float(bend[k])
                # where: the interior vertex (1 .. n-2) as a fraction of the rod from its first end
                self.worst["bend"] = {"t_s": t, "value": float(bend[k]),
                                      "at_fraction": (k + 1) / (len(rod) - 1)}
        n = data.ncon
        self._wire_touch = {"left": False, "right": False}
        if n == 0:
            return
        geom = np.array(data.contact.geom[:n])
        flex = np.array(data.contact.flex[:n])
        cat = np.where(geom >= 0, self.cat[np.maximum(geom, 0)], -1)
        part_of = np.where(geom >= 0, self.part_of_geom[np.maximum(geom, 0)], -1)
        wire = flex >= 0
        for i in range(n):
            a, b = int(cat[i, 0]), int(cat[i, 1])
            wa, wb = bool(wire[i, 0]), bool(wire[i, 1])
            if wa or wb:
                other = b if wa else a
                name = "wire-" + (CATEGORIES[other] if other >= 0 else "wire")
                self.pairs[name] = self.pairs.get(name, 0) + 1
                if other == 4:
                    k = int(part_of[i, 1] if wa else part_of[i, 0])
                    self._mark_part(k, "wire_target", t)
                    if 0 <= k < len(self.parts) and self.parts[k].watched:
                        self._mark_part(k, "wire_target_during_extraction", t)
                elif other in (1, 2):
                    self._wire_touch[CATEGORIES[other]] = True
                continue
            pair = tuple(sorted((a, b)))
            if pair == (1, 2):
                self._mark("arm_arm", t)
            elif pair in ((1, 3), (2, 3)):
                self._mark("arm_panel", t)
            elif pair in ((1, 4), (2, 4)):
                k = int(part_of[i, 0] if a == 4 else part_of[i, 1])
                if 0 <= k < len(self.parts):
                    part = self.parts[k]
                    if part.watched and part.extracting_arm is None:
                        part.extracting_arm = CATEGORIES[pair[0]]
                    if part.watched and part.extracting_arm == CATEGORIES[pair[0]]:
                        part.arm_touch_s = t
            key = f"{CATEGORIES[pair[0]]}-{CATEGORIES[pair[1]]}"
            self.pairs[key] = self.pairs.get(key, 0) + 1
        for k, part in enumerate(self.parts):
            if part.watched and part.extracting_arm and \
                    self._wire_touch[part.extracting_arm]:
                self._mark_part(k, "wire_extracting_arm", t)
        self._close_let_go(t)

    def _close_let_go(self, t: float) -> None:
        """With several parts, a part out of its socket that its extracting arm let go of (no
        contact for RELEASED_S) is done: what touches it or that arm later is another part's."""
        if len(self.parts) < 2:
            return
        needed = L.CUBE_SIZE + L.EXTRACT_MARGIN
        for part in self.parts:
            if part.watched and part.max_extraction_m >= needed and \
                    part.arm_touch_s is not None and t - part.arm_touch_s > RELEASED_S:
                part.done = True

    def verdict(self) -> dict[str, Any]:
        needed = L.CUBE_SIZE + L.EXTRACT_MARGIN
        checks = {
            "target_extracted": self.max_extraction_m >= needed,
            "wire_clear_of_target": self.events["wire_target_during_extraction"] is None,
            "wire_clear_of_extracting_arm": self.events["wire_extracting_arm"] is None,
            "strain_ok": (self.max_tension_N <= TENSION_LIMIT_N
                          and self.max_bend_strain <= BEND_STRAIN_LIMIT),
            "no_arm_arm_collision": self.events["arm_arm"] is None,
            "no_arm_panel_collision": self.events["arm_panel"] is None,
        }
        failed = [k for k, ok in checks.items() if not ok]
        return {"success": not failed, "checks": checks, "failed": failed,
                "extraction_m": self.max_extraction_m, "extraction_needed_m": needed,
                "max_strain": self.max_axial_strain, "max_bend_strain": self.max_bend_strain,
                "max_tension_N": self.max_tension_N,
                "tension_limit_N": TENSION_LIMIT_N, "bend_strain_limit": BEND_STRAIN_LIMIT,
                "extracting_arm": self.extracting_arm,
                "events": dict(self.events),
                "worst": {k: (dict(v) if v is not None else None) for k, v in self.worst.items()},
                # every part on its own (the first's are the checks above)
                "targets": [p.report(k, self.blocked[k] if k < len(self.blocked) else None)
                            for k, p in enumerate(self.parts)]}


def _has_joint(model: mujoco.MjModel, name: str) -> bool:
    return bool(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0)


def _part_slides(model: mujoco.MjModel) -> list[int]:
    """The qpos address of each part's slide, in part order (a model without the first part,
    a settle's, has none)."""
    out = []
    for k in range(SCENARIO_MAX_PARTS):
        name = f"{L.target_body(k)}_slide"
        if not _has_joint(model, name):
            break
        out.append(int(model.jnt_qposadr[model.joint(name).id]))
    return out


def _part_of_geom(model: mujoco.MjModel) -> np.ndarray:
    """Per geom, the index of the part whose body it belongs to, else -1."""
    bodies = {L.target_body(k): k for k in range(SCENARIO_MAX_PARTS)}
    out = np.full(model.ngeom, -1, dtype=np.int16)
    for g in range(model.ngeom):
        out[g] = bodies.get(model.body(model.geom_bodyid[g]).name, -1)
    return out
