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
    n = len(points)
    operators = K.triangle_operators if parallel else K.triangle_operators_serial
    area, B = operators(points, triangles)
    kernel = K.assemble_csr if parallel else K.assemble_csr_serial
    indptr, indices, data = kernel(n, triangles, area, B, material, D, float(thickness))
    return sp.csr_matrix((data, indices, indptr), shape=(2 * n, 2 * n))
