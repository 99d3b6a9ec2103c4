"""The cohesive faces' mode II energy (``[fracture] G_F_II``, issue 28, sections 1 and 6):
with ``rho = G_F_II / G_F`` the sliding counts ``beta / rho`` in Camacho and Ortiz's
effective opening and the shear traction ``beta^2 / rho`` (``decm_fast/contact/
softening.py``), so that a face sliding alone softens from ``beta f_t`` with the area
G_F_II under its curve, and a face opening alone is the law without it.

A block 0.1 x 0.1 m (nu = 0, one element) cut across its middle by a cohesive initial
crack: its base held, its top moved sideways (pure sliding), up (pure opening) or both at
once (the mode mix fixed along the path). Once the faces are past their end the load's work
(the area under the force-displacement curve, an independent measure) is what the faces
dissipated, and their own record says the same. With ``face_strength = "leon"`` a face
yields on Leon's parabola, the tip's criterion, and goes on down its curve from there with
no drop. And a crack along an element side counts its faces once (it counted them twice:
twice f_t and twice G_F).
"""

import dataclasses

import numpy as np
import pytest

import decm_fast as d
from decm_fast.fracture.leon import leon_a
from decm_fast.scene import SceneError
from test_cohesive_cracks import bar, curve_of

E, F_T, G_F = 3e10, 3e6, 100.0
W = H = 0.1
STEPS = 60


def block(G_F_II, move, friction: float = 0.6) -> d.Scene:
    """The block with its top moved by ``move`` (x, y) in :data:`STEPS` steps."""
    return d.Scene(
        grid=d.Grid(rows=1, cols=1, size=(W, H)), mesh=d.MeshOptions(size=H / 8),
        materials={"matrix": d.Material(E=E, nu=0.0, f_t=F_T, f_c=10 * F_T, G_F=G_F)},
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value={"x": move[0], "y": move[1]}),),
        cracks=(d.Crack(start=(0.0, H / 2), end=(W, H / 2), faces="cohesive"),),
        fracture=d.Fracture(tip_radius=0.01, nucleation=False, faces="cohesive",
                            G_F_II=G_F_II, crack_friction=friction),
        steps=d.Steps(count=STEPS), solver=d.SolverOptions(method="monolithic", check=False))


def top_curve(res) -> np.ndarray:
    """Per step the top's displacement (x, y) and the force on it (x, y), from zero."""
    out = [np.zeros(4)]
    for s in res.steps:
        top = np.flatnonzero(np.isclose(s.model.mesh.points[:, 1], H))
        R = s.model.reactions(s.u, s.loads)
        out.append([s.u[2 * top[0]], s.u[2 * top[0] + 1], R[2 * top].sum(),
                    R[2 * top + 1].sum()])
    return np.array(out)


def work(curve: np.ndarray) -> float:
    return float(np.trapezoid(curve[:, 2], curve[:, 0]) + np.trapezoid(curve[:, 3], curve[:, 1]))


@pytest.mark.parametrize("rho", [1.0, 3.0])
def test_a_sliding_face_softens_from_beta_f_t_and_dissipates_G_F_II(rho):
    G2 = rho * G_F
    res = d.solve(block(G2, (1.2 * 2 * G2 / F_T, 0.0), friction=0.0))
    curve = top_curve(res)
    # rigid up to beta f_t, reached within the step that ends a little past it; the
    # linear curve's end in sliding is rho w_c / beta, past which nothing is carried
    assert 0.9 * F_T * W < curve[:, 2].max() <= (1 + 1e-9) * F_T * W
    assert abs(curve[-1, 2]) <= 1e-9 * F_T * W
    assert work(curve) == pytest.approx(G2 * W, rel=0.01)
    assert res.run.cracks.cohesive[-1].dissipated == pytest.approx(G2 * W, rel=0.01)


def test_pure_opening_is_the_law_without_a_mode_II_energy():
    pulled = [top_curve(d.solve(block(G2, (0.0, 1.2 * 2 * G_F / F_T)))) for G2 in
              (None, 3 * G_F)]
    assert np.abs(pulled[1] - pulled[0]).max(axis=0)[3] <= 1e-9 * F_T * W
    assert work(pulled[1]) == pytest.approx(G_F * W, rel=0.01)


def test_a_mixed_path_dissipates_the_mode_factor_of_G_F():
    # equal opening and sliding: tan psi = (beta / rho) w_t / w_n = 1 / rho all along, so
    # the faces spend cos^2 psi + rho sin^2 psi = 1.2 times G_F
    rho, w = 3.0, 1.5 * 2 * G_F / F_T
    res = d.solve(block(rho * G_F, (w, w), friction=0.0))
    curve = top_curve(res)
    assert np.abs(curve[-1, 2:]).max() <= 1e-9 * F_T * W
    assert work(curve) == pytest.approx(1.2 * G_F * W, rel=0.01)
    assert res.run.cracks.cohesive[-1].dissipated == pytest.approx(1.2 * G_F * W, rel=0.01)


def test_a_face_sliding_under_compression_ends_on_coulomb():
    # pushed down as it slides: once the curve is spent the shear is mu times the
    # compression, before it beta f_t above that
    mu, G2 = 0.6, 3 * G_F
    res = d.solve(block(G2, (2.0 * 2 * G2 / F_T, -2e-5), friction=mu))
    curve = top_curve(res)
    assert curve[-1, 3] < 0  # the top pushes down: compression on the faces
    assert abs(curve[-1, 2]) == pytest.approx(mu * abs(curve[-1, 3]), rel=1e-9)
    excess = np.abs(curve[:, 2]) - mu * np.abs(np.minimum(curve[:, 3], 0.0))
    assert 0.9 * F_T * W < excess.max() <= (1 + 1e-6) * F_T * W


@pytest.mark.parametrize("mu, push", [(0.0, 0.0), (0.6, 2e-5)])
def test_a_face_on_leons_parabola_yields_there_without_a_drop(mu, push):
    # face_strength = "leon": the face yields where Leon's tau^2 = a (f_t - sigma) is met
    # and takes the shear weight that puts its law's strength there; the steps here are
    # coarse (the second ends 0.7 f_t past the first), so the peak is a step past the yield
    rho = 25.0
    scene = block(rho * G_F, (2.0 * 2 * rho * G_F / F_T, -push), friction=mu)
    scene = dataclasses.replace(scene, fracture=dataclasses.replace(
        scene.fracture, face_strength="leon"))
    res = d.solve(scene)
    curve = top_curve(res)
    tau, sigma = np.abs(curve[:, 2]) / W, curve[:, 3] / W
    k = int(np.argmax(tau))
    on_parabola = np.sqrt(leon_a(F_T, 10 * F_T) * (F_T - sigma[k]))  # 2.3 f_t
    assert 0.9 * on_parabola < tau[k] <= on_parabola * (1 + 1e-9)
    # from there down the curve, with no drop: each step after the peak sheds less than
    # a tenth of it (the effective strength, beta f_t + mu |sigma|, is under half of it)
    assert (np.diff(tau[k:]) > -0.1 * tau[k]).all()
    assert F_T + mu * abs(sigma[k]) < 0.5 * tau[k]
    assert res.run.cracks.cohesive[-1].dissipated >= 0.99 * rho * G_F * W


def test_a_crack_along_an_element_side_counts_its_faces_once():
    # the bar of test_cohesive_cracks with its crack on the side between two elements
    scene = bar("linear", 40)
    x = scene.grid.extent[0] / 3
    H_bar = scene.grid.extent[1]
    scene = dataclasses.replace(scene, cracks=(
        d.Crack(start=(x, 0.0), end=(x, H_bar), faces="cohesive"),))
    res = d.solve(scene)
    _, force, _, _ = curve_of(res).T
    assert force.max() == pytest.approx(F_T * H_bar, rel=1e-9)
    assert res.run.cracks.cohesive[-1].dissipated == pytest.approx(G_F * H_bar, rel=0.01)


def test_G_F_II_and_face_strength_are_checked():
    with pytest.raises(SceneError, match="G_F_II"):
        d.Fracture(faces="cohesive", G_F_II=-1.0)
    with pytest.raises(SceneError, match="G_F_II.*cohesive"):
        d.Fracture(G_F_II=100.0)
    with pytest.raises(SceneError, match="face_strength"):
        d.Fracture(faces="cohesive", face_strength="mohr")
    with pytest.raises(SceneError, match="face_strength.*cohesive"):
        d.Fracture(face_strength="leon")
