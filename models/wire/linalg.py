"""Stiffness assembly for the wire chain.

Nodes couple to neighbours at most two apart (structural i, i+1; bending i, i+2), so the
stiffness is block-pentadiagonal in 3x3 node blocks. The blocks are written in place with
slices (4-5x faster than a dense incidence product D^T H_s D, which also needs a transpose copy).
(A block-Thomas solve of the banded system was tried and was no faster than numpy's dense
batched solve for N = 20, K <= 48, so the solvers use dense matrices.)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def assemble_blocks(
    hs_struct: FloatArray, hs_bend: FloatArray, free: NDArray[np.bool_]
) -> FloatArray:
    """Dense stiffness (K, 3N, 3N) from per-spring 3x3 blocks: structural (K, N-1, 3, 3) for
    springs (i, i+1), bending (K, N-2, 3, 3) for (i, i+2). Rows/columns of fixed nodes zero."""
    k, n = hs_struct.shape[0], hs_struct.shape[1] + 1
    diag = np.zeros((k, n, 3, 3))
    diag[:, :-1] += hs_struct
    diag[:, 1:] += hs_struct
    diag[:, :-2] += hs_bend
    diag[:, 2:] += hs_bend
    h = np.zeros((k, n, 3, n, 3))
    i = np.arange(n)
    h[:, i, :, i, :] = diag.transpose(1, 0, 2, 3)
    h[:, i[:-1], :, i[1:], :] = -hs_struct.transpose(1, 0, 2, 3)
    h[:, i[1:], :, i[:-1], :] = -hs_struct.transpose(1, 0, 3, 2)
    h[:, i[:-2], :, i[2:], :] = -hs_bend.transpose(1, 0, 2, 3)
    h[:, i[2:], :, i[:-2], :] = -hs_bend.transpose(1, 0, 3, 2)
    fixed = ~free
    h[:, fixed] = 0.0
    h[:, :, :, fixed] = 0.0
    out: FloatArray = h.reshape(k, 3 * n, 3 * n)
    return out
