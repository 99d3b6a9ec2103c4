"""Numba kernels of decm_fast, installed as ``decm_fast.kernels``.

Kernels take NumPy arrays and scalars only, and validate nothing: the package's modules call
them directly and hand over contiguous arrays of the dtypes their explicit signatures name
(float64, int64, int32 where said), which Numba checks at the call (another dtype or a
non-contiguous array is a ``TypeError``, never a silent conversion). Input from users is
validated before it gets here, by the scene's checks. The JIT options live in :mod:`._jit`.
"""

from .cell_method import (
    assemble_csr,
    assemble_csr_serial,
    constitutive_matrices,
    gather_forces,
    nodal_average,
    nodal_tributary_areas,
    node_triangles,
    principal_stresses,
    scatter_forces,
    thermal_load,
    triangle_forces,
    triangle_operators,
    triangle_operators_serial,
    triangle_stresses,
    triangle_stresses_at,
    tributary_weights,
)
from .dense import cholesky_delete, strided_dot
from .dynamics import (
    advance,
    contact_passes,
    element_forces,
    gather_shared,
    leapfrog_advance,
    leapfrog_velocity,
    lumped_masses,
    probe_sample,
    triangle_masses,
)
from .fracture import leon_circles, leon_planes, leon_tractions, scan_triangles
from .geometry import nearest_segment, triangle_areas
from .joints import joint_tractions
from .laws import secant_ratios
from .softening import curve_arrays, curve_energy, curve_point, curve_points, end_opening
from .sparse import element_products, ldl_half_solve, ldl_solve, ldl_solve_vector, split_blocks
from .stabilisation import row_cycle, solve_condensed
from .substructure import bddc_finish, bddc_local, element_operators, schur_apply

__all__ = [
    "advance",
    "assemble_csr",
    "assemble_csr_serial",
    "bddc_finish",
    "scatter_forces",
    "triangle_forces",
    "bddc_local",
    "cholesky_delete",
    "curve_arrays",
    "curve_points",
    "curve_energy",
    "curve_point",
    "end_opening",
    "constitutive_matrices",
    "contact_passes",
    "element_operators",
    "element_forces",
    "element_products",
    "gather_shared",
    "leapfrog_advance",
    "leapfrog_velocity",
    "lumped_masses",
    "triangle_masses",
    "gather_forces",
    "joint_tractions",
    "ldl_half_solve",
    "ldl_solve",
    "ldl_solve_vector",
    "leon_circles",
    "leon_planes",
    "leon_tractions",
    "nearest_segment",
    "probe_sample",
    "nodal_average",
    "nodal_tributary_areas",
    "node_triangles",
    "principal_stresses",
    "row_cycle",
    "scan_triangles",
    "secant_ratios",
    "schur_apply",
    "solve_condensed",
    "split_blocks",
    "strided_dot",
    "thermal_load",
    "triangle_areas",
    "triangle_operators",
    "triangle_operators_serial",
    "triangle_stresses",
    "triangle_stresses_at",
    "tributary_weights",
]
