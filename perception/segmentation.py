"""2D wire segmentation (thesis 3.2.1) behind a mask-provider interface.

HSVSegmenter: cvtColor to HSV, inRange, dilation with the 3 x 3 cross, the largest contour
(findContours / contourArea), erosion with the same element. A learned segmenter can replace it
by implementing MaskProvider.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import cv2
import numpy as np
import numpy.typing as npt

from models.errors import InputError
from perception.errors import EmptyMaskError, ImageSizeError

Mask = npt.NDArray[np.uint8]  # (H, W), 0 or 255
CROSS_3X3 = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


@runtime_checkable
class MaskProvider(Protocol):
    """Anything that turns an RGB image (H, W, 3) uint8 into a wire mask (H, W) uint8 0/255."""

    def mask(self, rgb: npt.NDArray[np.uint8]) -> Mask: ...


@dataclass(frozen=True)
class HSVRange:
    """OpenCV HSV bounds (H in 0..179, S and V in 0..255). Hue may wrap: h_low > h_high means
    [h_low, 179] U [0, h_high] (pink/red sits across 0)."""

    h_low: int = 140
    h_high: int = 175
    s_low: int = 60
    s_high: int = 255
    v_low: int = 60
    v_high: int = 255

    def __post_init__(self) -> None:
        for name, hi in (("h_low", 179), ("h_high", 179), ("s_low", 255), ("s_high", 255),
                         ("v_low", 255), ("v_high", 255)):
            value = getattr(self, name)
            if not isinstance(value, int) or not 0 <= value <= hi:
                raise InputError(f"hsv.{name}", value, f"an integer in 0..{hi}")
        if self.s_low > self.s_high or self.v_low > self.v_high:
            raise InputError("hsv", (self.s_low, self.s_high, self.v_low, self.v_high),
                             "s_low <= s_high and v_low <= v_high")


@dataclass(frozen=True)
class HSVSegmenter:
    """The thesis's segmenter. `keep_largest=False` keeps every blob (for a debug view)."""

    hsv: HSVRange = HSVRange()
    dilate_iterations: int = 1
    erode_iterations: int = 1
    keep_largest: bool = True

    def raw(self, rgb: npt.NDArray[np.uint8]) -> Mask:
        """Step 1-2: HSV threshold only."""
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ImageSizeError(f"rgb: got shape {rgb.shape} dtype {rgb.dtype}; "
                                 "accepted: (H, W, 3) uint8")
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        r = self.hsv
        if r.h_low <= r.h_high:
            out: Mask = np.asarray(cv2.inRange(hsv, (r.h_low, r.s_low, r.v_low),
                                               (r.h_high, r.s_high, r.v_high)), dtype=np.uint8)
            return out
        lo = cv2.inRange(hsv, (r.h_low, r.s_low, r.v_low), (179, r.s_high, r.v_high))
        hi = cv2.inRange(hsv, (0, r.s_low, r.v_low), (r.h_high, r.s_high, r.v_high))
        both: Mask = np.asarray(cv2.bitwise_or(lo, hi), dtype=np.uint8)
        return both

    def mask(self, rgb: npt.NDArray[np.uint8]) -> Mask:
        raw = self.raw(rgb)
        dilated = cv2.dilate(raw, CROSS_3X3, iterations=self.dilate_iterations)
        if self.keep_largest:
            contours, _ = cv2.findContours(dilated, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            if not contours:
                raise EmptyMaskError("mask: no pixel of the image lies in the HSV range "
                                     f"{self.hsv}; accepted: a wire visible in the RGB image")
            largest = max(contours, key=cv2.contourArea)
            filled = np.zeros_like(dilated)
            cv2.drawContours(filled, [largest], -1, 255, thickness=cv2.FILLED)
            # the dilated pixels of the largest blob: inside its outer contour, and set in the
            # dilated mask (so the inside of a wire that loops in the image is not filled)
            dilated = cv2.bitwise_and(filled, dilated)
        out: Mask = np.asarray(cv2.erode(dilated, CROSS_3X3, iterations=self.erode_iterations),
                               dtype=np.uint8)
        if not self.keep_largest and not out.any():
            raise EmptyMaskError("mask: no pixel of the image lies in the HSV range "
                                 f"{self.hsv}; accepted: a wire visible in the RGB image")
        if not out.any():
            raise EmptyMaskError("mask: the largest contour vanished after erosion; accepted: a "
                                 "wire at least 3 px wide in the RGB image")
        return out
