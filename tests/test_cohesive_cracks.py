"""Cohesive crack faces (issue 28, section 1): a bar in tension cut across by one crack
whose faces carry the softening curve's traction while they open.

The bar (nu = 0, so the field is uniform) is held on its left edge and pulled by its right
one; the crack is a pre-set ``[[cracks]]`` line across the middle element. Before the faces
yield the bar is elastic; after, the stress in the bar and the faces' opening must lie on
the curve, and once the faces are past ``w_c`` the external work (the area under the
load-displacement curve, an independent measure) and the faces' own record of dissipated
energy are both G_F times the crack area.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import decm_fast as d
from decm_fast.contact.softening import CURVES, Softening
from decm_fast.errors import ConvergenceError
from decm_fast.scene import SceneError
from plates import notched_plate as plate
from plates import top_force as plate_curve
from test_crack_contact import compressed_crack

L, H, T = 0.3, 0.1, 1.0
E, F_T, G_F = 3e10, 3e6, 100.0


def bar(curve: str, count: int, faces: str = "cohesive", beta: float = 1.0) -> d.Scene:
    """The bar, pulled to the elastic elongation at f_t plus 1.05 w_c in ``count`` steps."""
    w_c = Softening(curve, F_T, G_F).w_c
    return d.Scene(
        grid=d.Grid(rows=1, cols=3, size=(L / 3, H)), mesh=d.MeshOptions(size=H / 8),
        materials={"matrix": d.Material(E=E, nu=0.0, f_t=F_T, f_c=10 * F_T, G_F=G_F)},
        supports=(d.Support(edge="left", fix=("x",)), d.Support(point=(0.0, 0.0), fix=("y",)),
                  d.Support(point=(L, 0.0), fix=("y",))),
        loads=(d.Load(kind="displacement", edge="right",
                      value={"x": F_T * L / E + 1.05 * w_c}),),
        cracks=(d.Crack(start=(L / 2, 0.0), end=(L / 2, H), faces="cohesive"),),
        fracture=d.Fracture(tip_radius=0.01, nucleation=False, faces=faces, softening=curve,
                            shear_weight=beta),
        steps=d.Steps(count=count), solver=d.SolverOptions(method="monolithic", check=False))


def curve_of(res):
    """Per step: the right edge's displacement, the force on it (N), the faces' mean
    opening (m) and the spread of the opening over the faces."""
    model = res.steps[-1].model
    right = np.flatnonzero(np.isclose(model.mesh.points[:, 0], L))
    faces = res.run.cracks.faces
    out = []
    for s in res.steps:
        R = s.model.reactions(s.u, s.loads)
        w = faces.opening(s.u)
        out.append((s.u[2 * right[0]], R[2 * right].sum(), w.mean(), np.ptp(w)))
    return np.array(out)


@pytest.fixture(scope="module", params=list(CURVES))
def pulled(request):
    return request.param, d.solve(bar(request.param, 240))


def test_the_softening_branch_follows_the_law(pulled):
    curve, res = pulled
    law = Softening(curve, F_T, G_F)
    c = curve_of(res)
    u, force, w, spread = c.T
    stress = force / (H * T)
    open_ = w > 1e-12 * law.w_c
    assert open_.sum() >= 120 and (~open_).sum() >= 10  # both branches are in the run
    # elastic before the faces yield: stress = E u / L, the faces shut
    assert np.allclose(stress[~open_], E * u[~open_] / L, rtol=1e-9)
    assert stress[~open_].max() <= F_T * (1 + 1e-9)
    # after: one uniform opening, and the bar's stress is the curve's traction there
    assert spread[open_].max() <= 1e-9 * w.max()
    assert np.abs(stress[open_] - law.traction(w[open_])).max() <= 1e-6 * F_T
    # the bar's elastic part and the crack make the elongation
    assert np.allclose(u[open_], w[open_] + stress[open_] * L / E, rtol=1e-9)


def test_the_dissipated_energy_is_G_F_times_the_crack_area(pulled):
    curve, res = pulled
    u, force, w, _ = curve_of(res).T
    area = H * T
    # the external work, by the trapezoid rule; the faces are past w_c: nothing is stored
    assert abs(force[-1]) <= 1e-9 * F_T * area
    work = np.trapezoid(np.concatenate([[0.0], force]), np.concatenate([[0.0], u]))
    assert work == pytest.approx(G_F * area, rel=0.01)
    # the faces' own record: per step, per crack; it never decreases
    steps = res.run.cracks.cohesive
    assert [s.step for s in steps] == [s.step for s in res.steps]
    spent = np.array([s.dissipated for s in steps])
    assert (np.diff(spent) >= -1e-9 * G_F * area).all()
    assert spent[-1] == pytest.approx(G_F * area, rel=0.01)
    assert steps[-1].per_crack == pytest.approx((spent[-1],), rel=1e-12)
    # the profile along the crack: every pair, ordered along it, all past w_c at the end
    prof = steps[-1].profiles[0]
    assert len(prof.s) == len(res.run.cracks.faces) and (np.diff(prof.s) >= 0).all()
    assert set(prof.state) == {"open"}


@pytest.mark.parametrize("curve", list(CURVES))
def test_the_face_tractions_and_their_tangent(curve):
    # the settle's tractions equal the curves' own mixed-mode law (Camacho-Ortiz, secant
    # below delta_max), and its tangent is their derivative (central differences)
    from decm_fast.fracture.cohesive_faces import face_tractions

    law = Softening(curve, F_T, G_F)
    rng = np.random.default_rng(3)
    w_n = rng.uniform(0.02, 0.9, 40) * law.w_c
    w_t = rng.uniform(-0.5, 0.5, 40) * law.w_c
    beta = 0.7
    dmax = np.where(rng.random(40) < 0.5, 0.0, 1.3 * np.hypot(w_n, beta * w_t))
    t_n, t_t, D = face_tractions(law, beta, w_n, w_t, dmax)
    ref = law.mixed(w_n, w_t, beta, dmax)
    assert np.allclose(t_n, ref.t_n, rtol=1e-12, atol=1e-9 * F_T)
    assert np.allclose(t_t, ref.t_t, rtol=1e-12, atol=1e-9 * F_T)
    h = 1e-7 * law.w_c
    for j, (dn, dt) in enumerate(((h, 0.0), (0.0, h))):
        up = face_tractions(law, beta, w_n + dn, w_t + dt, dmax)
        down = face_tractions(law, beta, w_n - dn, w_t - dt, dmax)
        fd = np.stack([(up[0] - down[0]) / (2 * h), (up[1] - down[1]) / (2 * h)], axis=1)
        smooth = np.abs(np.hypot(w_n, beta * w_t) - dmax) > 1e-5 * law.w_c
        if curve == "bilinear":  # the kink at w_1
            delta = np.hypot(w_n, beta * w_t)
            smooth &= np.abs(delta - 0.8 * G_F / F_T) > 1e-5 * law.w_c
        assert np.allclose(D[smooth, :, j], fd[smooth], rtol=1e-4,
                           atol=1e-6 * F_T / law.w_c)


def test_free_faces_stay_free_and_the_default_is_free():
    assert d.Fracture().faces == "free"
    scene = bar("linear", 4, faces="cohesive")
    res = d.solve(dataclasses.replace(scene, fracture=dataclasses.replace(scene.fracture, faces="free"), cracks=(dataclasses.replace(scene.cracks[0], faces="free"),)))
    assert res.run.cracks.cohesive == []
    assert all(s.contact is None for s in res.steps)  # the faces never close, carry nothing


def test_cohesive_faces_need_G_F_and_one_law():
    base = bar("linear", 2)
    with pytest.raises(SceneError, match="materials.matrix.G_F"):
        d.Scene(**{**base.__dict__, "materials": {
            "matrix": d.Material(E=E, nu=0.0, f_t=F_T, f_c=10 * F_T)}})
    with pytest.raises(SceneError, match="shear_weight"):
        d.Fracture(faces="cohesive", shear_weight=-1.0)
    with pytest.raises(SceneError, match="softening"):
        d.Fracture(faces="cohesive", softening="cubic")
    with pytest.raises(SceneError, match="faces"):
        d.Fracture(faces="sticky")


def test_the_state_changes_are_capped():
    # a cap of no state change in a step: the faces that must yield raise, naming the cap
    import dataclasses

    from decm_fast.fracture import cohesive_faces as cf

    scene = bar("linear", 4)
    original = cf.FaceSettle.__init__

    def capped(self, *args, **kw):
        original(self, *args, **{**kw, "max_changes": 0})

    cf.FaceSettle.__init__ = capped
    try:
        with pytest.raises(ConvergenceError, match="still change state"):
            d.solve(dataclasses.replace(scene, steps=d.Steps(count=1)))
    finally:
        cf.FaceSettle.__init__ = original


# ---------------------------------------------------------------- a notched plate
# (tests/plates.py; bench/cohesive_objectivity.py runs the finer radii and meshes)
@pytest.fixture(scope="module")
def plates():
    runs = {key: d.solve(plate(*key)) for key in
            [(0.02, 0.01), (0.0141, 0.01), (0.01, 0.01), (0.01, 0.005), (0.01, 0.02)]}
    return runs, {key: plate_curve(res) for key, res in runs.items()}


def test_a_notched_plate_keeps_its_residual_strength_on_a_continuous_curve(plates):
    runs, curves = plates
    res, f = runs[(0.01, 0.01)], curves[(0.01, 0.01)]
    k = int(np.argmax(f))
    assert 2 <= k <= 8  # the peak inside the run, the crack grown before it
    # the crack grows from the peak on, as its faces yield (never ahead of the steps'
    # stress: each step ends with every tip's check passed, d >= 0)
    grown = [i.step for i in res.run.cracks.history.increments]
    assert grown and min(grown) <= k + 1
    # past the peak it carries on, falling step by step: no jump, no lost piece
    after = f[k:]
    assert (np.diff(after) <= 1e-6 * f[k]).all()
    assert after[1] > 0.8 * f[k] and (after[:-5] > 0.05 * f[k]).all()
    assert np.abs(np.diff(f)).max() <= 0.3 * f[k]
    # the faces of the grown crack: at the end past w_c, having spent G_F over the
    # ligament (80 mm), and the notch spent nothing
    last = res.run.cracks.cohesive[-1]
    assert last.dissipated == pytest.approx(G_F * 0.08 * T, rel=0.01)
    states = set(last.profiles[0].state)
    assert states == {"open"}
    # before the peak a cohesive zone runs ahead of the open part: both are on the crack
    mid = res.run.cracks.cohesive[k - 1].profiles[0]
    assert "cohesive" in mid.state and mid.cohesive_length > 0.0


def test_the_curve_does_not_depend_on_the_tip_radius_or_the_mesh(plates):
    _, curves = plates
    peak = curves[(0.01, 0.01)].max()
    # r from 5 to 20 mm on a 10 mm mesh: under 3% of the peak at every step
    diff_r = np.abs(curves[(0.01, 0.005)] - curves[(0.01, 0.02)]).max() / peak
    assert diff_r < 0.03
    # three meshes (20, 14, 10 mm) at r = 10 mm: under 3%
    for h in (0.02, 0.0141):
        assert np.abs(curves[(h, 0.01)] - curves[(0.01, 0.01)]).max() / peak < 0.03


def test_a_snap_back_stops_at_its_step():
    # G_F = 0.01 N/m: w_c = 6.7 nm, and the bar (0.3 m) is longer than E w_c / f_t = 67 mm:
    # past the peak its elongation must fall, which the pulled edge cannot do. The edge is
    # pulled 0.1 mm in 10 steps (the bar of G_F = 100 N/m), so step 3 ends at the peak
    # (f_t L / E = 0.03 mm) and step 4 is the first past it: the run stops there, naming
    # it, instead of returning a jump
    base = bar("linear", 10)
    scene = dataclasses.replace(base, materials={"matrix": d.Material(
        E=E, nu=0.0, f_t=F_T, f_c=10 * F_T, G_F=0.01)})
    with pytest.raises(ConvergenceError, match=r"step 4: the cohesive crack faces snap back"):
        d.solve(scene)


@pytest.mark.parametrize("beta, mu", [(75.0, 0.6), (45.0, 0.3), (45.0, 0.0)])
def test_closed_faces_are_contact_pairs_as_with_free_faces(beta, mu):
    # a notch (free faces in a cohesive run) squeezed shut: it sticks (75 deg, mu 0.6) or
    # slips by Coulomb (45 deg): the cohesive faces' settle must give the field of the
    # contact settle of free faces (the Section 2.1 laws), the oracle here
    free = compressed_crack(beta, mu)
    m = free.materials["matrix"]
    cohesive = dataclasses.replace(
        free, materials={"matrix": dataclasses.replace(m, G_F=100.0)},
        fracture=dataclasses.replace(free.fracture, faces="cohesive"))
    a, b = d.solve(free), d.solve(cohesive)
    ua, ub = a.steps[-1].u, b.steps[-1].u
    assert np.abs(ua - ub).max() <= 1e-8 * np.abs(ua).max()
    ca, cb = a.steps[-1].contact, b.steps[-1].contact
    assert np.allclose(cb.normal_force, -ca.normal_force, atol=1e-8 *
                       np.abs(ca.normal_force).max()) or np.allclose(
        cb.normal_force, ca.normal_force, atol=1e-8 * np.abs(ca.normal_force).max())
    # Coulomb on every slipping pair: |T| = mu |N|; none in tension
    rec = b.run.cracks.cohesive[-1].faces
    assert (rec.t_n <= 1e-9 * np.abs(rec.t_n).max()).all()
    assert (np.abs(rec.t_t) <= mu * np.abs(rec.t_n) + 1e-8 * np.abs(rec.t_n).max()).all()


def test_coarse_steps_reach_the_same_end_and_the_files_are_written(tmp_path):
    # six steps jump over the whole softening branch in two: the faces end past w_c, all
    # G_F spent, and a run's files (cracks.png with the faces' states) are written
    res = d.solve(bar("linear", 6))
    spent = [s.dissipated for s in res.run.cracks.cohesive]
    assert spent[0] == 0.0 and spent[-1] == pytest.approx(G_F * H * T, rel=1e-9)
    res.write(tmp_path)
    assert (tmp_path / "cracks.png").stat().st_size > 0


@pytest.mark.parametrize("heading_deg, refused", [(0.0, False), (60.0, False), (89.0, False),
                                                  (95.0, True), (180.0, True), (-120.0, True)])
def test_a_cohesive_tip_turning_back_on_its_path_stops_the_run(heading_deg, refused):
    # the branch first grew along +y; a direction more than 90 deg from it turns back
    from decm_fast.fracture.cracks import Branch
    from decm_fast.fracture.growth import refuse_turning_back
    br = Branch([np.array([1.0, 0.1]), np.array([1.0, 0.11])], 1)
    direction = math.radians(90.0 + heading_deg)
    if not refused:
        refuse_turning_back(br, direction, 0, 0, 7)
        return
    with pytest.raises(d.ConvergenceError) as err:
        refuse_turning_back(br, direction, 0, 0, 7)
    assert err.value.reason == "turned_back" and "step 7" in str(err.value)


def test_petersson_beam_cracks_straight_through_its_peak_and_softens():
    # the cohesive tip's rule (traction: MTS with the averaged traction's mixity) keeps the
    # mode I crack of a deep-notched beam straight although its T-stress is positive (the
    # pole rule, the hoop stress's peak and the normal to sigma_1 all turned it sideways and
    # back, docs/explanation/cracks.md), and stops the tip where the ligament ahead is in
    # compression: the curve rises to its peak and softens to the last step
    scene = d.load_scene(Path(__file__).parent.parent / "bench" / "scenes"
                         / "petersson_beam.toml")
    res = d.solve(scene)
    curve = res.load_curve()
    assert len(curve.load) == 50
    path = np.concatenate(res.crack_paths())
    low = path[:, 1] < 0.17
    assert np.abs(path[low, 0] - 1.0).max() < 5e-4  # straight up from the notch
    assert np.abs(path[:, 0] - 1.0).max() < 1e-2  # bending a little under the plate only
    assert 0.17 < path[:, 1].max() < 0.2  # it rose most of the ligament, not through it
    peak = int(np.argmax(np.abs(curve.load)))
    # pinned (2026-12-24): 0.756 kN at 0.37 mm, code_aster's reference point 0.774 at 0.365
    assert abs(curve.load[peak]) == pytest.approx(756.0, rel=0.01)
    assert 0.3e-3 < abs(curve.displacement[peak]) < 0.45e-3
    assert abs(curve.load[-1]) < 0.7 * abs(curve.load[peak])  # softened
    # the faces spent no more than G_F over the ligament (0.1 m x 0.05 m)
    assert 0.0 < curve.dissipated[-1] <= 124.0 * 0.1 * 0.05


def test_petersson_beam_does_not_depend_on_the_tip_radius():
    # r = 10 and 20 mm on a 5 mm mesh: the onset is read within min(r, h) of the tip and
    # judged there (not over the direction's 2 r disc, which reached the compressed top of
    # the ligament and arrested the tip: the tail 36% high at r = 20 mm; read at r / 4
    # there the tip lagged and the beam peaked 5% high). bench/cohesive_objectivity.py
    # --beam runs r = 5, 10, 20 mm (the factor 4) at this mesh; on the scene's 10 mm mesh
    # the post-peak curve is a stair whose treads move a step with r (4.8%)
    scene = d.load_scene(Path(__file__).parent.parent / "bench" / "scenes"
                         / "petersson_beam.toml")
    curves = {}
    for r in (0.01, 0.02):
        run = dataclasses.replace(
            scene, mesh=dataclasses.replace(scene.mesh, size=0.005, inclusion_size=None),
            fracture=dataclasses.replace(scene.fracture, tip_radius=r))
        curves[r] = np.abs(d.solve(run).load_curve().load)
    peak = curves[0.01].max()
    assert np.abs(curves[0.01] - curves[0.02]).max() / peak < 0.03


def test_the_traction_rule_keeps_a_mode_i_tip_straight_under_a_positive_t_stress():
    # a uniform field whose stress along a vertical crack (sigma_yy, the T-stress) exceeds
    # the stress across it: the pole rule follows sigma_1 and turns the tip 90 deg; the
    # traction rule reads the traction on the plane ahead (no shear: mode I), straight
    from decm_fast.fracture.tips import check_tip
    pts, tris = _square_mesh(0.2, 21)
    stress = np.tile([1.0e6, 2.0e6, 0.0], (len(tris), 1))
    mat = np.zeros(len(tris), dtype=np.int64)
    f_t, a = np.array([0.5e6]), np.array([5.0e6])
    tip = np.array([0.0, 0.0])
    common = (tip, 0.5 * math.pi, 0.02, 12)
    pole = check_tip(*common, "pole", pts, tris, stress, mat, f_t, a, front=True)
    rule = check_tip(*common, "traction", pts, tris, stress, mat, f_t, a, front=True)
    assert abs(abs(pole.kink) - 0.5 * math.pi) < 1e-6
    assert abs(rule.kink) < 1e-9
    # its onset is the traction across the plane it extends: sigma_xx against f_t
    assert rule.d == pytest.approx(0.5e6 - 1.0e6, rel=1e-9)
    # shear on the plane ahead turns it by the MTS angle of (K_I, K_II) = (t_n, t_s): the
    # heading is +y, the plane's normal -x, so t_n = sigma_xx and t_s = -tau_xy
    stress[:, 2] = 0.4e6
    sheared = check_tip(*common, "traction", pts, tris, stress, mat, f_t, a, front=True)
    k1, k2 = 1.0e6, -0.4e6
    mts = 2 * math.atan((k1 - math.sqrt(k1**2 + 8 * k2**2)) / (4 * k2))
    assert mts > 0 and sheared.kink == pytest.approx(mts, abs=1e-9)
    # nearly pure shear ahead: towards the MTS limit, 70.5 deg
    stress[:] = [1.0e3, 0.0, 1.0e6]
    shear = check_tip(*common, "traction", pts, tris, stress, mat, f_t, a, front=True)
    assert abs(shear.kink) == pytest.approx(math.radians(70.53), abs=2e-3)
    # a closed plane ahead: no mixity to read, the tip is arrested whatever the stress
    # along it (here 3 MPa, six times the strength)
    stress[:] = [-1.0e6, 3.0e6, 1.0e6]
    closed = check_tip(*common, "traction", pts, tris, stress, mat, f_t, a, front=True)
    assert closed.kink == 0.0 and closed.d == pytest.approx(0.5e6 + 1.0e6, rel=1e-9)


def _square_mesh(half: float, n: int):
    """A structured triangle mesh of the square [-half, half]^2, n nodes a side."""
    x = np.linspace(-half, half, n)
    X, Y = np.meshgrid(x, x)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    k = np.arange(n * n).reshape(n, n)
    a, b, c, e = k[:-1, :-1].ravel(), k[:-1, 1:].ravel(), k[1:, :-1].ravel(), k[1:, 1:].ravel()
    return pts, np.concatenate([np.column_stack([a, b, e]), np.column_stack([a, e, c])])


def test_the_load_curve_carries_the_energy_the_faces_dissipated():
    # the bar's curve: what the faces spent by each step, from zero to G_F times the area
    res = d.solve(bar("linear", 6))
    curve = res.load_curve()
    spent = [s.dissipated for s in res.run.cracks.cohesive]
    assert curve.dissipated.tolist() == spent
    assert curve.dissipated[0] == 0.0
    assert curve.dissipated[-1] == pytest.approx(G_F * H * T, rel=1e-9)
    assert (np.diff(curve.dissipated) >= 0).all()


def test_an_intact_face_in_compression_yields_in_shear_past_beta_f_t_plus_coulomb():
    # what bounds a tied (intact) face: in tension its Camacho-Ortiz effective traction;
    # in compression its shear less mu |t_n|, over beta (before, an intact face in
    # compression never yielded, and a compressed prism's shear cracks carried 17 times
    # their compression)
    from decm_fast.contact.face_law import effective_traction

    f_t, beta, mu = 3e6, 0.5, 0.6
    t_n = np.array([2e6, -10e6, -10e6, -10e6, 0.0])
    t_t = np.array([0.0, beta * f_t + mu * 10e6 - 1.0, beta * f_t + mu * 10e6 + 1.0,
                    -(beta * f_t + mu * 10e6 + 1.0), beta * f_t])
    eff = effective_traction(t_n, t_t, beta, mu)
    assert eff[0] == pytest.approx(2e6)  # pure tension: t_n itself
    assert eff[1] < f_t < eff[2]  # compression: the shear strength beta f_t + mu |t_n|
    assert eff[3] == pytest.approx(eff[2])  # either sense of the shear
    assert eff[4] == pytest.approx(f_t)  # no normal traction: |t_t| / beta
    assert effective_traction(t_n[1:2], np.array([5e7]), 0.0, mu)[0] == 0.0  # beta = 0
