"""The P1 (= Cell Method) stiffness, assembled straight into CSR by the Numba kernel."""

from __future__ import annotations

import scipy.sparse as sp

from .. import kernels as K


def stiffness(n_nodes: int, triangles, operators: tuple, material, D,
              thickness) -> sp.csr_matrix:
    """Stiffness of the triangles (node indices below ``n_nodes``) with their ``operators``
    (signed areas and strain operators, kept by the mesh), whose ``material`` indices point
    into the constitutive matrices ``D``; assembled in parallel over the nodes."""
    area, B = operators
    indptr, indices, data = K.assemble_csr(n_nodes, triangles, area, B, material, D,
                                           float(thickness))
    n = 2 * n_nodes
    return sp.csr_matrix((data, indices, indptr), shape=(n, n))


def stiffness_arrays(n_nodes: int, triangles, operators: tuple, material, D,
                     thickness) -> tuple:
    """:func:`stiffness` in the calling thread (element matrices are built in a thread pool:
    the kernel releases the GIL), as the CSR arrays ``(indptr, indices, data)`` (sorted
    columns, int64 indices) without the scipy matrix."""
    area, B = operators
    return K.assemble_csr_serial(n_nodes, triangles, area, B, material, D, float(thickness))
