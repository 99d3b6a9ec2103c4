"""Discrete elements condensed onto their twin nodes, for the accelerated solvers.

Each element's DOFs are split into twin-node (interface) DOFs ``B``, shared with a
neighbour, and element-interior DOFs ``I`` (which include free domain-boundary DOFs).
Eliminating ``I`` gives the element's Schur complement ``S = K_BB - K_BI K_II^-1 K_IB``,
a dense matrix on its twin nodes. The twin-node problem ``sum_e S_e u_B = g`` is what the
paper's stabilisation solves iteratively; here it is solved by conjugate gradients with a
BDDC preconditioner (Dohrmann 2003) whose coarse space lives on the grid's cross points.

Elements with the same mesh and the same DOF pattern (interior, dual, primal, supported)
form one *type* and share one factorization and one set of dense operators; a periodic
grid has at most 9 types. The operators of distinct types are built in parallel threads.
"""

from __future__ import annotations

import logging
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import scipy.sparse as sp

from . import cholmod
from . import kernels as K
from .assembly import Model, _dofs
from .factor import SingularMatrixError, factorize
from .parallel import SerialComm, block_partition

log = logging.getLogger(__name__)

INTERIOR, DUAL, PRIMAL, FIXED = 0, 1, 2, 3
# A type with at least this many elements is applied as one matrix-matrix product (BLAS);
# the others go through the Numba kernels element by element.
GEMM_MIN = 8
# Elements handled together when condensing loads and recovering interiors.
CHUNK = 128


class _Type:
    """Dense operators of one element type (all local orders: primal first, then dual)."""

    def __init__(self, Kl: sp.csr_matrix, code: np.ndarray, label: str):
        self.I = np.flatnonzero(code == INTERIOR)
        self.B = np.concatenate([np.flatnonzero(code == PRIMAL), np.flatnonzero(code == DUAL)])
        self.p = int((code == PRIMAL).sum())
        # one pass over the element's CSR gives the three blocks (scipy's fancy indexing
        # cost as much as the factorization)
        nI, nB = len(self.I), len(self.B)
        pos = np.full(Kl.shape[0], -1, dtype=np.int64)
        pos[self.I] = np.arange(nI)
        pos[self.B] = nI + np.arange(nB)
        ptr, cols, vals, self.K_IB, K_BB = K.split_blocks(
            Kl.indptr.astype(np.int32, copy=False), Kl.indices.astype(np.int32, copy=False),
            Kl.data, pos, nI, nB)
        K_II = sp.csr_matrix((vals, cols, ptr), shape=(nI, nI))
        if nI:
            try:
                # the ctypes binding releases the GIL: distinct types factorize in parallel
                self.factor = cholmod.Factor(K_II) if cholmod.AVAILABLE else factorize(K_II)
            except SingularMatrixError as err:
                raise SingularMatrixError(f"{label}: the element-interior stiffness is singular "
                                          f"({err})") from None
            S = K_BB - self.K_IB.T @ self.factor(self.K_IB) if nB else K_BB
        else:
            self.factor = None
            S = K_BB
        self.S = np.ascontiguousarray(0.5 * (S + S.T))
        try:
            self.Sdd_inv, self.Phi, self.S_coarse = K.element_operators(self.S, self.p)
        except np.linalg.LinAlgError:
            raise SingularMatrixError(f"{label}: with its cross points held, the element's "
                                      "twin-node stiffness is singular") from None
        # only a ring of interior DOFs touches the twin nodes: keep K_IB sparse
        self.K_IB = sp.csr_matrix(self.K_IB)

    def interior_solve(self, F: np.ndarray) -> np.ndarray:
        """``K_II^-1 F`` for a block of right-hand sides (one column per element)."""
        if self.factor is None or F.shape[1] == 0:
            return np.zeros_like(F)
        return self.factor(F)


class Substructure:
    """The twin-node (interface) problem of a model, with everything its solvers need.

    ``elements`` restricts the work to a subset (one MPI rank's block); the numbering of
    the interface is global in any case.
    """

    def __init__(self, model: Model, threads: int | None = None, comm=None):
        t0 = time.perf_counter()
        self.model = model
        self.comm = comm or SerialComm()
        gm = model.mesh
        ne = gm.rows * gm.cols
        if self.comm.size > 1:
            self.part = block_partition(gm.rows, gm.cols, self.comm.size)
            self.elements = np.flatnonzero(self.part == self.comm.rank)
        else:
            self.part = np.zeros(ne, dtype=np.int64)
            self.elements = np.arange(ne)
        n_nodes = gm.n_nodes
        count = np.bincount(np.concatenate(gm.local_to_global), minlength=n_nodes)
        node_of = np.repeat(np.arange(n_nodes), 2)
        iface = (count[node_of] >= 2) & ~model.fixed
        corner = gm.is_grid_node[node_of]
        primal = iface & (corner | _stiff_contact(model)[node_of])
        self.gamma_of = np.full(model.n_dofs, -1, dtype=np.int64)
        self.gamma_dofs = np.flatnonzero(iface)
        self.gamma_of[self.gamma_dofs] = np.arange(len(self.gamma_dofs))
        self.primal_of = np.full(model.n_dofs, -1, dtype=np.int64)
        self.primal_dofs = np.flatnonzero(primal)
        self.primal_of[self.primal_dofs] = np.arange(len(self.primal_dofs))
        self.n_gamma = len(self.gamma_dofs)
        self.n_primal = len(self.primal_dofs)
        self._local_interface(gm, iface)

        # element types: same mesh and same DOF pattern
        keys, etype, codes = {}, [], {}
        gdofs = []
        for e in self.elements:
            gdof = _dofs(gm.local_to_global[e])
            code = np.where(model.fixed[gdof], FIXED,
                            np.where(primal[gdof], PRIMAL, np.where(iface[gdof], DUAL, INTERIOR)))
            key = (gm.elements[e].key, code.astype(np.int8).tobytes())
            if key not in keys:
                keys[key] = len(keys)
                codes[keys[key]] = (int(e), code)
            etype.append(keys[key])
            gdofs.append(gdof)
        # elements of one type next to each other: their slots form one block, and a block
        # is one matrix-matrix product
        order = np.argsort(np.asarray(etype), kind="stable")
        self.elements = self.elements[order]
        self.etype = np.asarray(etype, dtype=np.int64)[order]
        self.gdofs = [gdofs[k] for k in order]
        t1 = time.perf_counter()

        Ks = model.element_K  # built in parallel, once per distinct mesh

        def build(t):
            e, code = codes[t]
            r, c = divmod(e, gm.cols)
            return _Type(Ks[e], code, f"element [{r}, {c}]")

        n_types = len(codes)
        workers = threads or min(n_types, _cpu_count())
        if workers > 1:
            # CHOLMOD and LAPACK release the GIL: distinct types factorize in parallel
            with ThreadPoolExecutor(workers) as pool:
                self.types = list(pool.map(build, range(n_types)))
        else:
            self.types = [build(t) for t in range(n_types)]
        t2 = time.perf_counter()
        self._pack()
        self.timings = {"classify": t1 - t0, "stiffness_and_factor": t2 - t1,
                        "pack": time.perf_counter() - t2}
        log.info("substructure (rank %d of %d): %d elements, %d types, %d twin-node DOFs, "
                 "%d coarse DOFs", self.comm.rank, self.comm.size, len(self.elements), n_types,
                 self.n_gamma, self.n_primal)

    def _local_interface(self, gm, iface):
        """This rank's twin-node DOFs, which it owns, and what it shares with whom."""
        comm = self.comm
        if comm.size == 1:
            self.local = np.arange(self.n_gamma)
            self.owned = None
            self.shared = {}
            return
        # (twin DOF, rank) pairs over all elements: the mesh is known on every rank
        pairs = []
        for e in range(gm.rows * gm.cols):
            g = self.gamma_of[_dofs(gm.local_to_global[e])]
            g = g[g >= 0]
            pairs.append(g * comm.size + self.part[e])
        pairs = np.unique(np.concatenate(pairs))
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
        self.S_flat, self.S_off = _flat([t.S for t in T])
        self.Sdd_flat, self.Sdd_off = _flat([t.Sdd_inv for t in T])
        self.PhiT_flat, self.Phi_off = _flat([t.Phi.T for t in T])
        nb_e = self.nB[self.etype]
        self.off = np.concatenate([[0], np.cumsum(nb_e)[:-1]]).astype(np.int64)
        gglobal = np.concatenate([self.gamma_of[g[T[t].B]] for g, t in zip(self.gdofs, self.etype)])
        self.gidx = np.searchsorted(self.local, gglobal).astype(np.int64)  # local numbering
        np_e = self.nP[self.etype]
        self.poff = np.concatenate([[0], np.cumsum(np_e)[:-1]]).astype(np.int64)
        self.pidx = np.concatenate([self.primal_of[g[T[t].B[:T[t].p]]]
                                    for g, t in zip(self.gdofs, self.etype)]).astype(np.int64)
        self.n_slots = len(self.gidx)
        # blocks of same-type elements: (type, first element, count)
        starts = np.flatnonzero(np.r_[True, self.etype[1:] != self.etype[:-1]])
        counts = np.diff(np.r_[starts, len(self.etype)])
        self.blocks = [(int(self.etype[b]), int(b), int(m)) for b, m in zip(starts, counts)]
        big = [blk for blk in self.blocks if blk[2] >= GEMM_MIN]
        self.gemm_blocks = big
        small = [np.arange(b, b + m) for t, b, m in self.blocks if m < GEMM_MIN]
        self.small = np.concatenate(small).astype(np.int64) if small else np.zeros(0, np.int64)
        # stiffness scaling: each element's share of a twin DOF follows its diagonal of S
        diag = np.concatenate([np.diag(T[t].S) for t in self.etype])
        total = self.assemble(self.sum_to_gamma(diag))
        self.weights = diag / total[self.gidx]
        self._coarse_factor = None

    def _block(self, arr, t, b, m, width=None):
        """View of the packed slots of elements b .. b + m (all of type t) as (m, n_B)."""
        n = self.nB[t] if width is None else width
        o = self.off[b] if width is None else self.poff[b]
        return arr[o:o + m * n].reshape(m, n)

    def sum_to_gamma(self, packed: np.ndarray) -> np.ndarray:
        """Sum packed per-element values onto this rank's twin DOFs (before assembly)."""
        # (an empty interface makes bincount return integers)
        return np.bincount(self.gidx, weights=packed, minlength=len(self.local)).astype(float)

    # ---------------------------------------------------------------- operators
    def apply(self, x: np.ndarray) -> np.ndarray:
        """``sum_e R_e^T S_e R_e x``: the twin-node stiffness applied to ``x``."""
        out = np.empty(self.n_slots)
        for t, b, m in self.gemm_blocks:
            np.matmul(x[self._block(self.gidx, t, b, m)], self.types[t].S,
                      out=self._block(out, t, b, m))
        if len(self.small):
            K.schur_apply(self.small, x, self.gidx, self.off, self.etype, self.S_flat,
                          self.S_off, self.nB, out)
        return self.assemble(self.sum_to_gamma(out))

    def coarse_matrix(self) -> sp.csr_matrix:
        rows, cols, vals = [], [], []
        for t, b, m in self.blocks:
            p = self.nP[t]
            P = self._block(self.pidx, t, b, m, width=p)
            rows.append(np.repeat(P, p, axis=1).ravel())
            cols.append(np.tile(P, (1, p)).ravel())
            vals.append(np.tile(self.types[t].S_coarse.ravel(), m))
        n = self.n_primal
        parts = self.comm.allgather((np.concatenate(rows), np.concatenate(cols),
                                     np.concatenate(vals)))
        rows, cols, vals = (np.concatenate([p[k] for p in parts]) for k in range(3))
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()

    def precondition(self, r: np.ndarray, coarse_solve=None) -> np.ndarray:
        """The BDDC preconditioner: scaled local Neumann solves plus the coarse correction."""
        if self._coarse_factor is None and coarse_solve is None:
            Sc = self.coarse_matrix()
            self._coarse_factor = cholmod.Factor(Sc) if cholmod.AVAILABLE else factorize(Sc)
        solve = coarse_solve or self._coarse_factor
        out = np.empty(self.n_slots)
        coarse = np.empty(len(self.pidx))
        for t, b, m in self.gemm_blocks:
            T, p = self.types[t], self.nP[t]
            RE = self._block(self.weights, t, b, m) * r[self._block(self.gidx, t, b, m)]
            np.matmul(RE, T.Phi, out=self._block(coarse, t, b, m, width=p))
            Y = self._block(out, t, b, m)
            Y[:, :p] = 0.0
            Y[:, p:] = RE[:, p:] @ T.Sdd_inv
        if len(self.small):
            K.bddc_local(self.small, r, self.gidx, self.off, self.etype, self.weights, self.nB,
                         self.nP, self.Sdd_flat, self.Sdd_off, self.PhiT_flat, self.Phi_off,
                         self.poff, coarse, out)
        rP = self.comm.allreduce(np.bincount(self.pidx, weights=coarse, minlength=self.n_primal))
        uP = solve(rP)
        for t, b, m in self.gemm_blocks:
            T, p = self.types[t], self.nP[t]
            Y = self._block(out, t, b, m)
            Y += uP[self._block(self.pidx, t, b, m, width=p)] @ T.Phi.T
            Y *= self._block(self.weights, t, b, m)
        if len(self.small):
            K.bddc_finish(self.small, uP, self.off, self.pidx, self.poff, self.etype,
                          self.weights, self.nB, self.nP, self.PhiT_flat, self.Phi_off, out)
        return self.assemble(self.sum_to_gamma(out))

    # ---------------------------------------------------------------- loads and recovery
    def set_loads(self, element_f=None, point_f=None, fixed_values=None):
        """The loads of the next solves (default: the model's), prescribed values lifted."""
        m = self.model
        self._values = m.fixed_values if fixed_values is None else fixed_values
        self._ef = m.lifted_loads(m.element_f if element_f is None else element_f, self._values)
        self._pf = m.point_f if point_f is None else point_f

    def _interior_loads(self, t: int, ks: range) -> np.ndarray:
        """Interior load vectors (n_I, len(ks)) of elements ks (all of type t), point loads on
        interior DOFs included (each such DOF lies in one element only)."""
        T = self.types[t]
        F = np.empty((len(T.I), len(ks)))
        for j, k in enumerate(ks):
            g = self.gdofs[k][T.I]
            F[:, j] = self._ef[self.elements[k]][T.I] + self._pf[g]
        return F

    def _chunks(self):
        """(type, elements) pieces of at most CHUNK elements: bounded temporaries."""
        for t, b, m in self.blocks:
            for s in range(b, b + m, CHUNK):
                yield t, range(s, min(s + CHUNK, b + m))

    def condensed_rhs(self, element_f=None, point_f=None, fixed_values=None) -> np.ndarray:
        """``g = sum_e R_e^T (f_B - K_BI K_II^-1 f_I)`` plus the point loads on twin nodes.

        The loads default to the model's; the same loads are used by :meth:`recover`.
        """
        self.set_loads(element_f, point_f, fixed_values)
        packed = np.empty(self.n_slots)

        def work(piece):
            t, ks = piece
            T = self.types[t]
            X = T.interior_solve(self._interior_loads(t, ks))
            fB = np.stack([self._ef[self.elements[k]][T.B] for k in ks])
            self._block(packed, t, ks.start, len(ks))[:] = fB - (T.K_IB.T @ X).T

        _run(work, list(self._chunks()))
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
        fixed = self.model.fixed
        u[fixed] = self._values[fixed]

        def work(piece):
            t, ks = piece
            T = self.types[t]
            UB = x[self._block(self.gidx, t, ks.start, len(ks))]
            UI = T.interior_solve(self._interior_loads(t, ks) - T.K_IB @ UB.T)
            for j, k in enumerate(ks):
                u[self.gdofs[k][T.I]] = UI[:, j]  # interior DOFs of distinct elements

        _run(work, list(self._chunks()))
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


# A twin node touching material this many times stiffer than its element's own material
# becomes a coarse (primal) DOF, next to the cross points.
STIFF_CONTACT = 10.0


def _stiff_contact(model) -> np.ndarray:
    """Nodes where stiff inclusions reach the twin sides (per node, bool).

    Where a stiff inclusion touches an element side, stiff material joins the elements
    through a few twin nodes. Coarse DOFs on the cross points alone do not see that path,
    and the BDDC condition number grows with the contrast and with the grid; making those
    nodes primal removes that growth.
    """
    gm = model.mesh
    E = np.array([model.scene.materials[n].E for n in model.scene.material_names])
    out = np.zeros(gm.n_nodes, dtype=bool)
    seen: dict = {}
    for m, ids in zip(gm.elements, gm.local_to_global):
        if m.key not in seen:
            stiff = E[m.material] > STIFF_CONTACT * E[m.base_material]
            local = np.zeros(m.n_nodes, dtype=bool)
            local[m.triangles[stiff].ravel()] = True
            local[m.n_boundary:] = False  # only the side nodes matter
            seen[m.key] = np.flatnonzero(local)
        out[ids[seen[m.key]]] = True
    return out


_POOL: ThreadPoolExecutor | None = None


def _run(func, items):
    """Run ``func`` over items on a thread pool (CHOLMOD and BLAS release the GIL).

    The pool lives for the process: the contact condensation calls this twice per structural
    solve, hundreds of times, and starting threads each time cost as much as the work. The
    pieces are disjoint, so the result does not depend on which thread runs which."""
    global _POOL
    workers = min(_cpu_count(), len(items))
    if workers <= 1:
        for it in items:
            func(it)
        return
    if _POOL is None:
        _POOL = ThreadPoolExecutor(_cpu_count(), thread_name_prefix="decm_fast")
    for _ in _POOL.map(func, items):
        pass


def _flat(mats):
    sizes = [m.size for m in mats]
    off = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    flat = np.concatenate([np.ascontiguousarray(m, dtype=float).ravel() for m in mats]) \
        if mats else np.zeros(0)
    return np.ascontiguousarray(flat), off


def _cpu_count() -> int:
    import os

    from .parallel import threads

    if threads() is not None:  # MPI ranks sharing a node's cores
        return threads()
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1
