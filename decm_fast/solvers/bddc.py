"""The BDDC preconditioner of the twin-node problem (Dohrmann 2003): the preconditioner
conjugate gradients takes (PETSc's PC), built from a substructure's element operators.

One application is a scaled local Neumann solve per element, with the element's coarse DOFs
held, plus the coarse correction: the coarse problem, assembled from every element's coarse
stiffness over the coarse space (:mod:`.coarse_space`), solved once per set of element
operators. Each element's share of a twin DOF follows its diagonal of S (stiffness
scaling).

The coarse problem changes only in the rows of the coarse DOFs of the elements that
changed (a crack increment remeshes two or three): built again after such a change, it keeps
the factorization of the last coarse matrix factorized whole, ``A0``, and solves ``A = A0 +
E D E'`` (``E`` the columns of the changed rows, at most :data:`LOW_RANK_MAX` of them) by
Woodbury's identity (:class:`CoarseSolve`). It is a preconditioner's solve: its round-off
changes the iterations' path, never the tolerance the field meets.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .. import kernels as K
from ..kernels.substructure import bddc_finish_serial, bddc_local_serial
from .factorization import factorize
from .substructure import Substructure

# coarse DOFs whose rows changed since the last whole factorization, at most, for the
# low-rank update (and at most half of them): each costs a column of A0^-1 and the small
# system grows as its square
LOW_RANK_MAX = 96
# entries of the change below this fraction of the matrix's largest are its round-off (the
# same elements summed in another order), not a change
CHANGE_FLOOR = 1e-13
# the update's small system with a singular value past this, or under its inverse:
# factorized whole instead (where a singular matrix is refused)
COND_MAX = 1e8


class CoarseSolve:
    """``A^-1 b`` for the coarse matrix ``A``: from its own factorization, or, where ``A``
    differs from the matrix ``A0`` of ``previous``'s factorization in a few rows only, from
    that one and Woodbury's identity ``A^-1 = A0^-1 - W (I + D W_R)^-1 D A0^-1`` restricted
    to the rows ``R`` (``W = A0^-1 E``, ``D = (A - A0)[R, R]``). ``factorized``: whether this
    one factorized ``A`` whole."""

    def __init__(self, A: sp.csr_matrix, previous: CoarseSolve | None = None):
        self.update = None
        if previous is not None and previous.A0.shape == A.shape:
            self.A0, self.factor = previous.A0, previous.factor
            # the columns of A0^-1 found so far: a crack moving on within the elements
            # changed before needs no new ones
            self.columns = previous.columns
            self.update = self._low_rank(A)
        self.factorized = self.update is None
        if self.factorized:
            self.A0, self.factor, self.columns = A, factorize(A), {}

    def _low_rank(self, A: sp.csr_matrix):
        """(R, W, D, the small system's LU) of the update from A0 to A, or None where it
        does not pay or is not safe."""
        n = A.shape[0]
        dA = (A - self.A0).tocoo()
        big = np.abs(dA.data) > CHANGE_FLOOR * np.abs(A.data).max(initial=0.0)
        R = np.unique(dA.row[big])
        if len(R) > min(LOW_RANK_MAX, n // 2):  # low rank, or a factorization pays
            return None
        if not len(R):
            return R, np.zeros((n, 0)), np.zeros((0, 0)), None
        at = np.full(n, -1, dtype=np.int64)
        at[R] = np.arange(len(R))
        D = np.zeros((len(R), len(R)))  # every entry of the change lies in rows and columns R
        ok = at[dA.col] >= 0
        np.add.at(D, (at[dA.row[ok]], at[dA.col[ok]]), dA.data[ok])
        new = [int(i) for i in R if int(i) not in self.columns]
        if new:
            E = np.zeros((n, len(new)))
            E[new, np.arange(len(new))] = 1.0
            X = np.asarray(self.factor(E)).reshape(n, len(new))
            self.columns.update({i: X[:, k] for k, i in enumerate(new)})
        W = np.column_stack([self.columns[int(i)] for i in R])
        M = np.eye(len(R)) + D @ W[R]
        # M's eigenvalues are those of A0^-1 A on the changed rows' span: far from 1 either
        # way, A is as good as singular beside A0 (or the update would lose its digits)
        sv = np.linalg.svd(M, compute_uv=False) if np.isfinite(M).all() else np.array([0.0])
        if not (sv.min() >= 1.0 / COND_MAX and sv.max() <= COND_MAX):
            return None
        return R, W, D, sla.lu_factor(M)

    def __call__(self, b: np.ndarray) -> np.ndarray:
        x = self.factor(b)
        if self.update is None or not len(self.update[0]):
            return x
        R, W, D, lu = self.update
        return x - W @ sla.lu_solve(lu, D @ x[R])


class BDDC:
    """The BDDC preconditioner of a :class:`~.substructure.Substructure` as it is now
    (build it again when the substructure changes): its coarse space (``coarse``), the
    scaling ``weights`` per packed slot, and the coarse problem, factorized here (all
    ranks). ``previous``: the BDDC of the substructure before a change, whose coarse
    factorization the new coarse problem may keep (:class:`CoarseSolve`)."""

    def __init__(self, sub: Substructure, previous: BDDC | None = None):
        self.sub = sub
        self.coarse = sub.coarse
        s = sub.slots
        # stiffness scaling: each element's share of a twin DOF follows its diagonal of S
        diag = np.concatenate([np.zeros(0)] + [np.tile(np.diag(sub.types[t].S), m)
                                               for t, _, m in s.blocks])
        total = sub.interface.assemble(s.sum_to_gamma(diag))
        self.weights = diag / total[s.gidx]
        # each BLAS block's weights as (count, n_B), found once rather than at every iteration
        self._gemm_weights = [self.weights[blk.slots].reshape(blk.dofs.shape) for blk in s.gemm]
        self._local, self._finish = (K.bddc_local, K.bddc_finish) if s.threaded else \
            (bddc_local_serial, bddc_finish_serial)
        self.factor = CoarseSolve(self.coarse_matrix(),
                                  None if previous is None else previous.factor)

    def coarse_matrix(self) -> sp.csr_matrix:
        """The coarse problem: every element's ``Phi' S Phi`` summed over the coarse DOFs
        (of all ranks)."""
        sub = self.sub
        n = self.coarse.n_coarse
        parts = sub.comm.allgather(sub.slots.matrix_triplets(
            True, lambda t: sub.types[t].S_coarse))
        rows, cols, vals = (np.concatenate([p[k] for p in parts]) for k in range(3))
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()

    def precondition(self, r: np.ndarray) -> np.ndarray:
        """The BDDC preconditioner: scaled local Neumann solves plus the coarse correction."""
        sub, s = self.sub, self.sub.slots
        out = np.empty(s.n_slots)
        coarse = np.empty(len(s.pidx))
        for blk, W in zip(s.gemm, self._gemm_weights):
            T, G = blk.operators, blk.dofs
            RE = W * r[G]
            np.matmul(RE, T.Phi, out=coarse[blk.coarse_slots].reshape(len(G), T.c))
            Y = out[blk.slots].reshape(G.shape)
            Y[:, :T.p] = 0.0
            Y[:, T.p:] = RE[:, T.p:] @ T.Z
        if len(s.small):
            self._local(s.small, r, s.gidx, s.off, s.etype, self.weights, s.nB, s.nP, s.nC,
                        s.Z_flat, s.Z_off, s.PhiT_flat, s.Phi_off, s.poff, coarse, out)
        rP = sub.comm.allreduce(np.bincount(s.pidx, weights=coarse,
                                            minlength=self.coarse.n_coarse))
        uP = self.factor(rP)
        for blk, W in zip(s.gemm, self._gemm_weights):
            Y = out[blk.slots].reshape(blk.dofs.shape)
            Y += uP[blk.coarse] @ blk.operators.Phi.T
            Y *= W
        if len(s.small):
            self._finish(s.small, uP, s.off, s.pidx, s.poff, s.etype, self.weights, s.nB, s.nC,
                         s.PhiT_flat, s.Phi_off, out)
        return sub.interface.assemble(s.sum_to_gamma(out))


__all__ = ["BDDC", "CoarseSolve"]
