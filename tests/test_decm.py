"""The paper's stabilisation: agreement with the monolithic solve, invariants, diagnostics."""

import numpy as np
import pytest
from conftest import grid_scene, rel_max

import decm_fast as d

TOL = 1e-8


def both(scene):
    ref = d.solve(scene, method="monolithic")
    res = d.solve(scene, method="decm", tol=TOL, check=False)
    return res, ref


@pytest.mark.parametrize("edge,at", [("bottom", (0.0, 0.15)), ("top", (0.15, 0.0)),
                                     ("left", (0.15, 0.15)), ("right", (0.0, 0.15))])
def test_decm_equals_monolithic_for_each_support_edge(edge, at):
    scene = grid_scene(3, 3, mesh=0.008, edge=edge,
                       loads=[d.Load(kind="point", at=at, force=(300.0, 200.0))])
    res, ref = both(scene)
    assert res.history.sweep_edge == edge
    assert rel_max(res.displacement, ref.displacement) < 10 * TOL


@pytest.mark.parametrize("supports,sweep", [
    ([d.Support(edge="bottom"), d.Support(edge="left", fix=("x",))], "bottom"),
    ([d.Support(edge="left"), d.Support(edge="right", fix=("y",))], "left"),
    # the most constrained edge leads the sweep, whatever the order
    ([d.Support(edge="top", fix=("y",)), d.Support(edge="bottom")], "bottom"),
])
def test_decm_with_a_second_supported_edge(supports, sweep):
    scene = grid_scene(3, 3, mesh=0.01, supports=supports,
                       loads=[d.Load(kind="traction", edge="top", value=(2.0e3, -1.0e3)),
                              d.Load(kind="body", value=(1.0e4, -2.0e4))])
    res, ref = both(scene)
    assert res.history.sweep_edge == sweep
    assert rel_max(res.displacement, ref.displacement) < 10 * TOL


@pytest.mark.parametrize("rows,cols", [(1, 3), (1, 5), (3, 1), (2, 4), (4, 2)])
def test_decm_equals_monolithic_on_several_grids(rows, cols):
    scene = grid_scene(rows, cols, mesh=0.01, radius=0.012, inclusion_size=0.004)
    res, ref = both(scene)
    assert rel_max(res.displacement, ref.displacement) < 10 * TOL


def test_decm_equals_monolithic_on_non_uniform_grid_with_distributed_loads():
    loads = [d.Load(kind="traction", edge="top", value=(1.0e3, -2.0e3)),
             d.Load(kind="traction", edge="right", value=(-5.0e2, 0.0)),
             d.Load(kind="body", value=(0.0, -2.4e4)),
             d.Load(kind="point", at=(0.05, 0.05), force=(40.0, 0.0))]
    scene = grid_scene(3, 3, widths=(0.03, 0.05, 0.04), heights=(0.02, 0.06, 0.03),
                       mesh=0.006, loads=loads)
    res, ref = both(scene)
    assert rel_max(res.displacement, ref.displacement) < 10 * TOL
    assert rel_max(res.stress, ref.stress) < 1e3 * TOL


def test_decm_equals_monolithic_with_thermal_load_and_plane_strain():
    mats = {"matrix": d.Material(E=2e7, nu=0.3, alpha=1e-5),
            "stiff": d.Material(E=2e9, nu=0.2, alpha=3e-6)}
    scene = grid_scene(2, 2, mesh=0.008, radius=0.012, inclusion_size=0.004, materials=mats,
                       contrast=100.0, loads=[d.Load(kind="temperature", delta=20.0)],
                       analysis=d.Analysis(type="plane_strain"))
    assert scene.materials["stiff"].alpha == 3e-6
    res, ref = both(scene)
    assert rel_max(res.displacement, ref.displacement) < 10 * TOL


def test_action_equals_reaction_at_converged_twin_nodes():
    res = d.solve(grid_scene(3, 3, mesh=0.008, radius=0.012, inclusion_size=0.004),
                  tol=TOL, check=False)
    for kind in ("vertical", "horizontal"):
        tw = res.history.twins[kind]
        scale = np.abs(tw.reaction).max()
        assert len(tw.dof) > 0
        # the force imposed on the Neumann twin equals minus the Dirichlet twin's reaction
        assert np.abs(tw.force + tw.reaction).max() / scale < 1e-6
        assert np.abs(tw.gap).max() / res.umax < 10 * TOL


def test_single_row_contracts_by_one_half_per_cycle():
    res = d.solve(grid_scene(1, 3, mesh=0.008), tol=1e-10, check=False)
    assert res.iterations == 1
    gaps = np.array(res.history.rows[0].gaps)
    ratios = gaps[4:] / gaps[3:-1]
    assert 0.4 < np.median(ratios) < 0.6
    # about 0.5^k: 30 to 36 cycles to 1e-10, as the prototype measured
    assert 28 <= res.history.rows[0].inner <= 38


def test_history_records_inner_and_outer_cycles():
    res = d.solve(grid_scene(3, 3, mesh=0.01), tol=TOL, check=False)
    h = res.history
    counts = h.inner_counts
    assert len(counts) == res.iterations == len(h.gaps)
    assert h.gaps[-1] < TOL
    # the inner loops speed up as the outer cycles improve the row data (the paper's remark)
    assert np.mean(counts[0]) > 3 * np.mean(counts[-1])
    # a left-right-left cycle over 3 elements solves 3 + 1 of them
    assert h.element_solves == sum(4 * r.inner for r in h.rows)


def test_identical_elements_share_factorizations():
    res = d.solve(grid_scene(3, 3, mesh=0.01, radius=0.012, inclusion_size=0.004),
                  check=False)
    # one mesh; two Dirichlet patterns (bottom + right, bottom only)
    assert res.model.mesh.n_distinct == 1
    assert res.factorizations == 2


def test_unrestrained_element_is_named():
    scene = grid_scene(2, 2, mesh=0.01, supports=[d.Support(point=(0.0, 0.0)),
                                                  d.Support(point=(0.1, 0.0), fix=("y",))])
    with pytest.raises(d.SweepPatternError, match=r"element \[1, 1\] would be unrestrained"):
        d.solve(scene)
    # the monolithic solve of the same scene is fine
    assert np.isfinite(d.solve(scene, method="monolithic").displacement).all()


def test_max_cycles_raises_with_history():
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(grid_scene(3, 3, mesh=0.01), max_cycles=4)
    assert err.value.reason == "max_cycles"
    assert len(err.value.history.rows) > 0
    assert all(np.isfinite(r.gap) for r in err.value.history.rows)


def test_zero_load_converges_at_once_to_zero():
    res = d.solve(grid_scene(2, 2, mesh=0.01, loads=[]), check=False)
    assert res.iterations == 1
    assert np.abs(res.displacement).max() == 0.0
