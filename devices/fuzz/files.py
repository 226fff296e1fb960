"""Fuzz the file parsers in-process: scene JSON (models/geometry/scene.py) and scenario SPECs,
strings and files (devices/rig/scenario_spec.py). Each case must either parse or raise InputError
naming a field; anything else is counted by exception type (a finding).

Scenario SPECs go through the parser alone (`devices.rig.scenario_spec.parse_scenario_spec`): a
valid seeded SPEC comes back as a SeededSpec, nothing is drawn (no MuJoCo settle, no MuJoCo
import): the parser is fuzzed, not the draw.
"""

from __future__ import annotations

import copy
import json
import math
import pathlib
import random
import tempfile
from collections import Counter
from typing import Any

import devices.rig.scenario_spec as S
from models.errors import InputError
from models.geometry.scene import load_scene, parse_scene

EXAMPLE_SCENE = pathlib.Path(__file__).resolve().parents[2] / "examples" / "scenes" / \
    "horizontal_blocking.json"
BAD_VALUES: tuple[Any, ...] = (None, True, 0, -1, 1e308, math.nan, math.inf, "", "x", "0.25in",
                               [], [1.0], [1.0, 2.0, "a"], [[1.0]], {}, {"a": 1}, [None] * 3,
                               [math.nan] * 4, 2**70, "\x00")
KINDS = ("scene_dict", "scene_file", "scenario_file", "scenario_spec")


def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, prefix + (i,))
    return out


def _mutate_tree(obj: dict[str, Any], rng: random.Random) -> dict[str, Any]:
    out = copy.deepcopy(obj)
    path = rng.choice(_paths(out))
    parent = out
    for part in path[:-1]:
        parent = parent[part]
    action = rng.choice(("replace", "replace", "delete", "wrap", "unknown"))
    if action == "delete" and isinstance(parent, dict):
        del parent[path[-1]]
    elif action == "wrap":
        parent[path[-1]] = [parent[path[-1]]]
    elif action == "unknown" and isinstance(parent, dict):
        parent["zz_unknown"] = 1
    else:
        parent[path[-1]] = rng.choice(BAD_VALUES)
    return out


def _mutate_text(text: bytes, rng: random.Random) -> bytes:
    b = bytearray(text)
    kind = rng.choice(("truncate", "flip", "garbage", "nest", "nan"))
    if kind == "truncate":
        return bytes(b[:rng.randrange(len(b))])
    if kind == "flip":
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        return bytes(b)
    if kind == "garbage":
        return rng.randbytes(rng.choice((0, 1, 16, 4096)))
    if kind == "nest":
        depth = rng.choice((50, 5000, 100_000))
        return b"[" * depth + b"]" * depth
    return bytes(b).replace(b"0.", b"NaN", 1).replace(b"1", b"1e999", 1)


def _explicit_scenario() -> dict[str, Any]:
    return S.scenario_to_dict(S.Scenario(
        1, 0.00635, "horizontal", (0.5, 0.1, 0.5), (0.5, -0.1, 0.5), 0.1, (-1.0, 0.0, 0.0),
        (0.5, 0.0, 0.4)))


def _spec(rng: random.Random) -> str:
    pairs = [(rng.choice((*S.SPEC_KEYS, "bogus", "", "Seed")),
              rng.choice(("0", "-3", "7", "1e999", "nan", "0.25in", "9in", "0.375", "vertical",
                          "diagonal", "", "x" * 300, "\x00", "١")))
             for _ in range(rng.randint(0, 4))]
    return rng.choice((",", ", ", ";")).join(f"{k}={v}" for k, v in pairs)


def run_files(n: int, seed: int) -> dict[str, Counter[str]]:
    """Outcome counts per parser: input_error / accepted / <ExceptionType> (a finding)."""
    rng = random.Random(seed)
    scene = json.loads(EXAMPLE_SCENE.read_text())
    scene_text = EXAMPLE_SCENE.read_bytes()
    scenario = _explicit_scenario()
    out: dict[str, Counter[str]] = {k: Counter() for k in KINDS}
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "case.json"
        for i in range(n):
            kind = KINDS[i % len(KINDS)]
            try:
                if kind == "scene_dict":
                    parse_scene(_mutate_tree(scene, rng))
                elif kind == "scene_file":
                    path.write_bytes(_mutate_text(scene_text, rng))
                    load_scene(path)
                elif kind == "scenario_file":
                    data = _mutate_tree(scenario, rng) if rng.random() < 0.7 else None
                    path.write_bytes(json.dumps(data).encode() if data is not None else
                                     _mutate_text(json.dumps(scenario).encode(), rng))
                    S.parse_scenario_spec(str(path))
                else:
                    S.parse_scenario_spec(_spec(rng))
                out[kind]["accepted"] += 1
            except InputError as exc:
                out[kind]["input_error" if exc.field and exc.accepted else "unnamed"] += 1
            except Exception as exc:  # noqa: BLE001 - counted and reported: a finding
                out[kind][type(exc).__name__] += 1
    return out
