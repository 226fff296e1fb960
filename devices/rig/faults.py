"""Fault injection for the simulated rig: a small table of named faults and their parameters.

| name | params | effect |
|---|---|---|
| camera_drop | count (1; -1 = until cleared) | capture() raises CameraFault |
| depth_corrupt | mode zeros / stripes / invalid, count | the depth image is corrupted |
| rgb_blackout | count | the colour image is black |
| gripper_slip | side, force_scale (0.3), friction_scale (0.3) | weaker squeeze, slicker pads |
| arm_hung | side | goals are accepted but the arm never moves (progress stays 0) |
| estop | on (true) | e-stop: goals abort, arms hold, new goals are rejected |
| clear | - | removes every fault (e-stop included) |
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from models.errors import InputError, WireclearError

FAULTS = ("camera_drop", "depth_corrupt", "rgb_blackout", "gripper_slip", "arm_hung", "estop",
          "clear")
DEPTH_MODES = ("zeros", "stripes", "invalid")
PARAMS: dict[str, tuple[str, ...]] = {
    "camera_drop": ("count",), "depth_corrupt": ("mode", "count"), "rgb_blackout": ("count",),
    "gripper_slip": ("side", "force_scale", "friction_scale"), "arm_hung": ("side",),
    "estop": ("on",), "clear": (),
}


class CameraFault(WireclearError):
    """The (simulated) camera failed to deliver a frame."""


@dataclass
class FaultState:
    camera_drop: int = 0
    depth_corrupt: int = 0
    depth_mode: str = "zeros"
    rgb_blackout: int = 0
    slip: dict[str, tuple[float, float]] = field(default_factory=dict)
    hung: set[str] = field(default_factory=set)

    def active(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.camera_drop:
            out["camera_drop"] = {"count": self.camera_drop}
        if self.depth_corrupt:
            out["depth_corrupt"] = {"count": self.depth_corrupt, "mode": self.depth_mode}
        if self.rgb_blackout:
            out["rgb_blackout"] = {"count": self.rgb_blackout}
        for side, (f, mu) in self.slip.items():
            out.setdefault("gripper_slip", {})[side] = {"force_scale": f, "friction_scale": mu}
        if self.hung:
            out["arm_hung"] = sorted(self.hung)
        return out


def _count(params: dict[str, Any]) -> int:
    value = params.get("count", 1)
    if isinstance(value, bool) or not isinstance(value, int) or (value < 1 and value != -1):
        raise InputError("params.count", value, "a positive integer, or -1 for until cleared")
    return value


def _side(params: dict[str, Any]) -> str:
    side = params.get("side")
    if side not in ("left", "right"):
        raise InputError("params.side", side, "left | right")
    return str(side)


def _scale(params: dict[str, Any], key: str, default: float) -> float:
    value = params.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or \
            not 0.0 <= float(value) <= 1.0:
        raise InputError(f"params.{key}", value, "a number in [0, 1]")
    return float(value)


def parse_fault(name: Any, params: Any) -> tuple[str, dict[str, Any]]:
    if name not in FAULTS:
        raise InputError("fault", name, " | ".join(FAULTS))
    if params is None:
        params = {}
    if not isinstance(params, dict):
        raise InputError("params", params, "an object of fault parameters")
    accepted = PARAMS[str(name)]
    for key in params:
        if key not in accepted:
            raise InputError(f"params.{key}", params[key],
                             f"parameters of {name}: " + (", ".join(accepted) or "none"))
    out: dict[str, Any] = {}
    if name in ("camera_drop", "depth_corrupt", "rgb_blackout"):
        out["count"] = _count(params)
    if name == "depth_corrupt":
        mode = params.get("mode", "zeros")
        if mode not in DEPTH_MODES:
            raise InputError("params.mode", mode, " | ".join(DEPTH_MODES))
        out["mode"] = mode
    if name in ("gripper_slip", "arm_hung"):
        out["side"] = _side(params)
    if name == "gripper_slip":
        out["force_scale"] = _scale(params, "force_scale", 0.3)
        out["friction_scale"] = _scale(params, "friction_scale", 0.3)
    if name == "estop":
        on = params.get("on", True)
        if not isinstance(on, bool):
            raise InputError("params.on", on, "true | false")
        out["on"] = on
    return str(name), out


def corrupt_depth(depth_mm: np.ndarray, mode: str, rng: np.random.Generator) -> np.ndarray:
    out = depth_mm.copy()
    if mode == "zeros":
        out[:] = 0
    elif mode == "stripes":
        period = 16
        rows = (np.arange(out.shape[0]) // period) % 2 == 1
        out[rows] = 0
        out[:, ::period] = 65535
    else:  # invalid: saturated and random garbage
        mask = rng.random(out.shape) < 0.5
        out[mask] = rng.integers(60000, 65536, size=int(mask.sum()), dtype=np.uint16)
    return out
