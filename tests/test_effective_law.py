"""Effective laws (Section 2.3): the secant iterations reproduce the law in uniaxial
compression, converge at second order on a manufactured solution, give the same field with
every method and every secant option, follow the load steps from the previous secant state,
refactorize only the elements whose moduli changed, and fail loudly."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import Delaunay

import decm_fast as d
from decm_fast import kernels as K
from decm_fast.mesh import build_mesh
from decm_fast.model import Model
from decm_fast.solvers.secant import SecantIteration

E, NU = 3.0e10, 0.2
E1, E0 = 3e-4, 2e-3  # linear up to E1, then the secant modulus E / (1 + (eps - E1) / E0)


def smooth_law(points=40, last=8e-3):
    eps = np.concatenate([[0.0], np.linspace(E1, last, points)])
    sig = E * eps / (1 + np.maximum(eps - E1, 0) / E0)
    return d.Law(kind="effective", strain=eps.tolist(), stress=sig.tolist())


LAW = d.Law(kind="effective", strain=[0, 1e-3, 2e-3, 3e-3, 5e-3],
            stress=[0, 30e6, 50e6, 60e6, 68e6])


def uniaxial(method, secant="refactorize", count=6, strain=6e-3, tol=1e-10):
    """One element (or 2 x 2 of them), rollers below, the top edge driven down: uniaxial
    compression in plane stress, homogeneous."""
    return d.Scene(grid=d.Grid(1, 1, size=(0.1, 0.1)), mesh=d.MeshOptions(size=0.03),
                   materials={"c": d.Material(E, NU, law=LAW)}, elements=d.Elements(material="c"),
                   supports=[d.Support(edge="bottom", fix=("y",)),
                             d.Support(point=(0.0, 0.0), fix=("x",))],
                   loads=[d.Load(kind="displacement", edge="top", value={"y": -strain * 0.1})],
                   steps=d.Steps(count),
                   solver=d.SolverOptions(method=method, secant=secant, tol=tol))


@pytest.mark.parametrize("method,secant", [("monolithic", "refactorize"), ("decm", "refactorize"),
                                           ("decm-fast", "frozen"), ("decm-fast", "initial")])
def test_uniaxial_compression_reproduces_the_law(method, secant):
    r = d.solve(uniaxial(method, secant))
    assert len(r.steps) == 6
    peak = max(LAW.stress)
    for k, st in enumerate(r.steps):
        eps = st.factor * 6e-3  # beyond the law's last point at the last step
        s = r.at_step(k).stress
        expected = LAW(np.array([eps]))[0]
        assert np.abs(s[:, 1] + expected).max() / peak < 1e-8, (k, eps)
        assert np.abs(s[:, [0, 2]]).max() / peak < 1e-8
    # the lateral expansion keeps Poisson's ratio: u_x = nu eps x at the right edge
    x = r.points[:, 0]
    right = np.isclose(x, 0.1)
    assert np.allclose(r.displacement[right, 0], NU * 6e-3 * 0.1, rtol=1e-8)


def test_beyond_the_last_point_the_law_goes_on_with_its_last_slope():
    eps = np.array([0.0, 5e-4, 2.5e-3, 5e-3, 7e-3])
    sig = LAW(eps)
    assert sig.tolist() == pytest.approx([0.0, 15e6, 55e6, 68e6, 76e6])


def test_the_secant_kernel_against_numpy():
    rng = np.random.default_rng(3)
    pts = rng.random((40, 2))
    tri = np.ascontiguousarray(Delaunay(pts).simplices[:60], dtype=np.int64)
    area, B = K.triangle_operators(pts, tri)
    u = rng.normal(scale=4e-3, size=80)
    eps0 = np.zeros((60, 3))
    law_index = np.where(rng.random(60) < 0.7, 0, -1).astype(np.int64)
    out = K.secant_ratios(tri, B, u, eps0, law_index, np.array([0, len(LAW.strain)]),
                          np.array(LAW.strain), np.array(LAW.stress))
    strain = np.einsum("tkj,tj->tk", B, u[(2 * tri[:, :, None] + [0, 1]).reshape(60, 6)])
    for t in range(60):
        exx, eyy, gxy = strain[t]
        eq = -np.linalg.eigvalsh([[exx, gxy / 2], [gxy / 2, eyy]])[0]
        assert out[t, 0] == pytest.approx(eq, rel=1e-12, abs=1e-18)
        want = LAW(np.array([eq]))[0] / (E * eq) if law_index[t] >= 0 and eq > 1e-3 else 1.0
        assert out[t, 1] == pytest.approx(want, rel=1e-12)


def manufactured(size, law):
    """u = U (s, s / 2), s = sin(pi x) sin(pi y), on the clamped unit square, heated by an
    imposed strain eps_0 = 4e-3: the mechanical strain eps(u) - eps_0 is compressive in
    both principal directions everywhere, deep in the law's nonlinear range. The body force
    is -div sigma, the law's stress differentiated numerically (central differences)."""
    U, pi, alpha, dT = 5e-4, np.pi, 1e-5, 400.0
    e0 = alpha * dT

    def stress(x, y):
        s = np.sin(pi * x) * np.sin(pi * y)
        sx = pi * np.cos(pi * x) * np.sin(pi * y)
        sy = pi * np.sin(pi * x) * np.cos(pi * y)
        exx, eyy = U * sx - e0, 0.5 * U * sy - e0
        gxy = U * sy + 0.5 * U * sx
        del s
        r = np.sqrt((0.5 * (exx - eyy)) ** 2 + (0.5 * gxy) ** 2)
        eq = r - 0.5 * (exx + eyy)
        ratio = np.where(eq > law.strain[1], law(np.maximum(eq, 1e-300)) / (E * np.maximum(
            eq, 1e-300)), 1.0)
        c = E / (1 - NU**2) * ratio
        return c * (exx + NU * eyy), c * (eyy + NU * exx), c * (1 - NU) / 2 * gxy

    def body(x, y):
        h = 1e-5
        sxx_p, _, sxy_px = stress(x + h, y)
        sxx_m, _, sxy_mx = stress(x - h, y)
        _, syy_p, sxy_py = stress(x, y + h)
        _, syy_m, sxy_my = stress(x, y - h)
        fx = -((sxx_p - sxx_m) + (sxy_py - sxy_my)) / (2 * h)
        fy = -((sxy_px - sxy_mx) + (syy_p - syy_m)) / (2 * h)
        return fx, fy

    def exact(x, y):
        s = np.sin(pi * x) * np.sin(pi * y)
        return np.column_stack([U * s, 0.5 * U * s])

    scene = d.Scene(grid=d.Grid(2, 2, size=(0.5, 0.5)), mesh=d.MeshOptions(size=size),
                    materials={"m": d.Material(E, NU, alpha=alpha, law=law)},
                    elements=d.Elements(material="m"),
                    supports=[d.Support(edge=e) for e in ("bottom", "top", "left", "right")],
                    loads=[d.Load(kind="body", value=body), d.Load(kind="temperature", delta=dT)],
                    solver=d.SolverOptions(method="monolithic", tol=1e-10))
    return scene, exact


def test_a_manufactured_solution_converges_at_second_order():
    law = smooth_law(400, 2e-2)
    hs, errs, nonlinear = [], [], []
    for size in (0.1, 0.05, 0.025, 0.0125):
        scene, exact = manufactured(size, law)
        r = d.solve(scene)
        x, y = r.points[:, 0], r.points[:, 1]
        u = exact(x, y)
        area, _ = K.triangle_operators(r.points, r.triangles)
        w = K.tributary_weights(r.points, r.triangles, area, 0)
        A = K.nodal_tributary_areas(len(x), r.triangles, w)[:, None]
        errs.append(np.sqrt((A * (r.displacement - u) ** 2).sum() / (A * u**2).sum()))
        hs.append(np.sqrt(area.mean() * 4 / np.sqrt(3)))
        ratio = np.concatenate([r.model.secant_ratio(e) for e in range(4)])
        nonlinear.append(ratio.min())
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert abs(slope - 2.0) < 0.15, (slope, errs)
    assert max(nonlinear) < 0.6  # deep in the nonlinear range, on every mesh


def composite(method, secant="refactorize", count=2, tol=1e-8, n=3):
    law = smooth_law(12)
    return d.Scene(grid=d.Grid(n, n, size=(0.05, 0.05)),
                   mesh=d.MeshOptions(size=0.008, inclusion_size=0.004),
                   materials={"matrix": d.Material(E, NU, law=law), "stiff": d.Material(7e10, NU)},
                   elements=d.Elements(material="matrix"),
                   inclusions=[d.Inclusion(shape="circle", center=(0.025, 0.025), radius=0.0125,
                                           material="stiff", elements="all")],
                   supports=[d.Support(edge="bottom")],
                   loads=[d.Load(kind="displacement", edge="top",
                                 value=(1e-5 * n, -1.5e-4 * n))],
                   steps=d.Steps(count), solver=d.SolverOptions(method=method, secant=secant,
                                                                tol=tol))


@pytest.fixture(scope="module")
def reference():
    return d.solve(composite("monolithic"))


def test_the_composite_is_driven_into_the_nonlinear_range(reference):
    ratio = np.concatenate([reference.model.secant_ratio(e) for e in range(9)])
    assert ratio.min() < 0.5
    assert reference.run.history.converged
    assert all(s.iterations > 2 for s in reference.steps)
    assert reference.run.history.residuals[-1] <= 1e-8


@pytest.mark.parametrize("method,secant", [
    ("decm", "refactorize"), ("decm-fast", "refactorize"), ("decm-fast", "frozen"),
    ("decm-fast", "initial"), ("decm-direct", "frozen"), ("monolithic", "frozen"),
    ("monolithic", "initial")])
def test_every_method_and_option_gives_the_monolithic_field(reference, method, secant):
    r = d.solve(composite(method, secant))
    u, ref = r.displacement, reference.displacement
    assert np.abs(u - ref).max() / np.abs(ref).max() < 10 * 1e-8
    h = r.run.history
    assert h.option == secant and h.iterations == r.steps[-1].iterations
    if secant == "initial":
        assert sum(h.factorized) == 0
    if secant == "frozen" and method == "decm-fast":
        assert sum(h.linear) > h.iterations  # CG iterations on the secant operator


def test_load_steps_follow_the_secant_path(reference):
    # a nonlinear elastic law has no history: one step and two end at the same field, and
    # each step after the first starts from the previous state (fewer iterations than one
    # from scratch would take)
    one = d.solve(composite("monolithic", count=1))
    assert np.abs(one.displacement - reference.displacement).max() \
        / np.abs(reference.displacement).max() < 1e-7
    # each step's stresses use its own secant state: twice the load, less than twice the
    # stress
    s1, s2 = reference.at_step(0).stress, reference.at_step(1).stress
    assert 1.1 * np.abs(s1).max() < np.abs(s2).max() < 1.8 * np.abs(s1).max()
    assert reference.steps[0].tables is not reference.steps[1].tables


def test_only_the_elements_whose_moduli_change_are_refactorized():
    # a 4 x 4 grid driven at the left half of its top edge only... the point load on one
    # corner compresses a few elements into the law; the rest stay linear and keep their
    # factorization (and their shared stiffness)
    law = smooth_law(12)
    scene = d.Scene(grid=d.Grid(4, 4, size=(0.05, 0.05)), mesh=d.MeshOptions(size=0.01),
                    materials={"m": d.Material(E, NU, law=law)}, elements=d.Elements(material="m"),
                    supports=[d.Support(edge="bottom")],
                    loads=[d.Load(kind="point", at=(0.1, 0.2), force=(0.0, -2.0e5))],
                    solver=d.SolverOptions(method="decm-fast"))
    model = Model(scene, build_mesh(scene))
    solver = d.make_solver(model, scene.solver)
    before = solver.factorizations
    it = SecantIteration(solver, "refactorize", 1e-8, 100)
    it.solve(model.loads(), model.prescribed())
    changed = [e for e in range(16) if model.secant_ratio(e).min() < 1.0]
    assert 0 < len(changed) < 16
    per_iteration = max(it.history.factorized)
    assert 0 < per_iteration <= len(changed)
    assert solver.factorizations - before == sum(it.history.factorized)
    linear = [e for e in range(16) if e not in changed]
    assert len({model.element_key(e) for e in linear}) < len(linear)  # still shared


def test_non_convergence_raises_with_the_history():
    scene = composite("monolithic").with_solver(max_secant=3)
    with pytest.raises(d.ConvergenceError) as info:
        d.solve(scene)
    h = info.value.history
    assert info.value.reason == "max_cycles"
    assert len(h.residuals) == 3 and h.residuals[-1] > 1e-8 and not h.converged


def test_a_linear_scene_is_not_iterated():
    scene = composite("decm-fast")
    mats = {"matrix": d.Material(E, NU, law=d.Law()), "stiff": d.Material(7e10, NU)}
    lin = replace(scene, materials=mats)
    r = d.solve(lin)
    assert not r.model.nonlinear
    assert type(r.run.history).__name__ == "KrylovHistory"


@pytest.mark.parametrize("bad,message", [
    (dict(kind="effective", strain=[0, 1e-3, 2e-3], stress=[0, 3e7, 2.9e7]),
     "stress[2] = 29000000.0: is not above stress[1]"),
    (dict(kind="effective", strain=[0, 1e-3, 2e-3], stress=[0, 3e7, 7e7]),
     "stress[2] = 70000000.0: gives the secant modulus"),
    (dict(kind="effective", strain=[0, 1e-3, 1e-3], stress=[0, 3e7, 4e7]),
     "strain[2] = 0.001: must exceed strain[1]"),
    (dict(kind="effective", strain=[0, 1e-3], stress=[0, 3e7, 4e7]), "strain has 2"),
    (dict(kind="effective", strain=[1e-4, 1e-3], stress=[0, 3e7]), "strain[0] = 0.0001"),
    (dict(kind="effective", strain=[0, 1e-3]), "stress = (missing)"),
    (dict(kind="linear", strain=[0, 1e-3]), "is not used by kind = 'linear'"),
    (dict(kind="plastic"), "kind = 'plastic'"),
    (dict(kind="effective", strain=[0, float("nan")], stress=[0, 3e7]), "strain[1] = nan"),
])
def test_bad_laws_are_refused_naming_the_point(bad, message):
    with pytest.raises(d.SceneError, match=None) as info:
        d.Material(E, NU, law=d.Law(**bad))
    assert message in str(info.value)


def test_a_law_whose_slope_is_not_E_is_refused():
    with pytest.raises(d.SceneError, match=r"law.stress\[1\] = 30000000.0: makes the law's "
                                            "first slope 3e\\+10 Pa, not E = 2e\\+10 Pa"):
        d.Material(2e10, NU, law=LAW)


def test_the_converged_state_is_the_law_at_its_own_strains(reference, tmp_path):
    # the result's secant moduli are those the law gives at the result's equivalent strains
    law = smooth_law(12)
    eq, ratio = reference.secant.T
    mat = reference.material == reference.scene.material_names.index("matrix")
    want = np.where(eq > law.strain[1], law(np.maximum(eq, 1e-300)) / (E * np.maximum(
        eq, 1e-300)), 1.0)
    assert np.abs(ratio[mat] - want[mat]).max() < 1e-7
    assert (ratio[~mat] == 1.0).all() and ratio.min() < 0.5
    # and ParaView gets both fields
    import meshio

    reference.write_vtu(tmp_path / "r.vtu")
    cells = meshio.read(tmp_path / "r.vtu").cell_data
    assert np.array_equal(cells["secant_modulus"][0], ratio)
    assert np.array_equal(cells["equivalent_strain"][0], eq)


def test_the_frozen_preconditioner_is_refreshed_only_when_cg_grows_by_half():
    # one load step from the elastic state deep into the law: the elastic preconditioner
    # grows poorer as the moduli fall, and is refactorized at the state then once the CG
    # iterations per decade have grown by half over the first window after a factorization
    scene = composite("monolithic", "frozen", count=1)
    model = Model(scene, build_mesh(scene))
    solver = d.make_solver(model, scene.solver)
    it = SecantIteration(solver, "frozen", 1e-8, 100)
    it.solve(model.loads(), model.prescribed())
    h = it.history
    assert h.refreshes >= 1 and h.converged
    refreshed = [w for w in h.windows if w[1] is not None and w[0] > 1.5 * w[1]]
    assert len(refreshed) == h.refreshes
    # nothing is factorized but at a refresh, and then only the elements that changed
    assert solver.factorizations - 1 == h.refreshes  # the monolithic matrix, once each
    assert sum(1 for f in h.factorized if f) == h.refreshes


def test_the_command_line_chooses_the_secant_option(tmp_path):
    import json
    from pathlib import Path

    from decm_fast.cli import main

    scene = str(Path(__file__).parent.parent / "scenes" / "law_3x3_compression.toml")
    out = tmp_path / "frozen"
    assert main(["run", scene, "--out", str(out), "--method", "monolithic", "--secant",
                 "frozen", "-q", "--no-figures"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["history"]["option"] == "frozen" and summary["converged"]
    assert summary["history"]["residuals"][-1] <= 1e-8
    bad = tmp_path / "bad"
    assert main(["run", scene, "--out", str(bad), "--method", "decm", "--secant", "frozen",
                 "-q"]) == 2
    assert not bad.exists()


def test_cracks_grow_on_the_converged_secant_state():
    # a closed inclined crack squeezed in a material with an effective law: at the step the
    # secant iterations converge (with its faces in contact), the tips are checked on that
    # field, the crack grows, and after each increment the state carries on; the field
    # returned is the law at its own strains, with the faces in contact
    law = d.Law(kind="effective", strain=[0, 2e-5, 1e-4, 4e-4, 1e-3],
                stress=[0, 6e5, 2.4e6, 6e6, 1.2e7])
    mat = d.Material(E=3e10, nu=0.2, f_t=3e6, f_c=3e7, law=law)
    scene = d.Scene(
        grid=d.Grid(2, 2, size=(0.05, 0.05)), mesh=d.MeshOptions(size=0.01),
        materials={"m": mat}, elements=d.Elements(material="m"),
        supports=[d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",))],
        loads=[d.Load(kind="displacement", edge="top", value={"y": -6.0e-5})],
        cracks=[d.Crack(start=(0.04, 0.04), end=(0.06, 0.06))],
        fracture=d.Fracture(direction="hoop", tip_radius=0.004, increment=0.004,
                            crack_friction=0.3, nucleation=False, max_increments=6),
        solver=d.SolverOptions(method="monolithic"))
    r = d.solve(scene)
    assert len(r.run.cracks.history.increments) >= 1
    counts = r.steps[-1].contact.counts
    assert counts["stick"] + counts["slip"] > 0  # the faces touch
    eq, ratio = r.secant.T
    want = np.where(eq > law.strain[1], law(np.maximum(eq, 1e-300)) / (3e10 * np.maximum(
        eq, 1e-300)), 1.0)
    assert np.abs(ratio - want).max() < 1e-7 and ratio.min() < 0.5
    assert r.steps[-1].equilibrium.residual <= r.steps[-1].equilibrium.bound


def test_a_prism_between_friction_platens_softens_through_its_cracks():
    """Section 2.3's claim, at a size the suite affords (the three slendernesses at the
    workload's own size are ``bench/test_prism_bench.py``): the h/d = 1 prism of the
    synthetic concrete, with its identified effective law, squeezed between steel platens
    with friction 0.3 in displacement control, rises with every step, peaks (at the first
    crack's onset, between two steps) within 15% of the test's strength f_cm, and softens
    to under 70% of its peak through its cracks alone."""
    from decm_fast.scene.workloads import concrete_prism

    scene = concrete_prism(1, count=12, mesh=0.02)
    res = d.solve(scene)
    f_c = scene.materials["concrete"].f_c
    curve = res.load_curve(onsets=True)
    stress = curve.load / (scene.grid.widths[0] * f_c)
    k = curve.peak
    assert curve.onset[k] and 0 < k < len(stress) - 1
    before = res.at_step(int(curve.step[k - 1]) - 1)  # the last step before the onset
    assert before.secant[:, 1].min() < 0.99  # the law is at work (0.977; linear: 1)
    assert (np.diff(stress[:k + 1]) > 0).all()  # it rises
    assert abs(stress[k] - 1.0) <= 0.15  # f_cm is the law's own strength
    assert stress[k + 1:].min() < 0.7 * stress[k]  # and softens
    assert len(res.run.cracks.cracks) > 2  # through cracks that grew (two are the platens')


def platen_interfaces(scene):
    """The prism ``scene`` with its platens held by contact interfaces (friction 0.3)
    instead of initial cracks along its ends."""
    rows = scene.grid.rows
    return replace(scene, cracks=(), interfaces=(
        d.Interface(kind="contact", between="rows", rows=(0, rows - 2), friction=0.3),))


def test_effective_laws_beside_contact_interfaces_are_iterated():
    """An effective law beside contact interfaces, no crack: the h/d = 1 prism with its
    platens on contact interfaces. Its secant iterations go around the pair solves (the
    contact settles alone took the moduli as they were, and the run was silently linear);
    the platens stick, so it is the prism bonded to them, a bonded secant run, to 1e-6."""
    from decm_fast.scene.workloads import concrete_prism

    base = concrete_prism(1, count=4, mesh=0.02, strain=1.0e-3)
    res = d.solve(replace(platen_interfaces(base), fracture=None))
    bonded = d.solve(replace(base, cracks=(), fracture=None))
    assert res.at_step(len(res.steps) - 1).secant[:, 1].min() < 0.99  # the law at work
    a, b = res.load_curve().load, bonded.load_curve().load
    assert np.abs(a - b).max() < 1e-6 * np.abs(b).max()
    assert (np.abs(np.diff(b)) < 0.99 * np.abs(b[0])).any()  # softer than linear


def test_effective_laws_crack_beside_contact_interfaces():
    """An effective law in a cracking run beside contact interfaces: the h/d = 1 prism of
    the synthetic concrete with its platens on contact interfaces. Every solve is a pair
    solve, the secant iterations around it. Before the first crack it is the prism bonded
    to its platens without cracks (a bonded secant run: the platens stick) to 1e-6; its
    cracks then start near the law's strength and grow, every step passing the
    equilibrium check."""
    from decm_fast.scene.workloads import concrete_prism

    base = concrete_prism(1, count=12, mesh=0.02)
    scene = platen_interfaces(base).with_solver(check=True)
    res = d.solve(scene)
    bonded = d.solve(replace(base, cracks=(), fracture=None, steps=d.Steps(count=12)))
    f_c = scene.materials["concrete"].f_c
    curve = res.load_curve(onsets=True)
    k = int(np.flatnonzero(curve.onset)[0])  # the first crack's onset
    assert curve.step[k] == 6
    without = bonded.load_curve().load
    assert np.abs(curve.load[:5] - without[:5]).max() < 1e-6 * without[4]
    assert abs(curve.load[k] / (scene.grid.widths[0] * f_c) - 1.0) <= 0.15
    assert len(res.run.cracks.cracks) >= 2
    assert res.steps[-1].equilibrium.residual <= res.steps[-1].equilibrium.bound
