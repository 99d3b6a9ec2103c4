"""Discrete elements condensed onto their twin nodes, for the accelerated solvers.

Each element's DOFs are split into twin-node (interface) DOFs ``B``, shared with a
neighbour, and element-interior DOFs ``I`` (which include free domain-boundary DOFs).
Eliminating ``I`` gives the element's Schur complement ``S = K_BB - K_BI K_II^-1 K_IB``,
a dense matrix on its twin nodes. The twin-node problem ``sum_e S_e u_B = g`` is what the
paper's stabilisation solves iteratively; here it is solved by conjugate gradients with a
BDDC preconditioner (Dohrmann 2003) whose coarse space lives on the grid's cross points, on
the twin nodes where stiff inclusions reach an element side and (by default) on the average
of each side's twin-node displacements (:func:`edge_averages`).

Elements with the same stiffness (mesh and material table) and the same DOF pattern
(interior, dual, primal, supported) form one *type* and share one factorization and one set
of dense operators; a periodic grid has at most 9 types. The operators of distinct types
are built in parallel threads. When the model changes some elements, only they get new
types (:meth:`Substructure.update`).

After a remesh (a new model, a new numbering) the substructure is built again, but only
the remeshed elements are factorized and condensed again: the twin-node index is read from
the mesh's element-ordered DOFs in whole-array operations, the types of the other elements
are kept, and so are their condensed loads while their loads stay the same.
"""

from __future__ import annotations

import logging
import time
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from .. import kernels as K
from ..errors import SingularMatrixError
from ..kernels.substructure import (
    bddc_finish_serial,
    bddc_local_serial,
    dense_to_csr,
    schur_apply_serial,
)
from ..mesh.cracks import floating_anchors
from ..model import Loads, Model
from ..model.loads import restricted
from ..model.model import SHARED_PRODUCTS
from ..threads import map_threads
from .cholmod import RCOND_MIN
from .factorization import factorize
from .parallel import SerialComm, block_partition

log = logging.getLogger(__name__)

INTERIOR, DUAL, PRIMAL, FIXED = 0, 1, 2, 3
# A type with at least this many elements is applied as one matrix-matrix product (BLAS);
# the others go through the Numba kernels element by element.
GEMM_MIN = 8
# Elements solved together (one block of right-hand sides) when condensing loads and
# recovering interiors.
CHUNK = 128
# Below this many multiply-adds (sum of n_B^2 over the elements the Numba kernels take) a
# kernel runs in the calling thread: starting the threads costs more (measured on the 16 x 16
# crack workload, 13 such elements and 66k: 36 ms per PCG solve in threads, 18 ms without).
THREADED_WORK = 1 << 19


class CondensedLoads(NamedTuple):
    """The condensed loads of one solve, which the next reuses where nothing changed."""

    types: list  # per element (grid index): its type then, None where it was not kept
    loads: np.ndarray  # the lifted loads, laid out as the element-ordered DOFs of the mesh
    start: np.ndarray  # (n_elements + 1,) where each element's loads begin in ``loads``
    packed: np.ndarray  # the condensed loads, per element slot
    off: np.ndarray  # per element: where its slots begin in ``packed``


def _ranges(starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The index ranges ``starts[i] .. starts[i] + lengths[i]``, one after the other."""
    return np.repeat(starts - (np.cumsum(lengths) - lengths), lengths) \
        + np.arange(int(lengths.sum()))


class OperatorStore:
    """The dense operators (S, Z and Phi transposed) of a batch of types, each kind in one
    flat array, every type's a view of its slot.

    The types of a batch write their operators straight into it: a grid of distinct elements
    built them apart and packed them afterwards, which held them twice and left the first
    copies as freed heap that the process never gave back (the peak of a 64 x 64 random
    run fell by 306 MB).
    """

    def __init__(self, nB: np.ndarray, nP: np.ndarray, nC: np.ndarray):
        nD = nB - nP
        self.S_off = _starts(nB * nB)
        self.Z_off = _starts(nD * nD)
        self.Phi_off = _starts(nC * nB)
        self.S = np.empty(int((nB * nB).sum()))
        self.Z = np.empty(int((nD * nD).sum()))
        self.PhiT = np.empty(int((nC * nB).sum()))
        self._shapes = np.column_stack([nB, nD, nC])

    def views(self, k: int) -> tuple:
        """Slot k's S (n_B, n_B), Z (n_D, n_D) and Phi transposed (n_C, n_B)."""
        n, d, c = (int(v) for v in self._shapes[k])
        s, z, f = int(self.S_off[k]), int(self.Z_off[k]), int(self.Phi_off[k])
        return (self.S[s:s + n * n].reshape(n, n), self.Z[z:z + d * d].reshape(d, d),
                self.PhiT[f:f + c * n].reshape(c, n))


def _starts(sizes: np.ndarray) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)


def pattern_sizes(code: np.ndarray, glob: np.ndarray) -> tuple[int, int, int]:
    """An element's twin-node DOFs, primal DOFs and coarse DOFs (the primal ones and its
    edges' averages), from its DOF roles ``code`` and its edge index ``glob``."""
    p = int((code == PRIMAL).sum())
    return p + int((code == DUAL).sum()), p, p + int(glob.max(initial=-1)) + 1


class _Type:
    """Dense operators of one element type (all local orders: primal first, then dual).

    ``glob`` gives, per local DOF, the element's edge (its local index) whose average that
    DOF enters, or -1: the edges' averages are coarse DOFs after the ``p`` primal ones."""

    def __init__(self, Kl: tuple, code: np.ndarray, glob: np.ndarray, label: str,
                 store: OperatorStore, slot: int):
        """``Kl``: the element's stiffness as CSR arrays (indptr, indices, data), int64. The
        dense operators are written into slot ``slot`` of ``store`` and kept as its views."""
        # the local interior and twin-node DOFs (int32: kept per type, and a grid of
        # distinct elements has thousands of types)
        self.I = np.flatnonzero(code == INTERIOR).astype(np.int32)
        dual = np.flatnonzero(code == DUAL)
        self.B = np.concatenate([np.flatnonzero(code == PRIMAL), dual]).astype(np.int32)
        _, self.p, self.c = pattern_sizes(code, glob)  # primal and coarse DOFs
        self.store, self.slot = store, slot
        C = edge_constraints(glob[dual], self.c - self.p)
        # one pass over the element's CSR gives the three blocks (scipy's fancy indexing
        # cost as much as the factorization)
        nI, nB = len(self.I), len(self.B)
        pos = np.full(len(code), -1, dtype=np.int64)
        pos[self.I] = np.arange(nI)
        pos[self.B] = nI + np.arange(nB)
        ptr, cols, vals, K_BI, K_BB = K.split_blocks(*Kl, pos, nI, nB)
        # only a ring of interior DOFs touches the twin nodes: K_BI is kept sparse (the same
        # CSR as scipy's from the dense block, in one pass) for the condensed loads and the
        # interior recovery
        bptr, bidx, bval = dense_to_csr(K_BI)
        self.K_BI = sp.csr_matrix((bval, bidx, bptr), shape=K_BI.shape)
        if nI:
            try:
                # the ctypes binding releases the GIL: distinct types factorize in parallel
                self.factor = factorize((ptr, cols, vals), simplicial=True)
            except SingularMatrixError as err:
                raise SingularMatrixError(f"{label}: the element-interior stiffness is singular "
                                          f"({err})") from None
            # K_BI.T is K_IB in column order: the half solve reads it without a copy
            S = K_BB - self.factor.inverse_form(K_BI.T) if nB else K_BB
            self.factor.keep_arrays()
        else:
            self.factor = None
            S = K_BB
        self.S, self.Z, PhiT = store.views(slot)
        np.multiply(0.5, S + S.T, out=self.S)
        try:
            Z, Phi, self.S_coarse, ratio = K.element_operators(self.S, self.p, C)
        except np.linalg.LinAlgError:
            raise SingularMatrixError(f"{label}: with its cross points held, the element's "
                                      "twin-node stiffness is singular") from None
        if not ratio >= RCOND_MIN:  # the same rank test as every sparse factorization's
            raise SingularMatrixError(f"{label}: with its cross points held, the element's "
                                      f"twin-node stiffness is numerically singular (pivot "
                                      f"ratio {ratio:.1e} < {RCOND_MIN:g})")
        self.Z[...] = Z
        PhiT[...] = Phi.T
        self.Phi = PhiT.T

    def interior_solve(self, F: np.ndarray) -> np.ndarray:
        """``K_II^-1 F`` for a block of right-hand sides (one column per element)."""
        if self.factor is None or F.shape[1] == 0:
            return np.zeros_like(F)
        return self.factor(F)


class Substructure:
    """The twin-node (interface) problem of a model, with everything its solvers need.

    ``fixed`` is the Dirichlet pattern (default: the model's supports and driven DOFs). On
    several MPI ranks (``comm``) each rank works on its own block of elements; the
    numbering of the interface is global in any case. The coarse DOFs are chosen once, when
    the object is built, and stay for its life: the primal DOFs (cross points, stiff-contact
    and piece anchors) and, with ``edges``, the averages of both displacement components over
    the dual DOFs of every side two elements share (Dohrmann's edge constraints: with them
    the iterations stay flat where vertices alone let them grow with contrast and grid).
    """

    def __init__(self, model: Model, fixed: np.ndarray | None = None, comm=None,
                 reuse: Substructure | None = None, edges: bool = True):
        t0 = time.perf_counter()
        self.model = model
        if reuse is not None:
            model.reuse_stiffnesses(reuse.model)
        self.fixed = model.fixed if fixed is None else fixed
        self.comm = comm or SerialComm()
        gm = model.mesh
        ne = gm.n_elements
        if self.comm.size > 1:
            self.part = block_partition(gm.rows, gm.cols, self.comm.size)
            mine = np.flatnonzero(self.part == self.comm.rank)
        else:
            self.part = np.zeros(ne, dtype=np.int64)
            mine = np.arange(ne)
        n_nodes = gm.n_nodes
        # every element's global DOFs in its local order, the elements one after the other:
        # the twin-node index below is read from it in whole-array operations
        all_dofs = gm.all_element_dofs
        count = np.bincount(all_dofs[::2] // 2, minlength=n_nodes)
        node_of = np.repeat(np.arange(n_nodes), 2)
        iface = (count[node_of] >= 2) & ~self.fixed
        corner = gm.is_grid_node[node_of]
        # a piece that cracks cut off an element hangs on its neighbours by twin nodes only:
        # two of them join the coarse space, or its local problem keeps its rigid modes
        shared = count >= 2
        anchored = (shared & gm.is_grid_node) | self.fixed[0::2] | self.fixed[1::2]
        # the pieces of the cracked element meshes, kept over remeshes (of those still used)
        keys = {m.key for m in gm.elements if len(m.crack_edges)}
        self._pieces = {} if reuse is None else \
            {k: v for k, v in reuse._pieces.items() if k in keys}
        pieces = floating_anchors(gm, shared, anchored, self._pieces)
        primal = iface & (corner | stiff_contact(model)[node_of] | pieces[node_of])
        # per global DOF: its twin-node index, its primal index (-1: none); int32, as the
        # edge index below (a grid's DOFs are far below 2^31), halves the largest index
        # arrays a substructure keeps (56 MB at 64 x 64)
        self.gamma_of = np.full(model.n_dofs, -1, dtype=np.int32)
        self.gamma_dofs = np.flatnonzero(iface)
        self.gamma_of[self.gamma_dofs] = np.arange(len(self.gamma_dofs))
        self.primal_of = np.full(model.n_dofs, -1, dtype=np.int32)
        self.primal_dofs = np.flatnonzero(primal)
        self.primal_of[self.primal_dofs] = np.arange(len(self.primal_dofs))
        self.n_gamma = len(self.gamma_dofs)
        self.n_primal = len(self.primal_dofs)
        self._local_interface(gm, iface)
        # each element's DOF pattern, fixed for the life of the object: the role of every
        # global DOF, read at every element's DOFs at once; each element keeps views
        code = np.full(model.n_dofs, INTERIOR, dtype=np.int8)
        code[iface] = DUAL
        code[primal] = PRIMAL
        code[self.fixed] = FIXED
        codes = code[all_dofs]
        # per entry of the element-ordered DOFs: its edge's index in the element, or -1
        self.edge_index, self._edge_ids, self._edge_start, self.n_edges = \
            edge_averages(all_dofs, codes, gm.dof_start, count == 2) if edges else \
            (np.full(len(all_dofs), -1, dtype=np.int32), np.zeros(0, np.int64),
             np.zeros(ne + 1, np.int64), 0)
        self.n_coarse = self.n_primal + self.n_edges
        self._all_dofs, self._all_codes, self._dof_start = all_dofs, codes, gm.dof_start
        start = gm.dof_start.tolist()
        self._mine = mine
        self._gdof, self._code, self._glob = {}, {}, {}
        for e in mine.tolist():
            self._gdof[e] = all_dofs[start[e]:start[e + 1]]
            self._code[e] = codes[start[e]:start[e + 1]]
            self._glob[e] = self.edge_index[start[e]:start[e + 1]]
        # (element key, pattern) -> _Type, for the types in use; a remeshed model (``reuse``:
        # the substructure of the model before) keeps the types of its unchanged elements
        self._types: dict = {} if reuse is None else dict(reuse._types)
        # element factorizations computed (K_II of new types), and coarse ones: cumulative
        self.factorizations = 0 if reuse is None else reuse.factorizations
        self.coarse_factorizations = 0 if reuse is None else reuse.coarse_factorizations
        # the last condensed loads, per element: (type, its lifted loads, its packed values);
        # an element whose type and loads are the same at the next solve keeps them, and a
        # remeshed model's substructure starts from those of the one before
        self._condensed: CondensedLoads | None = None if reuse is None else reuse._condensed
        self.recondensed = 0  # elements condensed at the last solve (the others were kept)
        t1 = time.perf_counter()
        self._build_types(mine)
        t2 = time.perf_counter()
        self._arrange()
        self.timings = {"classify": t1 - t0, "stiffness_and_factor": t2 - t1,
                        "pack": time.perf_counter() - t2}
        log.info("substructure (rank %d of %d): %d elements, %d types, %d twin-node DOFs, "
                 "%d coarse DOFs (%d of them edge averages)", self.comm.rank, self.comm.size,
                 len(self.elements), len(self.types), self.n_gamma, self.n_coarse, self.n_edges)

    def _type_key(self, e: int) -> tuple:
        # same stiffness, same DOF pattern and same edges: same type
        return self.model.element_key(e), self._code[e].tobytes(), self._glob[e].tobytes()

    def _build_types(self, elements) -> int:
        """Build the types of ``elements`` not met before, in parallel threads (CHOLMOD and
        LAPACK release the GIL); returns how many factorizations that took."""
        gm = self.model.mesh
        new: dict = {}
        for e in map(int, elements):
            key = self._type_key(e)
            if key not in self._types:
                new.setdefault(key, e)
        if not new:
            return 0
        # the largest first: it is the one the others wait for, so it starts at once
        reps = sorted(new.values(), key=lambda e: -gm.elements[e].n_nodes)
        # each thread assembles its own element's stiffness, which goes once condensed when
        # the elements are mostly distinct (the model's reactions are then matrix-free)
        keep = len(reps) * SHARED_PRODUCTS <= gm.n_elements

        # the operators' sizes are known from the DOF patterns: one store for the batch
        sizes = np.array([pattern_sizes(self._code[e], self._glob[e]) for e in reps],
                         dtype=np.int64).reshape(-1, 3)
        store = OperatorStore(sizes[:, 0], sizes[:, 1], sizes[:, 2])

        def build(k):
            e = reps[k]
            r, c = divmod(e, gm.cols)
            Kl = self.model.element_stiffness_arrays(e, keep=keep)
            return _Type(Kl, self._code[e], self._glob[e], f"element [{r}, {c}]", store, k)

        built = map_threads(build, range(len(reps)))
        self._types.update(zip((self._type_key(e) for e in reps), built))
        n = sum(t.factor is not None for t in built)
        self.factorizations += n
        return n

    def _arrange(self):
        """Number the types by first appearance, put elements of one type next to each other
        (their slots form one block, and a block is one matrix-matrix product) and pack."""
        keys = [self._type_key(int(e)) for e in self._mine]
        index: dict = {}
        etype = [index.setdefault(k, len(index)) for k in keys]
        self._types = {k: self._types[k] for k in index}  # types no element uses any more go
        self.types = list(self._types.values())
        order = np.argsort(np.asarray(etype), kind="stable")
        self.elements = self._mine[order]
        self.etype = np.asarray(etype, dtype=np.int64)[order]
        self.gdofs = [self._gdof[int(e)] for e in self.elements]
        self._pack()

    def update(self, elements) -> int:
        """The named elements changed in the model: give this rank's ones their new types
        (factorizing those not met before), and repack. Returns the factorizations computed;
        the coarse problem then needs :meth:`factor_coarse` again."""
        mine = set(self._code)
        built = self._build_types([e for e in elements if int(e) in mine])
        self._arrange()
        return built

    def _local_interface(self, gm, iface):
        """This rank's twin-node DOFs, which it owns, and what it shares with whom."""
        comm = self.comm
        if comm.size == 1:
            self.local = np.arange(self.n_gamma)
            self.owned = None
            self.shared = {}
            return
        # (twin DOF, rank) pairs over all elements: the mesh is known on every rank
        g = self.gamma_of[gm.all_element_dofs]
        rank_of = np.repeat(self.part, np.diff(gm.dof_start))
        pairs = np.unique(g[g >= 0] * comm.size + rank_of[g >= 0])
        dof, rank = pairs // comm.size, pairs % comm.size
        self.local = np.unique(dof[rank == comm.rank])
        owner = np.full(self.n_gamma, comm.size, dtype=np.int64)
        np.minimum.at(owner, dof, rank)
        self.owned = owner[self.local] == comm.rank
        mine = np.isin(dof, self.local)
        self.shared = {}
        for q in np.unique(rank[mine & (rank != comm.rank)]):
            g = np.sort(dof[mine & (rank == q)])
            self.shared[int(q)] = np.searchsorted(self.local, g)

    def assemble(self, v: np.ndarray) -> np.ndarray:
        """Add the neighbouring ranks' contributions on shared twin DOFs (in place)."""
        if self.shared:
            recv = self.comm.exchange({q: v[idx] for q, idx in self.shared.items()})
            for q, idx in self.shared.items():
                v[idx] += recv[q]
        return v

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        """Global dot product of two assembled twin-node vectors (each DOF counted once)."""
        if self.owned is None:
            return float(np.dot(a, b))
        return self.comm.allreduce(float(np.dot(a[self.owned], b[self.owned])))

    # ---------------------------------------------------------------- packing for the kernels
    def _pack(self):
        T = self.types
        self.nB = np.array([len(t.B) for t in T], dtype=np.int64)
        self.nP = np.array([t.p for t in T], dtype=np.int64)
        self.nC = np.array([t.c for t in T], dtype=np.int64)
        stores = {id(t.store): t.store for t in T}
        if len(stores) > 1:
            # types from several batches (a model that changed): one store of them all,
            # whose views they take, and the old stores go once no type uses them
            store = OperatorStore(self.nB, self.nP, self.nC)
            for k, tp in enumerate(T):
                S, Z, PhiT = store.views(k)
                S[...], Z[...], PhiT[...] = tp.S, tp.Z, tp.Phi.T
                tp.S, tp.Z, tp.Phi, tp.store, tp.slot = S, Z, PhiT.T, store, k
        store = T[0].store if T else OperatorStore(*(np.zeros(0, np.int64),) * 3)
        slot = np.array([t.slot for t in T], dtype=np.int64)
        self.S_flat, self.Z_flat, self.PhiT_flat = store.S, store.Z, store.PhiT
        self.S_off, self.Z_off, self.Phi_off = \
            store.S_off[slot], store.Z_off[slot], store.Phi_off[slot]
        nb_e = self.nB[self.etype]
        self.off = _starts(nb_e)
        nc_e = self.nC[self.etype]
        self.poff = _starts(nc_e)
        # blocks of same-type elements: (type, first element, count)
        starts = np.flatnonzero(np.r_[True, self.etype[1:] != self.etype[:-1]])
        counts = np.diff(np.r_[starts, len(self.etype)])
        self.blocks = [(int(self.etype[b]), int(b), int(m)) for b, m in zip(starts, counts)]
        # the slots' global DOFs, one gather per block: its elements' first DOFs in the
        # element-ordered DOFs of the mesh plus the type's local twin-node DOFs
        first = self._dof_start[self.elements]
        gslots, pslots, diag = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)], [np.zeros(0)]
        for t, b, m in self.blocks:
            tp = T[t]
            dofs = self._all_dofs[first[b:b + m, None] + tp.B[None, :]]
            gslots.append(self.gamma_of[dofs].ravel())
            # the coarse DOFs: the primal ones, then the element's edges in their local order
            el = self.elements[b:b + m, None]
            edges = self.n_primal + self._edge_ids[self._edge_start[el]
                                                   + np.arange(tp.c - tp.p)[None, :]]
            pslots.append(np.hstack([self.primal_of[dofs[:, :tp.p]], edges]).ravel())
            diag.append(np.tile(np.diag(tp.S), m))
        gglobal = np.concatenate(gslots)
        # this rank's numbering (on one process, the global one)
        self.gidx = gglobal if self.comm.size == 1 else \
            np.searchsorted(self.local, gglobal).astype(np.int64)
        self.pidx = np.concatenate(pslots).astype(np.int64)
        self.n_slots = len(self.gidx)
        big = [blk for blk in self.blocks if blk[2] >= GEMM_MIN]
        self.gemm_blocks = big
        small = [np.arange(b, b + m) for t, b, m in self.blocks if m < GEMM_MIN]
        self.small = np.concatenate(small).astype(np.int64) if small else np.zeros(0, np.int64)
        threads = int((self.nB[self.etype[self.small]] ** 2).sum()) >= THREADED_WORK
        self._schur_apply, self._bddc_local, self._bddc_finish = \
            (K.schur_apply, K.bddc_local, K.bddc_finish) if threads else \
            (schur_apply_serial, bddc_local_serial, bddc_finish_serial)
        # stiffness scaling: each element's share of a twin DOF follows its diagonal of S
        diag = np.concatenate(diag)
        total = self.assemble(self.sum_to_gamma(diag))
        self.weights = diag / total[self.gidx]
        self._coarse_factor = None
        # each BLAS block's operators and (m, n_B) views, found once rather than at every
        # iteration: (type, twin DOFs, weights, coarse DOFs, its slots, its coarse slots)
        self._gemm = []
        for t, b, m in self.gemm_blocks:
            n, c, o, q = int(self.nB[t]), int(self.nC[t]), int(self.off[b]), int(self.poff[b])
            self._gemm.append((T[t], self.gidx[o:o + m * n].reshape(m, n),
                               self.weights[o:o + m * n].reshape(m, n),
                               self.pidx[q:q + m * c].reshape(m, c), slice(o, o + m * n),
                               slice(q, q + m * c)))

    def _block(self, arr, t, b, m, width=None):
        """View of the packed slots of elements b .. b + m (all of type t) as (m, n_B)."""
        n = self.nB[t] if width is None else width
        o = self.off[b] if width is None else self.poff[b]
        return arr[o:o + m * n].reshape(m, n)

    def sum_to_gamma(self, packed: np.ndarray) -> np.ndarray:
        """Sum packed per-element values onto this rank's twin DOFs (before assembly)."""
        # (an empty interface makes bincount return integers)
        return np.bincount(self.gidx, weights=packed,
                           minlength=len(self.local)).astype(float, copy=False)

    # ---------------------------------------------------------------- operators
    def apply(self, x: np.ndarray) -> np.ndarray:
        """``sum_e R_e^T S_e R_e x``: the twin-node stiffness applied to ``x``."""
        out = np.empty(self.n_slots)
        for T, G, _, _, slots, _ in self._gemm:
            np.matmul(x[G], T.S, out=out[slots].reshape(G.shape))
        if len(self.small):
            self._schur_apply(self.small, x, self.gidx, self.off, self.etype, self.S_flat,
                              self.S_off, self.nB, out)
        return self.assemble(self.sum_to_gamma(out))

    def coarse_matrix(self) -> sp.csr_matrix:
        rows, cols, vals = [], [], []
        for t, b, m in self.blocks:
            c = self.nC[t]
            P = self._block(self.pidx, t, b, m, width=c)
            rows.append(np.repeat(P, c, axis=1).ravel())
            cols.append(np.tile(P, (1, c)).ravel())
            vals.append(np.tile(self.types[t].S_coarse.ravel(), m))
        n = self.n_coarse
        parts = self.comm.allgather((np.concatenate(rows), np.concatenate(cols),
                                     np.concatenate(vals)))
        rows, cols, vals = (np.concatenate([p[k] for p in parts]) for k in range(3))
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()

    def factor_coarse(self) -> None:
        """Factorize the coarse problem of the current element operators (all ranks)."""
        self._coarse_factor = factorize(self.coarse_matrix())
        self.coarse_factorizations += 1

    def precondition(self, r: np.ndarray) -> np.ndarray:
        """The BDDC preconditioner: scaled local Neumann solves plus the coarse correction."""
        if self._coarse_factor is None:
            self.factor_coarse()
        solve = self._coarse_factor
        out = np.empty(self.n_slots)
        coarse = np.empty(len(self.pidx))
        for T, G, W, _, slots, cslots in self._gemm:
            RE = W * r[G]
            np.matmul(RE, T.Phi, out=coarse[cslots].reshape(len(G), T.c))
            Y = out[slots].reshape(G.shape)
            Y[:, :T.p] = 0.0
            Y[:, T.p:] = RE[:, T.p:] @ T.Z
        if len(self.small):
            self._bddc_local(self.small, r, self.gidx, self.off, self.etype, self.weights,
                             self.nB, self.nP, self.nC, self.Z_flat, self.Z_off, self.PhiT_flat,
                             self.Phi_off, self.poff, coarse, out)
        rP = self.comm.allreduce(np.bincount(self.pidx, weights=coarse, minlength=self.n_coarse))
        uP = solve(rP)
        for T, G, W, P, slots, _ in self._gemm:
            Y = out[slots].reshape(G.shape)
            Y += uP[P] @ T.Phi.T
            Y *= W
        if len(self.small):
            self._bddc_finish(self.small, uP, self.off, self.pidx, self.poff, self.etype,
                              self.weights, self.nB, self.nC, self.PhiT_flat, self.Phi_off, out)
        return self.assemble(self.sum_to_gamma(out))

    def carried(self, u: np.ndarray, mesh, kept: np.ndarray) -> np.ndarray:
        """Twin-node values (this rank's numbering) from ``u``, a field on ``mesh``: an
        earlier mesh of the model in which the ``kept`` elements (bool per element) had the
        same nodes in the same local order. A twin DOF of a kept element takes its value
        there; the others, new twin nodes on the sides between remeshed elements, take ``u``
        interpolated at their place in the earlier mesh (from zero, the increments whose tip
        zone reached a side took a fifth more iterations), or zero where it has none."""
        start = self._dof_start
        twin = (self._all_codes == DUAL) | (self._all_codes == PRIMAL)
        pos = np.flatnonzero(twin & np.repeat(kept, np.diff(start)))
        e = np.searchsorted(start, pos, side="right") - 1
        was = mesh.all_element_dofs[mesh.dof_start[e] + (pos - start[e])]
        x = np.zeros(self.n_gamma)
        set_ = np.zeros(self.n_gamma, dtype=bool)
        g = self.gamma_of[self._all_dofs[pos]]
        x[g] = u[was]
        set_[g] = True
        new = self.gamma_dofs[~set_]
        nodes = np.unique(new // 2)
        if len(nodes):
            at = mesh.side_values(u, self.model.mesh.points[nodes], np.flatnonzero(~kept))
            row = np.searchsorted(nodes, new // 2)
            val = at[row, new % 2]
            x[np.flatnonzero(~set_)] = np.where(np.isfinite(val), val, 0.0)
        return x[self.local]

    # ---------------------------------------------------------------- loads and recovery
    def set_loads(self, loads: Loads, prescribed: np.ndarray):
        """The loads of the next solves, with ``prescribed`` on the fixed DOFs moved to the
        right-hand side."""
        self._values = restricted(prescribed, self.fixed)
        lifted = self.model.lifted_loads(loads, self._values)
        # every element's loads in one array, laid out as the mesh's element-ordered DOFs:
        # one gather per piece of elements, and a copy the next solve's loads are checked
        # against (the caller's arrays may change); the per-element arrays are not kept
        self._ef_flat = np.concatenate(lifted) if lifted else np.zeros(0)
        self._pf = loads.point_f
        self._point_loads = bool(self._pf.any())

    def _element_dofs(self, ks, local: np.ndarray) -> np.ndarray:
        """Global DOFs (len(ks), len(local)) at the local DOFs ``local`` of elements ks (of
        one type): one gather from the element-ordered DOFs of the mesh."""
        return self._all_dofs[self._dof_start[self.elements[ks]][:, None] + local[None, :]]

    def _element_loads(self, ks, local: np.ndarray) -> np.ndarray:
        """Loads (len(ks), len(local)) of elements ks at their local DOFs ``local``."""
        return self._ef_flat[self._dof_start[self.elements[ks]][:, None] + local[None, :]]

    def _interior_loads(self, t: int, ks) -> np.ndarray:
        """Interior load vectors (n_I, len(ks)) of elements ks (all of type t), point loads on
        interior DOFs included (each such DOF lies in one element only)."""
        T = self.types[t]
        at = self._dof_start[self.elements[ks]][:, None] + T.I[None, :]
        if not self._point_loads:
            return self._ef_flat[at].T
        return (self._ef_flat[at] + self._pf[self._all_dofs[at]]).T

    def _chunks(self, todo: np.ndarray | None = None):
        """(type, elements) pieces of at most CHUNK elements, each solved as one block of
        right-hand sides. With ``todo`` (bool per element slot), only those elements, as
        index arrays."""
        for t, b, m in self.blocks:
            if todo is None:
                for s in range(b, b + m, CHUNK):
                    yield t, range(s, min(s + CHUNK, b + m))
                continue
            ks = b + np.flatnonzero(todo[b:b + m])
            for s in range(0, len(ks), CHUNK):
                yield t, ks[s:s + CHUNK]

    def _interior_solves(self, pieces: list, rhs: list) -> list:
        """``K_II^-1`` of each piece's type applied to its right-hand sides, the pieces in
        parallel threads, the largest first. Only the solves go to the threads (they release
        the GIL): the small numpy operations around them would make the threads wait on each
        other."""
        order = sorted(range(len(pieces)), key=lambda k: -rhs[k].size)
        solved = map_threads(lambda k: self.types[pieces[k][0]].interior_solve(rhs[k]), order)
        out = [None] * len(pieces)
        for k, x in zip(order, solved):
            out[k] = x
        return out

    def _inner_point_loads(self) -> np.ndarray:
        """Per element: whether a point load acts on one of its interior DOFs."""
        if not self._point_loads:
            return np.zeros(len(self._dof_start) - 1, dtype=bool)
        at = (self._pf[self._all_dofs] != 0) & (self._all_codes == INTERIOR)
        return np.logical_or.reduceat(at, self._dof_start[:-1])

    def _reuse_condensed(self, packed: np.ndarray, inner: np.ndarray) -> np.ndarray:
        """Copy into ``packed`` the condensed loads of the last solve for the elements whose
        type and lifted loads are still the same (no interior point loads, ``inner``);
        returns which element slots are left to condense. The loads are compared in whole-
        array operations: the loop over the elements cost a tenth of a solve."""
        todo = np.ones(len(self.elements), dtype=bool)
        prev = self._condensed
        if prev is None:
            return todo
        el = self.elements
        same = np.fromiter((prev.types[e] is self.types[t]
                            for e, t in zip(el.tolist(), self.etype.tolist())),
                           dtype=bool, count=len(el)) & ~inner[el]
        k = np.flatnonzero(same)
        if not len(k):
            return todo
        # the candidates' loads, compared run by run: consecutive candidates (one type, one
        # mesh each, so as many DOFs as before) are one slice of the loads, then and now
        start, ne = self._dof_start, len(self._dof_start) - 1
        cand = np.zeros(ne + 2, dtype=np.int8)
        cand[1 + el[k]] = 1
        edges = np.flatnonzero(np.diff(cand))
        changed = np.zeros(ne, dtype=bool)
        for a, b in zip(edges[0::2].tolist(), edges[1::2].tolist()):  # runs [a, b), a few
            lo, hi, old = start[a], start[b], prev.start[a]
            differs = self._ef_flat[lo:hi] != prev.loads[old:old + hi - lo]
            if differs.any():
                changed[a:b] = np.logical_or.reduceat(differs, start[a:b] - lo)
        hit = k[~changed[el[k]]]
        nb = self.nB[self.etype[hit]]
        packed[_ranges(self.off[hit], nb)] = prev.packed[_ranges(prev.off[el[hit]], nb)]
        todo[hit] = False
        return todo

    def _keep_condensed(self, packed: np.ndarray, inner: np.ndarray) -> None:
        """Keep this solve's condensed loads of every element, with the lifted loads they
        came from (this solve's copy of them)."""
        ne = len(self._dof_start) - 1
        types: list = [None] * ne
        for e, t in zip(self.elements.tolist(), self.etype.tolist()):
            if not inner[e]:
                types[e] = self.types[t]
        off = np.zeros(ne, dtype=np.int64)
        off[self.elements] = self.off
        self._condensed = CondensedLoads(types, self._ef_flat, self._dof_start, packed, off)

    def condensed_rhs(self, loads: Loads, prescribed: np.ndarray) -> np.ndarray:
        """``g = sum_e R_e^T (f_B - K_BI K_II^-1 f_I)`` plus the point loads on twin nodes.

        Only the elements whose type or loads changed since the last solve (of this object,
        or of the one it was remeshed from) are condensed again. :meth:`recover` then uses
        the same loads.
        """
        self.set_loads(loads, prescribed)
        packed = np.empty(self.n_slots)
        inner = self._inner_point_loads()
        todo = self._reuse_condensed(packed, inner)

        pieces = list(self._chunks(todo))
        solved = self._interior_solves(pieces, [self._interior_loads(t, ks) for t, ks in pieces])
        for (t, ks), X in zip(pieces, solved):
            T = self.types[t]
            fB = self._element_loads(ks, T.B)
            slots = (self.off[ks][:, None] + np.arange(self.nB[t])).ravel()
            packed[slots] = (fB - (T.K_BI @ X).T).ravel()
        self.recondensed = int(todo.sum())  # how many elements this solve condensed
        self._keep_condensed(packed, inner)
        g = self.sum_to_gamma(packed)
        point = self._pf[self.gamma_dofs[self.local]]
        g += point if self.owned is None else np.where(self.owned, point, 0.0)
        return self.assemble(g)

    def recover(self, x: np.ndarray) -> np.ndarray:
        """Global displacements from the twin-node solution: each interior solved once.

        On several ranks, each recovers its own elements and the pieces are gathered, so
        every rank returns the whole field.
        """
        u = np.zeros(self.model.n_dofs)
        u[self.gamma_dofs[self.local]] = x
        fixed = self.fixed
        u[fixed] = self._values[fixed]

        pieces = list(self._chunks())
        rhs = [self._interior_loads(t, ks)
               # K_BI.T is K_IB as a CSC view: no copy of it is kept per type
               - self.types[t].K_BI.T @ x[self._block(self.gidx, t, ks.start, len(ks))].T
               for t, ks in pieces]
        for (t, ks), UI in zip(pieces, self._interior_solves(pieces, rhs)):
            u[self._element_dofs(ks, self.types[t].I)] = UI.T  # distinct elements' DOFs
        if self.comm.size > 1:
            mine = np.concatenate([self.gamma_dofs[self.local[self.owned]]]
                                  + [g[self.types[t].I] for g, t in zip(self.gdofs, self.etype)])
            pieces = self.comm.allgather((mine, u[mine]))
            u = np.zeros(self.model.n_dofs)
            u[fixed] = self._values[fixed]
            for idx, val in pieces:
                u[idx] = val
        return u

    def assembled(self) -> sp.csr_matrix:
        """The twin-node stiffness as one sparse matrix (for the direct interface solve;
        one process only)."""
        rows, cols, vals = [], [], []
        for t, b, m in self.blocks:
            n = self.nB[t]
            G = self._block(self.gidx, t, b, m)
            rows.append(np.repeat(G, n, axis=1).ravel())
            cols.append(np.tile(G, (1, n)).ravel())
            vals.append(np.tile(self.types[t].S.ravel(), m))
        n = self.n_gamma
        return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(n, n)).tocsr()


def edge_constraints(glob: np.ndarray, q: int) -> np.ndarray:
    """The edge averages as rows (q, len(glob)): row j averages the DOFs with ``glob == j``."""
    C = np.zeros((q, len(glob)))
    on = np.flatnonzero(glob >= 0)
    C[glob[on], on] = 1.0
    size = C.sum(axis=1, keepdims=True)
    return np.ascontiguousarray(C / np.where(size > 0, size, 1.0))


def edge_averages(all_dofs: np.ndarray, codes: np.ndarray, start: np.ndarray,
                  twice: np.ndarray) -> tuple:
    """The edges of the coarse space: every set of dual DOFs that the same two elements share,
    one per displacement component (the inner nodes of a side, less its primal nodes).

    ``all_dofs`` and ``codes`` are every element's global DOFs and roles in its local order,
    the elements one after the other from ``start``; ``twice`` says per node whether exactly
    two elements hold it. Returns, per entry of ``all_dofs``, the local index (int32) of its
    edge in its element (-1 off the edges); the edges' global ids, element after element, each
    element's in its local order; where each element's begin there (n_elements + 1); and
    the number of edges. An element's edges are in the order of their global ids, which
    sort by the neighbour's index: the same order for every element with the same
    neighbours, so translated copies keep one type.
    """
    ne = len(start) - 1
    elem = np.repeat(np.arange(ne, dtype=np.int64), np.diff(start))
    pos = np.flatnonzero((codes == DUAL) & twice[all_dofs // 2])
    glob = np.full(len(all_dofs), -1, dtype=np.int32)
    if not len(pos):
        return glob, np.zeros(0, np.int64), np.zeros(ne + 1, np.int64), 0
    d = all_dofs[pos]
    # each DOF twice, from two elements: consecutive once sorted, the lower element first
    order = np.argsort(d, kind="stable")
    a, b = order[0::2], order[1::2]
    key = (elem[pos[a]] * ne + elem[pos[b]]) * 2 + d[a] % 2
    uniq, gid = np.unique(key, return_inverse=True)
    n_edges = len(uniq)
    g = np.empty(len(pos), dtype=np.int64)
    g[a], g[b] = gid, gid
    # per element, its edges in the order of their ids
    pair, local_of = np.unique(elem[pos] * n_edges + g, return_inverse=True)
    pair_elem = pair // n_edges
    first = np.searchsorted(pair_elem, pair_elem)
    glob[pos] = (np.arange(len(pair)) - first)[local_of]
    return glob, pair % n_edges, np.searchsorted(pair_elem, np.arange(ne + 1)), n_edges


# A twin node touching material this many times stiffer than its element's own material
# becomes a coarse (primal) DOF, next to the cross points.
STIFF_CONTACT = 10.0


def stiff_contact(model) -> np.ndarray:
    """Nodes where stiff inclusions reach the twin sides (per node, bool).

    Where a stiff inclusion touches an element side, stiff material joins the elements
    through a few twin nodes. Coarse DOFs on the cross points alone do not see that path,
    and the BDDC condition number grows with the contrast and with the grid; making those
    nodes primal removes that growth.
    """
    gm = model.mesh
    out = np.zeros(gm.n_nodes, dtype=bool)
    seen: dict = {}
    for e, (m, ids) in enumerate(zip(gm.elements, gm.local_to_global)):
        key = model.element_key(e)
        if key not in seen:
            E = np.array([mat.E for mat in model.table(e)])
            stiff = E[m.material] > STIFF_CONTACT * E[m.base_material]
            local = np.zeros(m.n_nodes, dtype=bool)
            local[m.triangles[stiff].ravel()] = True
            local[m.n_boundary:] = False  # only the side nodes matter
            seen[key] = np.flatnonzero(local)
        out[ids[seen[key]]] = True
    return out
