"""The Lourenco-Rots interface law per pair: the return mapping of its tension cut-off and
Coulomb surfaces, and its tangent (exact for a stiff pair with one surface active, by
differences of the return mapping otherwise).

Tractions: ``sigma`` normal (tension positive), ``tau`` tangential; jumps ``w_n``, ``w_t``;
elastic ``sigma = kn (w_n - wp_n)``, ``tau = ks (w_t - wp_t)``. Surfaces:

- ``f1 = sigma - t(kappa_1)``, ``t`` the softening curve of ``f_t``, ``G_F``
  (:mod:`.softening`; Lourenco-Rots: exponential), associated flow ``d wp_n = d lam_1``;
- ``f2 = |tau| + sigma tan(phi) - c``, ``c = c0 exp(-c0 kappa_2 / G_F_II)``,
  ``tan(phi) = mu0 + (mu_r - mu0)(c0 - c) / c0``; no dilatancy:
  ``d wp_t = d lam_2 sign(tau)``;
- the coupling (Lourenco 1996, as OOFEM's ``masonry02``): with ``h = G_F c0 / (G_F_II
  f_t)``, tension alone advances ``kappa_1`` by ``d lam_1`` and ``kappa_2`` by
  ``d lam_1 / h``; shear alone ``kappa_2`` by ``d lam_2`` and ``kappa_1`` by ``h d lam_2``;
  both at once ``kappa_1`` by ``sqrt(d lam_1^2 + (h d lam_2)^2)`` and ``kappa_2`` by
  ``sqrt((d lam_1 / h)^2 + d lam_2^2)``.

No compressive cap. A pair without shear surface (``c0`` infinite) has only ``f1``.
"""

import math

from numba import float64, int64, types

from ._jit import f1, f2, i1, jit
from .softening import curve_point

ITER = 60  # local Newton-bisection iterations of one return mapping


@jit(types.UniTuple(float64, 2)(float64, float64, float64, float64, float64))
def cohesion(c0, G_F_II, mu0, mu_r, k2):
    """The cohesion and the friction coefficient at the shear softening ``k2``."""
    if not math.isfinite(G_F_II):
        return c0, mu0
    c = c0 * math.exp(-c0 * k2 / G_F_II)
    return c, mu0 + (mu_r - mu0) * (c0 - c) / c0


@jit(types.UniTuple(float64, 2)(int64, float64, float64, float64, float64, float64,
                                float64, float64, float64, float64, float64, float64,
                                float64))
def surfaces(curve, f_t, G_F, c0, G_F_II, mu0, mu_r, sig, tau, k1, k2, d1, d2):
    """``(f1, f2)`` at the tractions ``sig``, ``tau`` and softening ``k1 + d1``,
    ``k2 + d2``; f2 is -inf without shear surface. ``tau`` is signed along the trial
    shear (its magnitude while it keeps the trial's sense): taking ``abs`` here gave the
    corner's Newton a mirror root, the shear turned against the slip."""
    ft = curve_point(curve, f_t, G_F, k1 + d1)[0]
    a = sig - ft
    if not math.isfinite(c0):
        return a, -math.inf
    c, mu = cohesion(c0, G_F_II, mu0, mu_r, k2 + d2)
    return a, tau + sig * mu - c


@jit(types.UniTuple(float64, 2)(float64, float64, float64, int64))
def increments(h, l1, l2, mode):
    """The softening increments ``(d kappa_1, d kappa_2)`` of the multipliers (module
    docstring); ``mode``: 1 tension, 2 shear, 3 both."""
    if mode == 1:
        return l1, l1 / h
    if mode == 2:
        return h * l2, l2
    return math.sqrt(l1 * l1 + (h * l2) ** 2), math.sqrt((l1 / h) ** 2 + l2 * l2)


@jit(types.UniTuple(float64, 6)(int64, float64, float64, float64, float64, float64,
                                float64, float64, float64, float64, float64, float64,
                                float64, float64, float64))
def return_map(curve, f_t, G_F, c0, G_F_II, mu0, mu_r, kn, ks, k1, k2, wpn, wpt, wn, wt):
    """The tractions and the history after the jumps ``(wn, wt)`` from the history
    ``(k1, k2, wpn, wpt)``: ``(sigma, tau, k1, k2, wp_n, wp_t)``."""
    sig0 = kn * (wn - wpn)
    tau0 = ks * (wt - wpt)
    s = 1.0 if tau0 >= 0.0 else -1.0
    h = G_F * c0 / (G_F_II * f_t) if math.isfinite(c0) and math.isfinite(G_F_II) else 1.0
    g1, g2 = surfaces(curve, f_t, G_F, c0, G_F_II, mu0, mu_r, sig0, abs(tau0), k1, k2, 0.0,
                      0.0)
    tol = 1e-15 * (f_t + (c0 if math.isfinite(c0) else 0.0))
    if g1 <= tol and g2 <= tol:
        return sig0, tau0, k1, k2, wpn, wpt
    # one surface at a time, each a bracketed root of a decreasing function of its
    # multiplier: Newton steps kept inside the bracket, bisection where they leave it
    for mode in (1, 2):
        if (g1 if mode == 1 else g2) <= tol:
            continue
        lo = 0.0
        hi = sig0 / kn if mode == 1 else abs(tau0) / ks
        if hi <= 0.0:
            continue
        d1, d2 = increments(h, hi if mode == 1 else 0.0, hi if mode == 2 else 0.0, mode)
        a, b = surfaces(curve, f_t, G_F, c0, G_F_II, mu0, mu_r,
                        sig0 - (kn * hi if mode == 1 else 0.0),
                        abs(tau0) - (ks * hi if mode == 2 else 0.0), k1, k2, d1, d2)
        if (a if mode == 1 else b) > tol:
            continue  # no root on this surface alone (shear in tension past the apex)
        x = 0.0
        for _ in range(ITER):
            x = 0.5 * (lo + hi)
            d1, d2 = increments(h, x if mode == 1 else 0.0, x if mode == 2 else 0.0, mode)
            a, b = surfaces(curve, f_t, G_F, c0, G_F_II, mu0, mu_r,
                            sig0 - (kn * x if mode == 1 else 0.0),
                            abs(tau0) - (ks * x if mode == 2 else 0.0), k1, k2, d1, d2)
            g = a if mode == 1 else b
            if g > 0.0:
                lo = x
            else:
                hi = x
            if abs(g) <= tol:
                break
        if (b if mode == 1 else a) <= tol:  # the other surface holds: one is active
            return (sig0 - (kn * x if mode == 1 else 0.0),
                    tau0 - (s * ks * x if mode == 2 else 0.0), k1 + d1, k2 + d2,
                    wpn + (x if mode == 1 else 0.0), wpt + (s * x if mode == 2 else 0.0))
    # the corner: both surfaces active, a 2 x 2 Newton with a difference Jacobian, from
    # the tension-only and shear-only estimates
    l1 = max(g1, 0.0) / kn
    l2 = max(g2, 0.0) / ks
    for _ in range(ITER):
        d1, d2 = increments(h, l1, l2, 3)
        a, b = surfaces(curve, f_t, G_F, c0, G_F_II, mu0, mu_r, sig0 - kn * l1,
                        abs(tau0) - ks * l2, k1, k2, d1, d2)
        if abs(a) <= tol and abs(b) <= tol:
            break
        e1 = 1e-9 * (abs(l1) + f_t / kn)
        e2 = 1e-9 * (abs(l2) + f_t / ks)
        d1, d2 = increments(h, l1 + e1, l2, 3)
        a1, b1 = surfaces(curve, f_t, G_F, c0, G_F_II, mu0, mu_r, sig0 - kn * (l1 + e1),
                          abs(tau0) - ks * l2, k1, k2, d1, d2)
        d1, d2 = increments(h, l1, l2 + e2, 3)
        a2, b2 = surfaces(curve, f_t, G_F, c0, G_F_II, mu0, mu_r, sig0 - kn * l1,
                          abs(tau0) - ks * (l2 + e2), k1, k2, d1, d2)
        j11, j12, j21, j22 = (a1 - a) / e1, (a2 - a) / e2, (b1 - b) / e1, (b2 - b) / e2
        det = j11 * j22 - j12 * j21
        if det == 0.0:
            break
        n1 = l1 - (j22 * a - j12 * b) / det
        n2 = l2 - (-j21 * a + j11 * b) / det
        # a multiplier that would turn negative goes halfway to zero instead
        l1 = n1 if n1 >= 0.0 else 0.5 * l1
        l2 = n2 if n2 >= 0.0 else 0.5 * l2
        # the shear cannot turn against the slip: at most the whole trial shear goes
        l2 = min(l2, abs(tau0) / ks)
    d1, d2 = increments(h, l1, l2, 3)
    return sig0 - kn * l1, tau0 - s * ks * l2, k1 + d1, k2 + d2, wpn + l1, wpt + s * l2


@jit(int64(types.UniTuple(float64, 6), float64, float64))
def branch(r, wpn, wpt):
    """Which surfaces a return mapping ``r`` flowed on from the plastic jumps ``wpn``,
    ``wpt``: 0 none (elastic), 1 the cut-off, 2 Coulomb, 3 both."""
    return (1 if r[4] > wpn else 0) + (2 if r[5] != wpt else 0)


@jit(types.UniTuple(float64, 2)(float64, float64, float64, float64, float64, float64,
                                float64, float64, int64))
def difference(sa, ta, sb, tb, sr, tr, h, k, along):
    """(d sigma, d tau) per unit jump from the return mapping at +h (``sa, ta``), -h
    (``sb, tb``) and 0 (``sr, tr``): central, or where the one-sided ones differ by more
    than 1e-4 of the stiffness ``k`` (a surface), the one whose component ``along`` (0:
    sigma, 1: tau) is the softer."""
    f0, f1_, b0, b1 = (sa - sr) / h, (ta - tr) / h, (sr - sb) / h, (tr - tb) / h
    if abs(f0 - b0) > 1e-4 * k or abs(f1_ - b1) > 1e-4 * k:
        fwd = abs(f0) <= abs(b0) if along == 0 else abs(f1_) <= abs(b1)
        return (f0, f1_) if fwd else (b0, b1)
    return 0.5 * (f0 + b0), 0.5 * (f1_ + b1)


@jit(types.UniTuple(float64, 4)(int64, float64, float64, float64, float64, float64,
                                float64, float64, float64, float64, float64, float64,
                                float64, float64, float64, float64))
def single_tangent(curve, f_t, G_F, c0, G_F_II, mu0, mu_r, kn, ks, k1, k2, sig, tau, dn,
                   dt, mode):
    """The consistent tangent ``(d sigma/d wn, d sigma/d wt, d tau/d wn, d tau/d wt)`` of
    an elastic state (``mode`` 0) or one surface active (1: tension, 2: shear) after the
    return mapping reached ``sig``, ``tau`` with the softening ``k1 + dn``, ``k2 + dt``
    (the history after it). Tension: ``sigma = t(kappa_1)``, so ``d sigma = kn t' / (kn +
    t') d wn``; shear: ``|tau| = c - sigma mu`` with ``F' = c' - sigma mu'`` per unit
    multiplier, ``d lam = (s ks d wt + mu kn d wn) / (ks + F')``."""
    if mode == 0:
        return kn, 0.0, 0.0, ks
    h = G_F * c0 / (G_F_II * f_t) if math.isfinite(c0) and math.isfinite(G_F_II) else 1.0
    if mode == 1:
        slope = curve_point(curve, f_t, G_F, k1 + dn)[1]
        return kn * slope / (kn + slope), 0.0, 0.0, ks
    s = 1.0 if tau >= 0.0 else -1.0
    c, mu = cohesion(c0, G_F_II, mu0, mu_r, k2 + dt)
    dc = -c0 / G_F_II * c if math.isfinite(G_F_II) else 0.0  # d c / d kappa_2
    dmu = -(mu_r - mu0) * dc / c0
    # the multiplier also moves kappa_1 by h, which f1 (inactive) does not see here
    Fp = dc - sig * dmu
    den = ks + Fp
    return kn, 0.0, -s * ks * mu * kn / den, ks * Fp / den


@jit(types.void(i1, f1, f1, f1, f1, f1, f1, f1, f1, f1, f1, f1, f1, f1, f1, f2, f2))
def joint_tractions(curve, f_t, G_F, c0, G_F_II, mu0, mu_r, kn, ks, k1, k2, wpn, wpt, wn, wt,
                    out, tangent):
    """Per pair: ``out[p] = (sigma, tau, k1, k2, wp_n, wp_t)`` after the jumps
    (:func:`return_map`) and ``tangent[p] = (d sigma/d wn, d sigma/d wt, d tau/d wn,
    d tau/d wt)``: for a stiff (penalty) pair the consistent one of an elastic state or
    one active surface (:func:`single_tangent`; a trial exactly on a surface is taken as
    loading it); at the corner, and for a compliant joint, central differences of the
    return mapping (one-sided on a surface; a compliant joint within a difference step of
    a surface, the consistent one of the branch it is on)."""
    for p in range(len(wn)):
        c, ft, gf, cc, g2, m0, mr = curve[p], f_t[p], G_F[p], c0[p], G_F_II[p], mu0[p], mu_r[p]
        n, t, a1, a2, pn, pt = kn[p], ks[p], k1[p], k2[p], wpn[p], wpt[p]
        r = return_map(c, ft, gf, cc, g2, m0, mr, n, t, a1, a2, pn, pt, wn[p], wt[p])
        for j in range(6):
            out[p, j] = r[j]
        # steps of 1e-6 of the softening curves' own openings
        hn = 1e-6 * gf / ft
        ht = 1e-6 * (g2 / cc if math.isfinite(g2) and math.isfinite(cc) else gf / ft)
        # a stiff (penalty) pair's elastic range is far below those steps, and a difference
        # across it averages elastic and plastic: there the consistent tangent, by which
        # surfaces the return mapping used (the plastic jumps it added; on a surface within
        # 1e-9 of the strength, elastic still, the loading one). A compliant joint keeps
        # the differences (its elastic range is a thousand steps and more) but near a
        # surface
        coarse = hn > 1e-3 * ft / n or (math.isfinite(cc) and ht > 1e-3 * cc / t)
        l1, l2 = r[4] - pn, abs(r[5] - pt)
        g1, g2s = surfaces(c, ft, gf, cc, g2, m0, mr, r[0], abs(r[1]), r[2], r[3], 0.0, 0.0)
        near = 1e-9 * (ft + (cc if math.isfinite(cc) else 0.0))
        on1 = l1 > 0.0 or g1 >= -near
        on2 = l2 > 0.0 or g2s >= -near
        corner = on1 and on2
        across = False
        if corner or not coarse:
            # the corner, or a compliant joint: one-sided differences each way; where they
            # differ, the jump sits on a surface (a converged plastic state, at the next
            # step's start, or a released rigid pair) and a central difference would
            # average loading and unloading: the loading side's (the softer) is taken there
            a = return_map(c, ft, gf, cc, g2, m0, mr, n, t, a1, a2, pn, pt, wn[p] + hn, wt[p])
            b = return_map(c, ft, gf, cc, g2, m0, mr, n, t, a1, a2, pn, pt, wn[p] - hn, wt[p])
            tangent[p, 0], tangent[p, 2] = difference(a[0], a[1], b[0], b[1], r[0], r[1], hn,
                                                      n, 0)
            now = branch(r, pn, pt)
            across = branch(a, pn, pt) != now or branch(b, pn, pt) != now
            a = return_map(c, ft, gf, cc, g2, m0, mr, n, t, a1, a2, pn, pt, wn[p], wt[p] + ht)
            b = return_map(c, ft, gf, cc, g2, m0, mr, n, t, a1, a2, pn, pt, wn[p], wt[p] - ht)
            tangent[p, 1], tangent[p, 3] = difference(a[0], a[1], b[0], b[1], r[0], r[1], ht,
                                                      t, 1)
            across = across or branch(a, pn, pt) != now or branch(b, pn, pt) != now
        if not corner and (coarse or across):
            # a stiff pair; or a compliant one within a difference step of a surface, whose
            # steps straddle it so that even the one-sided difference mixes both branches
            # (J6D: a joint elastic just inside its softened cut-off got a tangent between
            # kn and the softening one, and Newton converged at a rate of 0.9995): the
            # consistent tangent of the branch the jump is on
            mode = 1 if on1 else (2 if on2 else 0)
            d = single_tangent(c, ft, gf, cc, g2, m0, mr, n, t, a1, a2, r[0], r[1],
                               r[2] - a1, r[3] - a2, mode)
            for j in range(4):
                tangent[p, j] = d[j]
