"""Leon's domain in the Mohr plane: signed distances of Mohr circles, crack planes, and the
nucleation scan over the triangles.

Tension is positive. Leon's domain is ``tau^2 <= a (f_t - sigma)``: the vertex sits at the
tensile strength ``f_t`` and the parabola opens towards compression. For a Mohr circle of
centre ``C`` and radius ``R`` the point of the parabola nearest to ``(C, 0)`` is

- the **vertex** ``(f_t, 0)`` when ``C >= f_t - a/2`` (a/2 is the parabola's radius of
  curvature at the vertex), at distance ``f_t - C``;
- otherwise one of the two mirror **tangency** points ``(s*, +-tau*)``, ``s* = C + a/2``,
  ``tau* = sqrt(a (f_t - s*))``, at distance ``sqrt((a/2)^2 + tau*^2)``.

The signed distance is ``d = dist(C, parabola) - R``: negative when the circle leaves the
domain, that is when the material fails. The crack plane is the plane whose traction is the
circle's point on the ray from ``(C, 0)`` to the nearest point: its normal lies at ``+-alpha``
from the sigma_1 direction, ``alpha = atan2(tau*, a/2) / 2`` (0 at the vertex: Rankine).

A material that never cracks has ``f_t = inf``: ``d = inf``, ``s* = f_t``, ``tau* = 0`` and
``alpha = 0``. The kernels treat every ``f_t`` that is not finite and positive so; the
wrappers in :mod:`decm_fast.fracture` accept only ``inf`` among those.
"""

import numpy as np
from numba import float64, int64, types

from ._jit import f1, f2, i1, jit, prange

_F3 = types.UniTuple(float64, 3)
_F2 = types.UniTuple(float64, 2)


# Square roots of sums of squares, not hypot: hypot's guard against overflow makes the scan
# three times slower, and no stress comes near 1e154.
@jit(_F2(float64, float64, float64))
def _mohr(sxx, syy, sxy):
    """Centre and radius of the Mohr circle of one plane stress state."""
    u = 0.5 * (sxx - syy)
    return 0.5 * (sxx + syy), np.sqrt(u * u + sxy * sxy)


@jit(_F3(float64, float64, float64, float64))
def _circle(C, R, f_t, a):
    """``(d, s*, tau*)`` of one Mohr circle against Leon's domain ``(f_t, a)``."""
    if not (f_t > 0.0 and f_t < np.inf):
        return np.inf, f_t, 0.0
    h = 0.5 * a
    if C >= f_t - h:
        # the vertex; right for C > f_t too, where the centre itself lies outside the domain
        return (f_t - C) - R, f_t, 0.0
    # rounding can leave f_t - s* a hair below 0 at the regime boundary: the vertex then
    tau2 = a * max(0.0, (f_t - C) - h)
    return np.sqrt(h * h + tau2) - R, C + h, np.sqrt(tau2)


@jit(types.Tuple((f1, f1, f1))(f1, f1, f1, f1), parallel=True)
def leon_circles(C, R, f_t, a):
    """Signed distance ``d``, and nearest point ``(s*, tau* >= 0)`` of the parabola, for each
    Mohr circle ``(C[i], R[i])`` against its own Leon's domain ``(f_t[i], a[i])``."""
    n = C.shape[0]
    d = np.empty(n)
    s_star = np.empty(n)
    tau_star = np.empty(n)
    for i in prange(n):
        d[i], s_star[i], tau_star[i] = _circle(C[i], R[i], f_t[i], a[i])
    return d, s_star, tau_star


@jit(types.void(int64, f2, f1, f1, f1, f1, f1))
def _plane(i, stress, f_t, a, d, theta1, alpha):
    """:func:`leon_planes` of stress state ``i``, into its slots."""
    sxx, syy, sxy = stress[i, 0], stress[i, 1], stress[i, 2]
    C, R = _mohr(sxx, syy, sxy)
    d[i], _, tau = _circle(C, R, f_t[i], a[i])
    theta1[i] = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    # the ray from the centre to the tangency point runs along (s* - C, tau*) = (a/2, tau*)
    alpha[i] = 0.5 * np.arctan2(tau, 0.5 * a[i]) if tau > 0.0 else 0.0


@jit(types.Tuple((f1, f1, f1))(f2, f1, f1), parallel=True)
def _leon_planes_parallel(stress, f_t, a):
    n = stress.shape[0]
    d, theta1, alpha = np.empty(n), np.empty(n), np.empty(n)
    for i in prange(n):
        _plane(i, stress, f_t, a, d, theta1, alpha)
    return d, theta1, alpha


@jit(types.Tuple((f1, f1, f1))(f2, f1, f1))
def _leon_planes_serial(stress, f_t, a):
    n = stress.shape[0]
    d, theta1, alpha = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        _plane(i, stress, f_t, a, d, theta1, alpha)
    return d, theta1, alpha


# Below this many states a parallel region's start costs more than the work: a tip's dozen
# vertices took 3 ms on two threads beside a busy core (16 x 16 crack increments), 5 us here.
SERIAL_PLANES = 4096


def leon_planes(stress, f_t, a):
    """Signed distance ``d``, sigma_1 direction ``theta1`` (rad from x, in (-pi/2, pi/2]; 0 for a
    hydrostatic state) and half-angle ``alpha`` of the two candidate crack normals
    ``theta1 +- alpha`` (0 at the vertex), for each stress state ``[sxx, syy, sxy]``; in the
    calling thread for few states (the same values: each state's are its own)."""
    kernel = _leon_planes_serial if stress.shape[0] < SERIAL_PLANES else _leon_planes_parallel
    return kernel(stress, f_t, a)


@jit(f1(f2, i1, f1, f1), parallel=True)
def scan_triangles(stress, material, f_t, a):
    """Nucleation scan: the signed distance ``d`` of every triangle's Mohr circle from its
    material's Leon's domain ``(f_t[material], a[material])``; ``inf`` where it never cracks."""
    M = stress.shape[0]
    d = np.empty(M)
    for t in prange(M):
        m = material[t]
        C, R = _mohr(stress[t, 0], stress[t, 1], stress[t, 2])
        d[t] = _circle(C, R, f_t[m], a[m])[0]
    return d


@jit(float64(float64, float64, float64, float64))
def _traction(sigma, tau, f_t, a):
    """Signed distance of one traction point ``(sigma, |tau|)`` from Leon's parabola.

    In units of ``a``, with ``u = (f_t - sigma) / a`` and ``v = |tau| / a``, the parabola is
    ``(S^2, S)`` and the nearest point's ``S`` solves ``S^3 + (1/2 - u) S - v/2 = 0``; of its
    real roots (Cardano, or the trigonometric form for three) the nearest is taken, then
    polished by one Newton step."""
    if not (f_t > 0.0 and f_t < np.inf):
        return np.inf
    u = (f_t - sigma) / a
    v = abs(tau) / a
    p = 0.5 - u
    q = -0.5 * v
    disc = 0.25 * q * q + p * p * p / 27.0
    best = np.inf
    if disc >= 0.0:
        r = np.sqrt(disc)
        roots = (np.cbrt(-0.5 * q + r) + np.cbrt(-0.5 * q - r), np.inf, np.inf)
    else:
        m = 2.0 * np.sqrt(-p / 3.0)
        c = min(1.0, max(-1.0, 3.0 * q / (p * m)))
        t = np.arccos(c) / 3.0
        roots = (m * np.cos(t), m * np.cos(t - 2.0 * np.pi / 3.0),
                 m * np.cos(t - 4.0 * np.pi / 3.0))
    for S in roots:
        if S == np.inf:
            continue
        g = S * S * S + p * S + q
        dg = 3.0 * S * S + p
        if dg != 0.0:
            S = S - g / dg
        e = (S * S - u) ** 2 + (S - v) ** 2
        if e < best:
            best = e
    dist = a * np.sqrt(best)
    return dist if v * v <= u else -dist


@jit(f1(f1, f1, f1, f1), parallel=True)
def leon_tractions(sigma, tau, f_t, a):
    """Signed distance ``d`` of each traction point ``(sigma[i], |tau[i]|)`` on a given
    plane (a bonded contour) from its Leon's domain ``(f_t[i], a[i])``: positive inside,
    negative where the plane fails; ``inf`` where it never cracks. A Mohr circle's ``d``
    is the smallest of these over the planes of its stress state."""
    n = sigma.shape[0]
    d = np.empty(n)
    for i in prange(n):
        d[i] = _traction(sigma[i], tau[i], f_t[i], a[i])
    return d
