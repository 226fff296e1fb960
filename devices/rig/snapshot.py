"""`write_snapshot(scenario, out_png)`: one PNG with the camera's view and overviews of the rig.

Panels (each 960 x 540): the D435i colour image as captured (with sensor noise), its depth image
(false colour, black = no depth), an overview from above and behind the left robot, and a side
view. Used by `wireclear sim --scenario SPEC --snapshot OUT.png`.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from devices.rig.scenario import Scenario, parse_spec
from perception.frame import Intrinsics

PANEL_W, PANEL_H = 960, 540


def _label(img: np.ndarray, text: str) -> np.ndarray:
    out = img.copy()
    cv2.rectangle(out, (0, 0), (len(text) * 11 + 16, 30), (0, 0, 0), -1)
    cv2.putText(out, text, (8, 21), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1,
                cv2.LINE_AA)
    return out


def depth_false_colour(depth_mm: np.ndarray, near_mm: int = 300, far_mm: int = 1400) -> np.ndarray:
    scaled = np.clip((depth_mm.astype(np.float32) - near_mm) / (far_mm - near_mm), 0, 1)
    bgr = cv2.applyColorMap((255 * (1 - scaled)).astype(np.uint8), cv2.COLORMAP_TURBO)
    bgr[depth_mm == 0] = 0
    return np.asarray(bgr[:, :, ::-1])


def snapshot_image(scenario: Scenario | str) -> np.ndarray:
    """(1080, 1920, 3) RGB mosaic."""
    from devices.rig.sim import SimRig

    sc = parse_spec(scenario) if isinstance(scenario, str) else scenario
    rig = SimRig(sc)
    try:
        frame = rig.capture()
        view = Intrinsics(PANEL_W, PANEL_H, 1.0, 1.0, 0.0, 0.0)
        over = rig.render_rgb("overview", view)
        side = rig.render_rgb("side", view)
    finally:
        rig.close()
    tiles = [
        _label(cv2.resize(frame.rgb, (PANEL_W, PANEL_H), interpolation=cv2.INTER_AREA),
               f"D435i colour  {sc.name}"),
        _label(cv2.resize(depth_false_colour(frame.depth_mm), (PANEL_W, PANEL_H),
                          interpolation=cv2.INTER_NEAREST), "D435i depth (0.3-1.4 m, black: none)"),
        _label(over, "overview"),
        _label(side, "side view"),
    ]
    return np.vstack([np.hstack(tiles[:2]), np.hstack(tiles[2:])])


def write_snapshot(scenario: Scenario | str, out_png: str | Path) -> Path:
    path = Path(out_png)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), snapshot_image(scenario)[:, :, ::-1]):
        raise OSError(f"could not write {path}")
    return path
