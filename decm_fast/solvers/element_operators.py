"""The dense operators of one element type of a substructure.

Eliminating an element's interior DOFs ``I`` gives its Schur complement
``S = K_BB - K_BI K_II^-1 K_IB``, a dense matrix on its twin-node DOFs ``B``; the BDDC
preconditioner needs, besides, the inverse ``Z`` of its dual block with the coarse DOFs
held, the coarse basis ``Phi`` and the coarse stiffness ``Phi' S Phi``
(:func:`decm_fast.kernels.element_operators`). The operators of a batch of types live in one
:class:`OperatorStore`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .. import kernels as K
from ..errors import SingularMatrixError
from ..kernels.substructure import dense_to_csr
from .cholmod import RCOND_MIN
from .coarse_space import edge_constraints, pattern_sizes
from .factorization import factorize
from .interface import DUAL, INTERIOR, PRIMAL


def starts(sizes: np.ndarray) -> np.ndarray:
    """Where each of consecutive pieces of ``sizes`` begins (int64)."""
    return np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)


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
        self.S_off = starts(nB * nB)
        self.Z_off = starts(nD * nD)
        self.Phi_off = starts(nC * nB)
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


class ElementTypeOperators:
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

    def move_to(self, store: OperatorStore, slot: int) -> None:
        """Copy the operators into slot ``slot`` of ``store`` and keep its views."""
        S, Z, PhiT = store.views(slot)
        S[...], Z[...], PhiT[...] = self.S, self.Z, self.Phi.T
        self.S, self.Z, self.Phi, self.store, self.slot = S, Z, PhiT.T, store, slot

    def interior_solve(self, F: np.ndarray) -> np.ndarray:
        """``K_II^-1 F`` for a block of right-hand sides (one column per element)."""
        if self.factor is None or F.shape[1] == 0:
            return np.zeros_like(F)
        return self.factor(F)
