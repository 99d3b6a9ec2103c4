"""Sparse Cholesky factorization: CHOLMOD when scikit-sparse is installed, SuperLU otherwise."""

from __future__ import annotations

import logging

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

log = logging.getLogger(__name__)

try:
    from sksparse.cholmod import CholmodNotPositiveDefiniteError
    from sksparse.cholmod import cholesky as _cholesky

    BACKEND = "cholmod"
except ImportError:  # pragma: no cover - exercised only without the extra
    _cholesky = None
    CholmodNotPositiveDefiniteError = None
    BACKEND = "superlu"

_warned = False


class SingularMatrixError(RuntimeError):
    """The matrix to factorize is singular or not positive definite."""


class Factor:
    """A factorization of a symmetric positive definite matrix; ``factor(b)`` solves."""

    def __init__(self, A: sp.spmatrix):
        global _warned
        A = sp.csc_matrix(A)
        self.n = A.shape[0]
        if BACKEND == "cholmod":
            try:
                self._f = _cholesky(A)
            except CholmodNotPositiveDefiniteError as e:
                raise SingularMatrixError(str(e)) from None
            self._solve = self._f
        else:
            if not _warned:
                log.warning("scikit-sparse (CHOLMOD) is not installed: falling back to scipy's "
                            "SuperLU, which is slower; pip install 'decm_fast[cholmod]'")
                _warned = True
            from scipy.sparse.linalg import splu

            try:
                self._f = splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                               options={"SymmetricMode": True})
            except RuntimeError as e:
                raise SingularMatrixError(str(e)) from None
            self._solve = self._f.solve

    def __call__(self, b: np.ndarray) -> np.ndarray:
        return self._solve(b)


def factorize(A: sp.spmatrix) -> Factor:
    """Factorize ``A`` once; the returned object solves for any right-hand side."""
    return Factor(A)


def factorize_any(A):
    """:func:`factorize` for a sparse ``A``, dense Cholesky (LAPACK) for a dense one; either
    raises :class:`SingularMatrixError`. Returns the solve function."""
    if sp.issparse(A):
        return factorize(A)
    try:
        c = sla.cho_factor(np.asarray(A))
    except np.linalg.LinAlgError as e:
        raise SingularMatrixError(str(e)) from None
    return lambda b: sla.cho_solve(c, b)
