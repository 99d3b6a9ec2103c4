"""The twin-node operator of a substructure: ``sum_e R_e^T S_e R_e``, the matrix that
conjugate gradients iterates on (PETSc's KSP operator), with the two steps around its
solve: the condensed loads and the recovery of the element interiors.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .. import kernels as K
from ..kernels.substructure import schur_apply_serial
from ..model import Loads
from ..threads import map_threads
from .condensed_loads import CondensedLoads, ElementLoads
from .substructure import Substructure

# Elements solved together (one block of right-hand sides) when condensing loads and
# recovering interiors.
CHUNK = 128


class SchurComplement:
    """The twin-node problem of a :class:`~.substructure.Substructure`.

    The substructure may change (:meth:`~.substructure.Substructure.update`): every call
    reads its current types and layout. ``condensed`` is the last solve's condensed loads,
    which the next solve reuses where nothing changed; ``reuse`` (the operator of the model
    before a remesh) hands over its own. ``recondensed`` counts the elements the last solve
    condensed (the others were kept).
    """

    def __init__(self, sub: Substructure, reuse: SchurComplement | None = None):
        self.sub = sub
        self.condensed: CondensedLoads | None = None if reuse is None else reuse.condensed
        self.recondensed = 0
        self.loads: ElementLoads | None = None  # those of the last condensed_rhs

    @property
    def n_gamma(self) -> int:
        """The number of twin-node DOFs (all ranks')."""
        return self.sub.interface.n_gamma

    # ---------------------------------------------------------------- the operator
    def apply(self, x: np.ndarray) -> np.ndarray:
        """``sum_e R_e^T S_e R_e x``: the twin-node stiffness applied to ``x``."""
        s = self.sub.slots
        out = np.empty(s.n_slots)
        for blk in s.gemm:
            np.matmul(x[blk.dofs], blk.operators.S, out=out[blk.slots].reshape(blk.dofs.shape))
        if len(s.small):
            kernel = K.schur_apply if s.threaded else schur_apply_serial
            kernel(s.small, x, s.gidx, s.off, s.etype, s.S_flat, s.S_off, s.nB, out)
        return self.assemble(s.sum_to_gamma(out))

    def assemble(self, v: np.ndarray) -> np.ndarray:
        """Add the neighbouring ranks' contributions on shared twin DOFs (in place)."""
        return self.sub.interface.assemble(v)

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        """Global dot product of two assembled twin-node vectors (each DOF counted once)."""
        return self.sub.interface.dot(a, b)

    def assembled(self) -> sp.csr_matrix:
        """The twin-node stiffness as one sparse matrix (for the direct interface solve;
        one process only)."""
        sub = self.sub
        rows, cols, vals = sub.slots.matrix_triplets(False, lambda t: sub.types[t].S)
        n = self.n_gamma
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()

    # ---------------------------------------------------------------- loads and recovery
    def condensed_rhs(self, loads: Loads, prescribed: np.ndarray) -> np.ndarray:
        """``g = sum_e R_e^T (f_B - K_BI K_II^-1 f_I)`` plus the point loads on twin nodes,
        with ``prescribed`` on the fixed DOFs moved to the right-hand side.

        Only the elements whose type or loads changed since the last solve (of this object,
        or of the one it was remeshed from) are condensed again. :meth:`recover` then uses
        the same loads.
        """
        sub, s = self.sub, self.sub.slots
        el = self.loads = ElementLoads.lifted(sub.model, loads, prescribed, sub.fixed)
        packed = np.empty(s.n_slots)
        inner = el.inner(sub)
        todo = np.ones(len(sub.elements), dtype=bool) if self.condensed is None else \
            self.condensed.reuse(sub, el.flat, packed, inner)

        pieces = list(self._chunks(todo))
        solved = self._interior_solves(pieces, [self._interior_loads(t, ks) for t, ks in pieces])
        for (t, ks), X in zip(pieces, solved):
            T = sub.types[t]
            fB = el.flat[sub.entries(ks, T.B)]
            slots = (s.off[ks][:, None] + np.arange(s.nB[t])).ravel()
            packed[slots] = (fB - (T.K_BI @ X).T).ravel()
        self.recondensed = int(todo.sum())  # how many elements this solve condensed
        self.condensed = CondensedLoads.kept(sub, el.flat, packed, inner)
        g = s.sum_to_gamma(packed)
        tw = sub.interface
        point = el.point_f[tw.gamma_dofs[tw.local]]
        g += point if tw.owned is None else np.where(tw.owned, point, 0.0)
        return self.assemble(g)

    def recover(self, x: np.ndarray, todo: np.ndarray | None = None) -> np.ndarray:
        """Global displacements from the twin-node solution: each interior solved once;
        with ``todo`` (bool per element slot) only those elements' interiors, the others'
        left at zero.

        On several ranks, each recovers its own elements and the pieces are gathered, so
        every rank returns the whole field.
        """
        sub, s, tw = self.sub, self.sub.slots, self.sub.interface
        u = np.zeros(sub.model.n_dofs)
        u[tw.gamma_dofs[tw.local]] = x
        fixed, values = sub.fixed, self.loads.values
        u[fixed] = values[fixed]

        pieces = list(self._chunks(todo))
        rhs = [self._interior_loads(t, ks)
               # K_BI.T is K_IB as a CSC view: no copy of it is kept per type
               - sub.types[t].K_BI.T @ x[self._twin_slots(t, ks)].T
               for t, ks in pieces]
        for (t, ks), UI in zip(pieces, self._interior_solves(pieces, rhs)):
            u[sub.all_dofs[sub.entries(ks, sub.types[t].I)]] = UI.T  # distinct elements' DOFs
        if sub.comm.size > 1:
            mine = np.concatenate([tw.gamma_dofs[tw.local[tw.owned]]]
                                  + [g[sub.types[t].I] for g, t in zip(sub.gdofs, sub.etype)])
            pieces = sub.comm.allgather((mine, u[mine]))
            u = np.zeros(sub.model.n_dofs)
            u[fixed] = values[fixed]
            for idx, val in pieces:
                u[idx] = val
        return u

    def _twin_slots(self, t: int, ks) -> np.ndarray:
        """The twin DOFs of elements ks (all of type t) as (len(ks), n_B): a view for a run
        of slots, a gather for chosen ones."""
        s = self.sub.slots
        if isinstance(ks, range):
            return s.block(s.gidx, t, ks.start, len(ks))
        return s.gidx[s.off[ks][:, None] + np.arange(s.nB[t])]

    def _interior_loads(self, t: int, ks) -> np.ndarray:
        """Interior load vectors (n_I, len(ks)) of elements ks (all of type t), point loads on
        interior DOFs included (each such DOF lies in one element only)."""
        sub, el = self.sub, self.loads
        at = sub.entries(ks, sub.types[t].I)
        if not el.point_loads:
            return el.flat[at].T
        return (el.flat[at] + el.point_f[sub.all_dofs[at]]).T

    def _chunks(self, todo: np.ndarray | None = None):
        """(type, elements) pieces of at most CHUNK elements, each solved as one block of
        right-hand sides. With ``todo`` (bool per element slot), only those elements, as
        index arrays."""
        for t, b, m in self.sub.slots.blocks:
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
        types = self.sub.types
        order = sorted(range(len(pieces)), key=lambda k: -rhs[k].size)
        solved = map_threads(lambda k: types[pieces[k][0]].interior_solve(rhs[k]), order)
        out = [None] * len(pieces)
        for k, x in zip(order, solved):
            out[k] = x
        return out
