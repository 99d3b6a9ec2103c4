"""The softening curves (failure.md §1) and the pair-law record."""

import numpy as np
import pytest
from scipy.integrate import quad

from decm_fast.contact.pair_laws import FACE, JOINT, PairLaws
from decm_fast.contact.softening import CURVES, Softening, effective_opening

F_T, G_F = 2.0e6, 80.0


@pytest.mark.parametrize("curve", list(CURVES))
def test_each_curve_starts_at_f_t_ends_at_w_c_and_holds_G_F(curve):
    s = Softening(curve, F_T, G_F)
    assert s.traction(0.0) == pytest.approx(F_T, rel=1e-12)
    assert s.traction(s.w_c * (1 + 1e-9)) == 0.0
    w = np.linspace(0.0, s.w_c, 2001)
    t = s.traction(w)
    assert (np.diff(t) <= 1e-9 * F_T).all()  # it never hardens
    # the energy function equals an independent quadrature of the traction, and G_F at w_c
    # (Hordijk's rounded constants: +7.7e-4)
    area = quad(lambda x: float(s.traction(x)), 0.0, s.w_c, limit=200,
                points=[0.8 * G_F / F_T] if curve == "bilinear" else None)[0]
    assert float(s.energy(s.w_c)) == pytest.approx(area, rel=1e-8)
    assert area == pytest.approx(G_F, rel=1.1e-3)
    # the slope is the derivative of the traction
    x = np.linspace(0.01, 0.97, 13) * s.w_c
    h = 1e-7 * s.w_c
    fd = (s.traction(x + h) - s.traction(x - h)) / (2 * h)
    assert np.allclose(s.slope(x), fd, rtol=1e-5, atol=1e-6 * F_T / s.w_c)


def test_end_openings_as_the_note_gives_them():
    assert Softening("linear", F_T, G_F).w_c == pytest.approx(2 * G_F / F_T)
    assert Softening("bilinear", F_T, G_F).w_c == pytest.approx(3.6 * G_F / F_T)
    assert Softening("hordijk", F_T, G_F).w_c == pytest.approx(5.14 * G_F / F_T)
    s = Softening("exponential", F_T, G_F)
    # Lourenco-Rots' exponential shifted to reach zero at w_c continuously, G_F kept
    assert s.w_c == pytest.approx(np.log(1000) * G_F / F_T / 0.99308533, rel=1e-7)
    assert float(s.traction(s.w_c * (1 - 1e-9))) <= 1e-7 * F_T
    w = np.linspace(0.0, s.w_c, 101)
    assert np.abs(s.traction(w) - F_T * np.exp(-F_T * w / G_F)).max() <= 7e-3 * F_T
    assert float(s.energy(s.w_c)) == pytest.approx(G_F, rel=1e-12)
    b = Softening("bilinear", F_T, G_F)
    assert float(b.traction(0.8 * G_F / F_T)) == pytest.approx(F_T / 3, rel=1e-12)


def test_secant_unloading_goes_to_the_origin_and_reloads_on_it():
    s = Softening("linear", F_T, G_F)
    dmax = 0.3 * s.w_c
    T, d = s.secant(np.array([0.0, 0.5 * dmax, dmax, 1.5 * dmax]), dmax)
    env = float(s.traction(dmax))
    assert T[:3] == pytest.approx([0.0, 0.5 * env, env], rel=1e-12)
    assert T[3] == pytest.approx(float(s.traction(1.5 * dmax)), rel=1e-12)
    assert d == pytest.approx([dmax, dmax, dmax, 1.5 * dmax])


def test_camacho_ortiz_opening_and_tractions():
    assert effective_opening(3.0, 4.0, 1.0) == pytest.approx(5.0)
    assert effective_opening(-3.0, 4.0, 0.5) == pytest.approx(2.0)  # closed: slip only
    s = Softening("exponential", F_T, G_F)
    wn, wt, beta = 1e-5, 2e-5, 0.7
    m = s.mixed(wn, wt, beta, 0.0)
    delta = np.hypot(wn, beta * wt)
    T = float(s.traction(delta))
    assert float(m.t_n) == pytest.approx(T * wn / delta, rel=1e-12)
    assert float(m.t_t) == pytest.approx(beta ** 2 * T * wt / delta, rel=1e-12)
    assert float(m.delta_max) == pytest.approx(delta)


def test_bad_curves_are_refused():
    with pytest.raises(ValueError, match="curve"):
        Softening("cubic", F_T, G_F)
    with pytest.raises(ValueError, match="positive"):
        Softening("linear", F_T, 0.0)


def test_pair_laws_faces_join_select_and_history():
    faces = PairLaws.faces(Softening("bilinear", F_T, G_F), [1e-3, 2e-3], beta=0.5,
                           friction=0.3)
    joints = PairLaws.uniform(3, JOINT, 1e-3, f_t=0.25e6, G_F=18.0, cohesion=0.35e6,
                              G_F_II=125.0, friction=0.75, residual_friction=0.75,
                              kn=82e9, ks=36e9)
    laws = PairLaws.join(joints, faces)
    assert len(laws) == 5 and list(laws.kind) == [JOINT] * 3 + [FACE] * 2
    assert list(laws.rigid) == [False] * 3 + [True] * 2
    h = laws.history()
    h["kappa_1"][0] = 1e-5
    assert laws.kappa_1[0] == 0.0  # a copy
    laws.commit(h)
    assert laws.kappa_1[0] == 1e-5 and laws.at_rest().kappa_1[0] == 0.0
    assert list(laws.select(laws.kind == FACE).area) == [1e-3, 2e-3]
