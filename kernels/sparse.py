"""Sparse-matrix helpers used while setting up elements (serial kernels)."""

import numpy as np
from numba import float64, int64, types

from ._jit import f1, f2, i1, i2, i4, jit


@jit(types.Tuple((i1, i1, f1, f2, f2))(i4, i4, f1, i1, int64, int64))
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



@jit(types.Tuple((i1, i1, f1, f1))(i4, i4, f1, i4))
def ldl_lower(p, i, x, nz):
    """A simplicial LDL' factor as CHOLMOD holds it (column ``j``: ``nz[j]`` entries from
    ``p[j]`` in ``i``/``x``, the diagonal first and holding D) as arrays: the strictly lower
    part of L as CSC (ptr, rows, values) and D."""
    n = nz.shape[0]
    ptr = np.zeros(n + 1, dtype=np.int64)
    for j in range(n):
        ptr[j + 1] = ptr[j] + nz[j] - 1
    rows = np.empty(ptr[n], dtype=np.int64)
    vals = np.empty(ptr[n])
    d = np.empty(n)
    for j in range(n):
        d[j] = x[p[j]]
        q = ptr[j]
        for k in range(p[j] + 1, p[j] + nz[j]):
            rows[q] = i[k]
            vals[q] = x[k]
            q += 1
    return ptr, rows, vals, d


@jit(f2(i1, i1, f1, f1, i1, float64[:, :]))
def ldl_solve(ptr, rows, vals, d, perm, b):
    """``A^-1 b`` for a block of right-hand sides ``b`` (n, m), in any layout, from
    ``P A P' = L D L'`` (``L`` strictly lower as CSC: ptr, rows, vals; ``D`` in ``d``;
    ``perm[k]`` the row of ``A`` that is row k of ``P A P'``). All the right-hand sides move
    through each column of L together, which is what makes a block of them fast."""
    n, m = b.shape
    y = np.empty((n, m))
    for k in range(n):
        for c in range(m):
            y[k, c] = b[perm[k], c]
    for j in range(n):
        for q in range(ptr[j], ptr[j + 1]):
            r = rows[q]
            v = vals[q]
            for c in range(m):
                y[r, c] -= v * y[j, c]
    for j in range(n):
        inv = 1.0 / d[j]
        for c in range(m):
            y[j, c] *= inv
    for j in range(n - 1, -1, -1):
        for q in range(ptr[j], ptr[j + 1]):
            r = rows[q]
            v = vals[q]
            for c in range(m):
                y[j, c] -= v * y[r, c]
    out = np.empty((n, m))
    for k in range(n):
        for c in range(m):
            out[perm[k], c] = y[k, c]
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
