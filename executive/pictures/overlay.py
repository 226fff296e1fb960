"""Overlays on a captured frame for the mission record: the wire mask's outline, the estimated
nodes, and once planned, the chosen push and the free-space polygon (the wire's end points, the
grasp point where the push leaves it and that point mirrored across the line through the ends)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import cv2
import numpy as np
import numpy.typing as npt

from perception.frame import RGBDFrame

if TYPE_CHECKING:  # types only: the picture needs none of their code
    from models.planning.candidate import Candidate
    from models.planning.planner import PlanResult


class Estimate(Protocol):
    """What the overlays read of a wire estimate (perception.estimate.WireEstimate): its nodes,
    and its `debug` mask when it has one."""

    @property
    def nodes(self) -> npt.ArrayLike: ...  # (N, 3) world [m]

MASK = (0, 255, 255)
NODES = (255, 255, 0)
PUSH = (0, 255, 0)
FREE = (255, 128, 0)
COMPLETED = (255, 255, 255)


def project(frame: RGBDFrame, points_world: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """World points (M, 3) -> RGB pixels (M, 2); points behind the camera come back as NaN."""
    p = np.atleast_2d(np.asarray(points_world, dtype=float))
    T_rgb_world = np.linalg.inv(frame.T_world_rgb)
    cam = p @ T_rgb_world[:3, :3].T + T_rgb_world[:3, 3]
    z = cam[:, 2]
    uv = np.full((len(p), 2), np.nan)
    ok = z > 1e-6
    K = frame.K_rgb
    uv[ok, 0] = K.fx * cam[ok, 0] / z[ok] + K.cx
    uv[ok, 1] = K.fy * cam[ok, 1] / z[ok] + K.cy
    return uv


def free_space_polygon(final_nodes: npt.ArrayLike, grasp_index: int) -> npt.NDArray[np.float64]:
    nodes = np.asarray(final_nodes, dtype=float)
    a, b, g = nodes[0], nodes[-1], nodes[int(grasp_index)]
    axis = b - a
    n = float(axis @ axis)
    foot = a + (((g - a) @ axis) / n) * axis if n > 0 else a
    return np.array([a, g, b, 2.0 * foot - g])


def _pix(uv: npt.NDArray[np.float64]) -> npt.NDArray[np.int32]:
    return np.round(uv).astype(np.int32)


def draw_overlays(frame: RGBDFrame, estimate: Estimate | None = None,
                  plan: PlanResult | None = None, chosen: Candidate | None = None,
                  nodes: npt.ArrayLike | None = None) -> np.ndarray:
    """`chosen`: the candidate being tried (default: the plan's best action); `nodes`: the
    wire the tree acts on when it differs from the estimate's (completed through the gripper),
    drawn in white."""
    image = np.ascontiguousarray(frame.rgb.copy())
    scale = max(1, round(image.shape[1] / 640))
    mask = None if estimate is None else getattr(estimate, "debug", {}).get("mask")
    if mask is not None and np.asarray(mask).shape[:2] == image.shape[:2]:
        contours, _ = cv2.findContours(np.asarray(mask, dtype=np.uint8), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(image, contours, -1, MASK, scale)
    if estimate is not None:
        uv = project(frame, estimate.nodes)
        good = uv[np.all(np.isfinite(uv), axis=1)]
        if len(good) > 1:
            cv2.polylines(image, [_pix(good)], False, NODES, scale)
        for u, v in good:
            cv2.circle(image, (round(u), round(v)), 3 * scale, NODES, -1)
    if nodes is not None and estimate is not None and (
            np.shape(nodes) != np.shape(estimate.nodes)
            or not np.allclose(nodes, estimate.nodes)):
        uv = project(frame, nodes)
        good = uv[np.all(np.isfinite(uv), axis=1)]
        if len(good) > 1:
            cv2.polylines(image, [_pix(good)], False, COMPLETED, scale)
    action = chosen if chosen is not None else (
        None if plan is None else getattr(plan, "action", None))
    if action is not None:
        g = np.asarray(action.grasp_point, dtype=float)
        tip = g + 0.08 * np.asarray(action.push_vector, dtype=float)
        uv = project(frame, np.vstack([g, tip]))
        if np.all(np.isfinite(uv)):
            p0, p1 = _pix(uv)
            cv2.arrowedLine(image, (int(p0[0]), int(p0[1])), (int(p1[0]), int(p1[1])), PUSH,
                            2 * scale, tipLength=0.25)
        poly = project(frame, free_space_polygon(action.final_nodes, action.grasp_index))
        if np.all(np.isfinite(poly)):
            cv2.polylines(image, [_pix(poly)], True, FREE, scale)
    return image
