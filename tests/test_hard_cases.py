"""Hard cases, each tested for the behaviour promised: stiffness contrast, touching
inclusions, point loads on twin nodes, slivers, many elements, thread counts."""

import numpy as np
import pytest
from conftest import grid_scene, in_numba_threads, rel_max

import decm_fast as d

TOL = 1e-8


def agree(scene, **kw):
    ref = d.solve(scene, method="monolithic")
    res = d.solve(scene, method="decm", tol=TOL, check=False, **kw)
    return res, rel_max(res.displacement, ref.displacement)


@pytest.mark.parametrize("contrast", [1e3, 1e6])
def test_touching_inclusions_diverge_and_are_detected_early(contrast):
    # the paper's literal R = 25 mm: stiff material on every twin node
    scene = grid_scene(3, 3, mesh=0.008, radius=0.025, inclusion_size=0.003, contrast=contrast)
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(scene)
    e = err.value
    assert e.reason == "diverged"
    first = e.history.rows[0]
    assert first.cycle == 1 and first.inner <= 12  # caught in the first row
    assert "diverges" in str(e)
    assert np.isfinite(first.gaps).all()
    ref = d.solve(scene, method="monolithic")
    assert np.isfinite(ref.displacement).all() and ref.umax > 0


def test_touching_inclusions_with_low_contrast_converge():
    # contrast 10 keeps the interface Schur complements close enough: the scheme converges
    res, err = agree(grid_scene(3, 3, mesh=0.008, radius=0.025, inclusion_size=0.003,
                                contrast=10.0))
    assert err < 10 * TOL


@pytest.mark.parametrize("radius,contrast", [(0.0125, 1e6), (0.024, 1e3)])
def test_stiff_inclusions_clear_of_the_sides_converge(radius, contrast):
    res, err = agree(grid_scene(3, 3, mesh=0.008, radius=radius, inclusion_size=0.002,
                                contrast=contrast))
    assert err < 10 * TOL
    assert res.iterations < 45


def test_point_loads_on_twin_nodes_and_cross_points():
    loads = [d.Load(kind="point", at=(0.05, 0.1), force=(0.0, -300.0)),   # cross point
             d.Load(kind="point", at=(0.05, 0.0731), force=(200.0, 0.0)),  # vertical side
             d.Load(kind="point", at=(0.0817, 0.05), force=(0.0, 150.0)),  # horizontal side
             d.Load(kind="point", at=(0.15, 0.15), force=(-100.0, 0.0))]   # domain corner
    res, err = agree(grid_scene(3, 3, mesh=0.008, loads=loads))
    assert err < 10 * TOL


def test_flat_sliver_elements_converge():
    scene = grid_scene(3, 3, size=(0.05, 0.005), mesh=0.0025,
                       loads=[d.Load(kind="point", at=(0.0, 0.015), force=(500.0, 0.0))])
    res, err = agree(scene)
    assert err < 10 * TOL


def test_slender_sliver_elements_diverge_and_are_detected():
    # tall thin elements (aspect 10) side by side: the element-level sweep diverges
    scene = grid_scene(1, 3, size=(0.005, 0.05), mesh=0.0025,
                       loads=[d.Load(kind="point", at=(0.0, 0.05), force=(500.0, 0.0))])
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(scene)
    assert err.value.reason == "diverged"
    assert err.value.history.rows[0].inner <= 12


def test_tall_column_converges_although_its_absolute_gap_first_grows():
    # 12 rows of one element: the load reaches the lower rows over many cycles, so the
    # absolute gap grows for a while; that is not divergence
    res, err = agree(grid_scene(12, 1, mesh=0.01))
    assert err < 10 * TOL
    gaps = np.array(res.history.gaps)
    assert (np.diff(gaps) < 0).mean() > 0.9  # the relative gap falls nearly every cycle


def test_many_elements():
    res, err = agree(grid_scene(5, 5, mesh=0.0125))
    assert err < 10 * TOL
    assert res.model.mesh.n_distinct == 1
    # the outer cycles grow with the number of rows (3 x 3 takes about 36)
    assert 36 < res.iterations < 80


def test_decm_identical_for_one_and_two_threads(tmp_path):
    code = """
    import decm_fast as d
    from conftest import grid_scene
    r = d.solve(grid_scene(2, 3, mesh=0.008, radius=0.012, inclusion_size=0.003), check=False)
    out["u"], out["stress"] = r.u, r.stress
    """
    one, two = (in_numba_threads(code, n, tmp_path) for n in (1, 2))
    assert np.array_equal(one["u"], two["u"]) and np.array_equal(one["stress"], two["stress"])
