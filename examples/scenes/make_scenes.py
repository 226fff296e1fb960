"""Regenerate the example scenes: `python examples/scenes/make_scenes.py`.

Geometry follows the simulated rig (devices/rig/layout.py): panel face at x = 0.508 m, 3/4 in
plywood; a 2 in target cube in a socket on the panel, removed along world -x (its local +x);
cable glands 60 mm proud of 3/8 in tracks, so the wire ends sit at x = 0.4385 m, in front of the
cube; a 12 in side sheet at the right edge. Each wire starts as a sagging arc and is settled at
rest under the planner's own model (zero force), so what clears the path is the push alone.
"""

from __future__ import annotations

import json
import pathlib
import re

import numpy as np

from models.wire.dynamics import simulate_batch

OUT = pathlib.Path(__file__).resolve().parent
IN = 0.0254
FACE = 0.508
THICK = 0.75 * IN
CUBE = 2 * IN
GLAND_X = round(FACE - 0.375 * IN - 0.06, 5)
RADIUS = 0.375 * IN / 2


def resample(pts: np.ndarray, n: int) -> np.ndarray:
    s = np.r_[0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    q = np.linspace(0, s[-1], n)
    return np.stack([np.interp(q, s, pts[:, i]) for i in range(3)], 1)


def settle(a: list[float], b: list[float], sag: float, side: tuple[float, float, float],
           n: int = 20) -> list[list[float]]:
    s = np.linspace(0, 1, 400)[:, None]
    bump = np.sin(np.pi * s)
    p = np.array(a) + (np.array(b) - np.array(a)) * s + np.array(side) * bump
    p[:, 2:3] -= sag * bump
    nodes = resample(p, n)
    for _ in range(20):
        result = simulate_batch(nodes, np.array([n // 2]), np.zeros((1, 3)))
        nodes = result.positions[0]
        if result.at_rest[0]:
            break
    return np.round(nodes, 5).tolist()


def base(ty: float, tz: float) -> dict:
    half = CUBE / 2
    wt = 0.01
    gap = half + 0.0015 + wt / 2
    walls = []
    for name, dy, dz, sy, sz in [("socket_top", 0, gap, CUBE + 2 * (0.0015 + wt), wt),
                                 ("socket_bottom", 0, -gap, CUBE + 2 * (0.0015 + wt), wt),
                                 ("socket_left", gap, 0, wt, CUBE + 0.003),
                                 ("socket_right", -gap, 0, wt, CUBE + 0.003)]:
        walls.append({"name": name, "type": "box",
                      "center": [round(FACE - THICK / 2, 5), round(ty + dy, 5), round(tz + dz, 5)],
                      "size": [round(THICK, 5), round(sy, 5), round(sz, 5)]})
    side_sheet = {"name": "side_sheet", "type": "box",
                  "center": [round(FACE - 0.1524, 5), round(-0.4572 - THICK / 2, 5), 0.4064],
                  "size": [0.3048, round(THICK, 5), 0.6096]}
    return {"version": 1, "units": "m",
            "panel": {"center": [round(FACE + THICK / 2, 5), 0.0, 0.4064],
                      "size": [round(THICK, 5), 0.9144, 0.6096]},
            "floor": {"z": 0.0},
            "obstacles": [*walls, side_sheet],
            "target": {"position": [round(FACE - half, 5), ty, tz],
                       "quat_wxyz": [0.0, 0.0, 0.0, 1.0], "size": [round(CUBE, 5)] * 3,
                       "grasp_axis": [1.0, 0.0, 0.0]},
            "end_effector": {"width": 0.12, "height": 0.06}}


def dump(obj: dict) -> str:
    txt = json.dumps({k: v for k, v in obj.items() if k != "wire"}, indent=1)[:-2]
    txt = re.sub(r"\[\s+([^\[\]{}]*?)\s+\]",
                 lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", txt)
    nodes = ",\n   ".join(json.dumps(p) for p in obj["wire"]["nodes"])
    return (txt + ',\n "wire": {"radius": ' + repr(obj["wire"]["radius"])
            + ',\n  "nodes": [\n   ' + nodes + "]}\n}\n")


def main() -> None:
    horizontal = base(0.05, 0.40)
    horizontal["wire"] = {"nodes": settle([GLAND_X, -0.25, 0.44], [GLAND_X, 0.25, 0.45], 0.05,
                                          (-0.03, 0, 0)), "radius": RADIUS}
    vertical = base(-0.03, 0.38)
    vertical["obstacles"].append({"name": "connector", "type": "sphere",
                                  "center": [0.48, 0.12, 0.52], "radius": 0.025})
    vertical["wire"] = {"nodes": settle([GLAND_X, -0.07, 0.64], [GLAND_X, -0.01, 0.18], 0.0,
                                        (-0.02, 0.03, 0)), "radius": RADIUS}
    clear = base(0.0, 0.33)
    clear["wire"] = {"nodes": settle([GLAND_X, -0.25, 0.46], [GLAND_X, 0.25, 0.46], 0.04,
                                     (-0.03, 0, 0)), "radius": RADIUS}
    for name, obj in [("horizontal_blocking", horizontal), ("vertical_blocking", vertical),
                      ("already_clear", clear)]:
        (OUT / f"{name}.json").write_text(dump(obj))


if __name__ == "__main__":
    main()
