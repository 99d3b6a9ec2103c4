"""Internal forces ``K u`` element by element, with no global matrix: the product of an
explicit step.

The elements of one stiffness (elements equal up to translation share it: a periodic grid
has nine for any size) go through one product with it, in parallel over the elements
(``kernels.element_forces``). A DOF only one element has gets its force from that element
alone; the forces of the DOFs elements share (twin nodes merged by a bonded side) are then
summed, each DOF in parallel and its elements in a fixed order
(``kernels.gather_shared``). Only where the distinct stiffnesses would not fit
:data:`STIFFNESS_MEMORY` is the product matrix-free over the triangles
(``kernels.triangle_forces``, ``kernels.gather_forces``: 1.4 times slower on 5,000
triangles). Either way the sums are made in one order, the same for any number of
threads.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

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
        start = gm.dof_start
        firsts = np.array([members[0] for members in groups.values()])
        self.shared = int((start[firsts + 1] - start[firsts]).sum()) * ENTRY_BYTES \
            <= STIFFNESS_MEMORY
        if self.shared:
            self._tables(model, groups)
        else:
            self.constitutive = model.triangle_constitutive()
            self.incidence = kernels.node_triangles(gm.n_nodes, gm.triangles)

    def _tables(self, model: Model, groups: dict) -> None:
        """The arrays of ``kernels.element_forces``: every distinct stiffness's CSR one
        after the other, its elements' DOF tables, the blocks of elements, and the gather
        of the local forces on the DOFs."""
        gm = model.mesh
        start, all_dofs = gm.dof_start, gm.all_element_dofs
        lanes = kernels.dynamics.FORCE_LANES
        indptr, indices, data, dofs, diagonal = [], [], [], [], []
        type_n, type_row, type_start, type_upper = [], [], [], []
        block_type, block_first, block_count = [], [], []
        rows = entries = offset = 0
        for t, members in enumerate(groups.values()):
            es = np.asarray(members)
            n = int(start[es[0] + 1] - start[es[0]])
            K = model.element_stiffnesses([members[0]])[0]
            upper = len(es) == 1
            if upper:  # read from memory for one element: half of it, the kernel's way
                diagonal.append(K.diagonal())
                K = sp.triu(K, k=1, format="csr")
                K.sort_indices()
            else:  # in cache for a block of elements: whole
                diagonal.append(np.zeros(n))
            type_upper.append(upper)
            indptr.append(K.indptr[:-1] + entries)
            indices.append(K.indices)
            data.append(K.data)
            dofs.append(all_dofs[start[es][:, None] + np.arange(n)[None, :]].ravel())
            type_n.append(n)
            type_row.append(rows)
            type_start.append(offset)
            first = np.arange(0, len(es), lanes)
            block_type.append(np.full(len(first), t))
            block_first.append(first)
            block_count.append(np.minimum(lanes, len(es) - first))
            rows += n
            entries += K.nnz
            offset += n * len(es)
        if max(offset, entries, self.n) >= 2 ** 31:  # pragma: no cover - 16 GB of forces
            raise MemoryError(f"{offset:,} local forces: more than int32 indices hold")
        # int32 tables: the products read an index per entry and local force, half the
        # traffic of int64
        i32 = np.int32
        self.arrays = tuple(np.ascontiguousarray(np.concatenate(x), dtype=i32)
                            for x in (block_type, block_first, block_count)) + (
            np.asarray(type_n, dtype=i32), np.asarray(type_row, dtype=np.int64),
            np.asarray(type_upper, dtype=i32),
            np.ascontiguousarray(np.concatenate(diagonal), dtype=float),
            np.ascontiguousarray(np.concatenate(indptr + [[entries]]), dtype=i32),
            np.ascontiguousarray(np.concatenate(indices), dtype=i32),
            np.ascontiguousarray(np.concatenate(data), dtype=float),
            np.ascontiguousarray(np.concatenate(dofs), dtype=i32),
            np.asarray(type_start, dtype=np.int64))
        # where each local force goes: straight to its DOF where only one element has
        # it (the element kernel is its one writer), else to a slot that the gather sums
        # with the other elements' on the shared DOFs (the twin nodes merged)
        flat = self.arrays[10]
        owned = np.bincount(flat, minlength=self.n)[flat] == 1
        slot = np.cumsum(~owned) - 1
        target = np.where(owned, flat, -1 - slot)
        self.arrays = self.arrays[:11] + (np.ascontiguousarray(target, dtype=i32),) \
            + self.arrays[11:]
        shared_dof = flat[~owned]
        order = np.argsort(shared_dof, kind="stable")
        self.shared_dofs, counts = np.unique(shared_dof[order], return_counts=True)
        self.shared_dofs = self.shared_dofs.astype(i32)
        self.position = np.ascontiguousarray(order, dtype=i32)
        self.ptr = np.concatenate([[0], np.cumsum(counts)]).astype(i32)
        self.shared_forces = np.empty(int((~owned).sum()))

    def absolute_row_sums(self) -> np.ndarray:
        """(n_dofs,) ``sum_j |K_ij|`` of the element stiffnesses summed on the DOFs (at
        least the assembled matrix's: a Gershgorin bound on its eigenvalues)."""
        if not self.shared:
            K = self.model.global_stiffness()
            return np.asarray(abs(K).sum(axis=1)).ravel()
        a = self.arrays  # |K_e| in the same layout: the absolute values of its entries
        out = np.empty(self.n)
        kernels.element_forces(*a[:6], np.abs(a[6]), a[7], a[8], np.abs(a[9]), *a[10:],
                               np.ones(self.n), out, self.shared_forces)
        kernels.gather_shared(self.shared_dofs, self.ptr, self.position, self.shared_forces,
                              out)
        return out

    def __call__(self, u: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        u = np.ascontiguousarray(u, dtype=float)
        out = np.empty(self.n) if out is None else out
        if self.shared:
            kernels.element_forces(*self.arrays, u, out, self.shared_forces)
            kernels.gather_shared(self.shared_dofs, self.ptr, self.position,
                                  self.shared_forces, out)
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
