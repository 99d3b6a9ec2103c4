"""The cohesive crack-face law per pair, for the softening settle (:mod:`.joints`): the
:class:`~.softening.Softening` curve of each :data:`~.pair_laws.FACE` pair in Camacho &
Ortiz's effective opening, secant unloading from the largest opening reached.

- the effective opening ``delta = sqrt(<w_n>^2 + (beta / rho)^2 w_t^2)``, its traction
  ``T = min(k delta, t(delta))`` past the largest opening ``delta_max`` and
  ``T = t(delta_max) delta / delta_max`` below it (``k``: the penalty the settle gives a
  rigid pair once it has left its tie, so that a released face starts from zero opening);
  ``t_n = T w_n / delta``, ``t_t = (beta^2 / rho) T w_t / delta`` (``rho = G_F_II /
  G_F``, 1 unless the faces have a mode II energy of their own: :mod:`.softening`);
- closed (``w_n < 0``): the normal is a penalty contact ``t_n = k w_n``; the sliding
  still follows the curve in ``(beta / rho) |w_t|`` (its shear ``beta`` times the curve's
  traction, the work of a whole slide G_F_II), and Coulomb friction (the pair's
  ``friction``) adds ``k (w_t - wp_t)`` bounded by ``mu |t_n|``, ``wp_t`` the slip where
  the face last stuck (the history's ``wp_t``: an open face slides freely, so it closes
  sticking where it is).

The tangent is the law's own (:func:`face_law`). A face on its envelope at a step's start
takes the envelope's (loading) slope. A :data:`~.pair_laws.CONTACT` pair takes the law of a
face cut through (past any opening: no cohesive traction), its penalty contact and
friction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels import curve_points
from ..scene.fracture import SHEAR_WEIGHT_SPAN
from .pair_laws import CONTACT, FACE


def envelope(laws, p: np.ndarray, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The curve's traction and slope of each face ``p`` at ``delta`` (one kernel call per
    curve)."""
    out, slope = np.zeros(len(p)), np.zeros(len(p))
    keys = np.stack([laws.curve[p].astype(float), laws.f_t[p], laws.G_F[p]], axis=1)
    uniq, which = np.unique(keys, axis=0, return_inverse=True)
    which = which.ravel()
    for j, (curve, f_t, G_F) in enumerate(uniq):  # a few curves: a loop over sets, not pairs
        q = np.flatnonzero(which == j)
        w = np.ascontiguousarray(delta[q])
        t, s = np.empty_like(w), np.empty_like(w)
        curve_points(int(curve), float(f_t), float(G_F), w, t, s)
        out[q], slope[q] = t, s
    return out, slope


@dataclass(frozen=True)
class FaceBranch:
    """Where each face is on its law at some jumps: the effective opening ``delta``, the
    ratio ``g = T / delta`` and its derivative in delta ``dg`` (zero off the envelope:
    on the rising penalty branch, unloading on the secant), whether it is closed."""

    delta: np.ndarray
    g: np.ndarray
    dg: np.ndarray
    closed: np.ndarray


def weights(laws, p) -> tuple[np.ndarray, np.ndarray]:
    """The faces' ``p`` weights of the sliding, in the effective opening (``beta / rho``)
    and in the shear traction (``beta^2 / rho``), ``rho = G_F_II / G_F`` (1 for a contact
    pair, whose curve is none; :mod:`.softening`)."""
    G, G2 = laws.G_F[p], laws.G_F_II[p]
    ok = np.isfinite(G) & np.isfinite(G2) & (G > 0)
    rho = np.where(ok, G2 / np.where(ok, G, 1.0), 1.0)
    beta = laws.beta[p]
    return beta / rho, beta * beta / rho


def branch(laws, p, dmax0, k, w_n, w_t, extend=False) -> FaceBranch:
    """The faces ``p`` on their law at the jumps (module docstring); ``extend`` (one bool,
    or one per face): none of those is closed, the open branch goes on into overlap
    (:mod:`.face_contact`)."""
    a, _ = weights(laws, p)
    delta = np.sqrt(np.maximum(w_n, 0.0) ** 2 + (a * w_t) ** 2)
    loading = delta >= dmax0
    at = np.where(loading, delta, dmax0)  # where the secant is taken
    finite = np.isfinite(at)
    t, slope = envelope(laws, p, np.where(finite, at, 0.0))
    t = np.where(finite, t, 0.0)  # past any w_c (a notch): nothing
    with np.errstate(invalid="ignore", divide="ignore"):
        secant = np.where(at > 0, t / np.where(at > 0, at, 1.0), np.inf)
        on = loading & (secant < k) & (delta > 0)  # on the softening envelope
        dg = np.where(on, (slope * delta - t) / np.where(on, delta, 1.0) ** 2, 0.0)
    # a contact pair touching (no jump: at rest, as the contact settles start it) is closed;
    # a brittle one just released is not (it broke in tension or slides: closed, Newton's
    # first step would pull its penalty and fall back to the shortest damped step)
    closed = (w_n < 0) | ((w_n == 0) & (laws.kind[p] == CONTACT) & ~laws.brittle[p])
    closed = closed & ~np.asarray(extend)
    return FaceBranch(delta, np.minimum(k, secant), dg, closed)


def face_tractions(laws, p, dmax0, k, w_n, w_t, wp0, extend=False):
    """``(t_n, t_t, delta_max, wp_t)`` of the faces ``p`` at the jumps, from the largest
    openings ``dmax0`` and the slips ``wp0`` where they stuck (module docstring;
    ``extend``: :func:`branch`)."""
    _, c = weights(laws, p)
    b = branch(laws, p, dmax0, k, w_n, w_t, extend)
    t_n = np.where(b.closed, k * w_n, b.g * w_n)
    limit = laws.friction[p] * k * np.maximum(-w_n, 0.0)  # mu |t_n|
    friction = np.where(b.closed, np.clip(k * (w_t - wp0), -limit, limit), 0.0)
    wp = np.where(b.closed, w_t - friction / k, w_t)
    return t_n, c * b.g * w_t + friction, np.maximum(dmax0, b.delta), wp


def face_law(laws, start: dict, kn: np.ndarray, p: np.ndarray, w_n, w_t, extend=False):
    """The columns the settle reads, ``(n, 6)``: ``t_n``, ``t_t``, ``delta_max`` and
    ``wp_t`` after the jumps (columns 0, 1, 2, 5), the rest of the history unchanged; and
    the consistent tangents ``(n, 4)``: ``d(t_n, t_t) / d(w_n, w_t)`` row by row.

    The tangent is exact (a difference quotient is not: near a face's yield the secant
    ``T / delta`` is as stiff as the penalty, and a step that a tenth of delta long puts
    errors of that order into the softening slope, which turned the pair system
    indefinite). With ``t = g(delta) (w_n, (beta^2 / rho) w_t)``: ``dt_i / dw_j = g I_ij +
    g'(delta) c_i d(delta) / dw_j``; closed, the penalty normal and the friction's
    stick (``k``) or slip (``-mu k`` on w_n, signed) terms. ``extend``: the faces on their
    open branch (:func:`branch`), for the exact contact of :mod:`.face_contact`."""
    k, wp0 = kn[p], start["wp_t"][p]
    # a contact pair is a face cut through (past any opening): contact and friction only
    dmax0 = np.where(laws.kind[p] == CONTACT, np.inf, start["delta_max"][p])
    out = np.zeros((len(p), 6))
    t_n, t_t, dmax, wp = face_tractions(laws, p, dmax0, k, w_n, w_t, wp0, extend)
    out[:, 0], out[:, 1], out[:, 2] = t_n, t_t, dmax
    out[:, 3] = start["kappa_2"][p]
    out[:, 4], out[:, 5] = start["wp_n"][p], wp
    a, c = weights(laws, p)
    br = branch(laws, p, dmax0, k, w_n, w_t, extend)
    open_n = np.where(br.closed, 0.0, w_n)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(br.delta > 0, 1.0 / np.where(br.delta > 0, br.delta, 1.0), 0.0)
    # d(delta) / d(w_n, w_t): an overlap (extend) does not count in delta
    dd_n, dd_t = np.maximum(open_n, 0.0) * inv, a * a * w_t * inv
    tangent = np.zeros((len(p), 4))
    tangent[:, 0] = np.where(br.closed, k, br.g + open_n * br.dg * dd_n)
    tangent[:, 1] = open_n * br.dg * dd_t
    tangent[:, 2] = c * w_t * br.dg * dd_n
    tangent[:, 3] = c * br.g + c * w_t * br.dg * dd_t
    trial = k * (w_t - wp0)
    limit = laws.friction[p] * k * np.maximum(-w_n, 0.0)
    stick = br.closed & (np.abs(trial) <= limit)
    slip = br.closed & ~stick
    tangent[:, 3] += np.where(stick, k, 0.0)
    tangent[:, 2] += np.where(slip, -laws.friction[p] * k * np.sign(trial), 0.0)
    return out, tangent


def effective_traction(t_n, t_t, beta, friction) -> np.ndarray:
    """A tied (intact) face's effective traction, what its strength ``f_t`` bounds:
    ``sqrt(<t_n>^2 + (s / beta)^2)`` with ``s`` its shear less the Coulomb friction
    ``mu <-t_n>`` that a closed face adds to the curve's ``beta T`` once it has yielded. In
    compression the face then yields in shear at ``beta f_t + mu |t_n|``, where the law
    here (:func:`face_law`) takes over with that same traction; the faces' own settle
    (:mod:`decm_fast.fracture.cohesive_faces`) keeps Coulomb's ``mu |t_n|`` alone for a
    closed face, so there the face drops ``beta f_t`` as it yields. Without the friction
    term an intact face in compression never yielded at all (a concrete prism's shear
    cracks carried 17 times their compression)."""
    s = np.maximum(np.abs(t_t) - friction * np.maximum(-t_n, 0.0), 0.0)
    beta = np.asarray(beta, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        shear = np.where(beta > 0, s / np.where(beta > 0, beta, 1.0), 0.0)
    return np.sqrt(np.maximum(t_n, 0.0) ** 2 + shear ** 2)


def face_excess(laws, sigma: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """A tied face's traction past its strength, relative to ``f_t``: its effective
    traction (:func:`effective_traction`) past ``f_t``; with a finite ``leon_a``, Leon's
    ``sigma + tau^2 / a`` past ``f_t`` (the parabola ``tau^2 = a (f_t - sigma)``, the
    criterion that started the crack)."""
    effective = (effective_traction(sigma, tau, laws.beta, laws.friction) - laws.f_t) / laws.f_t
    with np.errstate(invalid="ignore", divide="ignore"):
        leon = (sigma + tau * tau / laws.leon_a - laws.f_t) / laws.f_t
    return np.where(np.isfinite(laws.leon_a), leon, effective)


def yield_weights(laws, lam_n: np.ndarray, released: np.ndarray) -> None:
    """The faces ``released`` (a mask) that yield on Leon's parabola (finite ``leon_a``)
    take the shear weight that puts their law's strength on the parabola at their normal
    traction ``t_n``: ``beta = s / sqrt(f_t^2 - <t_n>^2)``, ``s = sqrt(a (f_t - t_n)) - mu
    <-t_n>`` Leon's shear strength less Coulomb's friction (:func:`effective_traction` at
    Leon's shear is then ``f_t``: a face yielding on the parabola goes on along its law
    with no drop; one a coarse step took past it drops to the parabola), within the shear
    weight's span 0 to 10; at the parabola's vertex (pure tension) their own. ``lam_n``:
    the ties' normal forces (compression positive)."""
    p = np.flatnonzero(released & (laws.kind == FACE) & np.isfinite(laws.leon_a))
    if not len(p):
        return
    t_n = -lam_n[p] / laws.area[p]
    leon = np.sqrt(laws.leon_a[p] * np.maximum(laws.f_t[p] - t_n, 0.0))
    s = np.maximum(leon - laws.friction[p] * np.maximum(-t_n, 0.0), 0.0)
    room = laws.f_t[p] ** 2 - np.maximum(t_n, 0.0) ** 2
    ok = room > 1e-6 * laws.f_t[p] ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        beta = np.clip(s / np.sqrt(np.where(ok, room, 1.0)), *SHEAR_WEIGHT_SPAN)
    laws.beta[p] = np.where(ok, beta, laws.beta[p])
