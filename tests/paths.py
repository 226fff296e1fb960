"""Paths the tests share: the repository root and the example scenes."""

from __future__ import annotations

import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLE_SCENES = ROOT / "examples" / "scenes"
