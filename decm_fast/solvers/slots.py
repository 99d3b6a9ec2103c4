"""The packed layout of a substructure's elements for the batched kernels.

Every element owns a contiguous slot of its twin-node values in "packed" arrays, the
elements of one type next to each other (:mod:`decm_fast.kernels.substructure`). A type
with at least :data:`GEMM_MIN` elements is one block, applied as one matrix-matrix product
(BLAS); the elements of the others go through the Numba kernels one by one.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .element_operators import ElementTypeOperators, OperatorStore, starts

# A type with at least this many elements is applied as one matrix-matrix product (BLAS);
# the others go through the Numba kernels element by element.
GEMM_MIN = 8
# Below this many multiply-adds (sum of n_B^2 over the elements the Numba kernels take) a
# kernel runs in the calling thread: starting the threads costs more (measured on the 16 x 16
# crack workload, 13 such elements and 66k: 36 ms per PCG solve in threads, 18 ms without).
THREADED_WORK = 1 << 19


class Block(NamedTuple):
    """The elements of one type, next to each other in slot order."""

    type: int  # the type's index
    first: int  # the first element's position in slot order
    count: int


class GemmBlock(NamedTuple):
    """A block applied as one matrix-matrix product, with its (count, n) views found once
    rather than at every iteration."""

    operators: ElementTypeOperators
    dofs: np.ndarray  # (count, n_B): the elements' twin DOFs (this rank's numbering)
    slots: slice  # their packed twin-node slots
    coarse: np.ndarray  # (count, n_C): their coarse DOFs
    coarse_slots: slice  # their packed coarse slots


class ElementSlots:
    """Where every element's values sit in the packed arrays, and its type's operators
    packed for the kernels.

    The elements come in slot order (``elements``, their types ``etype``, same-type elements
    next to each other). Per type: ``nB``, ``nP``, ``nC`` (twin-node, primal and coarse
    DOFs), and the offsets of its operators in the flat ``S_flat``, ``Z_flat`` and
    ``PhiT_flat``. Per element: ``off`` and ``poff``, where its twin-node and coarse slots
    begin; per twin-node slot its twin DOF ``gidx`` (this rank's numbering), per coarse slot
    its coarse DOF ``pidx``. ``blocks`` are the runs of one type, ``gemm_blocks`` those
    applied by BLAS (``gemm`` with their views), ``small`` the elements the kernels take
    (``threaded``: in parallel threads). ``n_local`` is the number of this rank's twin
    DOFs.
    """

    def __init__(self, types: list, etype: np.ndarray, elements: np.ndarray, all_dofs,
                 dof_start, interface, coarse):
        T = types
        self.etype = etype
        self.nB = np.array([len(t.B) for t in T], dtype=np.int64)
        self.nP = np.array([t.p for t in T], dtype=np.int64)
        self.nC = np.array([t.c for t in T], dtype=np.int64)
        stores = {id(t.store): t.store for t in T}
        if len(stores) > 1:
            # types from several batches (a model that changed): one store of them all,
            # whose views they take, and the old stores go once no type uses them
            store = OperatorStore(self.nB, self.nP, self.nC)
            for k, tp in enumerate(T):
                tp.move_to(store, k)
        store = T[0].store if T else OperatorStore(*(np.zeros(0, np.int64),) * 3)
        slot = np.array([t.slot for t in T], dtype=np.int64)
        self.S_flat, self.Z_flat, self.PhiT_flat = store.S, store.Z, store.PhiT
        self.S_off, self.Z_off, self.Phi_off = \
            store.S_off[slot], store.Z_off[slot], store.Phi_off[slot]
        self.off = starts(self.nB[etype])
        self.poff = starts(self.nC[etype])
        # blocks of same-type elements
        first = np.flatnonzero(np.r_[True, etype[1:] != etype[:-1]])
        counts = np.diff(np.r_[first, len(etype)])
        self.blocks = [Block(int(etype[b]), int(b), int(m)) for b, m in zip(first, counts)]
        # the slots' global DOFs, one gather per block: its elements' first DOFs in the
        # element-ordered DOFs of the mesh plus the type's local twin-node DOFs
        at = dof_start[elements]
        gslots, pslots = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
        for t, b, m in self.blocks:
            tp = T[t]
            dofs = all_dofs[at[b:b + m, None] + tp.B[None, :]]
            gslots.append(interface.gamma_of[dofs].ravel())
            # the coarse DOFs: the primal ones, then the element's edges in their local order
            el = elements[b:b + m, None]
            edges = coarse.n_primal + coarse.edge_ids[coarse.edge_start[el]
                                                      + np.arange(tp.c - tp.p)[None, :]]
            pslots.append(np.hstack([coarse.primal_of[dofs[:, :tp.p]], edges]).ravel())
        gglobal = np.concatenate(gslots)
        # this rank's numbering (on one process, the global one)
        self.n_local = len(interface.local)
        self.gidx = gglobal if interface.comm.size == 1 else \
            np.searchsorted(interface.local, gglobal).astype(np.int64)
        self.pidx = np.concatenate(pslots).astype(np.int64)
        self.n_slots = len(self.gidx)
        self.gemm_blocks = [blk for blk in self.blocks if blk.count >= GEMM_MIN]
        small = [np.arange(b, b + m) for t, b, m in self.blocks if m < GEMM_MIN]
        self.small = np.concatenate(small).astype(np.int64) if small else np.zeros(0, np.int64)
        self.threaded = int((self.nB[etype[self.small]] ** 2).sum()) >= THREADED_WORK
        self.gemm = []
        for t, b, m in self.gemm_blocks:
            n, c, o, q = int(self.nB[t]), int(self.nC[t]), int(self.off[b]), int(self.poff[b])
            self.gemm.append(GemmBlock(T[t], self.gidx[o:o + m * n].reshape(m, n),
                                       slice(o, o + m * n), self.pidx[q:q + m * c].reshape(m, c),
                                       slice(q, q + m * c)))

    def block(self, arr: np.ndarray, t: int, b: int, m: int) -> np.ndarray:
        """View of the packed twin-node slots of elements b .. b + m (all of type t) as
        (m, n_B)."""
        n = self.nB[t]
        o = self.off[b]
        return arr[o:o + m * n].reshape(m, n)

    def coarse_block(self, arr: np.ndarray, t: int, b: int, m: int) -> np.ndarray:
        """View of the packed coarse slots of elements b .. b + m (all of type t) as
        (m, n_C)."""
        c = self.nC[t]
        o = self.poff[b]
        return arr[o:o + m * c].reshape(m, c)

    def matrix_triplets(self, coarse: bool, dense) -> tuple:
        """The (rows, cols, values) that sum every element's dense matrix ``dense(t)`` (of
        its type ``t``) onto its twin DOFs (``coarse``: its coarse DOFs), for a sparse
        matrix: the twin-node stiffness, or BDDC's coarse problem."""
        index, block = (self.pidx, self.coarse_block) if coarse else (self.gidx, self.block)
        rows, cols, vals = [], [], []
        for t, b, m in self.blocks:
            G = block(index, t, b, m)
            n = G.shape[1]
            rows.append(np.repeat(G, n, axis=1).ravel())
            cols.append(np.tile(G, (1, n)).ravel())
            vals.append(np.tile(dense(t).ravel(), m))
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)

    def sum_to_gamma(self, packed: np.ndarray) -> np.ndarray:
        """Sum packed per-element values onto this rank's twin DOFs (before assembly)."""
        # (an empty interface makes bincount return integers)
        return np.bincount(self.gidx, weights=packed,
                           minlength=self.n_local).astype(float, copy=False)
