"""Ordering the wire's points into a chain (thesis 3.3.1) and along the mask's skeleton.

- `end_indices_thesis`: the ends are the extreme points along world y or z, whichever spread
  is larger. Errata 10: this holds for THIS RIG ONLY, because its panel is parallel to the
  world y-z plane and the wire's fixtures sit on the panel's border tracks.
- `nearest_neighbour_chain`: from one end, repeatedly append the nearest unvisited point.
- `chain_is_ambiguous`: a step much longer than the typical one means the greedy sort jumped.
- `skeleton_path`: the ordered medial path of a 2D mask (robust method): the two ends of the
  mask's geodesic diameter, joined by the shortest path through the mask with a cost that
  favours pixels far from the border (the medial axis). It orders by the wire's topology in the
  image, so it does not care how the wire curls in 3D.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from perception.errors import EmptyMaskError, TooFewPointsError

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]


def end_indices_thesis(points: npt.ArrayLike) -> tuple[int, int]:
    """Indices of the two end points from the larger of the world y and z spreads (this rig
    only: panel parallel to world y-z, errata 10)."""
    p = np.asarray(points, dtype=np.float64)
    axis = 1 if np.ptp(p[:, 1]) >= np.ptp(p[:, 2]) else 2
    return int(np.argmin(p[:, axis])), int(np.argmax(p[:, axis]))


def nearest_neighbour_chain(points: npt.ArrayLike, start: int) -> I64:
    """Greedy chain from `start` (thesis 3.3.1). Returns the visiting order (n,)."""
    p = np.asarray(points, dtype=np.float64)
    n = p.shape[0]
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    order = np.empty(n, dtype=np.int64)
    visited = np.zeros(n, dtype=bool)
    cur = int(start)
    for k in range(n):
        order[k] = cur
        visited[cur] = True
        if k + 1 < n:
            row = np.where(visited, np.inf, d[cur])
            cur = int(np.argmin(row))
    return order


def sort_thesis(points: npt.ArrayLike) -> F64:
    p = np.asarray(points, dtype=np.float64)
    if p.shape[0] < 2:
        raise TooFewPointsError("sort", int(p.shape[0]), 2)
    start, _ = end_indices_thesis(p)
    return p[nearest_neighbour_chain(p, start)]


def chain_is_ambiguous(sorted_points: npt.ArrayLike, ratio: float = 2.5) -> bool:
    """True when one step of the chain is `ratio` x longer than the median step."""
    p = np.asarray(sorted_points, dtype=np.float64)
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    if steps.size < 3:
        return False
    return bool(steps.max() > ratio * np.median(steps))


@dataclass(frozen=True)
class SkeletonPath:
    uv: F64  # (m, 2) ordered medial-path pixels in the full-resolution image (u, v)
    width_px: F64  # (m,) local mask width (2 x max distance to the border near the
                   # path pixel) [full-res px]
    scale: int  # downsampling factor used


def _largest_component(mask: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        raise EmptyMaskError("mask: empty after downsampling; accepted: a visible wire")
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return (labels == best).astype(np.uint8)


def skeleton_path(mask: npt.NDArray[np.uint8], target_width_px: float = 5.0) -> SkeletonPath:
    """Ordered medial path of the mask (see module doc). The mask is downsampled so that the
    wire is about `target_width_px` wide (cheap graph, same topology)."""
    full = (np.asarray(mask) > 0).astype(np.uint8)
    if not full.any():
        raise EmptyMaskError("mask: no wire pixel; accepted: a non-empty mask")
    # work in the mask's bounding box (+ a border), offsets added back at the end
    ys, xs = np.nonzero(full)
    pad = 4
    y0, x0 = max(int(ys.min()) - pad, 0), max(int(xs.min()) - pad, 0)
    y1 = min(int(ys.max()) + pad + 1, full.shape[0])
    x1 = min(int(xs.max()) + pad + 1, full.shape[1])
    m = np.ascontiguousarray(full[y0:y1, x0:x1])
    dt_full = cv2.distanceTransform(m, cv2.DIST_L2, 3)
    ridge = dt_full[dt_full >= np.percentile(dt_full[m > 0], 90)]
    width = 2.0 * float(np.median(ridge))
    scale = max(1, int(round(width / target_width_px)))
    if scale > 1:
        h, w = m.shape
        small = cv2.resize(m * 255, (max(1, w // scale), max(1, h // scale)),
                           interpolation=cv2.INTER_AREA)
        ms = (small >= 96).astype(np.uint8)
        if not ms.any():
            ms = (small > 0).astype(np.uint8)
    else:
        ms = m
    ms = _largest_component(ms)
    dt = cv2.distanceTransform(ms, cv2.DIST_L2, 3).astype(np.float64)
    vv, uu = np.nonzero(ms)
    n = uu.size
    if n < 2:
        raise TooFewPointsError("skeleton", int(n), 2)
    index = -np.ones(ms.shape, dtype=np.int64)
    index[vv, uu] = np.arange(n)
    rows, cols, lens = [], [], []
    H, W = ms.shape
    for du, dv in ((1, 0), (0, 1), (1, 1), (1, -1)):
        u2, v2 = uu + du, vv + dv
        ok = (u2 >= 0) & (u2 < W) & (v2 >= 0) & (v2 < H)
        j = np.full(n, -1, dtype=np.int64)
        j[ok] = index[v2[ok], u2[ok]]
        good = j >= 0
        rows.append(np.arange(n)[good])
        cols.append(j[good])
        lens.append(np.full(int(good.sum()), float(np.hypot(du, dv))))
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    ln = np.concatenate(lens)
    length_graph = csr_matrix((ln, (r, c)), shape=(n, n))
    d0 = dijkstra(length_graph, directed=False, indices=0)
    a = int(np.argmax(np.where(np.isfinite(d0), d0, -1.0)))
    da = dijkstra(length_graph, directed=False, indices=a)
    b = int(np.argmax(np.where(np.isfinite(da), da, -1.0)))
    # medial cost: a step costs its length over the squared distance to the border
    cost = ln / (0.5 * (dt[vv[r], uu[r]] + dt[vv[c], uu[c]])) ** 2
    medial_graph = csr_matrix((cost, (r, c)), shape=(n, n))
    _, pred = dijkstra(medial_graph, directed=False, indices=a, return_predecessors=True)
    path = [b]
    while path[-1] != a:
        p = int(pred[path[-1]])
        if p < 0:
            break
        path.append(p)
    path_idx = np.asarray(path[::-1], dtype=np.int64)
    off = (scale - 1) / 2.0
    uv = np.stack([uu[path_idx] * scale + off, vv[path_idx] * scale + off], axis=1)
    ksz = 2 * scale + 1
    dt_max = cv2.dilate(dt_full, np.ones((ksz, ksz), np.uint8))
    uv_i = np.clip(np.rint(uv).astype(np.int64), 0, [m.shape[1] - 1, m.shape[0] - 1])
    wpx = 2.0 * dt_max[uv_i[:, 1], uv_i[:, 0]].astype(np.float64)
    uv = uv + np.array([x0, y0], dtype=np.float64)
    return SkeletonPath(uv.astype(np.float64), wpx, scale)


def refine_centreline(mask: npt.NDArray[np.uint8], uv: npt.ArrayLike, reach_px: float,
                      step_px: float = 0.5) -> tuple[F64, F64]:
    """Centre each ordered path point across the mask: sample the mask along the local normal
    (+-reach_px) and move the point to the middle of the mask run through it. Returns the
    refined points and the mask width along the normal [px]. Removes the half-pixel bias a
    downsampled medial path has when the wire is an even number of pixels wide."""
    p = np.asarray(uv, dtype=np.float64)
    if p.shape[0] < 2:
        return p.copy(), np.zeros(p.shape[0])
    tang = np.gradient(p, axis=0)
    tang /= np.maximum(np.linalg.norm(tang, axis=1, keepdims=True), 1e-9)
    normal = np.stack([-tang[:, 1], tang[:, 0]], axis=1)
    t = np.arange(-reach_px, reach_px + step_px / 2, step_px)
    q = p[:, None, :] + t[None, :, None] * normal[:, None, :]
    h, w = mask.shape
    qi = np.rint(q).astype(np.int64)
    inside = (qi[..., 0] >= 0) & (qi[..., 0] < w) & (qi[..., 1] >= 0) & (qi[..., 1] < h)
    on = np.zeros(inside.shape, dtype=bool)
    on[inside] = mask[qi[..., 1][inside], qi[..., 0][inside]] > 0
    # the run of mask samples that contains (or is nearest to) the path point
    c = t.size // 2
    idx = np.arange(t.size)[None, :]
    off = np.where(~on, idx, -1)
    left = np.where(idx <= c, off, -1).max(axis=1) + 1  # first on-sample of the run
    off2 = np.where(~on, idx, t.size)
    right = np.where(idx >= c, off2, t.size).min(axis=1) - 1  # last on-sample
    ok = on[:, c] & (right >= left)
    mid = np.where(ok, 0.5 * (t[np.clip(left, 0, t.size - 1)] + t[np.clip(right, 0, t.size - 1)]),
                   0.0)
    width = np.where(ok, (right - left + 1) * step_px, 0.0)
    return p + mid[:, None] * normal, width


def sort_along_path(points_world: npt.ArrayLike, path_uv: npt.ArrayLike,
                    T_rgb_world: npt.ArrayLike, fx: float, fy: float, cx: float,
                    cy: float) -> F64:
    """Order 3D points by where their image projection falls along an ordered 2D path (the
    mask's skeleton): the order the wire has in the image, whatever its shape in depth."""
    p = np.asarray(points_world, dtype=np.float64)
    T = np.asarray(T_rgb_world, dtype=np.float64)
    q = p @ T[:3, :3].T + T[:3, 3]
    uv = np.stack([fx * q[:, 0] / q[:, 2] + cx, fy * q[:, 1] / q[:, 2] + cy], axis=1)
    path = np.asarray(path_uv, dtype=np.float64)
    d = np.linalg.norm(uv[:, None, :] - path[None, :, :], axis=-1)
    return p[np.argsort(np.argmin(d, axis=1), kind="stable")]


def skeleton_path_blobs(mask: npt.NDArray[np.uint8], min_fraction: float = 0.05,
                        min_area_px: int = 150, max_gap_fraction: float = 0.3) -> SkeletonPath:
    """Ordered medial path through several blobs of one wire (the wire hidden in places, e.g.
    behind an arm): each blob's own path, chained end to end in the order and orientation that
    make the total gap shortest; gaps longer than `max_gap_fraction` of the chain's length
    drop the blobs beyond them (the chain keeps the largest blob). The gaps hold no mask, so
    the centreline refinement drops the bridged points and the wire is carried straight across
    in 3D."""
    from itertools import permutations, product

    full = (np.asarray(mask) > 0).astype(np.uint8)
    x0, y0, bw, bh = cv2.boundingRect(full)
    if bw == 0 or bh == 0:
        raise EmptyMaskError("mask: no wire pixel; accepted: a non-empty mask")
    m = np.ascontiguousarray(full[y0:y0 + bh, x0:x0 + bw])
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    big = [1 + int(i) for i in np.argsort(-areas)
           if areas[i] >= max(min_area_px, min_fraction * areas.max())][:5]
    if not big:  # every blob under min_area_px: specks, no wire to follow
        raise EmptyMaskError(f"mask: no blob of {min_area_px} px or more (the largest "
                             f"{int(areas.max()) if areas.size else 0} px); accepted: a "
                             "visible wire")
    offset = np.array([x0, y0], dtype=np.float64)
    paths = []
    for k in big:
        cx, cy, cw, ch = (int(v) for v in stats[k, :4])
        sub = (labels[cy:cy + ch, cx:cx + cw] == k).astype(np.uint8)
        p = skeleton_path(sub)
        paths.append(SkeletonPath(p.uv + offset + [cx, cy], p.width_px, p.scale))
    if len(paths) == 1:
        return paths[0]
    best: tuple[float, list[tuple[int, bool]]] | None = None
    for order in permutations(range(len(paths))):
        if order[0] > order[-1]:
            continue  # a chain and its reverse are the same
        for flips in product((False, True), repeat=len(paths)):
            ends = [(paths[i].uv[-1], paths[i].uv[0]) if f else (paths[i].uv[0], paths[i].uv[-1])
                    for i, f in zip(order, flips, strict=True)]
            gap = sum(float(np.linalg.norm(ends[j + 1][0] - ends[j][1]))
                      for j in range(len(ends) - 1))
            if best is None or gap < best[0]:
                best = (gap, list(zip(order, flips, strict=True)))
    if best is None:  # unreachable: there are at least two paths
        return paths[0]
    chain = best[1]
    # cut the chain at gaps that are too long, keep the part with the largest blob (index 0)
    seg_len = [float(np.linalg.norm(np.diff(p.uv, axis=0), axis=1).sum()) for p in paths]
    total = sum(seg_len)
    parts: list[list[tuple[int, bool]]] = [[chain[0]]]
    for prev, cur in zip(chain[:-1], chain[1:], strict=True):
        a = paths[prev[0]].uv[0 if prev[1] else -1]
        b = paths[cur[0]].uv[-1 if cur[1] else 0]
        if float(np.linalg.norm(b - a)) > max_gap_fraction * total:
            parts.append([])
        parts[-1].append(cur)
    keep = next(p for p in parts if any(i == 0 for i, _ in p))
    uv = np.vstack([paths[i].uv[::-1] if f else paths[i].uv for i, f in keep])
    width = np.concatenate([paths[i].width_px[::-1] if f else paths[i].width_px
                            for i, f in keep])
    return SkeletonPath(uv, width, max(paths[i].scale for i, _ in keep))
