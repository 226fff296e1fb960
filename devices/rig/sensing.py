"""The sim's sensing profile: how unkind the simulated rig is (docs/camera-model.md, "Profiles").

`ideal` is the rig as it was first built: the camera exactly where the world model says, CAD
that is exact, one cable, fixed lighting, and the stereo-window depth model of
`devices.rig.d435_noise`. `realistic` (the default of a SPEC) draws, per scenario, what a real
rig gets wrong, from its own random stream (`SENSING_STREAM`) so that each seed keeps its wire
and target geometry:
- the world model's camera pose (its nominal, from CAD) sits off the true camera by about 3 mm
  and 0.5 deg; `wireclear calibrate` recovers it;
- the world model's glands and target sit off the built ones by a few mm (CAD tolerance);
- the wire's pink varies within what one cable shows under rack lighting, the key light casts
  shadows (the arms shade the panel and the wire), and every capture has its own exposure and
  white balance, and more sensor noise (`devices.rig.rgb_model`);
- the depth has a distance-dependent bias, speckle and patch holes beyond the stereo-window
  artefacts (`devices.rig.d435_noise.RealisticDepth`);
- 0 to 2 distractor cables run across the panel's margins, clear of the target and the wire's
  span, one of them sometimes in a similar pink.

The truth (MuJoCo) never moves: what is drawn is how far the world model is from it and how the
sensors see it. Imports numpy only: the draw needs no MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devices.rig import layout as L
from devices.rig.d435_noise import RealisticDepth, draw_realistic_depth
from devices.rig.rgb_model import RealisticRgb, draw_realistic_rgb
from devices.rig.scenario_spec import EFFECTS

SENSING_STREAM = 0x5E4_51  # second word of the per-scenario seed sequence: [seed, STREAM]
CAPTURE_STREAM = 0xCA9_7  # per capture: [seed, index, CAPTURE_STREAM]

# Sizes, and why (docs/camera-model.md, "Realistic profile"):
# a hand-measured or CAD camera bracket: ~3 mm, ~0.5 deg (the residual hand-eye calibration
# papers report before calibration, and a D435's depth origin is only given to +-mm in Intel's
# datasheet); a rack built to a drawing: a few mm per part
CAMERA_OFFSET_M = (0.002, 0.004)  # magnitude, uniform in this range, random direction
CAMERA_ROTATION_DEG = (0.3, 0.7)
FIXTURE_TOLERANCE_M = 0.003  # per axis, uniform in +-
TARGET_TOLERANCE_M = 0.002
WIRE_PINK_RGB = (1.0, 0.42, 0.71)
DISTRACTOR_RADII_M = (0.003, 0.006)
SIMILAR_PINK_P = 0.5  # the first distractor's chance of a pink close to the wire's


@dataclass(frozen=True)
class Distractor:
    """A cable lying on the panel's face, static and visual only (it collides with nothing, so
    the wire settles as it would without it)."""

    points_m: tuple[tuple[float, float, float], ...]  # polyline, world [m]
    radius_m: float
    rgb: tuple[float, float, float]  # 0..1
    similar: bool  # a pink close to the wire's


@dataclass(frozen=True)
class RealisticDraw:
    """What the `realistic` profile drew for one scenario."""

    camera_offset_m: tuple[float, float, float]  # nominal - true, in the true camera's axes
    camera_rotvec_rad: tuple[float, float, float]  # R_true_nominal as a rotation vector
    fixture_offsets_m: tuple[tuple[float, float, float], tuple[float, float, float]]
    target_offset_m: tuple[float, float, float]  # world model - built [m], in the panel plane
    wire_rgb: tuple[float, float, float]
    distractors: tuple[Distractor, ...]
    depth: RealisticDepth
    rgb: RealisticRgb
    effects: frozenset[str] = frozenset(EFFECTS)  # the ones in force (parse_sensing)

    def has(self, effect: str) -> bool:
        return effect in self.effects

    def T_true_nominal(self) -> np.ndarray:
        """(4, 4) the nominal camera frame in the true camera's frame."""
        T = np.eye(4)
        T[:3, :3] = rotvec_to_matrix(np.array(self.camera_rotvec_rad))
        T[:3, 3] = self.camera_offset_m
        return T


def rotvec_to_matrix(v: np.ndarray) -> np.ndarray:
    theta = float(np.linalg.norm(v))
    if theta < 1e-15:
        return np.eye(3)
    k = v / theta
    Kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * Kx + (1 - math.cos(theta)) * (Kx @ Kx)


def _t3(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.standard_normal(3)
    return np.asarray(v / np.linalg.norm(v))


def _wire_pink(rng: np.random.Generator) -> tuple[float, float, float]:
    """One cable's pink: hue within +-4 deg, saturation and value within +-8 %."""
    import colorsys
    h, s, v = colorsys.rgb_to_hsv(*WIRE_PINK_RGB)
    h = (h + rng.uniform(-4.0, 4.0) / 360.0) % 1.0
    s = float(np.clip(s * rng.uniform(0.92, 1.08), 0.0, 1.0))
    v = float(np.clip(v * rng.uniform(0.92, 1.0), 0.0, 1.0))
    r, g, b = colorsys.hsv_to_rgb(h, s, v)
    return (float(r), float(g), float(b))


_OTHER_COLOURS = ((0.12, 0.12, 0.13), (0.55, 0.56, 0.58), (0.15, 0.30, 0.75),
                  (0.90, 0.90, 0.88), (0.10, 0.45, 0.20))


def _distractor_route(rng: np.random.Generator, band: str, radius_m: float) -> np.ndarray:
    """A gently sagging cable across one margin of the panel: along the top edge (above the top
    track) or down a side edge (outside the side tracks), flush with the face."""
    x = L.PANEL_FACE_X - radius_m - 0.0005
    half_w, z_lo = L.PANEL_WIDTH_Y / 2, L.PANEL_CENTER[2] - L.PANEL_HEIGHT_Z / 2
    z_hi = L.PANEL_CENTER[2] + L.PANEL_HEIGHT_Z / 2
    s = np.linspace(0.0, 1.0, 24)
    if band == "top":
        z0 = rng.uniform(L.TOPBOT_TRACK_Z[1] + 0.04, z_hi - 0.02)
        sag = rng.uniform(0.0, 0.008)
        y = -half_w + 0.01 + s * (2 * half_w - 0.02)
        z = z0 - sag * np.sin(np.pi * s) + rng.uniform(-0.003, 0.003) * np.sin(3 * np.pi * s)
    else:
        sign = 1.0 if band == "side_left" else -1.0
        y0 = sign * rng.uniform(L.SIDE_TRACK_Y + 0.11, half_w - 0.025)
        bow = rng.uniform(-0.012, 0.012)
        z = z_lo + 0.01 + s * (z_hi - z_lo - 0.02)
        y = y0 + bow * np.sin(np.pi * s)
    return np.stack([np.full_like(s, x), y, z], axis=1)


def _distractors(rng: np.random.Generator, wire_rgb: tuple[float, float, float],
                 ) -> tuple[Distractor, ...]:
    n = int(rng.integers(0, 3))
    bands = [str(b) for b in rng.permutation(["top", "side_left", "side_right"])[:n]]
    out = []
    for i, band in enumerate(bands):
        radius = float(rng.uniform(*DISTRACTOR_RADII_M))
        similar = i == 0 and bool(rng.random() < SIMILAR_PINK_P)
        if similar:
            base = np.array(wire_rgb)
            rgb = _t3(np.clip(base * rng.uniform(0.85, 1.05, 3), 0.0, 1.0))
        else:
            rgb = _OTHER_COLOURS[int(rng.integers(0, len(_OTHER_COLOURS)))]
        pts = _distractor_route(rng, band, radius)
        out.append(Distractor(tuple(_t3(p) for p in pts), radius, rgb, similar))
    return tuple(out)


def extra_target_offsets(seed: int, count: int) -> tuple[tuple[float, float, float], ...]:
    """The CAD's offsets (world model - built) of the parts after the first (`targets=N`),
    as the first part's: in the panel's plane, within TARGET_TOLERANCE_M per axis. Their own
    stream ([seed, SENSING_STREAM, 3]), so every other draw of the profile stays."""
    rng = np.random.default_rng([seed, SENSING_STREAM, 3])
    return tuple(_t3(rng.uniform(-TARGET_TOLERANCE_M, TARGET_TOLERANCE_M, 3)
                     * np.array([0.0, 1.0, 1.0])) for _ in range(count))


def draw_realistic(seed: int, effects: frozenset[str] = frozenset(EFFECTS)) -> RealisticDraw:
    """The realistic profile's draw for a scenario seed (its own stream: [seed, SENSING_STREAM]).
    Every effect is drawn whichever are in force, so a subset sees the same values."""
    rng = np.random.default_rng([seed, SENSING_STREAM])
    offset = _unit(rng) * rng.uniform(*CAMERA_OFFSET_M)
    rotvec = _unit(rng) * math.radians(rng.uniform(*CAMERA_ROTATION_DEG))
    fixtures = (_t3(rng.uniform(-FIXTURE_TOLERANCE_M, FIXTURE_TOLERANCE_M, 3)),
                _t3(rng.uniform(-FIXTURE_TOLERANCE_M, FIXTURE_TOLERANCE_M, 3)))
    # the part sits seated against the panel whatever the drawing's tolerance: in the panel's
    # plane only (an offset along its normal would put the modelled cube inside the panel)
    in_plane = rng.uniform(-TARGET_TOLERANCE_M, TARGET_TOLERANCE_M, 3) * np.array([0.0, 1.0, 1.0])
    target = _t3(in_plane)
    wire_rgb = _wire_pink(rng)
    distractors = _distractors(rng, wire_rgb)
    depth = draw_realistic_depth(np.random.default_rng([seed, SENSING_STREAM, 1]))
    rgb = draw_realistic_rgb(np.random.default_rng([seed, SENSING_STREAM, 2]))
    return RealisticDraw(_t3(offset), _t3(rotvec), fixtures, target, wire_rgb, distractors,
                         depth, rgb, frozenset(effects))
