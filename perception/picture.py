"""Pictures of an estimate: the RGB image with the mask outline, the projected curve and nodes,
and a 3D plot of the cloud, the nodes and (on a sim) the ground truth. matplotlib is imported
lazily (Agg backend), so perception stays importable without a display."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from perception.estimate import WireEstimate
from perception.frame import RGBDFrame
from perception.pointcloud import project, transform


def overlay(frame: RGBDFrame, estimate: WireEstimate,
            truth_world: npt.ArrayLike | None = None) -> npt.NDArray[np.uint8]:
    """RGB (H, W, 3) with the mask outline (yellow), the curve (cyan), the nodes (red) and the
    ground truth (green) drawn on it."""
    img = np.ascontiguousarray(frame.rgb.copy())
    debug = estimate.debug
    mask = debug.get("mask")
    if mask is not None:
        contours, _ = cv2.findContours((mask > 0).astype(np.uint8), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(img, contours, -1, (255, 230, 0), 2)
    T_rgb_world = np.linalg.inv(frame.T_world_rgb)

    def uv(points: npt.ArrayLike) -> npt.NDArray[np.int32]:
        return np.rint(project(transform(T_rgb_world, points), frame.K_rgb)).astype(np.int32)

    if truth_world is not None:
        cv2.polylines(img, [uv(truth_world).reshape(-1, 1, 2)], False, (0, 200, 0), 2)
    curve = estimate.curve
    if curve is not None:
        cv2.polylines(img, [uv(curve).reshape(-1, 1, 2)], False, (0, 220, 255), 2)
    for k, (u, v) in enumerate(uv(estimate.nodes)):
        cv2.circle(img, (int(u), int(v)), 7, (255, 0, 0), -1)
        if k in (0, 19):
            cv2.putText(img, str(k), (int(u) + 8, int(v) - 8), cv2.FONT_HERSHEY_SIMPLEX, 1.0,
                        (255, 0, 0), 2)
    return img


def write_picture(path: str | Path, frame: RGBDFrame, estimate: WireEstimate,
                  truth_world: npt.ArrayLike | None = None, title: str = "") -> Path:
    """A PNG with the overlay (left) and the 3D view (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(path)
    img = overlay(frame, estimate, truth_world)
    fig = plt.figure(figsize=(16, 6.5))
    ax = fig.add_subplot(1, 2, 1)
    ax.imshow(img)
    ax.set_axis_off()
    ax.set_title("RGB: mask (yellow), curve (cyan), nodes (red), truth (green)")
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    debug = estimate.debug
    cloud = debug.get("cloud")
    if cloud is not None and len(cloud):
        c = np.asarray(cloud)[:: max(1, len(cloud) // 3000)]
        ax3.scatter(c[:, 0], c[:, 1], c[:, 2], s=1, c="0.6", label="cloud")
    nodes = np.asarray(estimate.nodes)
    ax3.plot(nodes[:, 0], nodes[:, 1], nodes[:, 2], "o-", color="red", ms=4, label="nodes")
    if truth_world is not None:
        t = np.asarray(truth_world)
        ax3.plot(t[:, 0], t[:, 1], t[:, 2], "-", color="green", label="truth")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.legend(loc="upper left")
    pts = nodes if cloud is None else np.vstack([nodes, np.asarray(cloud)])
    mid, half = pts.mean(0), float(np.ptp(pts, axis=0).max()) / 2 + 0.01
    ax3.set_xlim(mid[0] - half, mid[0] + half)
    ax3.set_ylim(mid[1] - half, mid[1] + half)
    ax3.set_zlim(mid[2] - half, mid[2] + half)
    ax3.view_init(elev=15, azim=-160)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return out
