"""decm-fast (BDDC-preconditioned CG on the twin-node problem) and decm-direct."""

from pathlib import Path

import numpy as np
import pytest
from conftest import grid_scene, in_numba_threads, rel_max

import decm_fast as d
from decm_fast.mesh import build_mesh
from decm_fast.model import Model
from decm_fast.scene import workloads
from decm_fast.solvers import coarse_space, slots, substructure

TOL = 1e-8
FAST = ("decm-fast", "decm-direct")


def agree(scene, method, **kw):
    ref = d.solve(scene, method="monolithic")
    res = d.solve(scene, method=method, tol=TOL, check=False, **kw)
    return res, rel_max(res.displacement, ref.displacement)


@pytest.mark.parametrize("method", FAST)
@pytest.mark.parametrize("edge,at", [("bottom", (0.0, 0.15)), ("top", (0.15, 0.0)),
                                     ("left", (0.15, 0.15)), ("right", (0.0, 0.15))])
def test_equals_monolithic_for_each_support_edge(method, edge, at):
    scene = grid_scene(3, 3, mesh=0.008, edge=edge, radius=0.012, inclusion_size=0.004,
                       loads=[d.Load(kind="point", at=at, force=(300.0, 200.0))])
    res, err = agree(scene, method)
    assert err < TOL


@pytest.mark.parametrize("method", FAST)
def test_equals_monolithic_on_non_uniform_grid_with_all_loads(method):
    mats = {"matrix": d.Material(E=2e7, nu=0.3, alpha=1e-5),
            "stiff": d.Material(E=2e10, nu=0.3, alpha=3e-6)}
    loads = [d.Load(kind="traction", edge="top", value=(1.0e3, -2.0e3)),
             d.Load(kind="body", value=(0.0, -2.4e4)),
             d.Load(kind="temperature", delta=15.0),
             d.Load(kind="point", at=(0.05, 0.05), force=(40.0, 0.0)),   # cross point
             d.Load(kind="point", at=(0.061, 0.071), force=(0.0, 30.0))]  # element interior
    scene = grid_scene(3, 3, widths=(0.03, 0.05, 0.04), heights=(0.02, 0.06, 0.03),
                       mesh=0.006, loads=loads, materials=mats)
    res, err = agree(scene, method)
    assert err < TOL


@pytest.mark.parametrize("method", FAST)
@pytest.mark.parametrize("case", ["touching_1e3", "touching_1e6", "points", "slender", "tall",
                                  "wide", "one_edge_roller"])
def test_converges_where_the_paper_scheme_does_not(method, case):
    P = [d.Load(kind="point", at=(0.0, 0.15), force=(500.0, 0.0))]
    scenes = {
        # stiff inclusions touching the element sides: the paper's sweeps diverge
        "touching_1e3": grid_scene(3, 3, mesh=0.008, radius=0.025, inclusion_size=0.003,
                                   contrast=1e3),
        "touching_1e6": grid_scene(3, 3, mesh=0.008, radius=0.025, inclusion_size=0.003,
                                   contrast=1e6),
        # point supports only: unrestrained elements under the sweep pattern
        "points": grid_scene(3, 3, mesh=0.01, loads=P,
                             supports=[d.Support(point=(0.0, 0.0)),
                                       d.Support(point=(0.15, 0.0), fix=("y",))]),
        # tall thin elements side by side: the element-level sweep diverges
        "slender": grid_scene(1, 4, size=(0.005, 0.05), mesh=0.0025,
                              loads=[d.Load(kind="point", at=(0.0, 0.05), force=(500.0, 0.0))]),
        "tall": grid_scene(16, 1, mesh=0.01),
        "wide": grid_scene(1, 16, mesh=0.01),
        # a roller on one edge and a pin at one point
        "one_edge_roller": grid_scene(3, 3, mesh=0.01, loads=P,
                                      supports=[d.Support(edge="bottom", fix=("y",)),
                                                d.Support(point=(0.0, 0.0), fix=("x",))]),
    }
    res, err = agree(scenes[case], method)
    assert err < TOL


def test_the_paper_scheme_indeed_fails_on_those_cases():
    # the cases above are hard for the faithful scheme (so the test above means something)
    with pytest.raises(d.ConvergenceError):
        d.solve(grid_scene(3, 3, mesh=0.008, radius=0.025, inclusion_size=0.003), method="decm")
    with pytest.raises(d.SweepPatternError):
        d.solve(grid_scene(3, 3, mesh=0.01, supports=[d.Support(point=(0.0, 0.0)),
                                                      d.Support(point=(0.15, 0.0), fix=("y",))]),
                method="decm")


def test_iterations_do_not_grow_with_the_number_of_elements():
    its = {}
    for n in (4, 8, 16):
        res = d.solve(workloads.periodic(n), method="decm-fast", tol=TOL, check=False)
        its[n] = res.iterations
        assert res.history.gaps[-1] < TOL
    assert max(its.values()) <= 1.5 * min(its.values()), its


def test_periodic_grid_needs_nine_factorizations():
    scene = workloads.periodic(5)
    model = Model(scene, build_mesh(scene))
    assert model.mesh.n_distinct == 1
    sub = substructure.Substructure(model)
    # corner, edge and interior positions: 3 x 3 patterns of one mesh (a 5 x 5 grid has
    # them all, as any larger one)
    assert len(sub.types) == sub.factorizations == 9
    assert len(sub.elements) == 5 * 5


def test_blas_blocks_and_numba_kernels_agree(monkeypatch):
    scene = workloads.periodic(6)
    ref = d.solve(scene, method="decm-fast", tol=1e-10, check=False)
    monkeypatch.setattr(slots, "GEMM_MIN", 10**9)  # every element through Numba
    alt = d.solve(scene, method="decm-fast", tol=1e-10, check=False)
    assert ref.iterations == alt.iterations
    assert rel_max(alt.displacement, ref.displacement) < 1e-12


def test_history_and_summary():
    res = d.solve(workloads.periodic(4), method="decm-fast", check=True)
    h = res.history
    assert res.iterations == h.iterations == len(h.gaps) > 3
    assert h.gaps[-1] < TOL <= h.gaps[-2]
    assert res.converged and res.max_gap == h.gaps[-1]
    assert 1.0 <= h.condition < 50.0  # BDDC with cross points: a small condition number
    s = res.summary()
    assert s["method"] == "decm-fast"
    assert s["history"]["iterations"] == res.iterations
    assert s["reference"]["relative_error"] < TOL
    assert s["factorizations"] == 9 and s["global_factorizations"] == 1  # the coarse problem


def test_non_convergence_raises_with_history():
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(workloads.periodic(4), method="decm-fast", max_cycles=3)
    assert err.value.reason == "max_cycles"
    assert len(err.value.history.gaps) == 3 and not err.value.history.converged


def test_cli_runs_decm_fast(tmp_path):
    from decm_fast.cli import main

    out = tmp_path / "o"
    scene = Path(__file__).parent.parent / "scenes" / "paper_3x3_inclusions.toml"
    assert main(["run", str(scene), "--out", str(out), "--method", "decm-fast", "--quiet"]) == 0
    import json

    s = json.loads((out / "summary.json").read_text())
    assert s["method"] == "decm-fast" and s["reference"]["relative_error"] < TOL
    assert (out / "convergence.png").stat().st_size > 1000


def test_stiff_contacts_join_the_coarse_space():
    # touching inclusions: without the contact nodes as coarse DOFs, BDDC needed 52, 168 and
    # 198 iterations at 4x4, 16x16 and 32x32 (condition numbers up to 4e5)
    scene = workloads.touching(8)
    res, err = agree(scene, "decm-fast")
    assert err < TOL
    assert res.iterations <= 15 and res.history.condition < 10
    model = Model(scene, build_mesh(scene))
    coarse = substructure.Substructure(model).coarse
    contact = coarse_space.stiff_contact(model)
    # the side midpoints where the inclusions touch are coarse DOFs, besides the cross points
    assert coarse.n_primal > 2 * ((8 + 1) ** 2 - 9 - 2 * 8)
    assert contact[coarse.primal_dofs // 2].sum() > 0


def test_identical_for_numba_num_threads_1_and_2_in_separate_processes(tmp_path):
    # the environment variable, as a user sets it, read when Numba starts
    code = """
    import decm_fast as d
    from decm_fast.scene import workloads
    for m in ("decm-fast", "decm"):
        out[m] = d.solve(workloads.random(4, seed=5), method=m, check=False).u
    """
    one, two = (in_numba_threads(code, n, tmp_path) for n in (1, 2))
    for m in ("decm-fast", "decm"):
        assert np.array_equal(one[m], two[m]), m


def test_edge_averages_keep_the_iterations_flat():
    # vertices alone: 18, 22 and 24 iterations at 4x4, 8x8 and 16x16; with the side
    # averages 10, 11 and 12 (condition ~2.6), the count PETSc's PCBDDC needs in its norm
    its = {}
    for coarse in ("edges", "vertices"):
        for n in (4, 8, 16):
            scene = workloads.periodic(n).with_solver(coarse=coarse)
            res = d.solve(scene, method="decm-fast", tol=TOL, check=False)
            its[coarse, n] = res.iterations
            assert res.history.gaps[-1] < TOL
    edges = [its["edges", n] for n in (4, 8, 16)]
    assert max(edges) <= 12 and max(edges) - min(edges) <= 2, its
    assert all(its["vertices", n] >= 1.5 * its["edges", n] for n in (4, 8, 16)), its


def test_edge_averages_equal_monolithic_on_random_grid():
    scene = workloads.random(4, seed=3)
    res, err = agree(scene, "decm-fast")
    assert err < 10 * TOL and res.history.condition < 5


def test_edge_averages_are_the_shared_sides():
    scene = workloads.periodic(5)
    model = Model(scene, build_mesh(scene))
    sub = substructure.Substructure(model)
    coarse, s = sub.coarse, sub.slots
    # 2 x 5 x 4 sides inside the grid, two components each
    assert coarse.n_edges == 2 * 2 * 5 * 4
    assert coarse.n_coarse == coarse.n_primal + coarse.n_edges
    assert len(sub.types) == 9  # translated copies keep one type
    # both elements of a side see the same average of any twin-node field
    rng = np.random.default_rng(0)
    x = rng.standard_normal(sub.n_gamma)
    seen: dict = {}
    for k, e in enumerate(sub.elements.tolist()):
        T = sub.types[sub.etype[k]]
        local = x[s.gidx[s.off[k]:s.off[k] + len(T.B)]]
        C = coarse_space.edge_constraints(
            coarse.edge_index[model.mesh.dof_start[e] + T.B[T.p:]], T.c - T.p)
        ids = s.pidx[s.poff[k] + T.p:s.poff[k] + T.c]
        for i, v in zip(ids.tolist(), C @ local[T.p:]):
            seen.setdefault(i, []).append(v)
    assert len(seen) == coarse.n_edges
    assert all(len(v) == 2 and abs(v[0] - v[1]) < 1e-14 for v in seen.values())


def test_unknown_coarse_space_is_refused():
    with pytest.raises(d.SceneError, match="solver.coarse"):
        workloads.periodic(2).with_solver(coarse="faces")
