"""Scenario SPECs, parsed without MuJoCo: `parse_scenario_spec(spec) -> ScenarioSpec`.

A SPEC is a JSON file (keys `seed`, `thickness`, `layout`, optionally every explicit field of
`scenario_to_dict`) or `seed=7,thickness=0.25in,layout=vertical`. `slack=LO-HI` (fractions,
`slack=0.15-0.35`) draws the wire's slack from that range instead of `SLACK_RANGE`; in a JSON
file a string `slack` is that range and a number the explicit field. `targets=N` (1 .. 3,
default 1) puts N parts in the rack: the first as every seed always had it, the others drawn
on a stream of their own (`devices.rig.extra_targets`), so the wire and the first part stay.
Parsing validates it and says what it names: a `SeededSpec` (a scenario still to be drawn from
the seed) or, when every explicit field is given, the `Scenario` itself. Drawing a seeded
scenario (the wire settled in MuJoCo) is the separate step `devices.rig.scenario_gen.generate`;
`devices.rig.scenario` joins the two (`parse_spec`, `scenario_from_spec`). Imports numpy and
models only: no MuJoCo.

Refused, naming the field: an empty SPEC (a record could not say what ran), a key given twice, a
seed outside 0 .. 2**32-1, and a scene, world or MuJoCo (.xml) file passed as a scenario.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeAlias

import numpy as np

from models.errors import InputError
from models.units import INCH_M, parse_length

Layout = Literal["horizontal", "vertical"]
LAYOUTS: tuple[str, ...] = ("horizontal", "vertical")
SPEC_KEYS = ("seed", "thickness", "layout", "sensing", "slack", "targets")
EFFECTS: tuple[str, ...] = ("camera", "cad", "depth", "rgb", "distractors")
SENSING_PROFILES: tuple[str, ...] = ("realistic", "ideal")
DEFAULT_SENSING = "realistic"  # a SPEC that does not say: the sim as unkind as a real rig
THICKNESS_RANGE_M = (0.1 * INCH_M, 0.75 * INCH_M)
# extra length over the gland-to-gland distance, as a fraction, that a seed draws from when its
# SPEC names no `slack` range (devices.rig.scenario_gen; here so parsing needs no MuJoCo)
SLACK_RANGE = (0.06, 0.22)
EXPLICIT_KEYS = ("end_a_m", "end_b_m", "slack", "bulge_dir", "target_position_m")
# slack_range: the range an explicit scenario's slack was drawn from (provenance: its name
# re-draws it), never used to draw
OPTIONAL_KEYS = ("version", "target_quat_wxyz", "exit_a_dir", "exit_b_dir", "attempts",
                 "slack_range", "extra_targets_m")
# parts in the rack a SPEC may ask for (`targets=N`): the first is every seed's own target, the
# others are drawn beside it (devices.rig.extra_targets); the target region fits three sockets
# with the gripper's footprint between them, not more
MAX_TARGETS = 3
TARGETS_ACCEPTED = f"an integer in 1 .. {MAX_TARGETS} (parts in the rack; default 1)"
SLACK_ACCEPTED = "LO-HI, two fractions with 0 < LO < HI < 1 (e.g. 0.15-0.35)"
SEED_MAX = 2**32 - 1  # a seed is a 32-bit unsigned integer
SEED_ACCEPTED = f"an integer in 0 .. {SEED_MAX}"
SPEC_ACCEPTED = "seed=N,thickness=...,layout=... or a scenario JSON file (docs/rig.md)"
# top-level keys of a scene file (models.geometry.scene) and a world file (docs/world-model.md)
# that no scenario has: a file with them is one of those, passed where a scenario goes
SCENE_FILE_KEYS = ("units", "panel", "floor", "obstacles", "end_effector")
WORLD_FILE_KEYS = ("camera", "tolerances")

Vec3 = tuple[float, float, float]
SlackRange = tuple[float, float]


@dataclass(frozen=True)
class Scenario:
    """One rig set-up, world frame [m] (docs/rig.md: origin midway between the robot bases on the
    table top, +x toward the panel, +z up)."""

    seed: int
    thickness_m: float
    layout: Layout
    end_a_m: Vec3  # gland tip (wire end) on the first track
    end_b_m: Vec3
    slack: float  # wire length / end distance - 1
    bulge_dir: Vec3  # unit, direction the reference shape bows
    target_position_m: Vec3  # seated cube centre
    target_quat_wxyz: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    exit_a_dir: Vec3 = (-1.0, 0.0, 0.0)  # unit, wire leaving gland a
    exit_b_dir: Vec3 = (-1.0, 0.0, 0.0)
    attempts: int = 1  # draws it took to find an obstructing scenario
    sensing: str = DEFAULT_SENSING  # canonical (sensing_name): realistic, ideal or effects
    slack_range: SlackRange | None = None  # drawn from this range (None: SLACK_RANGE)
    # seated centres of the parts after the first (`targets=N`, N > 1), in their own sockets;
    # every part has target_quat_wxyz's orientation. () : the one part every scenario had
    extra_targets_m: tuple[Vec3, ...] = ()

    @property
    def targets(self) -> int:
        """How many parts the rack holds (`targets=N`)."""
        return 1 + len(self.extra_targets_m)

    @property
    def target_positions_m(self) -> tuple[Vec3, ...]:
        """Every part's seated centre, the first (`target_position_m`) first."""
        return (self.target_position_m, *self.extra_targets_m)

    @property
    def wire_length_m(self) -> float:
        chord = float(np.linalg.norm(np.subtract(self.end_b_m, self.end_a_m)))
        return chord * (1.0 + self.slack)

    @property
    def name(self) -> str:
        return (f"seed={self.seed},thickness={self.thickness_m / INCH_M:.4g}in,"
                f"layout={self.layout},sensing={self.sensing}"
                + slack_spec_suffix(self.slack_range) + targets_spec_suffix(self.targets))

    @property
    def effects(self) -> frozenset[str]:
        return parse_sensing(self.sensing)


@dataclass(frozen=True)
class SeededSpec:
    """A scenario still to be drawn: `devices.rig.scenario_gen.generate(seed, thickness_m,
    layout)` (MuJoCo) turns it into a `Scenario`."""

    seed: int
    thickness_m: float  # validated: within THICKNESS_RANGE_M [m]
    layout: Layout
    sensing: str = DEFAULT_SENSING
    slack_range: SlackRange | None = None  # None: SLACK_RANGE, the draw every seed had before
    targets: int = 1  # parts in the rack (1 .. MAX_TARGETS); 1: the scenario every seed had


ScenarioSpec: TypeAlias = SeededSpec | Scenario
"""What a SPEC names: a seed to draw from, or the whole scenario given explicitly."""


def parse_sensing(value: object) -> frozenset[str]:
    """A SPEC's `sensing`: `realistic` (every effect), `ideal` (none), or effects joined by `+`
    (`depth+rgb`: those alone, to measure what each costs). Raises InputError."""
    accepted = "realistic | ideal | effects joined by '+' from " + ", ".join(EFFECTS)
    if not isinstance(value, str) or not value.strip():
        raise InputError("scenario.sensing", value, accepted)
    v = value.strip()
    if v == "realistic":
        return frozenset(EFFECTS)
    if v == "ideal":
        return frozenset()
    parts = [p.strip() for p in v.split("+")]
    for part in parts:
        if part not in EFFECTS:
            raise InputError("scenario.sensing", value, accepted)
    return frozenset(parts)


def sensing_name(effects: frozenset[str]) -> str:
    """The canonical SPEC value of a set of effects (`parse_sensing`'s inverse)."""
    if effects == frozenset(EFFECTS):
        return "realistic"
    if not effects:
        return "ideal"
    return "+".join(e for e in EFFECTS if e in effects)


def parse_slack_range(value: object, field: str = "scenario.slack") -> SlackRange:
    """A SPEC's `slack=LO-HI` (or a (LO, HI) pair): the range a seed draws its wire's slack
    from. Raises InputError naming `field`."""
    if isinstance(value, str):
        parts = value.strip().split("-")
        if len(parts) != 2:
            raise InputError(field, value, SLACK_ACCEPTED)
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            raise InputError(field, value, SLACK_ACCEPTED) from None
    elif isinstance(value, tuple | list) and len(value) == 2 and all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        lo, hi = float(value[0]), float(value[1])
    else:
        raise InputError(field, value, SLACK_ACCEPTED)
    # written so that NaN fails too; 1 and above would be a wire twice its chord or more
    if not 0.0 < lo < hi < 1.0:
        raise InputError(field, value, SLACK_ACCEPTED)
    return (lo, hi)


def slack_range_name(slack_range: SlackRange) -> str:
    """The canonical SPEC value `LO-HI` (`parse_slack_range`'s inverse: positional digits, the
    shortest that read back as the same floats, so a name re-draws the same wire)."""
    return "-".join(np.format_float_positional(v, trim="-") for v in slack_range)


def slack_spec_suffix(slack_range: SlackRange | None) -> str:
    """`,slack=LO-HI` for a SPEC string, "" for the default range (a SPEC without the key keeps
    the name it always had)."""
    return "" if slack_range is None else f",slack={slack_range_name(slack_range)}"


def parse_targets(value: object, field: str = "scenario.targets") -> int:
    """A SPEC's `targets=N`: how many parts the rack holds. Raises InputError naming `field`."""
    if isinstance(value, str):
        text = value.strip()
        n = int(text) if text.isascii() and text.isdigit() else None  # ASCII digits only
    elif isinstance(value, int) and not isinstance(value, bool):
        n = value
    else:
        n = None
    if n is None or not 1 <= n <= MAX_TARGETS:
        raise InputError(field, value, TARGETS_ACCEPTED)
    return n


def targets_spec_suffix(targets: int) -> str:
    """`,targets=N` for a SPEC string, "" for the one part (a SPEC without the key keeps the
    name it always had)."""
    return "" if targets == 1 else f",targets={targets}"


def _vec(value: Any, field: str, n: int = 3) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float) if isinstance(value, list) else None
    except (ValueError, TypeError):  # non-numbers or ragged rows
        arr = None
    if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InputError(field, value, f"a list of {n} finite numbers")
    return tuple(float(v) for v in arr)


def _vec3(value: Any, field: str) -> Vec3:
    x, y, z = _vec(value, field)
    return (x, y, z)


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
    if seed > SEED_MAX:
        raise InputError("scenario.seed", value, SEED_ACCEPTED)
    return seed


def parse_scenario_spec(spec: str) -> ScenarioSpec:
    """A JSON scenario file path, or comma-separated key=value pairs; raises InputError.
    Never draws (no MuJoCo): a seeded SPEC comes back as a SeededSpec. Refused: an empty SPEC
    (nothing a record could name), a key given twice, a scene, world or MuJoCo (.xml) file."""
    if not isinstance(spec, str):
        raise InputError("scenario", spec, "a JSON file path or 'seed=7,thickness=0.25in,...'")
    if not any(s.strip() for s in spec.split(",")):
        # "" would run seed 0 under a name that does not say so: nothing could reproduce it
        raise InputError("scenario", spec, "a non-empty SPEC: " + SPEC_ACCEPTED
                         + ", e.g. seed=7,thickness=0.25in,layout=vertical")
    path = Path(spec)
    if spec.lower().endswith(".xml") and ("=" not in spec or _is_file(path)):
        raise InputError("scenario", spec, _not_a_scenario("a MuJoCo scene file (.xml; the sim "
                                                           "builds its own from the scenario)"))
    if spec.endswith(".json") or ("=" not in spec and _is_file(path)):
        if not _is_file(path):
            raise InputError("scenario", spec, "an existing JSON scenario file")
        try:
            text = path.read_text(encoding="utf-8")
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            if text.lstrip("\ufeff \t\r\n").startswith("<"):
                raise InputError("scenario", spec, _not_a_scenario(
                    "a MuJoCo scene file (XML; the sim builds its own from the scenario)")) \
                    from None
            raise InputError("scenario", spec, f"valid JSON ({exc.msg}, line {exc.lineno})") \
                from None
        except (UnicodeDecodeError, RecursionError, OSError) as exc:
            raise InputError("scenario", spec, f"a readable UTF-8 JSON file, not nested too "
                             f"deeply ({type(exc).__name__})") from None
        kind = _file_kind(obj)
        if kind is not None:
            raise InputError("scenario", spec, _not_a_scenario(kind))
        return scenario_spec_from_dict(obj)
    fields: dict[str, str] = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise InputError("scenario", item, "key=value pairs, keys: " + ", ".join(SPEC_KEYS))
        if key not in SPEC_KEYS:
            raise InputError(f"scenario.{key}", value, "keys: " + ", ".join(SPEC_KEYS))
        if key in fields:  # the last would win silently, and the record would name both
            raise InputError(f"scenario.{key}", value.strip(),
                             f"each key once ({key} is already {fields[key]!r})")
        fields[key] = value.strip()
    return scenario_spec_from_dict(fields)


def _not_a_scenario(what: str) -> str:
    """The `accepted` of an InputError for a file that is `what`, not a scenario."""
    return f"a scenario, not {what}; a scenario is {SPEC_ACCEPTED}"


def _file_kind(obj: Any) -> str | None:
    """What a JSON object passed as a scenario is instead (a world or scene file), or None.
    Only an object with no scenario key: one with both is a scenario with unknown keys."""
    if not isinstance(obj, dict) or any(k in obj for k in SPEC_KEYS + EXPLICIT_KEYS):
        return None
    if any(k in obj for k in WORLD_FILE_KEYS) and any(k in obj for k in SCENE_FILE_KEYS):
        return "a world file (docs/world-model.md: pass it as --world FILE)"
    if any(k in obj for k in SCENE_FILE_KEYS):
        return ("a scene file (a planning scene: pass it to `wireclear plan SCENE`, or as "
                "--world FILE)")
    return None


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


def scenario_spec_from_dict(obj: Any) -> ScenarioSpec:
    """A parsed JSON object (or the key=value fields) -> the spec; raises InputError."""
    if not isinstance(obj, dict):
        raise InputError("scenario", obj, "a JSON object")
    allowed = SPEC_KEYS + EXPLICIT_KEYS + OPTIONAL_KEYS
    for key in obj:
        if key not in allowed:
            raise InputError(f"scenario.{key}", obj[key], "keys: " + ", ".join(allowed))
    seed = _seed(obj.get("seed", 0))
    thickness = _thickness(obj.get("thickness", "0.375in"))
    layout = _layout(obj.get("layout", "horizontal"))
    sensing = sensing_name(parse_sensing(obj.get("sensing", DEFAULT_SENSING)))
    # a string `slack` is the range to draw from (a key=value SPEC's values are all strings), a
    # number is the explicit field
    slack_is_range = isinstance(obj.get("slack"), str)
    given = [k for k in EXPLICIT_KEYS if k in obj and not (k == "slack" and slack_is_range)]
    targets = parse_targets(obj["targets"]) if "targets" in obj else None
    if not given:
        for key, hint in (("slack_range", "a seeded SPEC says slack=LO-HI"),
                          ("extra_targets_m", "a seeded SPEC says targets=N")):
            if key in obj:
                raise InputError(f"scenario.{key}", obj[key],
                                 f"only beside the explicit fields ({hint})")
        slack_range = parse_slack_range(obj["slack"]) if slack_is_range else None
        return SeededSpec(seed, thickness, layout, sensing, slack_range,
                          1 if targets is None else targets)
    missing = [k for k in EXPLICIT_KEYS if k not in obj]
    if missing:
        raise InputError(f"scenario.{missing[0]}", None,
                         "all of " + ", ".join(EXPLICIT_KEYS) + " when any is given")
    slack = obj["slack"]
    if isinstance(slack, bool) or not isinstance(slack, int | float) or not 0.0 < slack < 1.0:
        raise InputError("scenario.slack", slack, "a fraction in (0, 1) (a LO-HI range only "
                         "in a seeded SPEC)" if slack_is_range else "a fraction in (0, 1)")
    drawn_from = (parse_slack_range(obj["slack_range"], "scenario.slack_range")
                  if obj.get("slack_range") is not None else None)
    bulge = _vec3(obj["bulge_dir"], "scenario.bulge_dir")
    if np.linalg.norm(bulge) < 1e-6:
        raise InputError("scenario.bulge_dir", obj["bulge_dir"], "a non-zero vector")
    exits = [_unit(obj.get(k, [-1.0, 0.0, 0.0]), f"scenario.{k}")
             for k in ("exit_a_dir", "exit_b_dir")]
    extra = _extra_targets(obj.get("extra_targets_m", []), targets)
    return Scenario(seed, thickness, layout,
                    _vec3(obj["end_a_m"], "scenario.end_a_m"),
                    _vec3(obj["end_b_m"], "scenario.end_b_m"),
                    float(slack), bulge,
                    _vec3(obj["target_position_m"], "scenario.target_position_m"),
                    exit_a_dir=exits[0], exit_b_dir=exits[1],
                    attempts=_attempts(obj.get("attempts", 1)), sensing=sensing,
                    slack_range=drawn_from, extra_targets_m=extra)


def _extra_targets(value: Any, targets: int | None) -> tuple[Vec3, ...]:
    """An explicit scenario's parts after the first: a list of seated centres [m], as many as
    `targets` (when given) says, less the first."""
    field = "scenario.extra_targets_m"
    if not isinstance(value, list) or len(value) > MAX_TARGETS - 1:
        raise InputError(field, value, f"a list of at most {MAX_TARGETS - 1} seated centres "
                         "[x, y, z] in metres (the parts after the first)")
    extra = tuple(_vec3(v, f"{field}[{i}]") for i, v in enumerate(value))
    if targets is not None and targets != 1 + len(extra):
        raise InputError("scenario.targets", targets,
                         f"1 + the {len(extra)} centres of extra_targets_m ({1 + len(extra)})")
    return extra


def _unit(value: Any, field: str) -> Vec3:
    v = np.array(_vec(value, field))
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        raise InputError(field, value, "a non-zero vector")
    x, y, z = (float(c) for c in v / n)
    return (x, y, z)


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    return {"version": 1, "seed": s.seed, "thickness": f"{s.thickness_m:.6g}m",
            "layout": s.layout, "end_a_m": list(s.end_a_m), "end_b_m": list(s.end_b_m),
            "slack": s.slack, "bulge_dir": list(s.bulge_dir),
            "target_position_m": list(s.target_position_m),
            "target_quat_wxyz": list(s.target_quat_wxyz), "exit_a_dir": list(s.exit_a_dir),
            "exit_b_dir": list(s.exit_b_dir), "attempts": s.attempts, "sensing": s.sensing,
            # only when drawn from a range of its own: every other scenario's file is unchanged
            **({} if s.slack_range is None else {"slack_range": slack_range_name(s.slack_range)}),
            # only with more than one part: a one-part scenario's file is unchanged
            **({} if not s.extra_targets_m else {
                "targets": s.targets, "extra_targets_m": [list(t) for t in s.extra_targets_m]})}
