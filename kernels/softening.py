"""Softening curves of cohesive cracks and joints (``failure.md`` section 1), per opening.

The curve is a code (:data:`LINEAR`, :data:`BILINEAR`, :data:`EXPONENTIAL`, :data:`HORDIJK`);
``f_t`` (Pa) and ``G_F`` (N/m) fix it. Every curve is zero from its end opening ``w_c`` on
(the exponential one ends where ``exp(-a w)`` falls to :data:`EXP_CUTOFF`: ``t = f_t
(exp(-a w) - e) / (1 - e)``, ``e = EXP_CUTOFF``, reaches zero there continuously, and its rate
``a = EXP_RATE f_t / G_F`` keeps the area under it G_F; it differs from Lourenco-Rots'
``f_t exp(-f_t w / G_F)`` by under 0.7% of f_t. A traction that jumped to zero at a cut-off
left the joints' Newton iterations without an equilibrium near the pairs that crossed it).
The scalar functions are also called by the joint kernel (:mod:`.joints`).
"""

import math

from numba import float64, int64, types

from ._jit import f1, jit

LINEAR, BILINEAR, EXPONENTIAL, HORDIJK = 0, 1, 2, 3
EXP_CUTOFF = 1e-3
# the exponential's rate, of f_t / G_F, that keeps G_F under the curve shifted to end at zero
EXP_RATE = 1.0 - EXP_CUTOFF * math.log(1.0 / EXP_CUTOFF) / (1.0 - EXP_CUTOFF)
HORDIJK_C1, HORDIJK_C2 = 3.0, 6.93


@jit(float64(int64, float64, float64))
def end_opening(curve, f_t, G_F):
    """``w_c``, where the traction reaches zero (the exponential curve: its cut-off)."""
    if curve == LINEAR:
        return 2.0 * G_F / f_t
    if curve == BILINEAR:
        return 3.6 * G_F / f_t
    if curve == EXPONENTIAL:
        return math.log(1.0 / EXP_CUTOFF) * G_F / (EXP_RATE * f_t)
    return 5.14 * G_F / f_t


@jit(types.UniTuple(float64, 2)(int64, float64, float64, float64))
def curve_point(curve, f_t, G_F, w):
    """The traction and its slope d t / d w at the opening ``w >= 0``."""
    wc = end_opening(curve, f_t, G_F)
    if w >= wc:
        return 0.0, 0.0
    if w < 0.0:
        w = 0.0
    if curve == LINEAR:
        return f_t * (1.0 - w / wc), -f_t / wc
    if curve == BILINEAR:  # Petersson: the kink at f_t / 3, w_1 = 0.8 G_F / f_t
        w1 = 0.8 * G_F / f_t
        if w < w1:
            s = -(2.0 / 3.0) * f_t / w1
            return f_t + s * w, s
        s = -(f_t / 3.0) / (wc - w1)
        return f_t / 3.0 + s * (w - w1), s
    if curve == EXPONENTIAL:
        a = EXP_RATE * f_t / G_F
        e = math.exp(-a * w)
        return f_t * (e - EXP_CUTOFF) / (1.0 - EXP_CUTOFF), -a * f_t * e / (1.0 - EXP_CUTOFF)
    # Hordijk (1991)
    x = w / wc
    c1, c2 = HORDIJK_C1, HORDIJK_C2
    e = math.exp(-c2 * x)
    g = (1.0 + (c1 * x) ** 3) * e - x * (1.0 + c1 ** 3) * math.exp(-c2)
    dg = (3.0 * c1 ** 3 * x * x - c2 * (1.0 + (c1 * x) ** 3)) * e - \
        (1.0 + c1 ** 3) * math.exp(-c2)
    return f_t * g, f_t * dg / wc


@jit(float64(int64, float64, float64, float64))
def curve_energy(curve, f_t, G_F, w):
    """The energy per area under the curve from 0 to ``w`` (J/m^2)."""
    wc = end_opening(curve, f_t, G_F)
    if w <= 0.0:
        return 0.0
    if w > wc:
        w = wc
    if curve == LINEAR:
        return f_t * (w - 0.5 * w * w / wc)
    if curve == BILINEAR:
        w1 = 0.8 * G_F / f_t
        a = min(w, w1)
        e = a * 0.5 * (f_t + curve_point(curve, f_t, G_F, a)[0])
        if w > w1:
            e += (w - w1) * 0.5 * (f_t / 3.0 + curve_point(curve, f_t, G_F, w)[0])
        return e
    if curve == EXPONENTIAL:
        a = EXP_RATE * f_t / G_F
        return f_t * ((1.0 - math.exp(-a * w)) / a - EXP_CUTOFF * w) / (1.0 - EXP_CUTOFF)
    # Hordijk: composite Simpson on 2000 panels, far below the 1e-6 tests need
    n = 2000
    h = w / n
    s = curve_point(curve, f_t, G_F, 0.0)[0] + curve_point(curve, f_t, G_F, w)[0]
    for i in range(1, n):
        s += (4.0 if i % 2 else 2.0) * curve_point(curve, f_t, G_F, i * h)[0]
    return s * h / 3.0


@jit(types.void(int64, float64, float64, f1, f1, f1))
def curve_points(curve, f_t, G_F, w, traction, slope):
    """:func:`curve_point` over the openings ``w`` (the tractions a settle reads: Hordijk's
    energy, a quadrature per opening, is left out)."""
    for i in range(len(w)):
        t, s = curve_point(curve, f_t, G_F, w[i])
        traction[i] = t
        slope[i] = s


@jit(types.void(int64, float64, float64, f1, f1, f1, f1))
def curve_arrays(curve, f_t, G_F, w, traction, slope, energy):
    """:func:`curve_point` and :func:`curve_energy` over the openings ``w``."""
    for i in range(len(w)):
        t, s = curve_point(curve, f_t, G_F, w[i])
        traction[i] = t
        slope[i] = s
        energy[i] = curve_energy(curve, f_t, G_F, w[i])
