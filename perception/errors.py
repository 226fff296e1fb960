"""Perception errors. Each is a WireclearError the tree can react to (re-capture, move the
camera, fall back), with a one-line message naming what was wrong and what was expected."""

from __future__ import annotations

from models.errors import WireclearError


class PerceptionError(WireclearError):
    """Root of the wire-estimation failures."""


class ImageSizeError(PerceptionError):
    """The RGB or depth image does not match its intrinsics (or the two disagree)."""


class NoValidDepthError(PerceptionError):
    """The depth image holds no valid (non-zero) pixel at all, or none under the mask."""


class EmptyMaskError(PerceptionError):
    """The segmenter found no wire pixel in the RGB image."""


class TooFewPointsError(PerceptionError):
    """Fewer valid 3D points (or clusters) than the estimate needs."""

    def __init__(self, stage: str, count: int, needed: int) -> None:
        self.stage = stage
        self.count = count
        self.needed = needed
        super().__init__(f"{stage}: {count} valid points; at least {needed} are needed")
