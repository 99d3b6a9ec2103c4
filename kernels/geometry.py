"""Plane geometry for the mesher and the scene checks (serial kernels)."""

import numpy as np
from numba import types

from ._jit import f1, f2, i1, jit


@jit(types.Tuple((f1, i1))(f2, f2, f2))
def nearest_segment(q, a, b):
    """Distance from each point q (n, 2) to the nearest of the segments a-b (m, 2), and the
    index of that segment (the first of equals; -1 when there are no segments)."""
    n, m = q.shape[0], a.shape[0]
    dist = np.empty(n)
    index = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        best = np.inf
        for j in range(m):
            dx, dy = b[j, 0] - a[j, 0], b[j, 1] - a[j, 1]
            px, py = q[i, 0] - a[j, 0], q[i, 1] - a[j, 1]
            L2 = dx * dx + dy * dy
            t = (px * dx + py * dy) / L2 if L2 > 0.0 else 0.0
            t = min(1.0, max(0.0, t))
            ex, ey = px - t * dx, py - t * dy
            d2 = ex * ex + ey * ey
            if d2 < best:
                best = d2
                index[i] = j
        dist[i] = np.sqrt(best)
    return dist, index
