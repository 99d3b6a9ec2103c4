"""Effective-law kernels: the equivalent strain and secant modulus of every triangle.

A triangle of a material with an effective law (Section 2.3) gets the secant modulus
``E_s = sigma(eps_eq) / eps_eq`` of its equivalent strain ``eps_eq``, the magnitude of its
compressive principal strain (mechanical: total minus imposed). Where it is not
compressed, or compressed less than the law's first point, ``E_s = E``.
"""

import numpy as np
from numba import int64, types

from ._jit import f1, f2, f3, i1, i2, jit, prange
from .cell_method import mechanical_strain_into


@jit(types.float64(f1, f1, int64, int64, types.float64))
def _law_stress(strain, stress, lo, hi, eps):
    """The law held in ``strain[lo:hi]``, ``stress[lo:hi]`` at ``eps >= 0``: piecewise
    linear, the last segment's slope beyond the last point."""
    if eps >= strain[hi - 1]:
        k = hi - 2
    else:
        a, b = lo, hi - 1  # strain[a] <= eps < strain[b]
        while b - a > 1:
            m = (a + b) // 2
            if strain[m] <= eps:
                a = m
            else:
                b = m
        k = a
    slope = (stress[k + 1] - stress[k]) / (strain[k + 1] - strain[k])
    return stress[k] + slope * (eps - strain[k])


@jit(f2(i2, f3, f1, f2, i1, i1, f1, f1), parallel=True)
def secant_ratios(triangles, B, u, eps0, law, law_start, law_strain, law_stress):
    """(M, 2): each triangle's equivalent strain and its ``E_s / E``.

    ``law[t]`` is the law of triangle t (-1: linear, ratio 1), held at
    ``law_start[law[t]]:law_start[law[t] + 1]`` of ``law_strain`` and ``law_stress`` (from
    the point (0, 0), whose next point fixes E)."""
    M = triangles.shape[0]
    out = np.empty((M, 2))
    for t in prange(M):
        e = np.empty(3)
        mechanical_strain_into(t, triangles, B[t], u, eps0, e)
        # the smaller principal strain (engineering shear: half of it is the tensor's)
        r = np.sqrt((0.5 * (e[0] - e[1])) ** 2 + (0.5 * e[2]) ** 2)
        eq = r - 0.5 * (e[0] + e[1])
        out[t, 0] = eq
        out[t, 1] = 1.0
        j = law[t]
        if j < 0:
            continue
        lo, hi = law_start[j], law_start[j + 1]
        if eq > law_strain[lo + 1]:
            E = law_stress[lo + 1] / law_strain[lo + 1]
            out[t, 1] = _law_stress(law_strain, law_stress, lo, hi, eq) / (E * eq)
    return out
