"""Small dense kernels shared by the solvers: a strided inner product and a Cholesky downdate."""

import math

from numba import float64, int64, types

from ._jit import f1, f2, jit


@jit(float64(f1, int64, f1, int64))
def strided_dot(a, a0, b, n):
    """``sum_j a[a0 + j] * b[j]``, j < n, with four independent accumulators."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    n4 = n - n % 4
    for j in range(0, n4, 4):
        s0 += a[a0 + j] * b[j]
        s1 += a[a0 + j + 1] * b[j + 1]
        s2 += a[a0 + j + 2] * b[j + 2]
        s3 += a[a0 + j + 3] * b[j + 3]
    for j in range(n4, n):
        s0 += a[a0 + j] * b[j]
    return (s0 + s1) + (s2 + s3)


@jit(types.void(f2, int64, int64))
def cholesky_delete(L, k, j):
    """Remove row and column ``j`` from the Cholesky factor ``L[:k, :k]``, in place.

    The rows below ``j`` move up and the columns right of ``j`` move left. The trailing block
    then takes the removed column as a rank-one update (the LINPACK ``chud`` rotations),
    so the new ``L[:k-1, :k-1]`` factors the matrix without row and column ``j`` in
    O((k - j)^2) instead of O(k^3)."""
    n = k - 1 - j
    x = L[j + 1:k, j].copy()
    for r in range(j, k - 1):
        for c in range(j):
            L[r, c] = L[r + 1, c]
        for c in range(j, r + 1):
            L[r, c] = L[r + 1, c + 1]
    for c in range(k):
        L[k - 1, c] = 0.0
        L[c, k - 1] = 0.0
    for i in range(n):
        a = L[j + i, j + i]
        r = math.sqrt(a * a + x[i] * x[i])
        c = r / a
        s = x[i] / a
        L[j + i, j + i] = r
        for t in range(i + 1, n):
            L[j + t, j + i] = (L[j + t, j + i] + s * x[t]) / c
            x[t] = c * x[t] - s * L[j + t, j + i]
