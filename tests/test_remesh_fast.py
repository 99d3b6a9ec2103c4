"""decm-fast after a remesh: what it keeps of the model before (the element types, the
condensed loads of the elements not meshed again) and what it rebuilds in whole-array
operations (the twin-node index) equal what a fresh solver of the new model builds."""

import numpy as np
import scipy.sparse as sp
from conftest import grid_scene, rel_max

import decm_fast as d
from decm_fast import kernels
from decm_fast.mesh import build_mesh
from decm_fast.mesh.cracks import CrackLayout, split_crack_nodes
from decm_fast.model import Model
from decm_fast.scene import workloads
from decm_fast.solvers import make_solver, slots
from decm_fast.solvers.carry_over import carried

OPTS = d.SolverOptions(method="decm-fast", tol=1e-12)
# the index arrays of a substructure, by part: its own, its interface's, its coarse space's
# and its packed layout's
INDEX = {None: ("elements", "etype"), "interface": ("gamma_dofs", "gamma_of", "local"),
         "coarse": ("primal_dofs", "primal_of"),
         "slots": ("gidx", "pidx", "off", "poff", "nB", "nP", "small")}


def model_of(scene):
    return Model(scene, build_mesh(scene))


def cracked(scene, model, cracks):
    """The model with the crack lines ``cracks`` ((a, b) pairs) meshed in, and the elements
    meshed again."""
    lines = tuple(np.array([a, b]) for a, b in cracks)
    tips = np.array([p for ab in cracks for p in ab])
    lay = CrackLayout(lines=lines, tips=tips, tip_size=0.0005, tip_zone=0.002,
                      line_size=0.002)
    unsplit = build_mesh(scene, lay, reuse=model.mesh)
    changed = [e for e in range(model.n_elements)
               if unsplit.elements[e].key != model.mesh.elements[e].key]
    return Model(scene, split_crack_nodes(unsplit, unsplit.crack_edges)[0]), changed


def assert_same_index(solver, fresh):
    """The remeshed solver's substructure and preconditioner against a fresh solver's."""
    sub, new = solver.sub, fresh.sub
    for part, names in INDEX.items():
        for name in names:
            a, b = (getattr(x if part is None else getattr(x, part), name) for x in (sub, new))
            assert a.dtype == b.dtype and np.array_equal(a, b), name
    s, f = sub.slots, new.slots
    assert s.blocks == f.blocks and s.gemm_blocks == f.gemm_blocks
    assert s.n_slots == f.n_slots and sub.n_gamma == new.n_gamma
    assert all(np.array_equal(a, b) for a, b in zip(sub.gdofs, new.gdofs, strict=True))
    assert np.abs(solver.bddc.weights - fresh.bddc.weights).max() < 1e-14


def crack_in(scene, row, col, dx=(0.004, 0.02), dy=(0.006, 0.008)):
    """A crack inside element (row, col), clear of its inclusion (R = 12.5 mm at the
    centre)."""
    x0, y0 = scene.grid.origin(row, col)
    return np.array([x0 + dx[0], y0 + dy[0]]), np.array([x0 + dx[1], y0 + dy[1]])


def test_remeshed_twin_node_index_and_condensed_loads_equal_a_fresh_solvers():
    """Two crack increments on a periodic 6 x 6 grid: after each, the twin-node index equals
    a fresh one exactly, only the remeshed elements are condensed again, and the solution
    equals the fresh solver's."""
    scene = workloads.periodic(6)
    model = model_of(scene)
    solver = make_solver(model, OPTS)
    u = solver.solve(model.loads(), model.prescribed())
    assert solver.schur.recondensed == model.n_elements
    a, b = crack_in(scene, 2, 3)
    steps = [[(a, b)], [(a, b + np.array([0.012, 0.0]))]]  # the crack, then it grows
    for cracks in steps:
        before = model
        model, changed = cracked(scene, model, cracks)
        assert changed
        solver.remesh(model, changed)
        fresh = make_solver(model, OPTS)
        assert_same_index(solver, fresh)
        # the first guess: the last field on the twin DOFs of the elements kept
        kept = np.ones(model.n_elements, dtype=bool)
        kept[changed] = False
        # the kept elements' stiffnesses taken over from the model before, not computed again
        e = int(np.flatnonzero(kept)[0])
        assert model.element_stiffnesses([e])[0] is before.element_stiffnesses([e])[0]
        assert np.array_equal(carried(solver.sub, u, before.mesh, kept),
                              full_field_guess(u, before, model, kept, fresh.sub))
        loads, prescribed = model.loads(), model.prescribed()
        g = solver.schur.condensed_rhs(loads, prescribed)
        assert solver.schur.recondensed == len(changed)
        assert rel_max(g, fresh.schur.condensed_rhs(loads, prescribed)) < 1e-12
        assert fresh.schur.recondensed == model.n_elements
        u = solver.solve(loads, prescribed)
        assert rel_max(u, fresh.solve(loads, prescribed)) < 1e-10


def full_field_guess(u, before, after, kept, sub):
    """The guess as the whole field carried element by element, read on the twin DOFs."""
    out = np.zeros(after.n_dofs)
    for e in np.flatnonzero(kept):
        out[after.mesh.element_dofs(e)] = u[before.mesh.element_dofs(e)]
    return out[sub.interface.gamma_dofs]


def test_two_remeshes_before_a_solve():
    """The guess then comes from the last solve's mesh, the elements remeshed by either
    remesh starting from zero."""
    scene = workloads.periodic(6)
    model = model_of(scene)
    solver = make_solver(model, OPTS)
    solver.solve(model.loads(), model.prescribed())
    for cracks in ([crack_in(scene, 2, 3)], [crack_in(scene, 2, 3), crack_in(scene, 4, 1)]):
        model, changed = cracked(scene, model, cracks)
        solver.remesh(model, changed)
    u = solver.solve(model.loads(), model.prescribed())
    assert rel_max(u, make_solver(model, OPTS).solve(model.loads(), model.prescribed())) < 1e-10


def test_kept_condensed_loads_follow_a_change_of_the_loads():
    """Solves at other load factors and a changed element on one solver: the elements whose
    loads (or type) changed are condensed again, and every solve equals a fresh one. A point
    load inside an element is condensed at every solve."""
    loads = [d.Load(kind="traction", edge="top", value=(1.0e3, -2.0e3)),
             d.Load(kind="point", at=(0.061, 0.071), force=(0.0, 30.0))]  # an interior
    scene = grid_scene(3, 3, mesh=0.008, radius=0.012, inclusion_size=0.004, loads=loads)
    model = model_of(scene)
    solver = make_solver(model, OPTS)
    for factor, kept in ((1.0, 0), (1.0, 8), (0.5, 5)):
        u = solver.solve(model.loads(factor), model.prescribed(factor))
        # the first solve condenses all; the same loads again keep all but the element with
        # the point load; half the loads keep the elements without any (the middle row)
        assert solver.schur.recondensed == model.n_elements - kept
        assert rel_max(u, make_solver(model, OPTS).solve(model.loads(factor),
                                                         model.prescribed(factor))) < 1e-10
    changed = model.set_material([0], "matrix", d.Material(E=2.0e6, nu=0.3))
    solver.update(changed)
    u = solver.solve(model.loads(0.5), model.prescribed(0.5))
    assert solver.schur.recondensed == 2  # the changed element, and the one with the point load
    assert rel_max(u, make_solver(model, OPTS).solve(model.loads(0.5),
                                                     model.prescribed(0.5))) < 1e-10


def test_lifted_loads_equal_the_element_by_element_sum():
    scene = workloads.cracked_periodic(4)  # the top driven in displacement
    model = model_of(scene)
    loads, prescribed = model.loads(0.7), model.prescribed(0.7)
    Ks = model.element_stiffnesses()
    ref = [f - Ks[e] @ prescribed[model.mesh.element_dofs(e)]
           if prescribed[model.mesh.element_dofs(e)].any() else f
           for e, f in enumerate(loads.element_f)]
    out = model.lifted_loads(loads, prescribed)
    assert sum(o is not f for o, f in zip(out, loads.element_f, strict=True)) == 4
    assert all(np.array_equal(o, r) for o, r in zip(out, ref, strict=True))


def test_small_element_kernels_in_threads_or_not_give_the_same_bits(monkeypatch):
    """The Numba kernels of the elements too few for a matrix product run in the calling
    thread below THREADED_WORK: the same arithmetic as in threads, the same displacements."""
    scene = workloads.random(3, seed=2)  # no two elements alike: all through the kernels
    runs = {}
    for work in (0, 10**12):
        monkeypatch.setattr(slots, "THREADED_WORK", work)
        model = model_of(scene)
        solver = make_solver(model, OPTS)
        assert len(solver.sub.slots.small) == model.n_elements
        assert solver.sub.slots.threaded == (work == 0)
        runs[work] = solver.solve(model.loads(), model.prescribed()), solver.history.iterations
    assert runs[0][1] == runs[10**12][1]
    assert np.array_equal(runs[0][0], runs[10**12][0])


def test_dense_to_csr_equals_scipy():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((40, 17))
    A[rng.random(A.shape) < 0.8] = 0.0
    A[0] = 0.0
    A[3, 4] = -0.0
    ref = sp.csr_matrix(A)
    ptr, idx, val = kernels.substructure.dense_to_csr(A)
    assert np.array_equal(ptr, ref.indptr) and np.array_equal(idx, ref.indices)
    assert np.array_equal(val, ref.data)
    ptr, idx, val = kernels.substructure.dense_to_csr(np.zeros((0, 3)))
    assert list(ptr) == [0] and len(idx) == len(val) == 0


def test_a_remeshed_coarse_problem_keeps_the_last_factorization_updated():
    """After a crack increment only the remeshed elements' coarse rows change: the coarse
    problem keeps the factorization it had, with a low-rank update (Woodbury), and solves
    as a fresh factorization of the new coarse matrix does."""
    from decm_fast.solvers.factorization import factorize

    scene = workloads.periodic(6)
    model = model_of(scene)
    solver = make_solver(model, OPTS)
    solver.solve(model.loads(), model.prescribed())
    before = solver.global_factorizations
    a, b = crack_in(scene, 2, 3)
    rng = np.random.default_rng(0)
    for cracks in ([(a, b)], [(a, b + np.array([0.012, 0.0]))]):
        model, changed = cracked(scene, model, cracks)
        solver.remesh(model, changed)
        coarse = solver.bddc.factor
        assert not coarse.factorized and len(coarse.update[0]) > 0
        A = solver.bddc.coarse_matrix()
        r = rng.standard_normal(A.shape[0])
        assert rel_max(coarse(r), factorize(A)(r)) < 1e-10
    assert solver.global_factorizations == before  # no coarse problem factorized whole
    u = solver.solve(model.loads(), model.prescribed())
    assert rel_max(u, make_solver(model, OPTS).solve(model.loads(), model.prescribed())) < 1e-10


def test_the_coarse_update_gives_way_to_a_factorization():
    """Many rows changed, or a change that leaves the matrix singular: factorized whole
    (where the factorization's own checks judge it)."""
    from decm_fast.solvers.bddc import LOW_RANK_MAX, CoarseSolve

    n = 3 * LOW_RANK_MAX
    A0 = sp.diags([-np.ones(n - 1), 2.05 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsr()
    base = CoarseSolve(A0)
    few = A0 + sp.csr_matrix(([0.5, 0.25, 0.25], ([3, 3, 4], [3, 4, 3])), shape=(n, n))
    upd = CoarseSolve(few, base)
    assert not upd.factorized and list(upd.update[0]) == [3, 4]
    b = np.arange(n, dtype=float)
    assert rel_max(few @ upd(b), b) < 1e-12
    many = A0 + sp.identity(n, format="csr")
    assert CoarseSolve(many, base).factorized
    # the last row's diagonal taken to where the matrix is singular
    e = np.zeros(n)
    e[-1] = 1.0
    x = base(e)
    singular = A0 - sp.csr_matrix(([1.0 / x[-1]], ([n - 1], [n - 1])), shape=(n, n))
    assert np.linalg.eigvalsh(singular.toarray())[0] < 1e-12
    assert CoarseSolve(singular, base).factorized
