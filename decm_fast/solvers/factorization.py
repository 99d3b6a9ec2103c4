"""Sparse Cholesky factorization, the one place that picks the library (and the LU of the
coupled contact systems, :func:`factorize_lu`).

CHOLMOD through the ctypes binding of :mod:`.cholmod` when its shared library loads (it
releases the GIL, so distinct elements factorize in parallel threads); else CHOLMOD through
scikit-sparse; else scipy's SuperLU, with one warning. Dense matrices go to LAPACK.
"""

from __future__ import annotations

import logging
import warnings

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SingularMatrixError
from . import cholmod

log = logging.getLogger(__name__)

try:
    from sksparse.cholmod import CholmodNotPositiveDefiniteError
    from sksparse.cholmod import cholesky as sksparse_cholesky
except ImportError:  # pragma: no cover - exercised only without the extra
    sksparse_cholesky = None
    CholmodNotPositiveDefiniteError = None

BACKEND = "cholmod" if cholmod.AVAILABLE or sksparse_cholesky is not None else "superlu"

_warned = False


class CholeskyFactor:
    """A factorization of a symmetric positive definite sparse matrix; ``factor(b)`` solves
    for a vector or a block of columns."""

    def __init__(self, A, simplicial: bool = False):
        global _warned
        if not sp.issparse(A):  # the arrays (indptr, indices, data) of a sorted CSR
            n = len(A[0]) - 1
            if not (BACKEND == "cholmod" and cholmod.AVAILABLE):
                A = sp.csr_matrix((A[2], A[1], A[0]), shape=(n, n))
        else:
            n = A.shape[0]
        self.n = n
        if BACKEND == "cholmod" and cholmod.AVAILABLE:
            self._f = cholmod.CholmodFactor(A, simplicial)
            self._solve = self._f
        elif BACKEND == "cholmod":  # pragma: no cover - scikit-sparse without libcholmod.so.3
            try:
                self._f = sksparse_cholesky(sp.csc_matrix(A))
            except CholmodNotPositiveDefiniteError as e:
                raise SingularMatrixError(str(e)) from None
            _check_pivots(np.abs(self._f.D()))
            self._solve = self._f
        else:
            if not _warned:
                log.warning("CHOLMOD is not available: falling back to scipy's SuperLU, which "
                            "is slower; install libsuitesparse-dev and "
                            "pip install 'decm_fast[cholmod]'")
                _warned = True
            from scipy.sparse.linalg import splu

            try:
                self._f = splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A",
                               diag_pivot_thresh=0.0, options={"SymmetricMode": True})
            except RuntimeError as e:
                raise SingularMatrixError(str(e)) from None
            # without pivoting, U's diagonal holds the pivots of LDL'
            _check_pivots(np.abs(self._f.U.diagonal()))
            self._solve = self._f.solve

    def __call__(self, b: np.ndarray) -> np.ndarray:
        return self._solve(b)

    def keep_arrays(self) -> None:
        """Hold the factor as plain arrays where the backend allows it (the CHOLMOD
        binding's simplicial LDL': :meth:`.cholmod.CholmodFactor.keep_arrays`), the least memory
        for a factor that only solves from now on."""
        if isinstance(self._f, cholmod.CholmodFactor):
            self._f.keep_arrays()

    def inverse_form(self, b: np.ndarray) -> np.ndarray:
        """``b' A^-1 b`` for a block of columns ``b`` (n, m): from half a solve where the
        factor allows it (the CHOLMOD binding's simplicial LDL', as ``W' W`` with ``W =
        D^-1/2 L^-1 P b``), which cost two thirds of a full solve and its product on an
        element's twin-node block."""
        if isinstance(self._f, cholmod.CholmodFactor) and self._f.block_kernel:
            W = self._f.half_solve(b)
            return W.T @ W
        return np.asarray(b.T @ self._solve(b))


def _check_pivots(d: np.ndarray) -> None:
    """The same test of numerical singularity as the CHOLMOD binding's, on the pivots."""
    if len(d) and not d.min() >= cholmod.RCOND_MIN * d.max():
        raise SingularMatrixError(f"the matrix is numerically singular (pivot ratio "
                                  f"{d.min() / d.max():.1e} < {cholmod.RCOND_MIN:g})")


def factorize(A, simplicial: bool = False) -> CholeskyFactor:
    """Factorize the sparse SPD matrix ``A`` once; the result solves for any right-hand side.
    ``A`` is a scipy sparse matrix, or the arrays ``(indptr, indices, data)`` of a CSR with
    sorted columns (which the CHOLMOD binding takes without scipy's checks).
    ``simplicial`` (an element's interior) asks the CHOLMOD binding for a simplicial factor
    at any size (:class:`.cholmod.CholmodFactor`).

    Raises :class:`~decm_fast.errors.SingularMatrixError` when ``A`` is not positive
    definite, or numerically singular: a stiffness with a rigid-body motion left free
    factorizes with round-off pivots, which the pivot ratio shows."""
    return CholeskyFactor(A, simplicial)


def factorize_any(A):
    """:func:`factorize` for a sparse ``A``, dense Cholesky (LAPACK) for a dense one; either
    raises :class:`SingularMatrixError`, also on a numerically singular ``A``. Returns the
    solve function."""
    if sp.issparse(A):
        return factorize(A)
    try:
        c = sla.cho_factor(np.asarray(A))
    except np.linalg.LinAlgError as e:
        raise SingularMatrixError(str(e)) from None
    # a rigid-body motion left free factorizes with a round-off pivot rather than failing
    # (a piece the contact states no longer hold): the same pivot test as the sparse path
    _check_pivots(np.diag(c[0]) ** 2)
    return lambda b: sla.cho_solve(c, b)


def factorize_lu(A):
    """LU factorization of a general square matrix, sparse (SuperLU, fill-reducing order
    on A^T + A, which suits a nearly symmetric matrix) or dense (LAPACK). Raises
    :class:`SingularMatrixError` on a singular ``A``, or on a numerically singular one by
    the pivot test of the Cholesky paths (on the pivots of U). Returns the solve function."""
    if sp.issparse(A):
        try:
            lu = spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A")
        except RuntimeError as e:  # an exactly zero pivot
            raise SingularMatrixError(str(e)) from None
        _check_pivots(np.abs(lu.U.diagonal()))
        return lu.solve
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", sla.LinAlgWarning)  # an exactly zero pivot
            lu = sla.lu_factor(np.asarray(A), check_finite=False)
    except (np.linalg.LinAlgError, ValueError, sla.LinAlgWarning) as e:
        raise SingularMatrixError(str(e)) from None
    _check_pivots(np.abs(np.diag(lu[0])))
    return lambda b: sla.lu_solve(lu, b, check_finite=False)
