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
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from devices.rig import layout as L
from devices.rig.wire_rod import BEND_STRAIN_LIMIT, TENSION_LIMIT_N, bend_strain, edge_strain

EXTRACTION_START_M = 0.002
STRAIN_EVERY = 3  # updates (one per servo tick, 4 ms) between strain samples; contacts: every
# update
CATEGORIES = ("other", "left", "right", "panel", "target", "table")
_PANEL_PREFIX = ("panel", "track_", "gland_", "socket_")
_EQ = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)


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
        elif body == "target":
            cat[g] = 4
        elif name == "table":
            cat[g] = 5
    return cat


class VerdictTracker:
    def __init__(self, model: mujoco.MjModel, rest_lengths: np.ndarray, radius_m: float) -> None:
        self.model = model
        self.cat = _geom_categories(model)
        self.rest_lengths = rest_lengths
        self.radius_m = radius_m
        jid = model.joint("target_slide").id if _has_joint(model, "target_slide") else -1
        self.target_qadr = int(model.jnt_qposadr[jid]) if jid >= 0 else -1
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
        self.max_extraction_m = 0.0
        self.extracting = False
        self.extracting_arm: str | None = None
        self.events: dict[str, float | None] = {  # first sim time each happened
            "arm_arm": None, "arm_panel": None, "wire_target": None,
            "wire_target_during_extraction": None, "wire_extracting_arm": None}
        self.pairs: dict[str, int] = {}
        self._wire_touch = {"left": False, "right": False}
        self._steps = 0

    def _mark(self, key: str, t: float) -> None:
        if self.events[key] is None:
            self.events[key] = t

    def update(self, data: mujoco.MjData, t: float, rod: np.ndarray) -> None:
        self._steps += 1
        if self.target_qadr >= 0:
            disp = float(data.qpos[self.target_qadr])
            self.max_extraction_m = max(self.max_extraction_m, disp)
            if disp > EXTRACTION_START_M:
                self.extracting = True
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
        wire = flex >= 0
        for i in range(n):
            a, b = int(cat[i, 0]), int(cat[i, 1])
            wa, wb = bool(wire[i, 0]), bool(wire[i, 1])
            if wa or wb:
                other = b if wa else a
                name = "wire-" + (CATEGORIES[other] if other >= 0 else "wire")
                self.pairs[name] = self.pairs.get(name, 0) + 1
                if other == 4:
                    self._mark("wire_target", t)
                    if self.extracting:
                        self._mark("wire_target_during_extraction", t)
                elif other in (1, 2):
                    self._wire_touch[CATEGORIES[other]] = True
                continue
            pair = tuple(sorted((a, b)))
            if pair == (1, 2):
                self._mark("arm_arm", t)
            elif pair in ((1, 3), (2, 3)):
                self._mark("arm_panel", t)
            elif pair in ((1, 4), (2, 4)) and self.extracting and self.extracting_arm is None:
                self.extracting_arm = CATEGORIES[pair[0]]
            key = f"{CATEGORIES[pair[0]]}-{CATEGORIES[pair[1]]}"
            self.pairs[key] = self.pairs.get(key, 0) + 1
        if self.extracting and self.extracting_arm and self._wire_touch[self.extracting_arm]:
            self._mark("wire_extracting_arm", t)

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
                "worst": {k: (dict(v) if v is not None else None) for k, v in self.worst.items()}}


def _has_joint(model: mujoco.MjModel, name: str) -> bool:
    return bool(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0)
