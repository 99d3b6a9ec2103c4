"""Materials: the elastic constants, the strengths of crack propagation, and the
compression laws (``[materials]``, a material's ``law``, an inclusion's ``bond``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dynamics import DENSITY
from .values import (
    ENERGY,
    EXPANSION,
    MISSING_VALUE,
    MODULUS,
    SceneError,
    choice,
    number,
)

__all__ = ["Bond", "Law", "Material"]


def strengths(f_t, f_c, G_F, *, need_f_c: bool) -> tuple:
    """Validated ``(f_t, f_c, G_F)``: each given one positive; f_c and G_F need f_t, and
    f_t needs f_c when ``need_f_c`` (Leon's parabola)."""
    out = tuple(None if v is None else number(k, v, positive=True, span=span, unit=unit)
                for k, v, span, unit in (("f_t", f_t, MODULUS, " Pa"), ("f_c", f_c, MODULUS, " Pa"),
                                         ("G_F", G_F, ENERGY, " N/m")))
    if out[0] is None:
        for k, v in (("f_c", out[1]), ("G_F", out[2])):
            if v is not None:
                raise SceneError(k, v, "requires f_t (without a tensile strength nothing cracks)")
    elif need_f_c and out[1] is None:
        raise SceneError("f_t", out[0], "requires f_c: Leon's parabola is fitted to both "
                         "uniaxial circles (tension f_t and compression f_c)")
    return out


# The kinds of material law: linear elastic, or the paper's effective law (Section 2.3).
LAW_KINDS = ("linear", "effective")
MAX_LAW_POINTS = 10_000
STRAIN = (1e-12, 1.0)  # a compressive strain of a law (beyond 1 no continuum is left)
# how closely a law's first segment must follow E (its slope at the origin)
LAW_SLOPE_TOL = 1e-6


@dataclass(frozen=True)
class Law:
    """A material's uniaxial compression law: ``kind = "linear"`` (the default: linear
    elastic) or ``"effective"``, the paper's monotone effective law (Section 2.3).

    An effective law is a list of points ``(strain[i], stress[i])`` of compressive strain and
    effective stress, both positive numbers (Pa), from ``(0, 0)``; between them it is
    piecewise linear, beyond the last it goes on with the last segment's slope. Its first
    segment's slope is the material's ``E``. It must be strictly nondecreasing (the stress
    rises at every point) and its secant modulus ``stress / strain`` must not grow from one
    point to the next: the secant iterations converge for such laws (their stiffness never
    exceeds the one they start from), and every effective law identified from a compression
    test is one (``decm identify`` says where data is not).
    """

    kind: str = "linear"
    strain: tuple | None = None
    stress: tuple | None = None

    def __post_init__(self):
        choice("kind", self.kind, LAW_KINDS)
        if self.kind == "linear":
            for name in ("strain", "stress"):
                if getattr(self, name) is not None:
                    raise SceneError(name, getattr(self, name), "is not used by kind = 'linear'")
            return
        points = {}
        for name, span, unit in (("strain", STRAIN, ""), ("stress", MODULUS, " Pa")):
            value = getattr(self, name)
            if value is None:
                raise SceneError(name, MISSING_VALUE, "is required for kind = 'effective'")
            if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
                raise SceneError(name, value, "must be a list of numbers")
            if not 2 <= len(value) <= MAX_LAW_POINTS:
                raise SceneError(name, value, f"must hold 2 to {MAX_LAW_POINTS:,} points")
            out = [number(f"{name}[0]", value[0], lo=-1.0, hi=1.0) if name == "strain" else
                   number(f"{name}[0]", value[0], span=MODULUS, unit=unit)]
            out += [number(f"{name}[{i}]", v, positive=True, span=span, unit=unit)
                    for i, v in enumerate(value[1:], start=1)]
            if out[0] != 0.0:
                raise SceneError(f"{name}[0]", value[0], "must be 0: a law starts at (0, 0)")
            points[name] = tuple(out)
        eps, sig = points["strain"], points["stress"]
        if len(eps) != len(sig):
            raise SceneError("stress", list(sig), f"has {len(sig)} points, strain has "
                             f"{len(eps)}")
        for i in range(1, len(eps)):
            if not eps[i] > eps[i - 1]:
                raise SceneError(f"strain[{i}]", eps[i], f"must exceed strain[{i - 1}] = "
                                 f"{eps[i - 1]:g}: a law's strains increase")
            if not sig[i] > sig[i - 1]:
                raise SceneError(f"stress[{i}]", sig[i], f"is not above stress[{i - 1}] = "
                                 f"{sig[i - 1]:g} (at strain {eps[i]:g}): the law is not "
                                 "strictly nondecreasing there")
            if i > 1 and sig[i] * eps[i - 1] > sig[i - 1] * eps[i] * (1 + 1e-12):
                raise SceneError(f"stress[{i}]", sig[i], f"gives the secant modulus "
                                 f"{sig[i] / eps[i]:g} Pa at strain {eps[i]:g}, above "
                                 f"{sig[i - 1] / eps[i - 1]:g} Pa at strain {eps[i - 1]:g}: "
                                 "a law's secant modulus must not grow (the secant "
                                 "iterations would not converge)")
        object.__setattr__(self, "strain", eps)
        object.__setattr__(self, "stress", sig)

    @property
    def effective(self) -> bool:
        return self.kind == "effective"

    @property
    def slope(self) -> float:
        """The slope at the origin (the material's E)."""
        return self.stress[1] / self.strain[1]

    def __call__(self, strain) -> np.ndarray:
        """The stress (Pa) at compressive ``strain`` (array; 0 and below give 0 and the
        slope at the origin: the law is read in compression only)."""
        eps = np.asarray(strain, dtype=float)
        if not self.effective:
            raise ValueError("a linear law has no points: its stress is E times the strain")
        x, y = np.asarray(self.strain), np.asarray(self.stress)
        out = np.interp(eps, x, y)
        last = (y[-1] - y[-2]) / (x[-1] - x[-2])
        beyond = eps > x[-1]
        out[beyond] = y[-1] + last * (eps[beyond] - x[-1])
        below = eps < 0
        out[below] = self.slope * eps[below]
        return out


@dataclass(frozen=True)
class Material:
    """Linear elastic isotropic material, with optional strengths for crack propagation.

    ``E`` Young's modulus (Pa), ``nu`` Poisson's ratio, ``alpha`` thermal expansion (1/K).
    ``law`` (a :class:`Law`) makes it follow an effective law in compression; without it
    the material is linear. ``f_t`` and ``f_c`` are the uniaxial tensile and compressive
    strengths (Pa, both
    positive) that fit Leon's parabola ``tau^2 = a (f_t - sigma)``; ``G_F`` is the fracture
    energy (N/m), which sets the tip radius (see :meth:`.Fracture.radius`). A material
    without ``f_t`` never cracks; ``f_t`` needs ``f_c``, and ``f_c`` and ``G_F`` need ``f_t``.
    ``rho`` is the density (kg/m^3), which a dynamic run (``[dynamics]``) needs.
    """

    E: float
    nu: float
    alpha: float = 0.0
    f_t: float | None = None
    f_c: float | None = None
    G_F: float | None = None
    law: Law | None = None
    rho: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "E", number("E", self.E, positive=True, span=MODULUS,
                                                  unit=" Pa"))
        if self.law is not None and not isinstance(self.law, Law):
            raise SceneError("law", self.law, "must be a Law (in TOML an inline table "
                             "law = { kind = \"effective\", strain = [...], stress = [...] })")
        if self.law is not None and self.law.effective and \
                abs(self.law.slope - self.E) > LAW_SLOPE_TOL * self.E:
            raise SceneError("law.stress[1]", self.law.stress[1],
                             f"makes the law's first slope {self.law.slope:.6g} Pa, not E = "
                             f"{self.E:.6g} Pa: an effective law starts at (0, 0) with slope E")
        object.__setattr__(self, "nu", number("nu", self.nu, lo=-1.0, hi=0.5))
        object.__setattr__(self, "alpha", number("alpha", self.alpha, span=EXPANSION,
                                                      unit=" 1/K"))
        for name, value in zip(("f_t", "f_c", "G_F"),
                               strengths(self.f_t, self.f_c, self.G_F, need_f_c=True)):
            object.__setattr__(self, name, value)
        if self.rho is not None:
            object.__setattr__(self, "rho", number("rho", self.rho, positive=True,
                                                   span=DENSITY, unit=" kg/m^3"))

    @property
    def crackable(self) -> bool:
        """Whether the material can crack (it has a tensile strength ``f_t``)."""
        return self.f_t is not None

    @property
    def nonlinear(self) -> bool:
        """Whether the material follows an effective law (a secant modulus per triangle)."""
        return self.law is not None and self.law.effective

    @property
    def characteristic_length(self) -> float | None:
        """Hillerborg's ``l_ch = E G_F / f_t^2`` (m), or ``None`` without ``f_t`` and ``G_F``."""
        if self.f_t is None or self.G_F is None:
            return None
        return self.E * self.G_F / self.f_t / self.f_t


@dataclass(frozen=True)
class Bond:
    """Strength of an inclusion's contour (the inclusion-matrix interface).

    ``f_t`` tensile strength (Pa, required), ``f_c`` compressive strength (Pa) and ``G_F``
    fracture energy (N/m), each positive when given. In TOML an inline table:
    ``bond = { f_t = 1.5e6, G_F = 40.0 }``.
    """

    f_t: float
    f_c: float | None = None
    G_F: float | None = None

    def __post_init__(self):
        if self.f_t is None:
            raise SceneError("f_t", MISSING_VALUE, "is required (the contour's tensile strength)")
        for name, value in zip(("f_t", "f_c", "G_F"),
                               strengths(self.f_t, self.f_c, self.G_F, need_f_c=False)):
            object.__setattr__(self, name, value)
