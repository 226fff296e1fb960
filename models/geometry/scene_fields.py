"""Field validators for hand-validated JSON files (models/geometry/scene.py): each error is an
`InputError` naming the field path, the value and what is accepted."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from models.errors import InputError

FloatArray = NDArray[np.float64]
QUAT_NORM_TOLERANCE = 1e-3


IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
IDENTITY.flags.writeable = False


def frozen(a: FloatArray) -> FloatArray:
    out = np.array(a, dtype=np.float64)
    out.flags.writeable = False
    return out


def mapping(obj: object, path: str, keys: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(obj, dict):
        raise InputError(path, obj, f"an object with keys {', '.join(keys)}")
    unknown = [k for k in obj if k not in keys]
    if unknown:
        where = f"{path}.{unknown[0]}" if path != "scene" else str(unknown[0])
        raise InputError(where, obj[unknown[0]],
                         f"no such key; valid keys here: {', '.join(keys)}")
    return obj


def require(obj: dict[str, Any], key: str, path: str) -> Any:
    if key not in obj:
        where = key if path == "scene" else f"{path}.{key}"
        raise InputError(where, None, "a required field (missing)")
    return obj[key]


def number(value: object, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(path, value, "a finite number")
    out = float(value)
    if not math.isfinite(out):
        raise InputError(path, value, "a finite number (no NaN or infinity)")
    return out


def positive(value: object, path: str) -> float:
    out = number(value, path)
    if out <= 0:
        raise InputError(path, value, "a positive number")
    return out


def vector(value: object, path: str, n: int) -> FloatArray:
    if not isinstance(value, list) or len(value) != n:
        raise InputError(path, value, f"a list of {n} finite numbers")
    return np.array([number(v, f"{path}[{i}]") for i, v in enumerate(value)], dtype=np.float64)


def quat(value: object, path: str) -> FloatArray:
    q = vector(value, path, 4)
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > QUAT_NORM_TOLERANCE:
        raise InputError(path, value,
                         f"a unit quaternion [w, x, y, z] (norm within {QUAT_NORM_TOLERANCE} of 1)")
    return frozen(q / norm)
