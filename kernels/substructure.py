"""Batched kernels of the interface (substructured) solvers.

Every element owns a contiguous slot of its interface values in "packed" arrays: element
``e`` holds ``off[e] .. off[e] + n_B(type of e)``. Dense operators are stored once per element
*type* (elements with the same mesh and DOF pattern share them) in flat arrays with per-type
offsets. The kernels handle the elements listed in ``elems`` (those whose type has too few
members for a matrix-matrix product), each in one ``prange`` iteration that writes only its
own slot; sums over twin nodes are done afterwards by a serial scatter, so results do not
depend on the number of threads. The ``_serial`` variants run the same per-element code in
the calling thread, for lists too small to repay starting the threads.

The inner products are split over four accumulators: without ``fastmath`` (kept off for
reproducibility) a single accumulator is bound by the latency of the additions.
"""

import numpy as np
from numba import float64, int64, types

from ._jit import f1, f2, i1, i4, jit, prange
from .dense import strided_dot


# One element's part of each kernel; the kernels run it over their list of elements, in
# parallel threads (``prange``) or, for a list too small to repay starting them, in the
# calling thread (the ``_serial`` kernels): the same arithmetic, the same bits.
@jit(types.void(int64, f1, i1, i1, i1, f1, i1, i1, f1))
def _schur_element(e, x, gidx, off, etype, S, S_off, nB, out):
    t = etype[e]
    n = nB[t]
    o = off[e]
    xe = np.empty(n)
    for j in range(n):
        xe[j] = x[gidx[o + j]]
    for i in range(n):
        out[o + i] = strided_dot(S, S_off[t] + i * n, xe, n)


SCHUR_APPLY = types.void(i1, f1, i1, i1, i1, f1, i1, i1, f1)


@jit(SCHUR_APPLY, parallel=True)
def schur_apply(elems, x, gidx, off, etype, S, S_off, nB, out):
    """``out[slot e] = S_type(e) @ x[gidx[slot e]]`` for the listed elements."""
    for k in prange(elems.shape[0]):
        _schur_element(elems[k], x, gidx, off, etype, S, S_off, nB, out)


@jit(SCHUR_APPLY)
def schur_apply_serial(elems, x, gidx, off, etype, S, S_off, nB, out):
    """:func:`schur_apply` in the calling thread."""
    for k in range(elems.shape[0]):
        _schur_element(elems[k], x, gidx, off, etype, S, S_off, nB, out)


@jit(types.void(int64, f1, i1, i1, i1, f1, i1, i1, i1, f1, i1, f1, i1, i1, f1, f1))
def _bddc_local_element(e, r, gidx, off, etype, w, nB, nP, nC, Z, Z_off, PhiT, Phi_off,
                        poff, coarse, out):
    t = etype[e]
    n = nB[t]
    p = nP[t]
    nd = n - p
    o = off[e]
    re = np.empty(n)
    for j in range(n):
        re[j] = w[o + j] * r[gidx[o + j]]
    for i in range(nC[t]):
        coarse[poff[e] + i] = strided_dot(PhiT, Phi_off[t] + i * n, re, n)
    for i in range(p):
        out[o + i] = 0.0
    rd = re[p:].copy()
    for i in range(nd):
        out[o + p + i] = strided_dot(Z, Z_off[t] + i * nd, rd, nd)


BDDC_LOCAL = types.void(i1, f1, i1, i1, i1, f1, i1, i1, i1, f1, i1, f1, i1, i1, f1, f1)


@jit(BDDC_LOCAL, parallel=True)
def bddc_local(elems, r, gidx, off, etype, w, nB, nP, nC, Z, Z_off, PhiT, Phi_off, poff,
               coarse, out):
    """First half of the BDDC preconditioner for the listed elements.

    With ``re = w * r[slot]`` (the ``nP`` primal DOFs first): the coarse right-hand side
    ``Phi^T re`` (``nC`` values: the primal DOFs, then the edge averages) goes to
    ``coarse[poff[e]..]``, the local correction ``[0; Z re_dual]`` to ``out[slot]``, where
    ``Z`` is the dual block's inverse under the edge constraints. ``PhiT`` holds Phi
    transposed (nC rows of length n_B).
    """
    for k in prange(elems.shape[0]):
        _bddc_local_element(elems[k], r, gidx, off, etype, w, nB, nP, nC, Z, Z_off, PhiT,
                            Phi_off, poff, coarse, out)


@jit(BDDC_LOCAL)
def bddc_local_serial(elems, r, gidx, off, etype, w, nB, nP, nC, Z, Z_off, PhiT, Phi_off,
                      poff, coarse, out):
    """:func:`bddc_local` in the calling thread."""
    for k in range(elems.shape[0]):
        _bddc_local_element(elems[k], r, gidx, off, etype, w, nB, nP, nC, Z, Z_off, PhiT,
                            Phi_off, poff, coarse, out)


@jit(types.void(int64, f1, i1, i1, i1, i1, f1, i1, i1, f1, i1, f1))
def _bddc_finish_element(e, uP, off, pidx, poff, etype, w, nB, nC, PhiT, Phi_off, out):
    t = etype[e]
    n = nB[t]
    p = nC[t]
    o = off[e]
    q = poff[e]
    f0 = Phi_off[t]
    for i in range(n):
        acc = out[o + i]
        for j in range(p):
            acc += PhiT[f0 + j * n + i] * uP[pidx[q + j]]
        out[o + i] = w[o + i] * acc


BDDC_FINISH = types.void(i1, f1, i1, i1, i1, i1, f1, i1, i1, f1, i1, f1)


@jit(BDDC_FINISH, parallel=True)
def bddc_finish(elems, uP, off, pidx, poff, etype, w, nB, nC, PhiT, Phi_off, out):
    """Second half: ``out[slot] = w * (out[slot] + Phi uP[pidx])`` for the listed elements
    (``nC`` coarse DOFs each)."""
    for k in prange(elems.shape[0]):
        _bddc_finish_element(elems[k], uP, off, pidx, poff, etype, w, nB, nC, PhiT, Phi_off,
                             out)


@jit(BDDC_FINISH)
def bddc_finish_serial(elems, uP, off, pidx, poff, etype, w, nB, nC, PhiT, Phi_off, out):
    """:func:`bddc_finish` in the calling thread."""
    for k in range(elems.shape[0]):
        _bddc_finish_element(elems[k], uP, off, pidx, poff, etype, w, nB, nC, PhiT, Phi_off,
                             out)


@jit(types.Tuple((float64[:, ::1], float64[:, ::1], float64[:, ::1], float64))(
    float64[:, ::1], int64, f2))
def element_operators(S, p, C):
    """BDDC pieces of one element from its Schur complement ``S`` (primal DOFs first).

    The coarse space holds the ``p`` primal DOFs and the rows of ``C`` (q x n_d): linear
    functionals of the dual DOFs, the edge averages. The local problem is the dual block
    held by them: ``[Sdd C^T; C 0]``. Returns

    - ``Z``: its inverse on the dual DOFs, ``Sdd^-1 - G H^-1 G^T`` with ``G = Sdd^-1 C^T``
      and ``H = C G`` (``Sdd^-1`` itself without edges);
    - the coarse basis ``Phi`` (n x (p + q)): the energy-minimal extension of each coarse
      DOF set to one and the others to zero, ``[I; -Z Sdp]`` for the primal DOFs and
      ``[0; G H^-1]`` for the edges;
    - the coarse matrix ``Phi^T S Phi``;
    - the pivot ratio of ``Sdd``'s Cholesky factor (the smallest squared pivot over the
      largest; 1 without dual DOFs), for the caller's rank test.

    Raises ``LinAlgError`` when ``Sdd`` is not positive definite (an element that its cross
    points do not hold).
    """
    n = S.shape[0]
    nd = n - p
    q = C.shape[0]
    Sdd = np.ascontiguousarray(S[p:, p:])
    ratio = 1.0
    if nd > 0:
        L = np.linalg.cholesky(Sdd)  # raises if not positive definite
        lo, hi = L[0, 0] * L[0, 0], L[0, 0] * L[0, 0]
        for i in range(1, nd):
            d = L[i, i] * L[i, i]
            lo = min(lo, d)
            hi = max(hi, d)
        ratio = lo / hi
        inv = np.linalg.inv(Sdd)
        Z = 0.5 * (inv + inv.T)
    else:
        Z = np.zeros((0, 0))
    Phi = np.zeros((n, p + q))
    for i in range(p):
        Phi[i, i] = 1.0
    if q > 0:
        G = Z @ np.ascontiguousarray(C.T)
        H = C @ G
        GH = np.ascontiguousarray(np.linalg.solve(0.5 * (H + H.T), np.ascontiguousarray(G.T)).T)
        Z = Z - GH @ np.ascontiguousarray(G.T)
        Z = 0.5 * (Z + Z.T)
        Phi[p:, p:] = GH
    if nd > 0 and p > 0:
        Sdp = np.ascontiguousarray(S[p:, :p])
        Phi[p:, :p] = -(Z @ Sdp)
    Sc = np.ascontiguousarray(Phi.T) @ (S @ Phi)
    Sc = 0.5 * (Sc + Sc.T)
    return np.ascontiguousarray(Z), Phi, np.ascontiguousarray(Sc), ratio


@jit(types.Tuple((i4, i4, f1))(f2))
def dense_to_csr(A):
    """CSR ``(indptr, indices, data)`` of the nonzero entries of ``A``, row by row with the
    columns in order: what scipy builds from a dense matrix, in one pass per row. The
    indices are int32, which scipy takes without scanning them (an element's blocks are far
    below 2^31 entries)."""
    m, n = A.shape
    ptr = np.zeros(m + 1, dtype=np.int32)
    for i in range(m):
        c = 0
        for j in range(n):
            if A[i, j] != 0.0:
                c += 1
        ptr[i + 1] = ptr[i] + c
    idx = np.empty(ptr[m], dtype=np.int32)
    val = np.empty(ptr[m])
    k = 0
    for i in range(m):
        for j in range(n):
            if A[i, j] != 0.0:
                idx[k] = j
                val[k] = A[i, j]
                k += 1
    return ptr, idx, val
