"""Regressions for fuzzing findings 7-12 (docs/fuzzing.md): scenario files and SPECs that raised
UnicodeDecodeError, RecursionError, OverflowError, ValueError, TypeError or OSError."""

from __future__ import annotations

import json
import pathlib

import pytest

import devices.rig.scenario as S
from models.errors import InputError


@pytest.mark.parametrize("content", [b"\xff\xfe{}", b"[" * 100_000 + b"]" * 100_000])
def test_unreadable_scenario_files(tmp_path: pathlib.Path, content: bytes) -> None:  # 7, 8
    path = tmp_path / "scenario.json"
    path.write_bytes(content)
    with pytest.raises(InputError) as info:
        S.parse_spec(str(path))
    assert info.value.field == "scenario"


EXPLICIT = S.scenario_to_dict(S.Scenario(
    1, 0.00635, "horizontal", (0.5, 0.1, 0.5), (0.5, -0.1, 0.5), 0.1, (-1.0, 0.0, 0.0),
    (0.5, 0.0, 0.4)))


@pytest.mark.parametrize(("key", "value", "field"), [
    ("seed", float("inf"), "scenario.seed"),  # finding 9
    ("attempts", "x", "scenario.attempts"), ("attempts", [1], "scenario.attempts"),  # 10
    ("attempts", None, "scenario.attempts"), ("attempts", 1.5, "scenario.attempts"),
    ("end_a_m", ["a", 0, 0], "scenario.end_a_m"), ("bulge_dir", [{}, 0, 0], "scenario.bulge_dir"),
    ("target_position_m", [[1], [2, 3], 0], "scenario.target_position_m"),  # 11
])
def test_bad_scenario_fields_name_the_field(tmp_path: pathlib.Path, key: str, value: object,
                                            field: str) -> None:
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps({**EXPLICIT, key: value}))
    with pytest.raises(InputError) as info:
        S.parse_spec(str(path))
    assert info.value.field == field


def test_spec_longer_than_a_file_name(monkeypatch: pytest.MonkeyPatch) -> None:  # finding 12
    monkeypatch.setattr(S, "generate", lambda *a, **kw: ("generated", *a))
    # long without repeating a key (each key may appear once): empty items pad it
    with pytest.raises(InputError) as info:
        S.parse_spec("seed=0" + "," * 300 + "layout=diagonal")
    assert info.value.field == "scenario.layout"
    with pytest.raises(InputError) as info:
        S.parse_spec("x" * 300)
    assert info.value.field == "scenario"
    assert S.parse_spec("seed=0" + "," * 300)[0] == "generated"
