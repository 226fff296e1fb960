"""Units. SI inside; inches only where a report sits beside the thesis."""

from __future__ import annotations

import math
import re

from models.errors import InputError

INCH_M = 0.0254  # [m / in]

_LENGTH_RE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(in|mm|cm|m)\s*$")
_SCALE = {"in": INCH_M, "mm": 1e-3, "cm": 1e-2, "m": 1.0}


def parse_length(text: str | float | int, field: str) -> float:
    """Parse '0.25in', '6.35mm' or '0.00635m' into metres. Bare numbers are rejected."""
    if isinstance(text, bool) or not isinstance(text, str):
        raise InputError(field, text, "a length with a unit, e.g. '0.25in', '6.35mm', '0.00635m'")
    match = _LENGTH_RE.match(text)
    if match is None:
        raise InputError(field, text, "a number followed by one of in, mm, cm, m (e.g. '0.25in')")
    value = float(match.group(1)) * _SCALE[match.group(2)]
    if not math.isfinite(value):
        raise InputError(field, text, "a finite length")
    return value


def m_to_in(value_m: float) -> float:
    return value_m / INCH_M
