"""Scenarios: where the wire's ends sit on the tracks, how slack it is, where the target is.

`generate(seed, thickness_m, layout)` draws a scenario from the seed alone (numpy PCG64) and
keeps only draws where the settled wire obstructs the target's extraction path without resting
on the target (`devices.rig.obstruction`); the settle runs the real rod in MuJoCo.
A SPEC is a JSON file (keys `seed`, `thickness`, `layout`, optionally every explicit field of
`scenario_to_dict`) or `seed=7,thickness=0.25in,layout=vertical`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from devices.rig import layout as L
from models.errors import InputError, WireclearError
from models.units import INCH_M, parse_length

Layout = Literal["horizontal", "vertical"]
LAYOUTS: tuple[str, ...] = ("horizontal", "vertical")
SPEC_KEYS = ("seed", "thickness", "layout")
THICKNESS_RANGE_M = (0.1 * INCH_M, 0.75 * INCH_M)
SLACK_RANGE = (0.06, 0.22)  # extra length over the gland-to-gland distance, as a fraction
MAX_ATTEMPTS = 25
EXPLICIT_KEYS = ("end_a_m", "end_b_m", "slack", "bulge_dir", "target_position_m")
OPTIONAL_KEYS = ("version", "target_quat_wxyz", "exit_a_dir", "exit_b_dir", "attempts")
GLAND_TILT = 0.8  # gland axis = normalize(-x + GLAND_TILT * toward the other end)


@dataclass(frozen=True)
class Scenario:
    seed: int
    thickness_m: float
    layout: Layout
    end_a_m: tuple[float, float, float]  # gland tip (wire end) on the first track
    end_b_m: tuple[float, float, float]
    slack: float  # wire length / end distance - 1
    bulge_dir: tuple[float, float, float]  # unit, direction the reference shape bows
    target_position_m: tuple[float, float, float]  # seated cube centre
    target_quat_wxyz: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    exit_a_dir: tuple[float, float, float] = (-1.0, 0.0, 0.0)  # unit, wire leaving gland a
    exit_b_dir: tuple[float, float, float] = (-1.0, 0.0, 0.0)
    attempts: int = 1  # draws it took to find an obstructing scenario

    @property
    def wire_length_m(self) -> float:
        chord = float(np.linalg.norm(np.subtract(self.end_b_m, self.end_a_m)))
        return chord * (1.0 + self.slack)

    @property
    def name(self) -> str:
        return f"seed={self.seed},thickness={self.thickness_m / INCH_M:.4g}in,layout={self.layout}"


class ScenarioError(WireclearError):
    """No obstructing scenario could be drawn from this seed."""


def _vec(value: Any, field: str, n: int = 3) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float) if isinstance(value, list) else None
    except (ValueError, TypeError):  # non-numbers or ragged rows
        arr = None
    if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InputError(field, value, f"a list of {n} finite numbers")
    return tuple(float(v) for v in arr)


def _thickness(value: Any) -> float:
    t = parse_length(value, "scenario.thickness")
    if not THICKNESS_RANGE_M[0] <= t <= THICKNESS_RANGE_M[1]:
        raise InputError("scenario.thickness", value,
                         "0.1in .. 0.75in (the rig's wires: 0.25in, 0.375in, 0.5in)")
    return t


def _layout(value: Any) -> Layout:
    if value not in LAYOUTS:
        raise InputError("scenario.layout", value, " | ".join(LAYOUTS))
    return "horizontal" if value == "horizontal" else "vertical"


def _seed(value: Any) -> int:
    try:
        seed = int(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError("scenario.seed", value, "a non-negative integer") from None
    if seed < 0 or (isinstance(value, float) and not value.is_integer()):
        raise InputError("scenario.seed", value, "a non-negative integer")
    return seed


def parse_spec(spec: str) -> Scenario:
    """A JSON scenario file path, or comma-separated key=value pairs; raises InputError."""
    if not isinstance(spec, str):
        raise InputError("scenario", spec, "a JSON file path or 'seed=7,thickness=0.25in,...'")
    path = Path(spec)
    if spec.endswith(".json") or ("=" not in spec and _is_file(path)):
        if not _is_file(path):
            raise InputError("scenario", spec, "an existing JSON scenario file")
        try:
            obj = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise InputError("scenario", spec, f"valid JSON ({exc.msg}, line {exc.lineno})") \
                from None
        except (UnicodeDecodeError, RecursionError, OSError) as exc:
            raise InputError("scenario", spec, f"a readable UTF-8 JSON file, not nested too "
                             f"deeply ({type(exc).__name__})") from None
        return scenario_from_dict(obj)
    fields: dict[str, str] = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise InputError("scenario", item, "key=value pairs, keys: " + ", ".join(SPEC_KEYS))
        if key not in SPEC_KEYS:
            raise InputError(f"scenario.{key}", value, "keys: " + ", ".join(SPEC_KEYS))
        fields[key] = value.strip()
    return scenario_from_dict(fields)


def _is_file(path: Path) -> bool:
    """False for paths the OS refuses (e.g. a SPEC longer than a file name), not OSError."""
    try:
        return path.is_file()
    except OSError:
        return False


def _attempts(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError("scenario.attempts", value, "a positive integer")
    return value


def scenario_from_dict(obj: Any) -> Scenario:
    if not isinstance(obj, dict):
        raise InputError("scenario", obj, "a JSON object")
    allowed = SPEC_KEYS + EXPLICIT_KEYS + OPTIONAL_KEYS
    for key in obj:
        if key not in allowed:
            raise InputError(f"scenario.{key}", obj[key], "keys: " + ", ".join(allowed))
    seed = _seed(obj.get("seed", 0))
    thickness = _thickness(obj.get("thickness", "0.375in"))
    layout = _layout(obj.get("layout", "horizontal"))
    given = [k for k in EXPLICIT_KEYS if k in obj]
    if not given:
        return generate(seed, thickness, layout)
    missing = [k for k in EXPLICIT_KEYS if k not in obj]
    if missing:
        raise InputError(f"scenario.{missing[0]}", None,
                         "all of " + ", ".join(EXPLICIT_KEYS) + " when any is given")
    slack = obj["slack"]
    if isinstance(slack, bool) or not isinstance(slack, int | float) or not 0.0 < slack < 1.0:
        raise InputError("scenario.slack", slack, "a fraction in (0, 1)")
    bulge = _vec(obj["bulge_dir"], "scenario.bulge_dir")
    if np.linalg.norm(bulge) < 1e-6:
        raise InputError("scenario.bulge_dir", obj["bulge_dir"], "a non-zero vector")
    exits = [_unit(obj.get(k, [-1.0, 0.0, 0.0]), f"scenario.{k}")
             for k in ("exit_a_dir", "exit_b_dir")]
    return Scenario(seed, thickness, layout,
                    _vec(obj["end_a_m"], "scenario.end_a_m"),  # type: ignore[arg-type]
                    _vec(obj["end_b_m"], "scenario.end_b_m"),  # type: ignore[arg-type]
                    float(slack), bulge,  # type: ignore[arg-type]
                    _vec(obj["target_position_m"],  # type: ignore[arg-type]
                         "scenario.target_position_m"),
                    exit_a_dir=exits[0], exit_b_dir=exits[1],  # type: ignore[arg-type]
                    attempts=_attempts(obj.get("attempts", 1)))


def _unit(value: Any, field: str) -> tuple[float, ...]:
    v = np.array(_vec(value, field))
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        raise InputError(field, value, "a non-zero vector")
    return tuple(float(x) for x in v / n)


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    return {"version": 1, "seed": s.seed, "thickness": f"{s.thickness_m:.6g}m",
            "layout": s.layout, "end_a_m": list(s.end_a_m), "end_b_m": list(s.end_b_m),
            "slack": s.slack, "bulge_dir": list(s.bulge_dir),
            "target_position_m": list(s.target_position_m),
            "target_quat_wxyz": list(s.target_quat_wxyz), "exit_a_dir": list(s.exit_a_dir),
            "exit_b_dir": list(s.exit_b_dir), "attempts": s.attempts}


def _base_on_track(rng: np.random.Generator, track: L.Track) -> np.ndarray:
    s = rng.uniform(-track.half_length + L.END_MARGIN, track.half_length - L.END_MARGIN)
    p = track.center + s * track.axis
    return np.array([L.TRACK_FACE_X, p[1], p[2]])


def _t3(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _draw_wire(rng: np.random.Generator, layout: Layout) -> tuple[Any, ...]:
    """Gland bases on the tracks; each gland leans toward the other end (GLAND_TILT)."""
    tr = L.tracks()
    first, second = ("left", "right") if layout == "horizontal" else ("top", "bottom")
    base_a, base_b = _base_on_track(rng, tr[first]), _base_on_track(rng, tr[second])
    chord = (base_b - base_a) / np.linalg.norm(base_b - base_a)
    out = np.array([-1.0, 0.0, 0.0])
    ea = (out + GLAND_TILT * chord) / np.linalg.norm(out + GLAND_TILT * chord)
    eb = (out - GLAND_TILT * chord) / np.linalg.norm(out - GLAND_TILT * chord)
    a, b = _t3(base_a + L.GLAND_LENGTH * ea), _t3(base_b + L.GLAND_LENGTH * eb)
    slack = float(rng.uniform(*SLACK_RANGE))
    # bow: mostly sideways (down for horizontal wires), partly out of the panel
    side = np.array([0.0, 0.0, -1.0]) if layout == "horizontal" else \
        np.array([0.0, float(rng.choice([-1.0, 1.0])), 0.0])
    phi = rng.uniform(math.radians(25), math.radians(70))
    bulge = math.cos(phi) * np.array([-1.0, 0.0, 0.0]) + math.sin(phi) * side
    return a, b, slack, tuple(float(v) for v in bulge), _t3(ea), _t3(eb)


def generate(seed: int, thickness_m: float, layout: Layout) -> Scenario:
    """Draw until the settled wire obstructs the target's path without touching it."""
    from devices.rig.obstruction import choose_target, obstruction_report
    from devices.rig.settle import settled_rod

    rng = np.random.default_rng(seed)
    for attempt in range(1, MAX_ATTEMPTS + 1):
        a, b, slack, bulge, ea, eb = _draw_wire(rng, layout)
        draft = Scenario(seed, thickness_m, layout, a, b, slack, bulge,
                         (float(L.cube_home_center()[0]), 0.0, 0.4), exit_a_dir=ea,
                         exit_b_dir=eb, attempts=attempt)
        rod = settled_rod(draft, include_target=False)
        target = choose_target(rng, rod, thickness_m / 2)
        if target is None:
            continue
        candidate = Scenario(seed, thickness_m, layout, a, b, slack, bulge, target,
                             exit_a_dir=ea, exit_b_dir=eb, attempts=attempt)
        rod = settled_rod(candidate, include_target=True)
        if obstruction_report(rod, candidate).ok:
            return candidate
    raise ScenarioError(f"scenario seed={seed}: no obstructing draw in {MAX_ATTEMPTS} attempts")
