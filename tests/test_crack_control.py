"""The opening control in cracking runs with cohesive faces (issue 28, section 1: "where the
curve snaps back under the scene's control, follow it with an indirect control on a crack
opening"): ``[steps] control = { kind = "opening", ... }`` finds each step's load factor
while the pairs' jumps (the crack faces', and the joints' beside them) advance.

- A bar cut by one cohesive crack and longer than ``E w_c / f_t`` snaps back: under the
  displacement control the run stops at the first step past the peak
  (``test_cohesive_cracks.test_a_snap_back_stops_at_its_step``); under the opening control
  its elongation falls while the crack opens, every step on the law, and the work of the
  load over the whole path is G_F times the crack area.
- Where the displacement control does follow the curve (a notched plate whose crack grows,
  alone or beside a softening joint) the opening control gives the same curve.
"""

import dataclasses

import numpy as np
import pytest

import decm_fast as d
from decm_fast.contact.softening import Softening
from plates import PH
from plates import notched_plate as plate
from plates import top_force
from test_cohesive_cracks import E, F_T, H, L, T, bar, curve_of
from test_face_joints import joint

G_SNAP = 0.03  # N/m: w_c = 20 nm (linear), and E w_c / f_t = 0.2 m, shorter than the bar


def controlled(scene: d.Scene, increment: float, count: int) -> d.Scene:
    return dataclasses.replace(scene, steps=d.Steps(
        count=count, control=d.Control(kind="opening", increment=increment)))


@pytest.fixture(scope="module")
def snapping():
    # the linear curve: with the steeper initial slopes of the others (bilinear: measured)
    # the crack's pairs open unevenly past the peak, another equilibrium of the bar
    law = Softening("linear", F_T, G_SNAP)
    scene = dataclasses.replace(bar("linear", 10), materials={"matrix": d.Material(
        E=E, nu=0.0, f_t=F_T, f_c=10 * F_T, G_F=G_SNAP)})
    # the crack's 9 pairs open alike: an advance of the jumps' norm of 3/20 w_c is w_c / 20
    # of each pair's opening
    return law, d.solve(controlled(scene, 0.15 * law.w_c, 60))


def test_the_opening_control_follows_a_cohesive_bar_through_its_snap_back(snapping):
    law, res = snapping
    u, force, w, spread = curve_of(res).T
    stress = force / (H * T)
    open_ = w > 1e-12 * law.w_c
    peak = int(np.argmax(stress))
    # while the faces are tied the steps are the scene's own (1/60 of the pull), the last
    # of them ending where the faces reach their strength: the peak, at f_t
    factors = np.array([s.factor for s in res.steps])
    assert np.allclose(factors[:peak], np.arange(1, peak + 1) / 60, rtol=1e-12)
    assert factors[peak] < (peak + 1) / 60 and stress[peak] == pytest.approx(F_T, rel=1e-9)
    # past it the elongation falls while the crack opens: the snap-back, followed
    assert u[open_].min() < 0.2 * u[peak]
    assert (np.diff(w[peak:]) > 0).all()
    # every step on the law, the crack's opening uniform, the bar elastic beside it
    assert spread[open_].max() <= 1e-9 * w.max()
    assert np.abs(stress[open_] - law.traction(w[open_])).max() <= 1e-6 * F_T
    assert np.allclose(u[open_], w[open_] + stress[open_] * L / E, rtol=1e-9, atol=1e-12 * L)
    # the faces past w_c at the end: the load's work over the path (the elastic energy it
    # gave back on the way down included) is what the crack dissipated
    assert w[-1] > law.w_c and abs(stress[-1]) <= 1e-9 * F_T
    work = np.trapezoid(np.concatenate([[0.0], force]), np.concatenate([[0.0], u]))
    assert work == pytest.approx(G_SNAP * H * T, rel=0.01)
    assert res.run.cracks.cohesive[-1].dissipated == pytest.approx(G_SNAP * H * T, rel=0.01)


def top_displacement(res) -> np.ndarray:
    out = []
    for s in res.steps:
        top = np.flatnonzero(np.isclose(s.model.mesh.points[:, 1], PH))
        out.append(s.u[2 * top + 1].mean())
    return np.array(out)


def same_curve(by_load, by_opening) -> float:
    """The largest difference between two runs' force-displacement curves, over the
    opening control's points within the other's range, relative to the other's peak."""
    u0 = np.concatenate([[0.0], top_displacement(by_load)])
    f0 = np.concatenate([[0.0], top_force(by_load)])
    u1, f1 = top_displacement(by_opening), top_force(by_opening)
    within = u1 <= u0[-1]
    assert within.sum() >= 20
    return float(np.abs(np.interp(u1[within], u0, f0) - f1[within]).max() / f0.max())


@pytest.mark.parametrize("interfaces", [(), (joint("cols", 100 * F_T),)],
                         ids=["alone", "beside a joint"])
def test_the_opening_control_keeps_a_growing_crack_on_the_displacement_controlled_curve(
        interfaces):
    by_load = d.solve(plate(0.01, 0.01, count=80, interfaces=interfaces))
    by_opening = d.solve(controlled(plate(0.01, 0.01, interfaces=interfaces), 4e-6, 50))
    # the crack grew through the peak under both
    assert len(by_opening.run.cracks.history.increments) >= 10
    # within 1.5% of the peak: the two controls grow the crack on slightly different paths
    # within a step (at the step's displacement, or at its jumps' advance), the largest
    # difference just after the peak. Measured: alone 1.01%, beside the joint 0.87%; the
    # peaks 0.04% and 0.09% apart (the displacement control's curve, 2.4% off at 20 steps
    # and 1.3% at 40, is straight between its points)
    assert same_curve(by_load, by_opening) < 0.015
    assert top_force(by_opening).max() == pytest.approx(top_force(by_load).max(), rel=0.005)
