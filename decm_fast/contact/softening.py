"""Softening curves of cohesive crack faces and joints (Hillerborg's fictitious crack), the
mixed-mode effective opening of Camacho & Ortiz (1996), and secant unloading.

A :class:`Softening` is one curve ``t(w)``: the normal traction falls from ``f_t`` at
``w = 0`` to zero at ``w_c``, the area under it ``G_F``. The curves (``failure.md`` §1):

- ``linear``: ``t = f_t (1 - w / w_c)``, ``w_c = 2 G_F / f_t``;
- ``bilinear`` (Petersson 1981): the kink at ``f_t / 3``, ``w_1 = 0.8 G_F / f_t``,
  ``w_c = 3.6 G_F / f_t``;
- ``exponential``: ``t = f_t (exp(-a w) - e) / (1 - e)`` with ``e = 1e-3`` and
  ``a = 0.99309 f_t / G_F``: Lourenco-Rots' ``f_t exp(-f_t w / G_F)`` shifted to reach zero
  continuously at ``w_c = ln(1000) / a = 6.96 G_F / f_t``, its rate keeping the area ``G_F``
  (it differs from the unshifted curve by under 0.7% of ``f_t``; a curve that jumped to
  zero at a cut-off stalled the joints' Newton iterations where pairs crossed it);
- ``hordijk`` (Hordijk 1991, after Cornelissen, Hordijk & Reinhardt 1986):
  ``t / f_t = (1 + (c1 x)^3) exp(-c2 x) - x (1 + c1^3) exp(-c2)``, ``x = w / w_c``,
  ``c1 = 3``, ``c2 = 6.93``, ``w_c = 5.14 G_F / f_t`` (its area is 1.0008 ``G_F``: the
  published constants are rounded).

Mixed mode: the effective opening ``delta = sqrt(<w_n>^2 + beta^2 w_t^2)`` (``<w_n>`` the
opening, zero when closed) follows the same curve; the tractions are ``t_n = T w_n / delta``
and ``t_t = beta^2 T w_t / delta`` with ``T`` the effective traction. The damage variable is
the largest effective opening reached, ``delta_max``: below it the faces unload and reload
along the secant to the origin, ``T = t(delta_max) delta / delta_max``; past it they follow
the curve. Faces in compression are contact pairs (the caller's ties), not this law.

A mode II energy of its own (``[fracture] G_F_II``, :class:`FaceCohesion`): with ``rho =
G_F_II / G_F`` the sliding counts ``beta / rho`` in the opening, ``delta = sqrt(<w_n>^2 +
(beta / rho)^2 w_t^2)``, and ``t_t = (beta^2 / rho) T w_t / delta``: in pure sliding the
shear strength stays ``beta f_t`` and the work of the shear traction is ``rho G_F =
G_F_II``. The law has no potential then (no single function's gradient gives both energies),
and a face that softens at the mode mix ``psi`` (``tan psi = (beta / rho) w_t / <w_n>``)
dissipates ``cos^2 psi + rho sin^2 psi`` times what it would in mode I (:meth:`FaceCohesion.
mode_factor`).

The curves are evaluated by the kernels of ``kernels/softening.py``, which the joint law's
kernel calls per pair.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.softening import (
    BILINEAR,
    EXPONENTIAL,
    HORDIJK,
    LINEAR,
    curve_arrays,
    curve_points,
    end_opening,
)

CURVES = {"linear": LINEAR, "bilinear": BILINEAR, "exponential": EXPONENTIAL,
          "hordijk": HORDIJK}
CURVE_NAMES = {v: k for k, v in CURVES.items()}

__all__ = ["CURVES", "CURVE_NAMES", "FaceCohesion", "MixedTractions", "Softening",
           "effective_opening"]


def effective_opening(w_n, w_t, beta: float) -> np.ndarray:
    """Camacho & Ortiz's ``delta = sqrt(<w_n>^2 + beta^2 w_t^2)`` (m): a closed pair's
    normal jump (``w_n < 0``) does not count."""
    wn = np.maximum(np.asarray(w_n, dtype=float), 0.0)
    wt = np.asarray(w_t, dtype=float)
    return np.sqrt(wn * wn + beta * beta * wt * wt)


@dataclass(frozen=True)
class MixedTractions:
    """The tractions of :meth:`Softening.mixed` (Pa): normal (tension positive), tangential
    (in the sense of the slip), and the damage variable after them (m)."""

    t_n: np.ndarray
    t_t: np.ndarray
    delta_max: np.ndarray


@dataclass(frozen=True)
class Softening:
    """One softening curve (module docstring): ``curve`` by name, strength ``f_t`` (Pa) and
    fracture energy ``G_F`` (N/m), both positive."""

    curve: str
    f_t: float
    G_F: float

    def __post_init__(self):
        if self.curve not in CURVES:
            raise ValueError(f"curve {self.curve!r}: one of {', '.join(CURVES)}")
        if not (self.f_t > 0 and self.G_F > 0 and np.isfinite(self.f_t)
                and np.isfinite(self.G_F)):
            raise ValueError(f"f_t = {self.f_t!r} and G_F = {self.G_F!r} must be positive")

    @property
    def code(self) -> int:
        """The curve's code in the kernels."""
        return CURVES[self.curve]

    @property
    def w_c(self) -> float:
        """The opening where the traction reaches zero (m)."""
        return float(end_opening(self.code, float(self.f_t), float(self.G_F)))

    def _arrays(self, w, energy: bool):
        w = np.ascontiguousarray(np.atleast_1d(np.asarray(w, dtype=float)).ravel())
        t, s = np.empty_like(w), np.empty_like(w)
        if not energy:
            curve_points(self.code, float(self.f_t), float(self.G_F), w, t, s)
            return t, s
        e = np.empty_like(w)
        curve_arrays(self.code, float(self.f_t), float(self.G_F), w, t, s, e)
        return t, s, e

    def _shaped(self, w, k: int) -> np.ndarray:
        return self._arrays(w, k == 2)[k].reshape(np.shape(w))

    def traction(self, w) -> np.ndarray:
        """The envelope's traction at the openings ``w`` (Pa; ``w < 0`` reads as 0)."""
        return self._shaped(w, 0)

    def slope(self, w) -> np.ndarray:
        """The envelope's slope ``dt/dw`` at ``w`` (Pa/m; zero past ``w_c``)."""
        return self._shaped(w, 1)

    def energy(self, w) -> np.ndarray:
        """The energy dissipated per area opening along the envelope to ``w`` (J/m^2):
        ``G_F`` from ``w_c`` on."""
        return self._shaped(w, 2)

    def secant(self, delta, delta_max) -> tuple[np.ndarray, np.ndarray]:
        """The effective traction at ``delta`` after the largest opening ``delta_max``, and
        the damage variable after it: on the envelope past ``delta_max``, on the secant to
        the origin below it. Before any opening (``delta_max = 0``) the law is rigid: the
        caller ties the pair until its traction reaches ``f_t``."""
        delta = np.asarray(delta, dtype=float)
        dmax = np.maximum(np.asarray(delta_max, dtype=float), delta)
        with np.errstate(invalid="ignore", divide="ignore"):
            T = np.where(dmax > 0, self.traction(dmax) * np.where(dmax > 0, delta / dmax, 0.0),
                         self.f_t)
        return T, dmax

    def mixed(self, w_n, w_t, beta: float, delta_max) -> MixedTractions:
        """Camacho & Ortiz's tractions at the jumps ``(w_n, w_t)`` (module docstring), with
        secant unloading from ``delta_max``."""
        w_n = np.asarray(w_n, dtype=float)
        w_t = np.asarray(w_t, dtype=float)
        delta = effective_opening(w_n, w_t, beta)
        T, dmax = self.secant(delta, delta_max)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(delta > 0, T / np.where(delta > 0, delta, 1.0), 0.0)
        return MixedTractions(ratio * np.maximum(w_n, 0.0), beta * beta * ratio * w_t, dmax)


@dataclass(frozen=True)
class FaceCohesion:
    """The cohesive crack faces' law of a run: the softening curve ``law``, Camacho and
    Ortiz's shear weight ``beta``, the mode II energy ``G_F_II`` (N/m; None: the curve's
    G_F, the law with a potential) and Leon's ``leon_a`` where the faces yield on his
    parabola (``[fracture] face_strength = "leon"``). Module docstring."""

    law: Softening
    beta: float
    G_F_II: float | None = None
    leon_a: float | None = None  # the faces yield on Leon's parabola of this a

    @property
    def rho(self) -> float:
        """``G_F_II / G_F``: 1 without a mode II energy of its own."""
        return 1.0 if self.G_F_II is None else float(self.G_F_II) / float(self.law.G_F)

    @property
    def own_sliding(self) -> bool:
        """Whether the faces have a mode II energy given (equal to G_F or not: the faces
        then soften in sliding when closed too, :mod:`.face_law`)."""
        return self.G_F_II is not None

    @property
    def by_joints(self) -> bool:
        """Whether the faces' solves are the joints' Newton settle's, which alone carries
        a closed face's softening in sliding and the yield on Leon's parabola."""
        return self.own_sliding or self.leon_a is not None

    def mode_factor(self, w_n, w_t) -> np.ndarray:
        """What the faces at the jumps ``(w_n, w_t)`` dissipate over what they would in
        mode I at the same effective opening: ``cos^2 psi + rho sin^2 psi`` at their mode mix
        (1 where the opening is zero: a face closed without sliding opened in mode I)."""
        wn = np.maximum(np.asarray(w_n, dtype=float), 0.0)
        s2 = (self.beta / self.rho * np.asarray(w_t, dtype=float)) ** 2
        d2 = wn * wn + s2
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(d2 > 0, (wn * wn + self.rho * s2) / np.where(d2 > 0, d2, 1.0), 1.0)
