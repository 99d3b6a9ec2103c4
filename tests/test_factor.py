"""The factorization wrapper: CHOLMOD, and the SuperLU fallback with its single warning."""

import logging

import numpy as np
import pytest
import scipy.sparse as sp

from decm_fast.solvers import factorization as factor


def spd(n=60, seed=0):
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=0.1, random_state=rng)
    return (A @ A.T + n * sp.eye(n)).tocsc()


@pytest.mark.parametrize("backend", ["cholmod", "superlu"])
def test_factor_solves(backend, monkeypatch, caplog):
    monkeypatch.setattr(factor, "BACKEND", backend)
    monkeypatch.setattr(factor, "_warned", False)
    A = spd()
    b = np.arange(A.shape[0], dtype=float)
    with caplog.at_level(logging.WARNING, logger="decm_fast"):
        f1 = factor.factorize(A)
        f2 = factor.factorize(A)
    assert np.abs(A @ f1(b) - b).max() < 1e-10 * np.abs(b).max()
    assert np.array_equal(f1(b), f2(b))
    warnings = [r for r in caplog.records if "SuperLU" in r.getMessage()]
    # the fallback says so once, however many matrices it factorizes
    assert len(warnings) == (1 if backend == "superlu" else 0)


def test_singular_matrix_is_reported():
    A = sp.csc_matrix(np.array([[1.0, 1.0], [1.0, 1.0]]))
    with pytest.raises(factor.SingularMatrixError):
        factor.factorize(A)
