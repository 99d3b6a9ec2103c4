"""Softening joints (Lourenco & Rots 1997) on twin-node pairs, settled by Newton's method on
the condensed pair system: a bar across one joint in tension, a joint under
pre-compression in shear, a compliant joint's springs, and the snap-back refusal."""

import numpy as np
import pytest

import decm_fast as d
from decm_fast.contact import SLIP, PairProblem
from decm_fast.contact.softening import CURVES, Softening
from decm_fast.errors import ConvergenceError
from decm_fast.mesh import build_mesh, split_twins
from decm_fast.model import Model

E, FT, GF, H, T = 30e9, 1e6, 100.0, 0.1, 0.1  # the bar: two 0.1 m squares, 0.1 m thick
AREA = H * T
KN = 1e12  # a compliant joint's normal stiffness (N/m^3)


def bar(curve, U, factors, stiffness=None, E=E, G_F=GF):
    """Two elements, one above the other, joined by a softening joint in tension: the
    bottom clamped, the top edge pulled up by U (nu = 0: the stress is uniform)."""
    return d.Scene(
        grid=d.Grid(rows=2, cols=1, size=(H, H)), mesh=d.MeshOptions(size=0.05),
        materials={"m": d.Material(E=E, nu=0.0)}, elements=d.Elements(material="m"),
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value={"y": U}),),
        interfaces=(d.Interface(kind="cohesive", between="rows", tensile_strength=FT,
                                G_F=G_F, softening=curve, stiffness=stiffness),),
        steps=d.Steps(factors=tuple(factors)), analysis=d.Analysis(thickness=T),
    ).with_solver(method="monolithic", contact="newton", check=False)


def curve_of(res):
    c = res.load_curve()
    return np.abs(c.load), c.displacement


def work(F, u):
    """The external work along the curve (trapezoids from the origin)."""
    return float(np.trapezoid(np.concatenate([[0.0], F]), np.concatenate([[0.0], u])))


@pytest.mark.parametrize("curve", list(CURVES))
def test_a_compliant_joint_in_tension_follows_its_softening_curve(curve):
    """The bar's force over the joint area equals the law at the joint's opening (the
    imposed displacement less the elements' and the joint's elastic stretch) to 1e-6 of
    f_t on the whole softening branch; the work done by the end is G_F times the joint
    area to 1% (the cut exponential tail, the trapezoids)."""
    s = Softening(curve, FT, GF)
    U = 1.05 * s.w_c + 2 * H * FT / E + FT / KN
    n = 120
    res = d.solve(bar(curve, U, np.linspace(1 / n, 1, n), {"normal": KN, "shear": KN}))
    F, u = curve_of(res)
    sigma = F / AREA
    w = u - sigma * (2 * H / E + 1 / KN)
    soft = w > 1e-3 * s.w_c
    assert soft.sum() > 60
    assert np.abs(sigma[soft] - s.traction(w[soft])).max() < 1e-6 * FT
    assert sigma[-1] == pytest.approx(0.0, abs=1e-6 * FT)
    assert work(F, u) == pytest.approx(GF * AREA, rel=1e-2)


@pytest.mark.parametrize("curve", ["linear", "exponential"])
def test_a_rigid_joint_in_tension_softens_and_dissipates_G_F(curve):
    """Without a stiffness the joint is tied until it reaches f_t (the elastic bar's
    E U / 2H exactly), then follows its curve: to 1e-4 f_t (the penalty's elastic part)
    and G_F times its area to 1%."""
    s = Softening(curve, FT, GF)
    U = 1.05 * s.w_c + 2 * H * FT / E
    n = 120
    res = d.solve(bar(curve, U, np.linspace(1 / n, 1, n)))
    F, u = curve_of(res)
    sigma = F / AREA
    elastic = u < 2 * H * FT / E
    assert np.abs(sigma[elastic] - E * u[elastic] / (2 * H)).max() < 1e-9 * FT
    w = u - sigma * 2 * H / E
    soft = w > 1e-3 * s.w_c
    assert np.abs(sigma[soft] - s.traction(w[soft])).max() < 1e-4 * FT
    assert work(F, u) == pytest.approx(GF * AREA, rel=1e-2)
    assert res.steps[-1].contact.counts["bonded"] == 0


def test_a_compliant_joint_is_a_spring_in_series_with_the_bar():
    """Below f_t the bar and the joint are springs in series: F / U = 1 / (2 H / (E A) +
    1 / (kn A))."""
    U = 0.5 * FT * (2 * H / E + 1 / KN)
    res = d.solve(bar("exponential", U, [0.5, 1.0], {"normal": KN, "shear": KN}))
    F, u = curve_of(res)
    k = 1.0 / (2 * H / (E * AREA) + 1.0 / (KN * AREA))
    assert F / u == pytest.approx(np.full(2, k), rel=1e-9)


def shear_joint(mu, mu_res, count, stiffness=None):
    """A joint between two 0.2 x 0.05 m blocks under 1 MPa of pre-compression (a platen on
    top, the force constant), the top pushed sideways; the bottom clamped."""
    b, h = 0.2, 0.05
    U = 20 * 125.0 / 0.35e6
    factors = np.concatenate([np.linspace(1e-4, 0.02, 200), np.linspace(0.02, 1, count)[1:]])
    return d.Scene(
        grid=d.Grid(rows=2, cols=1, widths=[b], heights=[h, h]),
        mesh=d.MeshOptions(size=0.025), materials={"m": d.Material(E=E, nu=0.2)},
        elements=d.Elements(material="m"), supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="platen", edge="top", value={"y": -1.0e6 * b * T}, constant=True),
               d.Load(kind="displacement", edge="top", value={"x": U})),
        interfaces=(d.Interface(kind="cohesive", between="rows", tensile_strength=0.25e6,
                                G_F=18.0, cohesion=0.35e6, G_F_II=125.0, friction=mu,
                                residual_friction=None if mu == 0 else mu_res,
                                stiffness=stiffness),),
        steps=d.Steps(factors=tuple(factors)), analysis=d.Analysis(thickness=T),
    ).with_solver(method="monolithic", contact="newton", check=False), b * T


@pytest.mark.parametrize("stiffness", [None, {"normal": 1e11, "shear": 1e10}])
def test_mode_II_peaks_at_c_plus_mu_sigma_and_softens_to_mu_residual_sigma(stiffness):
    """The shear force peaks at (c + mu sigma) A, within 1% (the shear is not quite uniform
    along the joint: the blocks deform), and never above it; with the cohesion gone every
    pair slides at mu_res times its own compression, which sums to mu_res N to 1e-6."""
    sc, A = shear_joint(0.75, 0.5, 150, stiffness)
    F, _ = curve_of(d.solve(sc))
    peak = (0.35e6 + 0.75 * 1.0e6) * A
    assert 0.99 * peak < F.max() <= peak * (1 + 1e-9)
    assert F[-1] == pytest.approx(0.5 * 1.0e6 * A, rel=1e-6)


def test_mode_II_without_friction_dissipates_G_F_II():
    """With mu = 0 the shear softens to zero and the work done is G_F_II times the joint
    area, to 1%."""
    sc, A = shear_joint(0.0, 0.0, 150)
    F, u = curve_of(d.solve(sc))
    assert F[-1] < 1e-6 * F.max()
    assert work(F, u) == pytest.approx(125.0 * A, rel=1e-2)


def test_a_bar_longer_than_its_characteristic_length_snaps_back_and_is_refused():
    """E G_F / f_t^2 = 1 cm, the bar 20 cm: past the peak the displacement would have to
    fall; the step after it is refused, named, as a snap-back (never a jump)."""
    Eb, gf = 1e9, 10.0
    U = 1.05 * Softening("exponential", FT, gf).w_c + 2 * H * FT / Eb
    n = 120
    with pytest.raises(ConvergenceError, match=r"step 88 .*snaps back"):
        d.solve(bar("exponential", U, np.linspace(1 / n, 1, n), E=Eb, G_F=gf))


def test_a_scene_without_softening_keys_keeps_the_contact_settles():
    sc = bar("exponential", 1e-5, [1.0])
    plain = d.Scene(**{**sc.__dict__, "interfaces": (
        d.Interface(kind="cohesive", between="rows", tensile_strength=FT),)})
    mesh, pairs = split_twins(build_mesh(plain), plain)
    assert PairProblem(Model(plain, mesh), pairs, plain.solver).laws is None
    mesh, pairs = split_twins(build_mesh(sc), sc)
    laws = PairProblem(Model(sc, mesh), pairs, sc.solver).laws
    # the tributary areas sum to the joint's
    assert laws.area.sum() == pytest.approx(AREA, rel=1e-12)
    assert sorted(laws.area) == pytest.approx([0.25 * AREA, 0.25 * AREA, 0.5 * AREA])


def face_bar(curve):
    """The bar with its joint's pairs given the cohesive crack-face law (the record a crack
    analysis hands the settle), settled directly step by step."""
    from decm_fast.contact import ContactHistory, PairLaws, PairStates, settle_joints

    s = Softening(curve, FT, GF)
    U = 1.05 * s.w_c + 2 * H * FT / E
    sc = bar(curve, U, [1.0])
    # the top held along x too: faces that have lost their traction leave no piece free
    sc = d.Scene(**{**sc.__dict__, "interfaces": (
        d.Interface(kind="cohesive", between="rows", tensile_strength=FT),),
        "loads": (d.Load(kind="displacement", edge="top", value=[0.0, U]),)})
    mesh, pairs = split_twins(build_mesh(sc), sc)
    prob = PairProblem(Model(sc, mesh), pairs, sc.solver)
    prob.laws = PairLaws.faces(s, pairs.length * T,
                               beta=0.5)
    ps = PairStates.at_rest(pairs)
    history = ContactHistory(method="contact", tol=1e-8)

    def at(k, factor):
        sol, _ = settle_joints(prob, ps, k, factor, history, 1e-8, 200, T)
        return float(-sol.lam_n.sum()), float(sol.gap.mean()), factor * U

    return s, U, at, prob


@pytest.mark.parametrize("curve", ["linear", "hordijk"])
def test_cohesive_faces_follow_the_curve_and_dissipate_G_F(curve):
    """Crack-face pairs (PairLaws.faces) in the softening settle: rigid until f_t, then the
    curve in the faces' opening to 1e-4 of f_t (the penalty's elastic part), G_F A to 1%."""
    s, U, at, _ = face_bar(curve)
    n = 120
    F, w, u = np.array([at(k, k / n) for k in range(1, n + 1)]).T
    soft = w > 1e-3 * s.w_c
    assert soft.sum() > 60
    assert np.abs(F[soft] / AREA - s.traction(w[soft])).max() < 1e-4 * FT
    assert work(F, u) == pytest.approx(GF * AREA, rel=1e-2)


def test_cohesive_faces_unload_along_the_secant_and_reload_on_it():
    """Opened to 0.3 w_c, unloaded to half that opening and loaded again: the traction lies
    on the secant to the origin, t(w_max) w / w_max, to 1e-4 of f_t, until the faces pass
    w_max and follow the curve again."""
    s, U, at, prob = face_bar("linear")
    wmax_factor = (0.3 * s.w_c + 2 * H * FT / E) / U
    path = list(np.linspace(wmax_factor / 40, wmax_factor, 40))
    path += list(np.linspace(wmax_factor, 0.2 * wmax_factor, 20)[1:])
    path += list(np.linspace(0.2 * wmax_factor, 1.5 * wmax_factor, 30)[1:])
    rows = np.array([at(k, f) for k, f in enumerate(path, start=1)])
    dmax = float(prob.laws.delta_max.max())
    F, w = rows[:, 0], rows[:, 1]
    wm = rows[39, 1]  # the largest opening before the unloading
    back = np.arange(40, 40 + 19 + 10)  # unloading, then reloading below w_max
    back = back[w[back] < 0.999 * wm]
    assert len(back) > 20
    env = float(s.traction(wm))
    assert np.abs(F[back] / AREA - env * w[back] / wm).max() < 1e-4 * FT
    assert F[-1] / AREA == pytest.approx(float(s.traction(w[-1])), abs=1e-4 * FT)
    assert dmax > wm


def test_the_softening_wall_reads_its_joints_and_both_methods_agree_while_elastic():
    """The shear wall of bench/scenes/masonry_shear_wall_softening.toml: every pair is a
    Lourenco-Rots joint with the scene's stiffness; over its first two steps (elastic,
    0.025 mm each) monolithic and decm-fast give the same base shear to 1e-6."""
    from pathlib import Path

    from decm_fast.contact.pair_laws import JOINT

    path = Path(__file__).parent.parent / "bench" / "scenes" / \
        "masonry_shear_wall_softening.toml"
    sc = d.load_scene(path)
    joint = sc.interfaces[0]
    assert (joint.G_F, joint.G_F_II, joint.stiffness) == (18.0, 125.0, (8.2e10, 3.6e10))
    # written out and read back (a checkpoint's scene), the joints are the same
    from decm_fast.scene.toml import scene_from_dict, scene_to_dict
    assert scene_from_dict(scene_to_dict(sc)).interfaces == sc.interfaces
    count = sc.steps.count
    loads = tuple(d.Load(kind="displacement", edge="top", value={"x": ld.value[0] * 2 / count})
                  if ld.kind == "displacement" else ld for ld in sc.loads)
    short = d.Scene(**{**sc.__dict__, "loads": loads, "steps": d.Steps(count=2)})
    mesh, pairs = split_twins(build_mesh(short), short)
    laws = PairProblem(Model(short, mesh), pairs, short.solver).laws
    assert (laws.kind == JOINT).all() and (laws.kn == 8.2e10).all()
    H = []
    for method in ("monolithic", "decm-fast"):
        res = d.solve(short.with_solver(method=method))
        H.append([-row["reactions"]["bottom"][0] for row in res.step_table()])
        assert [st.iterations for st in res.steps] == [1, 1]  # elastic: one solve a step
    assert H[1] == pytest.approx(H[0], rel=1e-6)


def platen_block(interfaces, ux: float) -> d.Scene:
    """Two rows of two 0.1 m elements, the bottom clamped, the top edge pushed down by
    10 um and sideways by ``ux``, with ``interfaces`` between them."""
    return d.Scene(
        grid=d.Grid(rows=2, cols=2, size=(0.1, 0.1)), mesh=d.MeshOptions(size=0.02),
        materials={"m": d.Material(E=E, nu=0.2)}, elements=d.Elements(material="m"),
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value={"x": ux, "y": -1e-5}),),
        interfaces=tuple(interfaces), steps=d.Steps(count=2),
    ).with_solver(method="monolithic", contact="newton", check=False)


@pytest.mark.parametrize("ux", [2e-5, 3e-5])
def test_contact_pairs_beside_softening_joints_settle_as_the_contact_newton_does(ux):
    # a contact interface between the rows, slipping in part (ux = 20 um) or
    # everywhere (30 um), beside joints too strong to yield between the columns: the
    # joints' Newton method (penalty contact) gives the semismooth Newton settle's field
    # without them. (Where part slips, the active set and align settles, two steps or
    # more, end on other stick-slip splits of the same reactions: frictional contact at
    # mu = 0.6 need not have one solution)
    contact = d.Interface(kind="contact", between="rows", friction=0.6)
    joint = d.Interface(kind="cohesive", between="cols", friction=0.6, tensile_strength=1e9,
                        cohesion=1e9, G_F=10.0, G_F_II=20.0)
    a, b = d.solve(platen_block((contact,), ux)), d.solve(platen_block((contact, joint), ux))
    pa, pb = a.model.mesh.points, b.model.mesh.points
    # the nodes off the contact line, where twin copies would differ by the slip
    off = np.abs(pa[:, 1] - 0.1) > 1e-9
    match = np.array([np.flatnonzero((np.abs(pb - q) < 1e-12).all(axis=1))[0]
                      for q in pa[off]])
    for sa, sb in zip(a.steps, b.steps):
        ua, ub = sa.u.reshape(-1, 2)[off], sb.u.reshape(-1, 2)[match]
        assert np.abs(ua - ub).max() < 1e-3 * np.abs(ua).max()
        ra = a.model.reactions(sa.u, sa.loads).reshape(-1, 2)[pa[:, 1] > 0.2 - 1e-9].sum(0)
        rb = b.model.reactions(sb.u, sb.loads).reshape(-1, 2)[pb[:, 1] > 0.2 - 1e-9].sum(0)
        assert np.abs(ra - rb).max() < 1e-3 * np.abs(ra).max()
    slipping = a.steps[-1].contact.state == SLIP
    assert slipping.all() if ux == 3e-5 else 0 < slipping.sum() < len(slipping)


def test_a_brittle_joint_beside_a_softening_one_breaks_at_its_strength():
    # a column of three elements: a softening joint (f_t) below, a brittle one (f_t / 2)
    # above; the brittle one breaks at its strength and the column then carries nothing
    scene = d.Scene(
        grid=d.Grid(rows=3, cols=1, size=(H, H)), mesh=d.MeshOptions(size=0.05),
        materials={"m": d.Material(E=E, nu=0.0)}, elements=d.Elements(material="m"),
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value={"x": 0.0, "y": 3 * H * FT / E}),),
        interfaces=(d.Interface(kind="cohesive", between="rows", rows=(0,),
                                tensile_strength=FT, G_F=GF),
                    d.Interface(kind="cohesive", between="rows", rows=(1,),
                                tensile_strength=FT / 2)),
        steps=d.Steps(count=12), analysis=d.Analysis(thickness=T),
    ).with_solver(method="monolithic", contact="newton", check=False)
    F, u = curve_of(d.solve(scene))
    k = int(np.argmax(F))
    assert F[k] <= 0.5 * FT * AREA * (1 + 1e-9)
    assert F[k] > 0.45 * FT * AREA  # the step before the break lies within a step of it
    assert np.abs(F[k + 1:]).max() < 1e-9 * FT * AREA


def test_a_brittle_joint_of_many_pairs_breaks_whole_within_one_step():
    # the column above, squeezed and sheared, with a brittle Mohr-Coulomb joint of 60 pairs:
    # pushed past its strength in one step, every tie leaves in one solve, one at a time,
    # each then slipping by friction (a few iterations each). The iterations are capped per
    # pattern of ties, so the step converges uncut (capped in all at 40 plus one per tie,
    # the solve ran out after some 40 ties, and the step was cut)
    squeeze = 1e-6 * 3 * H
    scene = d.Scene(
        grid=d.Grid(rows=3, cols=1, size=(H, H)), mesh=d.MeshOptions(size=H / 60),
        materials={"m": d.Material(E=E, nu=0.0)}, elements=d.Elements(material="m"),
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top",
                      value={"x": 1000 * squeeze, "y": -squeeze}),),
        interfaces=(d.Interface(kind="cohesive", between="rows", rows=(0,), friction=0.6,
                                tensile_strength=1e9, cohesion=1e9, G_F=GF, G_F_II=GF),
                    d.Interface(kind="cohesive", between="rows", rows=(1,), friction=0.6,
                                tensile_strength=FT, cohesion=FT)),
        steps=d.Steps(count=1), analysis=d.Analysis(thickness=T),
    ).with_solver(method="monolithic", contact="newton", check=False)
    res = d.solve(scene)
    r = res.model.reactions(res.steps[0].u, res.steps[0].loads).reshape(-1, 2)
    top = res.model.mesh.points[:, 1] > 3 * H - 1e-9
    shear, normal = np.abs(r[top].sum(axis=0))
    assert shear == pytest.approx(0.6 * normal, rel=1e-6)  # broken whole: friction alone


def test_the_determinant_sign_is_undetermined_at_a_round_off_pivot():
    # the sign of det says where a curve turns back (a negative determinant at a converged
    # state); a pivot at round-off is a zero whose sign is noise: the prism between its
    # frictional platens at rest has one (-1.7e-5 against 1e10), and its first step stopped
    # as a snap-back
    from decm_fast.contact.pair_system import lu_solve_signed

    A = np.diag([1e10, 2e10, -1.7e-5])
    x, sign = lu_solve_signed(A, np.ones(3))
    assert sign == 0 and np.allclose(A @ x, 1.0)
    assert lu_solve_signed(np.diag([1e10, -2e10, 3e10]), np.ones(3))[1] == -1
    assert lu_solve_signed(np.diag([1e10, 2e10, 3e0]), np.ones(3))[1] == 1


def test_the_pair_system_solve_is_refined_where_its_lu_loses_accuracy():
    # Wilkinson's matrix: partial pivoting's growth 2^(n-1) makes the LU's backward error
    # large; refined, the solve meets its system to round-off. The softening settle solves
    # for the whole displacement, and on the Eindhoven wall J6D a yielded rigid pair's
    # penalty spring left 0.1-0.3 N unmet, above its tolerance: Newton stalled there
    import scipy.linalg as sla

    from decm_fast.contact.pair_system import lu_solve_signed

    n = 45
    A = np.eye(n) - np.tril(np.ones((n, n)), -1)
    A[:, -1] = 1.0
    b = A @ np.linspace(1.0, 2.0, n)
    plain = sla.lu_solve(sla.lu_factor(A), b)
    x, _ = lu_solve_signed(A, b)
    assert np.abs(b - A @ plain).max() > 1e-4  # measured 2.3e-3
    assert np.abs(b - A @ x).max() < 1e-12  # measured 7e-15
    assert np.allclose(x, np.linspace(1.0, 2.0, n), atol=1e-12)


def kernel_law(k1, wpn, wn, wt=0.0, k2=0.0, wpt=0.0):
    """One J6D joint (k_n = 82 N/mm^3, k_s = 36 N/mm^3, f_t = 0.16 MPa, G_F = 12 N/m, c =
    0.224 MPa, G_F_II = 50 N/m, tan phi = 0.75) by the kernel: tractions and history,
    tangent."""
    from decm_fast.contact.softening import CURVES
    from decm_fast.kernels import joint_tractions

    def a(v, t=float):
        return np.array([v], dtype=t)
    out, tan = np.zeros((1, 6)), np.zeros((1, 4))
    joint_tractions(a(CURVES["exponential"], np.int64), a(0.16e6), a(12.0), a(0.224e6),
                    a(50.0), a(0.75), a(0.75), a(82e9), a(36e9), a(k1), a(k2), a(wpn),
                    a(wpt), a(wn), a(wt), out, tan)
    return out[0], tan[0]


@pytest.mark.parametrize("inside", [0.3, 0.01])
def test_a_compliant_joint_just_inside_its_softened_surface_takes_the_elastic_tangent(inside):
    # softened in tension, then a jump within the difference step (1e-6 G_F / f_t) of its
    # surface: elastic there, and Newton's tangent must say so. A difference across the
    # surface averaged both branches (2.3e10 N/m^3 at 0.3 of the step, the softening one at
    # 0.01), and J6D's Newton iterations converged at a rate of 0.9995 near its peak
    out, _ = kernel_law(0.0, 0.0, 3 * 0.16e6 / 82e9)
    k1, wpn, sigma = out[2], out[4], out[0]
    at = wpn + sigma / 82e9  # the jump that reaches the softened surface again
    h = 1e-6 * 12.0 / 0.16e6
    o, t = kernel_law(k1, wpn, at - inside * h)
    assert o[2] == k1  # elastic: no softening
    assert np.array_equal(t, [82e9, 0.0, 0.0, 36e9])
    o, t = kernel_law(k1, wpn, at + inside * h)  # just outside: it softens
    assert o[2] > k1 and t[0] < 0.0
    assert t[0] == pytest.approx((o[0] - kernel_law(k1, wpn, at + 2 * inside * h)[0][0]) /
                                 (-inside * h), rel=1e-3)
