"""The solver protocol and the run model: every method built from a model, updated element by
element when the model changes, and equal to a fresh solve of the changed model."""

import numpy as np
import pytest
from conftest import grid_scene, rel_max

import decm_fast as d
from decm_fast.contact import PairProblem
from decm_fast.mesh import build_mesh, split_twins
from decm_fast.model import Model
from decm_fast.scene import workloads
from decm_fast.solvers import SOLVERS, make_solver

SOFT = d.Material(E=2.0e6, nu=0.3)  # a tenth of the matrix: a damaged element


def model_of(scene):
    return Model(scene, build_mesh(scene))


def solve_fresh(model, options):
    return make_solver(model, options).solve(model.loads(), model.prescribed())


def test_every_method_is_a_registered_solver():
    assert set(SOLVERS) == set(d.scene.METHODS)
    for name, cls in SOLVERS.items():
        assert cls.name == name and issubclass(cls, d.Solver) and cls.description


@pytest.mark.parametrize("method", ["decm-fast", "decm-direct", "monolithic"])
def test_update_refactorizes_the_changed_element_only(method):
    # a periodic 8 x 8 grid: 9 element types; one interior element goes soft
    scene = workloads.periodic(8)
    model = model_of(scene)
    opts = d.SolverOptions(method=method, tol=1e-12)
    solver = make_solver(model, opts)
    u0 = solver.solve(model.loads(), model.prescribed())
    if method != "monolithic":
        assert solver.factorizations == 9
    e = model.mesh.element_index(3, 4)
    changed = model.set_material([e], "matrix", SOFT)
    assert changed == [e] and model.distinct_elements() == 2
    done = solver.update(changed)
    assert done.elements == (e,)
    if method == "monolithic":
        # no element factorizations to keep: its one matrix of the whole mesh again
        assert (done.factorizations, done.global_factorizations) == (1, 0)
    else:
        # the element's new stiffness: one new type, one factorization; and the global
        # problem built from the elements: decm-direct's assembled interface factorized
        # again, BDDC's coarse problem updated in that element's rows (no factorization)
        assert (done.factorizations, done.global_factorizations) == \
            (1, 0 if method == "decm-fast" else 1)
        assert len(solver.sub.types) == 10
    u1 = solver.solve(model.loads(), model.prescribed())
    fresh = solve_fresh(model, opts)
    assert rel_max(u1, fresh) < 1e-10
    assert rel_max(u1, u0) > 1e-3  # the change matters


def test_decm_update_refactorizes_the_changed_element_only():
    scene = grid_scene(3, 3, mesh=0.01, radius=0.012, inclusion_size=0.004)
    model = model_of(scene)
    opts = d.SolverOptions(method="decm", tol=1e-10)
    solver = make_solver(model, opts)
    solver.solve(model.loads(), model.prescribed())
    assert solver.factorizations == 2  # one mesh, two Dirichlet patterns
    e = model.mesh.element_index(1, 1)
    # half the stiffness, as a secant update might: the paper's scheme diverges when
    # neighbouring elements differ much more than that (a contrast of 10 already does)
    done = solver.update(model.set_material([e], "matrix", d.Material(E=1.0e7, nu=0.3)))
    assert done.factorizations == 1 and done.global_factorizations == 0
    assert solver.stab.n_factorizations == 3
    u1 = solver.solve(model.loads(), model.prescribed())
    assert rel_max(u1, solve_fresh(model, opts)) < 1e-10
    assert rel_max(u1, solve_fresh(model, d.SolverOptions(method="monolithic"))) < 1e-8


def test_a_changed_material_equals_the_same_scene_with_that_element_overridden():
    base = grid_scene(3, 3, mesh=0.01)
    model = model_of(base)
    model.set_material([model.mesh.element_index(0, 2)], "matrix", SOFT)
    mats = {**base.materials, "soft": SOFT}
    other = d.Scene(**{**base.__dict__, "materials": mats, "elements": d.Elements(
        material="matrix", override=(d.ElementOverride(material="soft", rows=(0,), cols=(2,)),))})
    opts = d.SolverOptions(method="monolithic")
    assert rel_max(solve_fresh(model, opts), solve_fresh(model_of(other), opts)) < 1e-12


def test_changing_back_reuses_the_old_factorization():
    model = model_of(workloads.periodic(4))
    solver = make_solver(model, d.SolverOptions(method="decm-fast"))
    e = model.mesh.element_index(1, 2)
    solver.update(model.set_material([e], "matrix", SOFT))
    # back to the scene's matrix: the element rejoins its old type, nothing to factorize
    done = solver.update(model.set_material([e], "matrix", model.scene.materials["matrix"]))
    assert done.factorizations == 0 and len(solver.sub.types) == 9


def test_model_changes_only_the_named_element():
    model = model_of(grid_scene(2, 2, mesh=0.01))
    before = model.element_stiffnesses()
    e = 3
    assert model.set_material([e], "matrix", model.scene.materials["matrix"]) == []
    model.set_material([e], "matrix", SOFT)
    after = model.element_stiffnesses()
    assert abs(after[e] - 0.1 * before[e]).max() < 1e-9 * abs(before[e]).max()
    assert all(after[k] is before[k] for k in range(3))  # the others keep their matrices
    with pytest.raises(d.SceneError, match="unknown material"):
        model.set_material([0], "concrete", SOFT)
    with pytest.raises(d.SceneError, match="elements = 7"):
        model.set_material([7], "matrix", SOFT)


def test_thermal_loads_follow_the_changed_element():
    mats = {"matrix": d.Material(E=2e7, nu=0.3, alpha=1e-5)}
    scene = grid_scene(2, 2, mesh=0.01, materials=mats,
                       loads=[d.Load(kind="temperature", delta=10.0)])
    model = model_of(scene)
    f0 = model.loads().element_f
    model.set_material([1], "matrix", d.Material(E=2e7, nu=0.3, alpha=2e-5))
    f1 = model.loads().element_f
    assert np.allclose(f1[1], 2 * f0[1]) and all(f1[k] is f0[k] for k in (0, 2, 3))


def test_result_keeps_the_material_state_of_its_step():
    scene = grid_scene(2, 2, mesh=0.01)
    res = d.solve(scene, method="monolithic")
    stress = res.stress.copy()
    res.model.set_material([0], "matrix", SOFT)
    again = res.at_step(-1)  # a new view of the same step: its stresses use the step's state
    assert np.array_equal(again.stress, stress)
    assert np.array_equal(again.reactions, res.reactions)


def test_pair_problem_recondenses_the_groups_of_the_changed_elements():
    scene = d.load_scene(d.shipped_scene("contact_masonry_wall"))
    mesh, pairs = split_twins(build_mesh(scene), scene)
    model = Model(scene, mesh)
    opts = d.SolverOptions(method="decm-fast", tol=1e-12)
    prob = PairProblem(model, pairs, opts)
    solves = prob.condensing_solves
    e = mesh.element_index(1, 1)
    done = prob.update(model.set_material([e], "block", SOFT))
    assert done.elements == (e,) and done.factorizations == 1
    # every side of the wall is relaxed: each element is its own bonded group, so only the
    # changed element's pair DOFs are condensed again
    group = prob.group == prob.element_group[e]
    assert prob.condensing_solves - solves == group.sum()
    fresh = PairProblem(model, pairs, opts)
    S, F = np.asarray(prob.S), np.asarray(fresh.S)
    assert np.abs(S - F).max() < 1e-8 * np.abs(F).max()
    assert rel_max(prob.r0_full, fresh.r0_full) < 1e-8


@pytest.mark.parametrize("method", ["decm-fast", "decm-direct", "monolithic"])
def test_remesh_factorizes_the_remeshed_element_only(method):
    """A crack cut into one interior element of a periodic 8 x 8 grid: the solver moves to
    the new model (new mesh, new numbering), factorizing that element alone, and solves as a
    fresh solver of the new model does."""
    from decm_fast.mesh.cracks import CrackLayout, split_crack_nodes

    scene = workloads.periodic(8)
    model = model_of(scene)
    opts = d.SolverOptions(method=method, tol=1e-12)
    solver = make_solver(model, opts)
    solver.solve(model.loads(), model.prescribed())
    before = solver.factorizations
    x0, y0 = scene.grid.origin(3, 4)
    # inside the element, clear of its inclusion (R = 12.5 mm at the centre)
    a, b = np.array([x0 + 0.004, y0 + 0.006]), np.array([x0 + 0.02, y0 + 0.008])
    lay = CrackLayout(lines=(np.array([a, b]),), tips=np.array([a, b]), tip_size=0.0005,
                      tip_zone=0.002, line_size=0.002)
    unsplit = build_mesh(scene, lay, reuse=model.mesh)
    changed = [e for e in range(model.n_elements)
               if unsplit.elements[e].key != model.mesh.elements[e].key]
    e = model.mesh.element_index(3, 4)
    assert changed == [e]
    cracked = Model(scene, split_crack_nodes(unsplit, unsplit.crack_edges)[0])
    assert cracked.n_dofs > model.n_dofs
    done = solver.remesh(cracked, changed)
    assert done.elements == (e,) and done.factorizations == 1
    assert solver.factorizations == before + 1
    if method != "monolithic":  # the assembled interface again; the coarse problem updated
        assert done.global_factorizations == (0 if method == "decm-fast" else 1)
    u = solver.solve(cracked.loads(), cracked.prescribed())
    assert rel_max(u, solve_fresh(cracked, opts)) < 1e-10


def test_element_types_build_each_new_key_once_and_drop_the_unused():
    """The one type cache of the condensed solvers (the sweeps' and the substructure's)."""
    from decm_fast.solvers.element_types import ElementTypes

    keys = ["a", "b", "a", "c", "b"]  # the type key of each of five elements
    made = []
    cache = ElementTypes(lambda e: keys[e])
    reps = cache.new(range(5))
    assert reps == [0, 1, 3] and cache.new(range(5), order=lambda e: -e) == [3, 1, 0]
    built = cache.build(reps, lambda k, e: made.append(e) or f"T{keys[e]}")
    assert built == ["Ta", "Tb", "Tc"] and sorted(made) == [0, 1, 3]
    assert cache.arrange(range(5)).tolist() == [0, 1, 0, 2, 1]
    assert cache.types == ["Ta", "Tb", "Tc"]
    keys[3] = "a"  # element 3 changes to a type met before: nothing to build, "c" goes
    assert cache.new([3]) == []
    assert cache.arrange(range(5)).tolist() == [0, 1, 0, 0, 1] and len(cache) == 2
    keys[1] = "d"  # a new type for element 1 only
    assert cache.new(range(5)) == [1]
    # a remeshed model's cache starts from the types of the one before
    assert ElementTypes(lambda e: keys[e], reuse=cache).new(range(5)) == [1]
    assert ElementTypes(lambda e: keys[e], reuse=cache)["a"] == "Ta"


def test_decm_fast_solves_many_columns_direct_as_its_conjugate_gradients_do(monkeypatch):
    # a condensation onto pairs: DOFs on element sides prescribed, one column each. From
    # MANY_COLUMNS columns on decm-fast factorizes the assembled twin-node operator once
    # (and again after an update); the fields equal its conjugate gradients' and the
    # monolithic solve's
    from decm_fast.solvers import fast
    scene = workloads.periodic(4)
    model = model_of(scene)
    x = model.mesh.points[:, 0]
    side = np.flatnonzero(np.isclose(x, 0.5 * x.max()))  # the grid's middle line
    P = np.sort(np.concatenate([2 * side, 2 * side + 1]))
    fixed = model.fixed.copy()
    fixed[P] = True
    rng = np.random.default_rng(7)
    cols = np.zeros((model.n_dofs, fast.MANY_COLUMNS))
    cols[P] = rng.standard_normal((len(P), cols.shape[1]))
    opts = d.SolverOptions(method="decm-fast", tol=1e-12)
    solver = make_solver(model, opts, fixed=fixed)
    mono = make_solver(model, d.SolverOptions(method="monolithic"), fixed=fixed)
    before = solver.global_factorizations
    many = solver.solve_many(cols, P)
    assert solver.global_factorizations == before + 1  # the assembled operator, once
    R = model.reactions(many, None, dofs=P)
    assert rel_max(R, model.reactions(mono.solve_many(cols, P), None, dofs=P)) < 1e-9
    monkeypatch.setattr(fast, "MANY_COLUMNS", 10**9)  # the conjugate gradients' way
    cg = solver.solve_many(cols, P)
    assert rel_max(R, model.reactions(cg, None, dofs=P)) < 1e-9
    monkeypatch.undo()
    # an update makes a new operator: factorized again, the fields follow the change
    e = model.mesh.element_index(1, 1)
    solver.update(model.set_material([e], "matrix", SOFT))
    mono = make_solver(model, d.SolverOptions(method="monolithic"), fixed=fixed)
    R1 = model.reactions(solver.solve_many(cols, P), None, dofs=P)
    assert rel_max(R1, model.reactions(mono.solve_many(cols, P), None, dofs=P)) < 1e-9
    assert rel_max(R1, R) > 1e-3
