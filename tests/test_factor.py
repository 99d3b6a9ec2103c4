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


# ------------------------------------------------------------------ the ctypes CHOLMOD binding
from concurrent.futures import ThreadPoolExecutor  # noqa: E402

from conftest import grid_scene  # noqa: E402

from decm_fast.contact.pair_system import BorderedPairSystem  # noqa: E402
from decm_fast.contact.ties import tie_groups  # noqa: E402
from decm_fast.errors import SingularMatrixError  # noqa: E402
from decm_fast.mesh import build_mesh  # noqa: E402
from decm_fast.model import Model  # noqa: E402
from decm_fast.solvers import cholmod  # noqa: E402


def test_cholmod_binding_against_a_dense_factorization():
    assert cholmod.AVAILABLE
    A = spd(80, seed=4)
    dense = A.toarray()
    rng = np.random.default_rng(5)
    b, B = rng.normal(size=80), rng.normal(size=(80, 7))
    f = cholmod.CholmodFactor(A)
    assert np.abs(f(b) - np.linalg.solve(dense, b)).max() < 1e-12 * np.abs(f(b)).max()
    X = f(B)
    assert X.shape == (80, 7)
    assert np.abs(X - np.linalg.solve(dense, B)).max() < 1e-12 * np.abs(X).max()


def test_cholmod_binding_refuses_singular_matrices():
    with pytest.raises(SingularMatrixError, match="not positive definite"):
        cholmod.CholmodFactor(sp.csr_matrix(np.array([[1.0, 1.0], [1.0, 1.0]])))
    # a floating element's stiffness: its rigid-body modes give round-off pivots, not zeros
    scene = grid_scene(1, 1, mesh=0.01)
    K = Model(scene, build_mesh(scene)).element_stiffnesses()[0]
    with pytest.raises(SingularMatrixError, match="numerically singular"):
        cholmod.CholmodFactor(K)
    # node 0 held, and node 1 (further along the bottom side) held vertically: restrained
    keep = np.setdiff1d(np.arange(K.shape[0]), [0, 1, 3])
    f = cholmod.CholmodFactor(K[keep][:, keep])
    assert f.rcond > 1e-8


def test_element_factor_blocks_against_cholmod_and_a_dense_solve():
    """An element interior's factor (``simplicial``): a block of right-hand sides goes to the
    Numba LDL' kernel on the factor's arrays, fewer to CHOLMOD; both agree with a dense
    solve. On a 3,000-DOF element CHOLMOD left to itself picks a supernodal factor (whose
    arrays the kernel does not read), and the element factor is simplicial all the same."""
    scene = grid_scene(1, 1, mesh=0.0012)
    K = Model(scene, build_mesh(scene)).element_stiffnesses()[0]
    keep = np.setdiff1d(np.arange(K.shape[0]), [0, 1, 3])  # as above: restrained
    A = K[keep][:, keep].tocsr()
    assert A.shape[0] > 2000
    auto, element = cholmod.CholmodFactor(A), cholmod.CholmodFactor(A, simplicial=True)
    assert cholmod.LAYOUT  # CHOLMOD 3.0, as the set-up installs it
    assert not auto.block_kernel and element.block_kernel
    rng = np.random.default_rng(7)
    B = rng.normal(size=(A.shape[0], cholmod.BLOCK_MIN))
    few = B[:, :3]
    dense = np.linalg.solve(A.toarray(), B)
    for f in (auto, element):
        X = f(B)
        assert np.abs(X - dense).max() < 1e-9 * np.abs(dense).max()
        assert np.abs(f(few) - dense[:, :3]).max() < 1e-9 * np.abs(dense).max()
    # the kernel and CHOLMOD's own solve of the same factor: the same numbers but round-off
    assert np.abs(element(B) - element.cholmod_solve(B)).max() < 1e-13 * np.abs(dense).max()
    # any layout of the block
    assert np.array_equal(element(np.asfortranarray(B)), element(np.ascontiguousarray(B)))


def test_a_factor_kept_as_arrays_solves_as_before():
    # an element interior's factor, once CHOLMOD's own is freed (keep_arrays): one column,
    # a few and a block go through the kernels, with CHOLMOD's answers but round-off
    A = spd(150, seed=8).tocsr()
    f = cholmod.CholmodFactor(A, simplicial=True)
    rng = np.random.default_rng(10)
    b, few, block = rng.normal(size=150), rng.normal(size=(150, 3)), \
        rng.normal(size=(150, cholmod.BLOCK_MIN))
    before = [f(b), f(b[:, None]), f(few), f(block)]
    f.keep_arrays()
    after = [f(b), f(b[:, None]), f(few), f(block)]
    for x, y in zip(before, after):
        assert x.shape == y.shape
        assert np.abs(x - y).max() < 1e-13 * np.abs(x).max()
    with pytest.raises(RuntimeError, match="freed"):
        f.cholmod_solve(b)


@pytest.mark.parametrize("backend", ["cholmod", "superlu"])
def test_inverse_form_against_a_dense_solve(backend, monkeypatch):
    """``b' A^-1 b`` of a block with zero rows, as an element's ``K_IB`` has: from half a
    solve on the CHOLMOD binding's simplicial factor (the rows that stay zero left out), from
    a whole solve elsewhere; the same numbers but round-off."""
    monkeypatch.setattr(factor, "BACKEND", backend)
    monkeypatch.setattr(factor, "_warned", True)
    A = spd(120, seed=3).tocsr()
    rng = np.random.default_rng(9)
    B = np.zeros((120, 20))
    B[rng.choice(120, 25, replace=False)] = rng.normal(size=(25, 20))
    ref = B.T @ np.linalg.solve(A.toarray(), B)
    f = factor.factorize((A.indptr, A.indices, A.data), simplicial=True)
    G = f.inverse_form(np.asfortranarray(B))
    assert G.shape == (20, 20)
    assert np.abs(G - ref).max() < 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("backend", ["cholmod", "superlu"])
def test_every_backend_refuses_a_floating_element(backend, monkeypatch):
    monkeypatch.setattr(factor, "BACKEND", backend)
    monkeypatch.setattr(factor, "_warned", True)
    scene = grid_scene(1, 1, mesh=0.01)
    K = Model(scene, build_mesh(scene)).element_stiffnesses()[0]
    with pytest.raises(SingularMatrixError, match="singular"):
        factor.factorize(K)


def test_cholmod_binding_in_parallel_threads_gives_the_serial_answers():
    mats = [spd(300, seed=s) for s in range(8)]
    b = np.ones(300)
    serial = [cholmod.CholmodFactor(A)(b) for A in mats]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda A: cholmod.CholmodFactor(A)(b), mats))
    assert all(np.array_equal(s, t) for s, t in zip(serial, threaded))


# ------------------------------------------------------------------ the bordered pair system
def _tied_reference(S, root, off, F, r0, held, held_values):
    """The pair system under ties, assembled and solved afresh (dense)."""
    n = len(root)
    _, T = np.unique(root, return_inverse=True)
    m = T.max() + 1
    G = np.zeros((m, n))
    G[T, np.arange(n)] = 1.0
    known = np.zeros(m, dtype=bool)
    known[T[held]] = True
    v = np.zeros(m)
    v[T[held]] = held_values[held] - off[held]
    A = G @ S @ G.T
    b = G @ (F - r0 - S @ off)
    f = ~known
    v[f] = np.linalg.solve(A[np.ix_(f, f)], b[f] - A[np.ix_(f, known)] @ v[known])
    return G.T @ v + off


def test_bordered_pair_system_against_fresh_factorizations():
    # 30 groups of copies (pairs, and four copies at cross points), one group held by a
    # support; each state releases some ties and the bordered solve must match a fresh
    # factorization of that state's system, as components appear and go
    rng = np.random.default_rng(7)
    sizes = rng.choice([2, 2, 2, 4], size=30)
    group_of = np.repeat(np.arange(30), sizes)
    n = len(group_of)
    Q = rng.normal(size=(n, n))
    S = Q @ Q.T + n * np.eye(n)
    held = group_of == 0
    held_values = np.where(held, 1e-3, 0.0)
    ties = [(i, i + 1) for i in range(n - 1) if group_of[i] == group_of[i + 1]]
    ii, jj = np.array(ties).T
    system = BorderedPairSystem(S, held, group_of, max_components=64)
    assert system.ok and system.factorizations == 1
    F, r0 = rng.normal(size=n), rng.normal(size=n)
    for trial in range(12):
        keep = rng.random(len(ties)) > (0.3 if trial % 3 else 0.0)
        keep |= held[ii] & held[jj]  # the held group stays whole
        # tangential offsets of sticking pairs; the held copies have none
        oo = np.where(held[ii[keep]], 0.0, rng.normal(size=keep.sum()) * 1e-4)
        root, off = tie_groups(n, ii[keep], jj[keep], oo)
        u = system.solve(root, off, F, r0, held_values)
        ref = _tied_reference(S, root, off, F, r0, held, held_values)
        assert u is not None
        assert np.abs(u - ref).max() < 1e-10 * np.abs(ref).max(), trial
    assert system.factorizations == 1  # never refactorized
