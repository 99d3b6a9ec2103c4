"""Plane geometry for the mesher and the scene checks (serial kernels)."""

import numpy as np
from numba import types

from ._jit import f1, f2, i1, i2, jit


@jit(f1(f2, i2))
def triangle_areas(P, T):
    """Signed areas of the triangles T (M, 3) of the points P (n, 2), positive counter-
    clockwise: ``0.5 ((x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0))``, as NumPy evaluates it."""
    M = T.shape[0]
    out = np.empty(M)
    for t in range(M):
        i, j, k = T[t, 0], T[t, 1], T[t, 2]
        out[t] = 0.5 * ((P[j, 0] - P[i, 0]) * (P[k, 1] - P[i, 1])
                        - (P[k, 0] - P[i, 0]) * (P[j, 1] - P[i, 1]))
    return out


@jit(types.Tuple((f1, i1))(f2, f2, f2))
def nearest_segment(q, a, b):
    """Distance from each point q (n, 2) to the nearest of the segments a-b (m, 2), and the
    index of that segment (the first of equals; -1 when there are no segments).

    A segment whose bounding box lies farther than the best distance so far is skipped
    without its projection. The margin on that test (1e-10 of the squared coordinate scale
    above the best) is far above the round-off of either distance, so a skipped segment
    could not have been chosen: the result is the one of the plain search over every pair
    (a tenth of an element's meshing)."""
    n, m = q.shape[0], a.shape[0]
    dist = np.empty(n)
    index = np.full(n, -1, dtype=np.int64)
    dx, dy, L2 = np.empty(m), np.empty(m), np.empty(m)
    lox, hix, loy, hiy = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    scale = 0.0
    for j in range(m):
        dx[j], dy[j] = b[j, 0] - a[j, 0], b[j, 1] - a[j, 1]
        L2[j] = dx[j] * dx[j] + dy[j] * dy[j]
        lox[j], hix[j] = min(a[j, 0], b[j, 0]), max(a[j, 0], b[j, 0])
        loy[j], hiy[j] = min(a[j, 1], b[j, 1]), max(a[j, 1], b[j, 1])
        scale = max(scale, abs(a[j, 0]), abs(a[j, 1]), abs(b[j, 0]), abs(b[j, 1]))
    for i in range(n):
        scale = max(scale, abs(q[i, 0]), abs(q[i, 1]))
    margin = 1e-10 * scale * scale
    for i in range(n):
        qx, qy = q[i, 0], q[i, 1]
        best = np.inf
        for j in range(m):
            gx = max(lox[j] - qx, 0.0, qx - hix[j])
            gy = max(loy[j] - qy, 0.0, qy - hiy[j])
            if gx * gx + gy * gy > best + margin:
                continue
            px, py = qx - a[j, 0], qy - a[j, 1]
            t = (px * dx[j] + py * dy[j]) / L2[j] if L2[j] > 0.0 else 0.0
            t = min(1.0, max(0.0, t))
            ex, ey = px - t * dx[j], py - t * dy[j]
            d2 = ex * ex + ey * ey
            if d2 < best:
                best = d2
                index[i] = j
        dist[i] = np.sqrt(best)
    return dist, index
