"""Hypothesis on the file parsers: scene JSON (models/geometry/scene.py) and scenario SPEC strings
and files (devices/rig/scenario.py). Every bad input raises InputError naming the field; nothing
raises another exception.

`generate` (the MuJoCo settle behind a valid scenario SPEC) is replaced by a stub in these
tests: they test the parser, not the draw.
"""

from __future__ import annotations

import copy
import json
import pathlib
import re
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import devices.rig.scenario as S
from models.errors import InputError
from models.geometry.scene import Scene, load_scene, parse_scene
from tests.paths import EXAMPLE_SCENES as EXAMPLES

GOOD_SCENE = json.loads((EXAMPLES / "horizontal_blocking.json").read_text())
FAST = settings(max_examples=300, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])
json_like = st.recursive(
    st.none() | st.booleans() | st.integers(-(10**20), 10**20) | st.floats()
    | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                max_size=4),
    max_leaves=12)


def first_segment(field: str) -> str:
    return re.split(r"[.\[]", field, maxsplit=1)[0]


def paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += paths(v, prefix + (i,))
    return out


SCENE_PATHS = paths(GOOD_SCENE)


# Values near 1e154..1e308 overflow inside numpy norms (RuntimeWarning, an error under this
# project's pytest config); the parsers then accept or reject on inf: open finding 13.
OVERFLOW_OK = pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")


@OVERFLOW_OK
@FAST
@given(st.sampled_from(SCENE_PATHS), st.sampled_from(("replace", "delete", "add_key", "wrap")),
       json_like)
def test_mutated_scene_raises_input_error_naming_the_field(path: tuple[Any, ...], action: str,
                                                           value: Any) -> None:
    scene = copy.deepcopy(GOOD_SCENE)
    parent = scene
    for part in path[:-1]:
        parent = parent[part]
    leaf = path[-1]
    if action == "replace":
        parent[leaf] = value
    elif action == "delete":
        del parent[leaf]
    elif action == "wrap":
        parent[leaf] = [parent[leaf]]
    else:
        target = parent[leaf] if isinstance(parent[leaf], dict) else parent
        if not isinstance(target, dict):
            return
        target["zz_unknown"] = value
    try:
        out = parse_scene(scene)
    except InputError as exc:
        assert exc.field and exc.accepted
        assert first_segment(exc.field) in (path[0], "zz_unknown"), (exc.field, path)
        return
    assert isinstance(out, Scene)


@OVERFLOW_OK
@FAST
@given(st.data())
def test_mutated_scene_file_bytes(tmp_path: pathlib.Path, data: st.DataObject) -> None:
    text = bytearray((EXAMPLES / "vertical_blocking.json").read_bytes())
    kind = data.draw(st.sampled_from(("truncate", "flip", "nan", "huge", "insert", "nest")))
    if kind == "truncate":
        text = text[:data.draw(st.integers(0, len(text) - 1))]
    elif kind == "flip":
        for _ in range(data.draw(st.integers(1, 6))):
            i = data.draw(st.integers(0, len(text) - 1))
            text[i] ^= 1 << data.draw(st.integers(0, 7))
    elif kind == "nest":
        depth = data.draw(st.sampled_from((10, 10_000, 100_000)))
        text = bytearray(b"[" * depth + b"]" * depth)
    else:
        numbers = [m.span() for m in re.finditer(rb"-?\d+\.?\d*(e-?\d+)?", bytes(text))]
        start, end = data.draw(st.sampled_from(numbers))
        new = {"nan": b"NaN", "huge": b"1e999", "insert": b'"0.5"'}[kind]
        text[start:end] = new
    path = tmp_path / "scene.json"
    path.write_bytes(bytes(text))
    try:
        load_scene(path)
    except InputError as exc:
        assert exc.field and exc.accepted


@pytest.mark.parametrize("content", [b"", b"{}", b"[]", b"null", b"{\"version\": 1}", b"NaN"])
def test_degenerate_scene_files(tmp_path: pathlib.Path, content: bytes) -> None:
    path = tmp_path / "s.json"
    path.write_bytes(content)
    with pytest.raises(InputError) as info:
        load_scene(path)
    assert info.value.field in ("scene", "version", "units")


@pytest.fixture()
def no_settle(monkeypatch: pytest.MonkeyPatch) -> list[tuple[Any, ...]]:
    calls: list[tuple[Any, ...]] = []

    def fake_generate(seed: int, thickness_m: float, layout: str,
                      sensing: str = "realistic",
                      slack_range: tuple[float, float] | None = None,
                      targets: int = 1) -> tuple[Any, ...]:
        calls.append((seed, thickness_m, layout, sensing))
        return ("generated", seed, thickness_m, layout, sensing)

    monkeypatch.setattr(S, "generate", fake_generate)
    return calls


spec_values = st.one_of(st.text(max_size=12), st.sampled_from(
    ("0", "-1", "7", "1e9", "nan", "inf", "0.25in", "6.35mm", "1e400in", "nanin", "-0.25in",
     "horizontal", "vertical", "0.375in", "")))


@FAST
@given(st.lists(st.tuples(st.sampled_from(S.SPEC_KEYS) | st.text(max_size=8), spec_values),
                max_size=4),
       st.sampled_from((",", ", ", ",,")))
def test_scenario_spec_strings(no_settle: list[tuple[Any, ...]], pairs: list[tuple[str, str]],
                               sep: str) -> None:
    spec = sep.join(f"{k}={v}" for k, v in pairs)
    assume(not spec.endswith(".json"))
    try:
        out = S.parse_spec(spec)
    except InputError as exc:
        assert exc.field.startswith("scenario"), exc.field
        return
    assert out[0] == "generated" and out[1] >= 0 and out[3] in S.LAYOUTS
    assert S.THICKNESS_RANGE_M[0] <= out[2] <= S.THICKNESS_RANGE_M[1]


EXPLICIT = S.scenario_to_dict(S.Scenario(
    1, 0.00635, "horizontal", (0.5, 0.1, 0.5), (0.5, -0.1, 0.5), 0.1, (-1.0, 0.0, 0.0),
    (0.5, 0.0, 0.4)))


@OVERFLOW_OK
@FAST
@given(st.sampled_from(sorted(EXPLICIT)), st.sampled_from(("replace", "delete")), json_like,
       st.booleans())
def test_scenario_files(tmp_path: pathlib.Path, no_settle: list[tuple[Any, ...]], key: str,
                        action: str, value: Any, explicit: bool) -> None:
    obj = dict(EXPLICIT) if explicit else {"seed": 3, "thickness": "0.25in",
                                           "layout": "vertical"}
    if action == "delete":
        obj.pop(key, None)
    else:
        obj[key] = value
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps(obj))
    try:
        out = S.parse_spec(str(path))
    except InputError as exc:
        assert exc.field.startswith("scenario"), exc.field
        return
    if isinstance(out, S.Scenario):
        assert 0.0 < out.slack < 1.0 and out.layout in S.LAYOUTS
    else:
        assert out[0] == "generated"


def test_scenario_file_errors_name_the_file(tmp_path: pathlib.Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{\"seed\": 1,")
    with pytest.raises(InputError, match="valid JSON"):
        S.parse_spec(str(bad))
    with pytest.raises(InputError, match="an existing JSON scenario file"):
        S.parse_spec(str(tmp_path / "missing.json"))
    bad.write_text("[1, 2]")
    with pytest.raises(InputError, match="a JSON object"):
        S.parse_spec(str(bad))
