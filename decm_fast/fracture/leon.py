"""Leon's domain in the Mohr plane (tension positive): the wrappers over the kernels of
:mod:`decm_fast.kernels.fracture`, which hold the geometry of the vertex and tangency regimes.

Leon's parabola is ``tau^2 = a (f_t - sigma)``. Calibrating ``a`` by tangency with the uniaxial
compression circle makes the uniaxial tension circle touch the vertex too, when
``f_c >= 3 f_t`` (for a weaker ``f_c`` that circle is wider than the vertex's curvature and
crosses the parabola).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import kernels as K

NEVER_CRACKS = math.inf
"""Tensile strength of a material that never cracks: its signed distance is ``inf``."""


def leon_a(f_t: float, f_c: float) -> float:
    """Parameter ``a = (sqrt(f_c + f_t) - sqrt(f_t))^2`` of Leon's parabola.

    It makes the parabola tangent to the uniaxial compression circle.
    """
    f_t, f_c = _strength("f_t", f_t), _strength("f_c", f_c)
    # the same value without the difference of close square roots that a large f_t / f_c has
    return f_c * f_c / (math.sqrt(f_c + f_t) + math.sqrt(f_t)) ** 2


@dataclass(frozen=True)
class MohrPlanes:
    """Signed distance ``d``, sigma_1 direction ``theta1`` and the half-angle ``alpha`` of the
    two candidate crack normals ``theta1 +- alpha`` (radians) of each stress state.

    ``alpha = 0`` at the vertex: one crack plane, normal to sigma_1 (Rankine). At a tangency the
    two normals are mirror images about the sigma_1 direction.
    """

    d: np.ndarray
    theta1: np.ndarray
    alpha: np.ndarray


@dataclass(frozen=True)
class LeonDomain:
    """Leon's domain of one material, from its tensile and compressive strengths (positive)."""

    f_t: float
    f_c: float

    def __post_init__(self):
        leon_a(self.f_t, self.f_c)  # rejects strengths that are not finite and positive

    @property
    def a(self) -> float:
        """Parameter of the parabola, ``tau^2 = a (f_t - sigma)``."""
        return leon_a(self.f_t, self.f_c)

    @property
    def cohesion(self) -> float:
        """Shear strength at ``sigma = 0``, ``sqrt(a f_t)``."""
        return math.sqrt(self.a * self.f_t)

    def distance(self, C, R) -> np.ndarray:
        """Signed distance ``dist(C, parabola) - R`` of the Mohr circles (centres ``C``, radii
        ``R``, broadcast together); negative where a circle crosses the parabola."""
        C, R = np.broadcast_arrays(np.asarray(C, dtype=np.float64),
                                   np.asarray(R, dtype=np.float64))
        if np.any(R < 0):
            raise ValueError("R: the radii of Mohr circles must not be negative")
        c, r = np.ascontiguousarray(C.ravel()), np.ascontiguousarray(R.ravel())
        d, _, _ = K.leon_circles(c, r, np.full(c.size, float(self.f_t)),
                                 np.full(c.size, self.a))
        return d.reshape(C.shape)

    def planes(self, stress) -> MohrPlanes:
        """Signed distance and candidate crack planes of the stress states ``(n, 3)``
        ``[sxx, syy, sxy]``."""
        s = _stress(stress)
        n = s.shape[0]
        return MohrPlanes(*K.leon_planes(s, np.full(n, float(self.f_t)), np.full(n, self.a)))


def scan(stress, material, f_t_table, a_table) -> np.ndarray:
    """Nucleation scan: the signed distance of each triangle's Mohr circle from its material's
    Leon's domain.

    Parameters
    ----------
    stress : (M, 3) array
        Constant stress ``[sxx, syy, sxy]`` of each triangle.
    material : (M,) integer array
        Material index of each triangle.
    f_t_table, a_table : (n_mat,) arrays
        Leon's domain of each material: ``f_t`` positive, or ``NEVER_CRACKS`` (``inf``) for a
        material that never cracks, whose ``a`` is then ignored.

    Returns
    -------
    d : (M,) array
        Negative where the triangle's material fails; ``inf`` where it never cracks.
    """
    s = _stress(stress)
    material = np.asarray(material)
    if material.shape != (s.shape[0],) or not np.issubdtype(material.dtype, np.integer):
        raise ValueError(f"material: expected {s.shape[0]} integer indices, got shape "
                         f"{material.shape} of {material.dtype}")
    f_t = np.ascontiguousarray(f_t_table, dtype=np.float64)
    a = np.ascontiguousarray(a_table, dtype=np.float64)
    if f_t.ndim != 1 or a.shape != f_t.shape:
        raise ValueError(f"f_t_table, a_table: expected two equal 1-D tables, got shapes "
                         f"{f_t.shape} and {a.shape}")
    if not np.all(f_t > 0):  # NaN fails this too
        raise ValueError("f_t_table: each tensile strength must be positive, or NEVER_CRACKS "
                         "(inf)")
    cracks = np.isfinite(f_t)
    if not np.all(np.isfinite(a[cracks]) & (a[cracks] > 0)):
        raise ValueError("a_table: a material that cracks needs a finite, positive a")
    if material.size and (material.min() < 0 or material.max() >= f_t.size):
        raise ValueError(f"material: indices must lie in [0, {f_t.size})")
    return K.scan_triangles(s, np.ascontiguousarray(material, dtype=np.int64), f_t, a)


def _strength(name: str, value) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: a strength must be finite and positive, got {value!r}")
    return value


def _stress(stress) -> np.ndarray:
    s = np.ascontiguousarray(stress, dtype=np.float64)
    if s.ndim != 2 or s.shape[1] != 3:
        raise ValueError(f"stress: expected shape (n, 3) [sxx, syy, sxy], got {s.shape}")
    return s
