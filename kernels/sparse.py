"""Sparse-matrix helpers used while setting up elements (serial kernels)."""

import numpy as np
from numba import float64, int64, types

from ._jit import f1, f2, i1, i2, i4, jit


@jit(types.Tuple((i1, i1, f1, f2, f2))(i1, i1, f1, i1, int64, int64))
def split_blocks(indptr, indices, data, pos, nI, nB):
    """Blocks of a CSR matrix after renumbering ``pos`` (-1: drop the row/column).

    New indices below ``nI`` are "interior", the next ``nB`` "boundary". Returns ``K_II`` as
    CSR (indptr, indices, data; columns sorted) and dense ``K_BI`` (nB, nI), ``K_BB`` (nB, nB).
    ``K_BI`` comes as the transpose of ``K_IB``: its C order is ``K_IB``'s column order, which
    is what a block solve with ``K_II`` reads, so it goes to the factorization uncopied.
    """
    n = indptr.shape[0] - 1
    count = np.zeros(nI + 1, dtype=np.int64)
    KBI = np.zeros((nB, nI))
    KBB = np.zeros((nB, nB))
    for r in range(n):
        a = pos[r]
        if a < 0:
            continue
        for k in range(indptr[r], indptr[r + 1]):
            b = pos[indices[k]]
            if b < 0:
                continue
            if a < nI:
                if b < nI:
                    count[a + 1] += 1
                else:
                    KBI[b - nI, a] += data[k]
            elif b >= nI:
                KBB[a - nI, b - nI] += data[k]
    ptr = np.cumsum(count)
    cols = np.empty(ptr[nI], dtype=np.int64)
    vals = np.empty(ptr[nI])
    fill = ptr[:-1].copy()
    for r in range(n):
        a = pos[r]
        if a < 0 or a >= nI:
            continue
        for k in range(indptr[r], indptr[r + 1]):
            b = pos[indices[k]]
            if 0 <= b < nI:
                cols[fill[a]] = b
                vals[fill[a]] = data[k]
                fill[a] += 1
    # sort each row by column (rows are short: insertion sort)
    for a in range(nI):
        for k in range(ptr[a] + 1, ptr[a + 1]):
            c, v = cols[k], vals[k]
            j = k - 1
            while j >= ptr[a] and cols[j] > c:
                cols[j + 1] = cols[j]
                vals[j + 1] = vals[j]
                j -= 1
            cols[j + 1] = c
            vals[j + 1] = v
    return ptr, cols, vals, KBI, KBB



@jit(f2(i4, i4, f1, i4, i4, float64[:, :]))
def ldl_solve(p, i, x, nz, perm, b):
    """``A^-1 b`` for a block of right-hand sides ``b`` (n, m), in any layout, from a
    simplicial ``P A P' = L D L'`` as CHOLMOD holds it: column ``j`` of L has ``nz[j]``
    entries from ``p[j]`` in ``i`` (rows) and ``x`` (values), the diagonal first and holding
    ``D``; ``perm[k]`` is the row of ``A`` that is row k of ``P A P'``. The arrays are read in
    place, not copied. All the right-hand sides move through each column of L together,
    which is what makes a block of them fast."""
    n, m = b.shape
    y = np.empty((n, m))
    for k in range(n):
        for c in range(m):
            y[k, c] = b[perm[k], c]
    for j in range(n):
        for q in range(p[j] + 1, p[j] + nz[j]):
            r = i[q]
            v = x[q]
            for c in range(m):
                y[r, c] -= v * y[j, c]
    for j in range(n):
        inv = 1.0 / x[p[j]]
        for c in range(m):
            y[j, c] *= inv
    for j in range(n - 1, -1, -1):
        for q in range(p[j] + 1, p[j] + nz[j]):
            r = i[q]
            v = x[q]
            for c in range(m):
                y[j, c] -= v * y[r, c]
    out = np.empty((n, m))
    for k in range(n):
        for c in range(m):
            out[perm[k], c] = y[k, c]
    return out


@jit(f1(i4, i4, f1, i4, i4, float64[:]))
def ldl_solve_vector(p, i, x, nz, perm, b):
    """:func:`ldl_solve` for one right-hand side (a vector, in any layout)."""
    n = b.shape[0]
    y = np.empty(n)
    for k in range(n):
        y[k] = b[perm[k]]
    for j in range(n):
        yj = y[j]
        for q in range(p[j] + 1, p[j] + nz[j]):
            y[i[q]] -= x[q] * yj
    for j in range(n):
        y[j] /= x[p[j]]
    for j in range(n - 1, -1, -1):
        s = y[j]
        for q in range(p[j] + 1, p[j] + nz[j]):
            s -= x[q] * y[i[q]]
        y[j] = s
    out = np.empty(n)
    for k in range(n):
        out[perm[k]] = y[k]
    return out


@jit(f2(i4, i4, f1, i4, i4, float64[:, :]))
def ldl_half_solve(p, i, x, nz, perm, b):
    """The nonzero rows of ``D^-1/2 L^-1 P b`` for a block ``b`` (n, m), in any layout, from
    the factor that :func:`ldl_solve` reads (D positive). With ``W`` this of ``K_IB``, the
    Schur complement's correction ``K_BI K_II^-1 K_IB`` is ``W' W``: half the solve, and one
    product. ``K_IB`` is nonzero on a ring of interior DOFs only, and the rows that stay
    zero (two fifths of an element's) are skipped and left out."""
    n, m = b.shape
    y = np.empty((n, m))
    for k in range(n):
        for c in range(m):
            y[k, c] = b[perm[k], c]
    nonzero = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        for c in range(m):
            if y[j, c] != 0.0:
                nonzero[j] = True
                break
        if not nonzero[j]:
            continue
        for q in range(p[j] + 1, p[j] + nz[j]):
            r = i[q]
            v = x[q]
            for c in range(m):
                y[r, c] -= v * y[j, c]
    count = 0
    for j in range(n):
        if nonzero[j]:
            count += 1
    out = np.empty((count, m))
    k = 0
    for j in range(n):
        if nonzero[j]:
            scale = 1.0 / np.sqrt(x[p[j]])
            for c in range(m):
                out[k, c] = y[j, c] * scale
            k += 1
    return out


# Values that one pass over a stiffness's entries multiplies at once in element_products:
# (element, column) pairs, as many as fit. A fixed count lets the compiler vectorize the
# innermost loop without reordering any sum (each lane has its own accumulator).
LANES = 8


@jit(types.void(i4, i4, f1, i2, f2, f2))
def element_products(indptr, indices, data, dofs, u, out):
    """``out[D] += K u[D]`` for every row D of ``dofs`` (m, n): the elements of one stiffness
    ``K`` (CSR, n x n), ``u`` and ``out`` (N, c) with c columns. Serial: elements share
    DOFs, so the sums are made in a fixed order (the same for any number of threads).

    The values of a few elements are gathered into one local block of :data:`LANES`
    columns, and each stiffness entry is read once for all of them: one entry per element
    and column at a time was bound by the latency of its additions (0.19 s for the 4,096
    elements of a 64 x 64 grid, 0.06 s this way)."""
    m, n = dofs.shape
    ue = np.zeros((n, LANES))
    acc = np.empty(LANES)
    for j0 in range(0, u.shape[1], LANES):  # more columns than lanes: a block at a time
        c = min(LANES, u.shape[1] - j0)
        per = LANES // c
        for e0 in range(0, m, per):
            ne = min(per, m - e0)
            for a in range(n):
                for j in range(LANES):
                    ue[a, j] = 0.0
                for i in range(ne):
                    d = dofs[e0 + i, a]
                    for j in range(c):
                        ue[a, i * c + j] = u[d, j0 + j]
            for a in range(n):
                for j in range(LANES):
                    acc[j] = 0.0
                for k in range(indptr[a], indptr[a + 1]):
                    v = data[k]
                    b = indices[k]
                    for j in range(LANES):
                        acc[j] += v * ue[b, j]
                for i in range(ne):
                    row = dofs[e0 + i, a]
                    for j in range(c):
                        out[row, j0 + j] += acc[i * c + j]
