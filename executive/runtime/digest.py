"""The mission's decisions in order, and their hash: `decision_digest` in `mission run --json`.

A decision is what the mission chose or commanded, with the tick it happened at: each candidate
tried and the arm allocation for it (from the blackboard), every goal sent to an arm (its joint
trajectory or gripper command) and every cancel, and the outcome with its reason. Numbers are
rounded (joint angles to 1 urad, times to 1 us) so that the hash compares decisions, not the
last bits of a float. Under lockstep (docs/lockstep.md) one seed and one commit give one digest;
the record's decisions.jsonl lists the decisions, so two runs that differ can be diffed.
Wall-clock figures (decision time, messages naming seconds of CPU) are not decisions.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import py_trees

from devices.client.interfaces import JointTrajectory, Side
from executive.runtime.disk import RecordDisk
from skills.blackboard import ALLOCATION, CANDIDATE

log = logging.getLogger("wireclear.executive")

DIGITS = 6  # decimals kept of every number [rad, s, m, N]
WATCHED = (CANDIDATE, ALLOCATION)


def plain(value: object, digits: int = DIGITS) -> Any:
    """JSON-able builtins, floats rounded to `digits` decimals (NaN and inf as strings)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name), digits) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): plain(v, digits) for k, v in sorted(value.items(), key=lambda i: str(i[0]))}
    if isinstance(value, (list, tuple)):
        return [plain(v, digits) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist(), digits)
    if isinstance(value, np.generic):
        return plain(value.item(), digits)
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        rounded = round(value, digits)
        return 0.0 if rounded == 0.0 else rounded  # -0.0 and 0.0 are one decision
    return str(value)


class DecisionLog:
    """Collects the decisions: a tick observer (the blackboard's choices) and a MotionLog goal
    listener (the goals), closed by `outcome`."""

    def __init__(self) -> None:
        self.decisions: list[dict[str, Any]] = []
        self.tick = 0
        self._seen: dict[str, str] = {}
        self._objects: dict[str, object] = {}  # the value last serialized, per key
        self._bb = py_trees.blackboard.Client(name="decision digest")
        for key in WATCHED:
            self._bb.register_key(key=key.name, access=py_trees.common.Access.READ)

    def on_tick(self, tick: int, root: py_trees.behaviour.Behaviour, sim_s: float,
                wall_s: float) -> None:
        self.tick = tick
        for key in WATCHED:
            if not self._bb.exists(key.name):
                continue
            obj = self._bb.get(key.name)
            if obj is self._objects.get(key.name):
                continue  # the same (frozen) value as last tick: nothing to serialize again
            self._objects[key.name] = obj
            value = plain(obj)
            text = json.dumps(value, sort_keys=True)
            if self._seen.get(key.name) != text:
                self._seen[key.name] = text
                self.decisions.append({"tick": tick, "what": key.name, "value": value})

    def on_goal(self, side: Side, kind: str, detail: object) -> None:
        """A goal sent (`trajectory`: a JointTrajectory; `gripper`: (command, force)) or a
        cancel; `tick` is the tick in which it was sent (the one after the last observed)."""
        if isinstance(detail, JointTrajectory):
            value: Any = {"t_s": plain(np.asarray(detail.t_s)),
                          "q_rad": plain(np.asarray(detail.q_rad))}
        elif isinstance(detail, tuple) and len(detail) == 2:
            value = {"command": str(detail[0]), "max_force_N": plain(detail[1])}
        else:
            value = None
        self.decisions.append({"tick": self.tick + 1, "what": f"{side} {kind}", "value": value})

    def outcome(self, outcome: str, reason: str) -> None:
        self.decisions.append({"tick": self.tick, "what": "outcome",
                               "value": {"outcome": outcome, "reason": reason}})

    def digest(self) -> str:
        return decision_digest(self.decisions)

    def write(self, record: Path, disk: RecordDisk | None = None) -> None:
        """decisions.jsonl in the record (one decision a line); never raises (a record that
        cannot take it loses only this file)."""
        text = "".join(json.dumps(d, sort_keys=True, separators=(",", ":")) + "\n"
                       for d in self.decisions)
        try:
            (disk or RecordDisk()).write_file(record / "decisions.jsonl", text.encode())
        except OSError as exc:  # the digest in result.json still compares the runs
            log.warning("decisions.jsonl not written in %s: %s", record, exc)


def decision_digest(decisions: Sequence[dict[str, Any]]) -> str:
    """sha256 of the decisions' canonical JSON lines, as 16 hex digits."""
    h = hashlib.sha256()
    for decision in decisions:
        h.update(json.dumps(decision, sort_keys=True, separators=(",", ":")).encode())
        h.update(b"\n")
    return h.hexdigest()[:16]
