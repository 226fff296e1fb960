"""Camera types shared by the rig, the camera protocol and perception.

Conventions (OpenCV): camera x right, y down, z forward (optical axis); pixel (u, v) = (column,
row); pinhole intrinsics without distortion. Depth images are uint16 millimetres, 0 = no depth.
`T_a_b` is the 4x4 homogeneous transform that maps points in frame b into frame a.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.errors import InputError


@dataclass(frozen=True)
class Intrinsics:
    width: int  # [px]
    height: int  # [px]
    fx: float  # [px]
    fy: float  # [px]
    cx: float  # [px]
    cy: float  # [px]

    def matrix(self) -> npt.NDArray[np.float64]:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class RGBDFrame:
    """One capture: RGB and depth from two sensors, with everything needed to register them."""

    rgb: npt.NDArray[np.uint8]  # (H_rgb, W_rgb, 3), RGB order
    depth_mm: npt.NDArray[np.uint16]  # (H_d, W_d), millimetres, 0 = invalid
    K_rgb: Intrinsics
    K_depth: Intrinsics
    T_rgb_depth: npt.NDArray[np.float64]  # (4, 4): depth-sensor points -> RGB-sensor frame
    T_world_rgb: npt.NDArray[np.float64]  # (4, 4): RGB-sensor points -> world frame
    stamp_s: float  # capture time on the device's clock [s]

    def validate(self) -> None:
        """Raise InputError naming the field when shapes or types disagree."""
        if self.rgb.ndim != 3 or self.rgb.shape[2] != 3:
            raise InputError("rgb.shape", self.rgb.shape, "(H, W, 3)")
        if self.rgb.shape[:2] != (self.K_rgb.height, self.K_rgb.width):
            raise InputError("rgb.shape", self.rgb.shape[:2], f"(H, W) = "
                             f"({self.K_rgb.height}, {self.K_rgb.width}) from K_rgb")
        if self.depth_mm.shape != (self.K_depth.height, self.K_depth.width):
            raise InputError("depth_mm.shape", self.depth_mm.shape, f"(H, W) = "
                             f"({self.K_depth.height}, {self.K_depth.width}) from K_depth")
        for name in ("T_rgb_depth", "T_world_rgb"):
            T = getattr(self, name)
            if T.shape != (4, 4) or not np.all(np.isfinite(T)):
                raise InputError(name, T.shape, "a finite 4x4 homogeneous transform")
