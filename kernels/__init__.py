"""Numba kernels of decm_fast, installed as ``decm_fast.kernels``.

Kernels take NumPy arrays and scalars only. Their wrappers in :mod:`decm_fast` validate the
input and hand over contiguous float64/int64 arrays. The JIT options live in :mod:`._jit`.
"""

from .cell_method import (
    constitutive_matrices,
    nodal_average,
    nodal_tributary_areas,
    principal_stresses,
    stiffness_triplets,
    thermal_load,
    triangle_operators,
    triangle_stresses,
    tributary_weights,
)
from .substructure import bddc_finish, bddc_local, schur_apply

__all__ = [
    "bddc_finish",
    "bddc_local",
    "schur_apply",
    "constitutive_matrices",
    "nodal_average",
    "nodal_tributary_areas",
    "principal_stresses",
    "stiffness_triplets",
    "thermal_load",
    "triangle_operators",
    "triangle_stresses",
    "tributary_weights",
]
