"""The cohesive crack-face law per pair, for the softening settle (:mod:`.joints`): the
:class:`~.softening.Softening` curve of each :data:`~.pair_laws.FACE` pair in Camacho &
Ortiz's effective opening, secant unloading from the largest opening reached.

- the effective opening ``delta = sqrt(<w_n>^2 + beta^2 w_t^2)``, its traction
  ``T = min(k delta, t(delta))`` past the largest opening ``delta_max`` and
  ``T = t(delta_max) delta / delta_max`` below it (``k``: the penalty the settle gives a
  rigid pair once it has left its tie, so that a released face starts from zero opening);
  ``t_n = T w_n / delta``, ``t_t = beta^2 T w_t / delta``;
- closed (``w_n < 0``): the normal is a penalty contact ``t_n = k w_n``, without friction
  (Coulomb friction on closed faces is the crack analysis's contact, not this law); the
  sliding still follows the curve in ``beta |w_t|``.

The tangent is by central differences of the tractions, from the softer side where the two
one-sided differences differ (a face on its envelope, at a step's start).
"""

from __future__ import annotations

import numpy as np

from ..kernels import curve_points

# the opening step of the differences, of each curve's G_F / f_t
STEP = 1e-6


def envelope(laws, p: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """The curve's traction of each face ``p`` at ``delta`` (one kernel call per curve)."""
    out = np.zeros(len(p))
    keys = np.stack([laws.curve[p].astype(float), laws.f_t[p], laws.G_F[p]], axis=1)
    uniq, which = np.unique(keys, axis=0, return_inverse=True)
    which = which.ravel()
    for j, (curve, f_t, G_F) in enumerate(uniq):  # a few curves: a loop over sets, not pairs
        q = np.flatnonzero(which == j)
        w = np.ascontiguousarray(delta[q])
        t, s = np.empty_like(w), np.empty_like(w)
        curve_points(int(curve), float(f_t), float(G_F), w, t, s)
        out[q] = t
    return out


def face_tractions(laws, p, dmax0, k, w_n, w_t):
    """``(t_n, t_t, delta_max)`` of the faces ``p`` at the jumps (module docstring)."""
    beta = laws.beta[p]
    delta = np.sqrt(np.maximum(w_n, 0.0) ** 2 + (beta * w_t) ** 2)
    dmax = np.maximum(dmax0, delta)
    with np.errstate(invalid="ignore", divide="ignore"):
        secant = np.where(dmax > 0, envelope(laws, p, dmax) / dmax, np.inf)
    T = np.minimum(k, secant) * delta
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(delta > 0, T / np.where(delta > 0, delta, 1.0), k)
    t_n = np.where(w_n < 0, k * w_n, ratio * w_n)
    return t_n, beta * beta * ratio * w_t, dmax


def face_law(laws, start: dict, kn: np.ndarray, p: np.ndarray, w_n, w_t):
    """The columns the settle reads, ``(n, 6)``: ``t_n``, ``t_t``, ``delta_max`` after the
    jumps, the rest of the history unchanged; and the tangents ``(n, 4)``."""
    k, dmax0 = kn[p], start["delta_max"][p]
    out = np.zeros((len(p), 6))
    t_n, t_t, dmax = face_tractions(laws, p, dmax0, k, w_n, w_t)
    out[:, 0], out[:, 1], out[:, 2] = t_n, t_t, dmax
    out[:, 3] = start["kappa_2"][p]
    out[:, 4], out[:, 5] = start["wp_n"][p], start["wp_t"][p]
    tangent = np.zeros((len(p), 4))
    h = STEP * laws.G_F[p] / laws.f_t[p]
    base = np.stack([t_n, t_t])
    for col, (dn, dt) in enumerate(((h, 0.0), (0.0, h))):
        fw = np.stack(face_tractions(laws, p, dmax0, k, w_n + dn, w_t + dt)[:2])
        bw = np.stack(face_tractions(laws, p, dmax0, k, w_n - dn, w_t - dt)[:2])
        f, b = (fw - base) / h, (base - bw) / h
        kink = (np.abs(f - b) > 1e-4 * k).any(axis=0)
        # the softer one-sided difference on a kink (its own diagonal entry), else central
        soft = np.abs(f[col]) <= np.abs(b[col])
        one = np.where(soft, f, b)
        d = np.where(kink, one, 0.5 * (f + b))
        tangent[:, col], tangent[:, 2 + col] = d[0], d[1]
    return out, tangent


def face_excess(laws, sigma: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """A tied face's effective traction past its strength, relative to it."""
    return (np.sqrt(np.maximum(sigma, 0.0) ** 2 + (tau / laws.beta) ** 2) - laws.f_t) / \
        laws.f_t
