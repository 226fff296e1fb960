"""Fault injection for missions: `--fault NAME[:k=v,...]` specs and the schedule that fires them.

Two kinds of fault (docs/faults.md has the table, the recovery each gets and the measured
outcome):

- rig faults go to the sim's fault channel (`sim/fault`, devices/rig/faults.py): camera_drop,
  depth_corrupt, rgb_blackout, gripper_slip, arm_hung, estop;
- executive-side faults are wrappers around the executive's own device clients, world model and
  services (executive/faults/wrappers.py): missed_grasp, estimate_off, ik_infeasible,
  goal_rejected, arm_restart; and disk_full, which fills the disk under the mission's record
  (executive.runtime.disk). Skills and trees know nothing of either.

Every fault takes `at=` (when it fires: `start`; a skill's class name, when that skill starts,
e.g. `at=MoveWire`; `capture<N>`, once N captures have succeeded) and `delay_s=` (mission-clock
seconds after that, e.g. an e-stop 0.3 s into the move). The schedule is a TickObserver: it
fires between ticks, never inside one.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import py_trees
from py_trees.common import Status

from devices.client.interfaces import Side
from models.errors import InputError
from skills.blackboard import wire_holder

RIG_FAULTS = ("camera_drop", "depth_corrupt", "rgb_blackout", "gripper_slip", "arm_hung",
              "estop", "clear")  # clear: every rig fault gone (a hung driver came back)
EXEC_FAULTS = ("missed_grasp", "estimate_off", "ik_infeasible", "goal_rejected", "arm_restart",
               "disk_full")
FAULTS = RIG_FAULTS + EXEC_FAULTS
TRIGGER = ("at", "delay_s")
PARAMS: dict[str, tuple[str, ...]] = {
    "camera_drop": ("count",), "depth_corrupt": ("mode", "count"), "rgb_blackout": ("count",),
    "gripper_slip": ("side", "force_scale", "friction_scale"), "arm_hung": ("side",),
    "estop": (), "clear": (),
    "missed_grasp": ("offset_mm", "count"),
    "estimate_off": ("offset_mm", "rot_deg", "count", "skip"),
    "ik_infeasible": ("offset_m",), "goal_rejected": ("side", "count"),
    "arm_restart": ("side", "down_s"),
    "disk_full": ("bytes",),
}
DEFAULT_AT = {"gripper_slip": "MoveWire", "arm_hung": "MoveWire", "estop": "MoveWire",
              "arm_restart": "MoveWire", "disk_full": "MoveWire"}
DEFAULT_DELAY_S = {"estop": 0.3, "arm_restart": 0.3}
SIDES_OR = ("left", "right", "both", "active")  # active: the arm of the skill that triggered
AT_PATTERN = re.compile(r"^(start|capture[1-9][0-9]*|[A-Z][A-Za-z]+)$")


@dataclass(frozen=True)
class FaultSpec:
    name: str
    params: dict[str, Any]  # fault parameters (trigger keys removed)
    at: str = "start"
    delay_s: float = 0.0

    @property
    def rig(self) -> bool:
        return self.name in RIG_FAULTS

    def text(self) -> str:
        kv = [f"{k}={v}" for k, v in self.params.items()] + [f"at={self.at}"]
        if self.delay_s:
            kv.append(f"delay_s={self.delay_s:g}")
        return f"{self.name}:{','.join(kv)}"


def _value(text: str) -> Any:
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            continue
    return text


def _number(field_name: str, value: Any, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not lo <= value <= hi:
        raise InputError(field_name, value, f"a number in [{lo:g}, {hi:g}]")
    return float(value)


def _count(field_name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or (value < 1 and value != -1):
        raise InputError(field_name, value, "a positive integer, or -1 for until cleared")
    return int(value)


def parse_fault_spec(spec: str) -> FaultSpec:
    """`NAME[:k=v,...]` -> FaultSpec; InputError naming the field and what is accepted."""
    if not isinstance(spec, str) or not spec.strip():
        raise InputError("fault", spec, "NAME[:k=v,...] with NAME one of " + " | ".join(FAULTS))
    name, _, rest = spec.strip().partition(":")
    if name not in FAULTS:
        raise InputError("fault", name, " | ".join(FAULTS))
    raw: dict[str, Any] = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise InputError(f"fault {name}", item, "k=v pairs separated by commas")
        if key not in PARAMS[name] + TRIGGER:
            raise InputError(f"fault {name}.{key}", text,
                             "parameters of " + name + ": " + ", ".join(PARAMS[name] + TRIGGER))
        if key in raw:
            raise InputError(f"fault {name}.{key}", text, "each parameter once")
        raw[key] = _value(text.strip())
    at = str(raw.pop("at", DEFAULT_AT.get(name, "start")))
    if not AT_PATTERN.match(at):
        raise InputError(f"fault {name}.at", at,
                         "start | capture<N> | a skill class name (e.g. MoveWire, GraspWire)")
    delay = _number(f"fault {name}.delay_s", raw.pop("delay_s", DEFAULT_DELAY_S.get(name, 0.0)),
                    0.0, 600.0)
    return FaultSpec(name, _check_params(name, raw), at, delay)


def _check_params(name: str, raw: dict[str, Any]) -> dict[str, Any]:
    out = dict(raw)
    f = f"fault {name}"
    if "count" in PARAMS[name]:
        out["count"] = _count(f"{f}.count", raw.get("count", 1))
    if "skip" in PARAMS[name]:  # estimates left alone first (the anchors come from the first)
        skip = raw.get("skip", 1)
        if isinstance(skip, bool) or not isinstance(skip, int) or skip < 0:
            raise InputError(f"{f}.skip", skip, "a non-negative integer")
        out["skip"] = skip
    if "side" in PARAMS[name]:
        side = raw.get("side", "active" if name != "goal_rejected" else "both")
        if side not in SIDES_OR:
            raise InputError(f"{f}.side", side, " | ".join(SIDES_OR))
        out["side"] = side
    if name == "depth_corrupt":
        mode = raw.get("mode", "zeros")
        if mode not in ("zeros", "stripes", "invalid"):
            raise InputError(f"{f}.mode", mode, "zeros | stripes | invalid")
        out["mode"] = mode
    for key, lo, hi, default in (("force_scale", 0.0, 1.0, 0.05),
                                 ("friction_scale", 0.0, 1.0, 0.05),
                                 ("offset_mm", -500.0, 500.0, 50.0 if name == "missed_grasp"
                                  else 80.0),
                                 ("rot_deg", -180.0, 180.0, 0.0),
                                 ("offset_m", 0.1, 100.0, 1.5), ("down_s", 0.0, 600.0, 1.0)):
        if key in PARAMS[name]:
            out[key] = _number(f"{f}.{key}", raw.get(key, default), lo, hi)
    if name == "disk_full":  # the bytes the disk still takes: part of a line, then nothing
        left = raw.get("bytes", 0)
        if isinstance(left, bool) or not isinstance(left, int) or not 0 <= left <= 10**9:
            raise InputError(f"{f}.bytes", left, "an integer in [0, 1000000000]")
        out["bytes"] = left
    return out


@dataclass
class FiredFault:
    spec: str
    tick: int
    sim_s: float
    detail: dict[str, Any] = field(default_factory=dict)


def active_side(node: py_trees.behaviour.Behaviour) -> Side | None:
    """The arm the triggering skill works with: the wire holder for skills that read it, else
    the skill's own `side`."""
    bb = getattr(node, "bb", None)
    if bb is not None:
        try:
            holder = wire_holder(bb)
        except (KeyError, RuntimeError):
            holder = None
        if holder is not None:
            return holder
    side = getattr(node, "side", None)
    return side if side in ("left", "right") else None


class FaultSchedule:
    """Fires each spec once, when its trigger is seen (a TickObserver). `fire(spec, side)` does
    the injection (a rig fault over Zenoh, or arming an executive-side wrapper)."""

    def __init__(self, specs: list[FaultSpec],
                 fire: Callable[[FaultSpec, Side | None], dict[str, Any]]) -> None:
        self.specs = list(specs)
        self.fire = fire
        self.fired: list[FiredFault] = []
        self._due: dict[int, tuple[float, Side | None]] = {}  # spec index -> (sim time, side)
        self._done: set[int] = set()
        self._captures = 0
        self._seen: dict[int, Status] = {}

    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None:
        started: dict[str, py_trees.behaviour.Behaviour] = {}
        for node in root.iterate():
            before = self._seen.get(id(node), Status.INVALID)
            if node.status != before:
                kind = type(node).__name__
                if node.status == Status.RUNNING:
                    started.setdefault(kind, node)
                if kind == "SenseWire" and node.status == Status.SUCCESS:
                    self._captures += 1
            self._seen[id(node)] = node.status
        for i, spec in enumerate(self.specs):
            if i in self._done or i in self._due:
                continue
            if spec.at == "start" or (spec.at.startswith("capture")
                                      and self._captures >= int(spec.at[7:])):
                self._due[i] = (sim_s + spec.delay_s, None)
            elif spec.at in started:
                self._due[i] = (sim_s + spec.delay_s, active_side(started[spec.at]))
        for i, (t_fire, side) in sorted(self._due.items()):
            if sim_s >= t_fire:
                del self._due[i]
                self._done.add(i)
                detail = self.fire(self.specs[i], side)
                self.fired.append(FiredFault(self.specs[i].text(), tick, round(sim_s, 3),
                                             detail))

    def report(self) -> list[dict[str, Any]]:
        fired = {f.spec for f in self.fired}
        return [{"spec": f.spec, "tick": f.tick, "sim_s": f.sim_s, **f.detail}
                for f in self.fired] + [{"spec": s.text(), "fired": False}
                                        for s in self.specs if s.text() not in fired]
