"""Internal forces ``K u`` element by element, with no global matrix: the product of an
explicit step.

The elements of one stiffness (elements equal up to translation share it: a periodic grid
has nine for any size) go through one product with it, in parallel over the elements
(``kernels.element_forces``), each element writing its own local forces; the local forces
are then summed on the DOFs, each DOF in parallel and in a fixed order
(``kernels.gather_local``). Twin nodes merged by a bonded side thus sum their copies'
forces. Only where the distinct stiffnesses would not fit :data:`STIFFNESS_MEMORY` is the
product matrix-free over the triangles (``kernels.triangle_forces``,
``kernels.gather_forces``: 1.4 times slower on 5,000 triangles). Either way the sums are
made in one order, the same for any number of threads.
"""

from __future__ import annotations

import numpy as np

from .. import kernels
from .model import Model

# bytes the distinct element stiffnesses may take (about 14 entries of 12 bytes per DOF)
STIFFNESS_MEMORY = 2 << 30
ENTRY_BYTES = 14 * 12


class ElementForces:
    """``K u`` of a model in its material state at construction (call it: ``forces(u)``).

    ``shared`` tells which product it uses: through the ``types`` distinct element
    stiffnesses (they are kept), or matrix-free."""

    def __init__(self, model: Model):
        self.model = model
        gm = model.mesh
        self.n = model.n_dofs
        groups: dict = {}
        for e in range(model.n_elements):
            groups.setdefault(model.element_key(e), []).append(e)
        self.types = len(groups)
        start, all_dofs = gm.dof_start, gm.all_element_dofs
        firsts = np.array([members[0] for members in groups.values()])
        self.shared = int((start[firsts + 1] - start[firsts]).sum()) * ENTRY_BYTES \
            <= STIFFNESS_MEMORY
        if self.shared:
            self.blocks = []
            offset = 0
            flat = []
            for members in groups.values():
                es = np.asarray(members)
                n = int(start[es[0] + 1] - start[es[0]])
                D = np.ascontiguousarray(all_dofs[start[es][:, None] + np.arange(n)[None, :]])
                K = model.element_stiffnesses([members[0]])[0]
                self.blocks.append((K.indptr.astype(np.int64), K.indices.astype(np.int64),
                                    np.ascontiguousarray(K.data, dtype=float), D, offset))
                flat.append(D.ravel())
                offset += D.size
            dofs = np.concatenate(flat)
            order = np.argsort(dofs, kind="stable")
            self.position = np.ascontiguousarray(order, dtype=np.int64)
            self.ptr = np.concatenate([[0], np.cumsum(np.bincount(dofs, minlength=self.n))])
            self.local = np.empty(offset)
        else:
            self.constitutive = model.triangle_constitutive()
            self.incidence = kernels.node_triangles(gm.n_nodes, gm.triangles)

    def absolute_row_sums(self) -> np.ndarray:
        """(n_dofs,) ``sum_j |K_ij|`` of the element stiffnesses summed on the DOFs (at
        least the assembled matrix's: a Gershgorin bound on its eigenvalues)."""
        if not self.shared:
            K = self.model.global_stiffness()
            return np.asarray(abs(K).sum(axis=1)).ravel()
        ones = np.ones(self.n)
        out = np.empty(self.n)
        for indptr, indices, data, D, offset in self.blocks:
            kernels.element_forces(indptr, indices, np.abs(data), D, ones, self.local, offset)
        kernels.gather_local(self.ptr, self.position, self.local, out)
        return out

    def __call__(self, u: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        u = np.ascontiguousarray(u, dtype=float)
        out = np.empty(self.n) if out is None else out
        if self.shared:
            for indptr, indices, data, D, offset in self.blocks:
                kernels.element_forces(indptr, indices, data, D, u, self.local, offset)
            kernels.gather_local(self.ptr, self.position, self.local, out)
            return out
        gm = self.model.mesh
        index, D = self.constitutive
        F = kernels.triangle_forces(gm.points, gm.triangles, index, D,
                                    float(self.model.thickness), u.reshape(-1, 1), 0,
                                    gm.n_triangles)
        res = np.zeros((self.n, 1))
        kernels.gather_forces(*self.incidence, F, res)
        out[:] = res[:, 0]
        return out
