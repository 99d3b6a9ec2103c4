"""Analytic checks: patch tests, free thermal expansion, Peterson's hole factor, and the
second-order convergence of displacements on a manufactured solution."""

import numpy as np
import pytest

import decm_fast as d
from decm_fast import kernels as K

E, NU = 2.0e7, 0.3


def _irregular_grid_scene(loads, supports, materials=None, **kw):
    """3 x 3 non-uniform grid; two elements hold an inclusion of a same-property material,
    so the meshes are graded and irregular while the continuum stays homogeneous."""
    mats = materials or {"matrix": d.Material(E, NU), "twin": d.Material(E, NU)}
    inc = [d.Inclusion(shape="ellipse", center=(0.015, 0.012), semi_axes=(0.01, 0.006),
                       angle=25.0, material="twin", elements=[(0, 0), (1, 2)])]
    return d.Scene(grid=d.Grid(3, 3, widths=(0.03, 0.05, 0.04), heights=(0.03, 0.04, 0.025)),
                   mesh=d.MeshOptions(size=0.006, inclusion_size=0.002), materials=mats,
                   inclusions=inc, supports=supports, loads=loads, **kw)


@pytest.mark.parametrize("method", ["monolithic", "decm"])
def test_patch_simple_shear_is_reproduced_exactly(method):
    # simple shear u_x = tau y / G, u_y = 0: clamped base, shear tractions on the other edges
    tau = 1.0e4
    G = E / (2 * (1 + NU))
    loads = [d.Load(kind="traction", edge="top", value=(tau, 0.0)),
             d.Load(kind="traction", edge="right", value=(0.0, tau)),
             d.Load(kind="traction", edge="left", value=(0.0, -tau))]
    scene = _irregular_grid_scene(loads, [d.Support(edge="bottom")])
    r = d.solve(scene, method=method, tol=1e-10, check=False)
    x, y = r.points[:, 0], r.points[:, 1]
    exact = np.column_stack([tau * y / G, 0 * x])
    err = np.abs(r.displacement - exact).max() / np.abs(exact).max()
    assert err < (1e-11 if method == "monolithic" else 1e-8)
    s_err = np.abs(r.stress - [0.0, 0.0, tau]).max() / tau
    assert s_err < (1e-9 if method == "monolithic" else 1e-5)


def test_patch_uniaxial_tension_on_rollers():
    p = 1.0e4
    loads = [d.Load(kind="traction", edge="top", value=(0.0, p))]
    supports = [d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",))]
    r = d.solve(_irregular_grid_scene(loads, supports), method="monolithic")
    x, y = r.points[:, 0], r.points[:, 1]
    exact = np.column_stack([-NU * p * x / E, p * y / E])
    assert np.abs(r.displacement - exact).max() / np.abs(exact).max() < 1e-11
    assert np.abs(r.stress - [0.0, p, 0.0]).max() / p < 1e-9
    # the reactions balance the traction
    W = r.scene.grid.extent[0]
    assert sum(v[1] for v in r.reaction_resultants().values()) == pytest.approx(-p * W, rel=1e-10)


@pytest.mark.parametrize("analysis", ["plane_stress", "plane_strain"])
def test_free_thermal_expansion_is_stress_free(analysis):
    # two materials of different stiffness but equal alpha and nu expand freely together
    alpha, dT = 1.2e-5, 30.0
    mats = {"matrix": d.Material(E, NU, alpha=alpha), "twin": d.Material(50 * E, NU, alpha=alpha)}
    supports = [d.Support(point=(0.0, 0.0)), d.Support(point=(0.12, 0.0), fix=("y",))]
    scene = _irregular_grid_scene([d.Load(kind="temperature", delta=dT)], supports,
                                  materials=mats, analysis=d.Analysis(type=analysis))
    r = d.solve(scene, method="monolithic")
    # plane strain: the blocked thickness expansion adds nu alpha dT in plane
    eps = alpha * dT * (1.0 if analysis == "plane_stress" else 1.0 + NU)
    assert np.abs(r.displacement - eps * r.points).max() / (eps * 0.12) < 1e-10
    assert np.abs(r.stress).max() < 1e-8 * E * eps


def test_hole_in_strip_matches_peterson():
    # strip of width W, length 5 W, central hole d = W / 4, uniaxial tension sigma
    W, a, sigma = 0.04, 0.005, 1.0e4
    scene = d.Scene(
        grid=d.Grid(1, 5, size=(W, W)),
        mesh=d.MeshOptions(size=0.004, inclusion_size=0.00025, grading=0.2),
        materials={"m": d.Material(E, NU)}, elements=d.Elements(material="m"),
        inclusions=[d.Inclusion(shape="circle", center=(W / 2, W / 2), radius=a,
                                material="void", elements=[(0, 2)])],
        supports=[d.Support(edge="left", fix=("x",)), d.Support(point=(0.0, W / 2), fix=("y",))],
        loads=[d.Load(kind="traction", edge="right", value=(sigma, 0.0))])
    r = d.solve(scene, method="monolithic")
    ratio = 2 * a / W
    # Peterson's finite-width factor on the net section (Howland's solution, fitted)
    kt_net = 3.00 - 3.13 * ratio + 3.66 * ratio**2 - 1.53 * ratio**3
    peak = kt_net * sigma * W / (W - 2 * a)
    assert r.stress[:, 0].max() == pytest.approx(peak, rel=0.05)
    assert r.nodal_stress()[:, 0].max() == pytest.approx(peak, rel=0.05)
    # the peak sits at the top or bottom of the hole, not at the supports
    t = np.argmax(r.stress[:, 0])
    c = r.points[r.triangles[t]].mean(0)
    assert abs(c[0] - 2.5 * W) < 0.3 * a and abs(abs(c[1] - W / 2) - a) < 0.3 * a


def test_displacements_converge_at_second_order():
    # manufactured u = U (s, s), s = sin(pi x) sin(pi y), clamped square, plane stress
    mu, lam = E / (2 * (1 + NU)), E * NU / (1 - NU**2)
    U, pi = 1.0e-3, np.pi

    def body(x, y):
        s, c = np.sin(pi * x) * np.sin(pi * y), np.cos(pi * x) * np.cos(pi * y)
        f = -U * (mu * (-2 * pi**2 * s) + (lam + mu) * pi**2 * (c - s))
        return f, f

    hs, errs = [], []
    for size in (0.1, 0.05, 0.025, 0.0125):
        scene = d.Scene(grid=d.Grid(2, 2, size=(0.5, 0.5)), mesh=d.MeshOptions(size=size),
                        materials={"m": d.Material(E, NU)}, elements=d.Elements(material="m"),
                        supports=[d.Support(edge=e) for e in ("bottom", "top", "left", "right")],
                        loads=[d.Load(kind="body", value=body)])
        r = d.solve(scene, method="monolithic")
        x, y = r.points[:, 0], r.points[:, 1]
        s = U * np.sin(pi * x) * np.sin(pi * y)
        exact = np.column_stack([s, s])
        area, _ = K.triangle_operators(r.points, r.triangles)
        w = K.tributary_weights(r.points, r.triangles, area, 0)
        A = K.nodal_tributary_areas(len(x), r.triangles, w)[:, None]
        errs.append(np.sqrt((A * (r.displacement - exact) ** 2).sum() / (A * exact**2).sum()))
        hs.append(np.sqrt(area.mean() * 4 / np.sqrt(3)))  # equilateral edge of the mean area
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert abs(slope - 2.0) < 0.15
    assert errs[-1] < 5e-4
