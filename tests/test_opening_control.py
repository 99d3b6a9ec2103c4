"""The opening control (``[steps] control = { kind = "opening", ... }``): the load factor is
found, the softening joints' jumps advance, and a snap-back is followed where the scene's
displacement control stops with a named error.

The oracle: a bar of two elements joined by one softening joint, pulled at its end. Its
stress is uniform, so the end displacement is ``u = sigma 2L / E + w`` with ``w`` the joint's
jump, and the law says ``sigma = f_t (exp(-a w_p) - e) / (1 - e)`` (Lourenco-Rots'
exponential shifted to end at zero, ``kernels/softening.py``), ``w_p = w - sigma / k_n`` for a
compliant joint. With ``2L f_t^2 / (E G_F)
= 60`` the curve snaps back far: past the peak the end moves back to a fraction of its
displacement there."""

import numpy as np
import pytest

import decm_fast as d
from decm_fast.kernels.softening import EXP_CUTOFF, EXP_RATE

E, FT, GF, L, H, T = 30e9, 3e6, 10.0, 1.0, 0.1, 0.1
KN = 1e13  # the compliant joint's normal stiffness (N/m^3)
AREA = H * T


def bar(control=None, count=200, stiffness=None, method="monolithic"):
    joint = d.Interface(kind="cohesive", between="cols", tensile_strength=FT, G_F=GF,
                        stiffness=stiffness)
    return d.Scene(
        grid=d.Grid(rows=1, cols=2, widths=[L, L], heights=[H]),
        mesh=d.MeshOptions(size=0.05), analysis=d.Analysis(thickness=T),
        materials={"m": d.Material(E=E, nu=0.0)}, elements=d.Elements(material="m"),
        interfaces=(joint,),
        supports=(d.Support(edge="left", fix=("x",)), d.Support(point=(0.0, 0.0), fix=("y",))),
        loads=(d.Load(kind="displacement", edge="right", value={"x": 4e-4}),),
        steps=d.Steps(count=count, control=control),
        solver=d.SolverOptions(method=method, check=False, contact="newton"))


def curve(res):
    c = res.load_curve()
    return np.asarray(c.displacement), np.asarray(c.load)


def test_a_compliant_joint_follows_its_law_through_the_snap_back():
    """Every step lies on the exact curve (the law to 1e-9 of f_t where the curve is not
    cut off), the end moves back past the peak to under a tenth of its displacement there,
    and the force never exceeds f_t times the section. decm-fast gives the same curve."""
    control = d.Control(kind="opening", increment=1e-6)
    u, F = curve(d.solve(bar(control, stiffness={"normal": KN, "shear": KN})))
    assert len(F) == 200
    sigma = F / AREA
    w_p = u - sigma * 2 * L / E - sigma / KN
    rate = EXP_RATE * FT / GF
    law = FT * (np.exp(-rate * w_p) - EXP_CUTOFF) / (1 - EXP_CUTOFF)
    soft = (sigma < 0.999 * FT) & (law > 1e-3 * FT)
    assert soft.sum() > 20
    assert np.abs(sigma - law)[soft].max() <= 1e-9 * FT
    assert sigma.max() <= FT * (1 + 1e-9)
    peak = int(np.argmax(F))
    assert u[peak:].min() < 0.1 * u[peak]  # it snapped back
    u_fast, F_fast = curve(d.solve(bar(control, stiffness={"normal": KN, "shear": KN},
                                       method="decm-fast")))
    assert np.allclose(F_fast, F, rtol=0, atol=1e-6 * FT * AREA)
    assert np.allclose(u_fast, u, rtol=0, atol=1e-6 * u.max())


def test_a_rigid_joint_starts_at_its_strength_and_dissipates_G_F():
    """Rigid until it yields: the first step is elastic to the factor where the joint
    reaches f_t (0.5 here: f_t 2L / E is half the imposed 4e-4 m), the rest follow the
    snap-back, and the work done on the bar equals G_F times the joint's area to 1% (the
    elastic energy given back). The scene's own displacement control refuses the same
    bar by name at the first step past the peak."""
    u, F = curve(d.solve(bar(d.Control(kind="opening", increment=1e-6))))
    assert F[0] == pytest.approx(FT * AREA, rel=1e-9)
    assert u[0] == pytest.approx(FT * 2 * L / E, rel=1e-9)
    assert abs(F[-1]) <= 1e-3 * FT * AREA
    work = np.trapezoid(np.r_[0.0, F], np.r_[0.0, u])
    assert work == pytest.approx(GF * AREA, rel=0.01)
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(bar(count=200))
    assert "snaps back" in str(err.value)


def test_the_control_ends_at_the_full_load():
    """With room to grow (max_increment), the advance doubles where the Newton iterations
    are few, the curve comes back up to the imposed displacement, and the last step is
    taken there by the scene's control: factor 1, fewer steps than count."""
    control = d.Control(kind="opening", increment=1e-6, max_increment=1e-4)
    res = d.solve(bar(control, count=400, stiffness={"normal": KN, "shear": KN}))
    factors = [row["factor"] for row in res.step_table()]
    assert factors[-1] == 1.0 and len(factors) < 400
    u, F = curve(res)
    assert u[-1] == pytest.approx(4e-4, rel=1e-12)
    assert abs(F[-1]) <= 1e-3 * FT * AREA


def test_the_control_advances_along_the_inelastic_part_of_the_last_step():
    # the next step's direction: the plastic opening and slip of the joints that softened
    # (their history's change), a face's largest opening and friction slip; nothing of the
    # elastic or tied pairs, whose jumps move back and forth as the structure loads and
    # unloads (along them the control turned back on the wall J6D)
    from decm_fast.contact.joints import inelastic_advance
    from decm_fast.contact.pair_laws import FACE, JOINT, PairLaws

    joints = PairLaws.uniform(3, JOINT, 0.01, f_t=1e5, G_F=10.0, kn=1e11, ks=1e11)
    faces = PairLaws.uniform(2, FACE, 0.01, f_t=1e6, G_F=100.0)
    laws = PairLaws.join(joints, faces)
    start = laws.history()
    start["wp_n"][0], start["delta_max"][3] = 1e-6, 2e-6
    start["delta_max"][4] = np.inf  # a free face's history
    p = np.array([0, 1, 3, 4])  # pair 2 tied
    out = np.zeros((4, 6))
    out[0, 4], out[0, 5] = 3e-6, -2e-6  # joint 0: plastic opening 2 um, slip -2 um
    out[1, 4:6] = 0.0  # joint 1 elastic: its jumps moved, its plastic ones did not
    out[2, 2], out[2, 5] = 5e-6, 1e-6  # face 3: opened 3 um further, slid 1 um
    out[3, 2] = np.inf
    d = inelastic_advance(laws, start, p, out)
    assert d == pytest.approx([2e-6, -2e-6, 0, 0, 0, 0, 3e-6, 1e-6, 0, 0])
