"""Kernels of the paper's stabilisation on condensed elements.

With its Dirichlet/Neumann pattern fixed, one element solve is an affine map from the data
on its twin nodes (forces on the Neumann ones, displacements on the Dirichlet ones) to the
unknowns there (displacements on the Neumann ones, reactions on the Dirichlet ones):
``out = c + M x``, with ``M`` dense and shared by every element of the same type. A whole
left-to-right-to-left cycle over a row is one call here.

Layout per element e: ``x``/``out`` hold the Neumann entries first (``nN``), then the
Dirichlet ones (``nD``). Neumann entry k takes ``g_v`` and/or ``g_h`` at global DOF
``Ngd[k]`` (flags ``Nv``, ``Nh``: a top-left corner takes both); Dirichlet entry k takes
``lam_h`` (``Dk == 1``) or ``lam_v`` (``Dk == 2``).
"""

import numpy as np
from numba import float64, int64, types

from ._jit import b1, f1, i1, jit
from .dense import strided_dot


@jit(types.void(int64, i1, f1, i1, i1, i1, f1, i1, i1, b1, b1, i1, i1, i1, i1,
                f1, f1, f1, f1, f1))
def solve_condensed(e, etype, M, M_off, nN, nD, c, off, Ngd, Nv, Nh, N_off, Dgd, Dk, D_off,
                    lam_h, lam_v, g_h, g_v, out):
    """One element solve with the current twin-node data: ``out[slot] = c + M x``."""
    t = etype[e]
    a = nN[t]
    b = nD[t]
    n = a + b
    x = np.empty(n)
    for i in range(a):
        gd = Ngd[N_off[e] + i]
        v = 0.0
        if Nv[N_off[e] + i]:
            v += g_v[gd]
        if Nh[N_off[e] + i]:
            v += g_h[gd]
        x[i] = v
    for i in range(b):
        gd = Dgd[D_off[e] + i]
        x[a + i] = lam_h[gd] if Dk[D_off[e] + i] == 1 else lam_v[gd]
    o = off[e]
    for i in range(n):
        out[o + i] = c[o + i] + strided_dot(M, M_off[t] + i * n, x, n)


@jit(types.UniTuple(float64, 2)(i1, i1, f1, i1, i1, i1, f1, i1, i1, b1, b1, i1,
                                i1, i1, i1, f1, f1, f1, f1, f1))
def row_cycle(row, etype, M, M_off, nN, nD, c, off, Ngd, Nv, Nh, N_off, Dgd, Dk, D_off,
              lam_h, lam_v, g_h, g_v, out):
    """One left-to-right-to-left cycle over the elements of a (view) row.

    Left to right, each element's reactions on its right side update the forces on its
    neighbour by a semi-difference; right to left, each element's displacements on its left
    side update the displacements imposed on its neighbour by a semi-sum. Returns the
    largest twin-node gap met on the way back and the largest twin-node displacement.
    """
    nJ = row.shape[0]
    for j in range(nJ):
        e = row[j]
        solve_condensed(e, etype, M, M_off, nN, nD, c, off, Ngd, Nv, Nh, N_off, Dgd, Dk, D_off,
                        lam_h, lam_v, g_h, g_v, out)
        if j < nJ - 1:
            a = nN[etype[e]]
            for i in range(nD[etype[e]]):
                k = D_off[e] + i
                if Dk[k] == 2:
                    gd = Dgd[k]
                    # the reaction acts with opposite sign on the neighbour
                    g_v[gd] = 0.5 * (g_v[gd] - out[off[e] + a + i])
    gap = 0.0
    for j in range(nJ - 1, 0, -1):
        e = row[j]
        if j < nJ - 1:
            solve_condensed(e, etype, M, M_off, nN, nD, c, off, Ngd, Nv, Nh, N_off, Dgd, Dk,
                            D_off, lam_h, lam_v, g_h, g_v, out)
        for i in range(nN[etype[e]]):
            k = N_off[e] + i
            if Nv[k]:
                gd = Ngd[k]
                w = out[off[e] + i]
                gap = max(gap, abs(w - lam_v[gd]))
                lam_v[gd] = 0.5 * (lam_v[gd] + w)
    scale = 0.0
    for j in range(nJ):
        e = row[j]
        t = etype[e]
        for i in range(nN[t]):
            scale = max(scale, abs(out[off[e] + i]))
        for i in range(nD[t]):
            k = D_off[e] + i
            scale = max(scale, abs(lam_h[Dgd[k]] if Dk[k] == 1 else lam_v[Dgd[k]]))
    return gap, scale
