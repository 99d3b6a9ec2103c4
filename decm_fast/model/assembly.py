"""The P1 (= Cell Method) stiffness, assembled straight into CSR by the Numba kernel."""

from __future__ import annotations

import scipy.sparse as sp

from .. import kernels as K


def stiffness(points, triangles, material, D, thickness, parallel=True) -> sp.csr_matrix:
    """Stiffness of the triangles (node indices into ``points``), whose ``material`` indices
    point into the constitutive matrices ``D``.

    ``parallel=False`` runs it in the calling thread only (for element matrices built by a
    thread pool: the kernel releases the GIL).
    """
    if not parallel:
        indptr, indices, data = stiffness_arrays(points, triangles, material, D, thickness)
    else:
        area, B = K.triangle_operators(points, triangles)
        indptr, indices, data = K.assemble_csr(len(points), triangles, area, B, material, D,
                                               float(thickness))
    n = 2 * len(points)
    return sp.csr_matrix((data, indices, indptr), shape=(n, n))


def stiffness_arrays(points, triangles, material, D, thickness) -> tuple:
    """:func:`stiffness` in the calling thread, as the CSR arrays ``(indptr, indices, data)``
    (sorted columns, int64 indices) without the scipy matrix."""
    area, B = K.triangle_operators_serial(points, triangles)
    return K.assemble_csr_serial(len(points), triangles, area, B, material, D, float(thickness))
