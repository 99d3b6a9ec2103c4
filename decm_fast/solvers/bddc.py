"""The BDDC preconditioner of the twin-node problem (Dohrmann 2003): the preconditioner
conjugate gradients takes (PETSc's PC), built from a substructure's element operators.

One application is a scaled local Neumann solve per element, with the element's coarse DOFs
held, plus the coarse correction: the coarse problem, assembled from every element's coarse
stiffness over the coarse space (:mod:`.coarse_space`), factorized once per set of element
operators. Each element's share of a twin DOF follows its diagonal of S (stiffness
scaling).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .. import kernels as K
from ..kernels.substructure import bddc_finish_serial, bddc_local_serial
from .factorization import factorize
from .substructure import Substructure


class BDDC:
    """The BDDC preconditioner of a :class:`~.substructure.Substructure` as it is now
    (build it again when the substructure changes): its coarse space (``coarse``), the
    scaling ``weights`` per packed slot, and the coarse problem, factorized here (all
    ranks)."""

    def __init__(self, sub: Substructure):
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
        self.factor = factorize(self.coarse_matrix())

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
