"""Regressions for fuzzing findings 7 and 8 (docs/fuzzing.md): a non UTF-8 or deeply nested
scene file raised UnicodeDecodeError / RecursionError instead of InputError."""

from __future__ import annotations

import pathlib

import pytest

from models.errors import InputError
from models.geometry.scene import load_scene


@pytest.mark.parametrize("content", [b"\xff\xfe{}", b"[" * 100_000 + b"]" * 100_000])
def test_unreadable_scene_files(tmp_path: pathlib.Path, content: bytes) -> None:  # 7, 8
    path = tmp_path / "scene.json"
    path.write_bytes(content)
    with pytest.raises(InputError) as info:
        load_scene(path)
    assert info.value.field == "scene"
