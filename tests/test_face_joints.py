"""Cohesive crack faces beside softening joints, one pair problem (issue 28, sections 2 and
3): the notched plate of the cohesive crack tests with Lourenco-Rots joints between its
elements, settled by the joints' Newton method together with the faces.

- Joints too strong to yield leave the run as it is without them: the curve of the faces'
  own settle (a different method: the faces one at a time on the dense condensed system)
  to 1e-3 of the peak, the same energy, whether the crack crosses a joint or not.
- A crack reaching a weak joint stops there and the joint softens; reaching a strong one it
  crosses and the ligament dissipates G_F over its length.
- The laws hold at every step: the faces' tractions within the curve, the joints within
  their tension cut-off and Coulomb surface.
- A wall on a platen whose bricks may crack and do not: the joints' own run.
- Cohesive faces beside brittle and contact interfaces, and free faces beside softening
  joints, are the same one pair problem: a brittle joint too strong to break leaves the
  curve as it was; a weak one stops the crack, breaks for good and then only touches
  (no tension, Coulomb); contact pairs settle as the contact settles' active set does.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import decm_fast as d
from decm_fast.contact import BONDED, OPEN, SLIP
from plates import G_F, PH, PW, F_T
from plates import notched_plate as plate
from plates import squeezed_plate, top_force

JOINT_X = PW / 2  # the vertical joint between the plate's two columns
FRICTION = 0.6


def joint(between: str, strength: float, stiffness: float | None = None) -> d.Interface:
    """A Lourenco-Rots joint of tensile strength and cohesion ``strength``; rigid, or of
    the given elastic ``stiffness`` (N/m^3) in both directions."""
    return d.Interface(kind="cohesive", between=between, friction=FRICTION,
                       tensile_strength=strength, cohesion=strength, G_F=10.0, G_F_II=20.0,
                       stiffness=None if stiffness is None else (stiffness, stiffness))


@pytest.fixture(scope="module")
def alone():
    res = d.solve(plate(0.01, 0.01))
    return res, top_force(res)


def tips(res) -> np.ndarray:
    return np.array([b.tip for c in res.run.cracks.cracks for b in c.branches])


@pytest.mark.parametrize("between", ["rows", "cols"])
def test_joints_that_never_yield_leave_the_curve_as_it_was(alone, between):
    base, f0 = alone
    res = d.solve(plate(0.01, 0.01, interfaces=(joint(between, 100 * F_T),)))
    f = top_force(res)
    assert np.abs(f - f0).max() < 1e-3 * f0.max()
    assert res.run.cracks.cohesive[-1].dissipated == pytest.approx(
        base.run.cracks.cohesive[-1].dissipated, rel=1e-3)
    # the crack ran through the ligament, across the vertical joint where there is one
    assert tips(res)[:, 0].max() == pytest.approx(PW)
    last = res.steps[-1].interfaces
    assert last is not None and not (last.state == OPEN).any()


@pytest.fixture(scope="module", params=["weak", "strong"])
def compliant(request):
    strength = 0.1 * F_T if request.param == "weak" else 100 * F_T
    spec = joint("cols", strength, 1e13)
    return request.param, spec, d.solve(plate(0.01, 0.01, interfaces=(spec,)))


def test_a_crack_stops_at_a_weak_joint_and_crosses_a_strong_one(compliant):
    kind, spec, res = compliant
    x = tips(res)[:, 0].max()
    f = top_force(res)
    if kind == "weak":
        # the tip stops a tip size before the joint, whose pairs at the crack soften
        assert JOINT_X - 0.0015 <= x < JOINT_X
        last = res.steps[-1].interfaces
        twins = res.run.cracks.twins
        at_crack = np.abs(twins.points[:, 1] - PH / 2) < 0.01
        assert np.isin(last.state[at_crack], (OPEN, SLIP)).all()
        # the right column, uncracked, carries the load on: the force keeps rising
        assert (np.diff(f[-5:]) > 0).all()
    else:
        # it crosses and runs to the right edge; the ligament (80 mm) spends G_F
        assert x == pytest.approx(PW)
        assert res.run.cracks.cohesive[-1].dissipated == pytest.approx(G_F * 0.08,
                                                                        rel=0.01)
        assert f[-1] < 0.05 * f.max()


def test_every_law_holds_at_every_step(compliant):
    _, spec, res = compliant
    twins = res.run.cracks.twins
    assert len(res.run.cracks.cohesive) >= len(res.steps) - 1
    for coh in res.run.cracks.cohesive:
        # the faces: the effective traction (shear weight 1) never above f_t
        t_eff = np.hypot(np.maximum(coh.faces.t_n, 0.0), coh.faces.t_t)
        assert (t_eff <= F_T * (1 + 1e-6)).all()
    for step in res.steps:
        rec = step.interfaces
        if rec is None or len(rec.state) != len(twins):
            continue
        area = twins.length * res.model.thickness
        sigma, tau = rec.normal_force / area, rec.tangential_force / area
        scale = spec.tensile_strength
        assert (sigma <= spec.tensile_strength + 1e-6 * scale).all()
        assert (np.abs(tau) <= spec.cohesion + FRICTION * np.maximum(-sigma, 0.0)
                + 1e-6 * scale).all()


def brittle(strength: float) -> d.Interface:
    """A brittle Mohr-Coulomb joint of tensile strength and cohesion ``strength``."""
    return d.Interface(kind="cohesive", between="cols", friction=FRICTION,
                       tensile_strength=strength, cohesion=strength)


def free_faces(scene: d.Scene) -> d.Scene:
    return dataclasses.replace(scene, fracture=dataclasses.replace(scene.fracture,
                                                                   faces="free"))


def test_a_brittle_joint_that_never_breaks_leaves_the_curve_as_it_was(alone):
    base, f0 = alone
    res = d.solve(plate(0.01, 0.01, interfaces=(brittle(100 * F_T),)))
    assert np.abs(top_force(res) - f0).max() < 1e-3 * f0.max()
    assert res.run.cracks.cohesive[-1].dissipated == pytest.approx(
        base.run.cracks.cohesive[-1].dissipated, rel=1e-3)
    assert tips(res)[:, 0].max() == pytest.approx(PW)
    assert (res.steps[-1].interfaces.state == BONDED).all()


def test_a_crack_stops_at_a_weak_brittle_joint_which_breaks_and_then_only_touches():
    res = d.solve(plate(0.01, 0.01, interfaces=(brittle(0.1 * F_T),)))
    x = tips(res)[:, 0].max()
    assert JOINT_X - 0.0015 <= x < JOINT_X
    twins = res.run.cracks.twins
    area = twins.length * res.model.thickness
    strength = 0.1 * F_T
    broke = np.zeros(len(twins), dtype=bool)
    checked = 0
    for step in res.steps:
        rec = step.interfaces
        if len(rec.state) != len(twins):  # before the last remesh by the joint
            continue
        checked += 1
        sigma, tau = rec.normal_force / area, np.abs(rec.tangential_force) / area
        bonded = rec.state == BONDED
        assert not (broke & bonded).any()  # broken for good
        broke |= ~bonded
        # bonded within the strength; broken: contact, no tension, Coulomb friction
        assert (sigma[bonded] <= strength * (1 + 1e-6)).all()
        assert (tau[bonded] <= strength + FRICTION * np.maximum(-sigma[bonded], 0.0)
                + 1e-6 * strength).all()
        assert (sigma[~bonded] <= 1e-9 * strength).all()
        assert (tau[~bonded] <= FRICTION * np.maximum(-sigma[~bonded], 0.0)
                + 1e-9 * strength).all()
    assert checked >= 10
    at_crack = np.abs(twins.points[:, 1] - PH / 2) < 0.01
    assert broke[at_crack].all() and not broke.all()
    f = top_force(res)
    assert (np.diff(f[-5:]) > 0).all()  # the right column carries on


def test_contact_interfaces_beside_cohesive_faces_settle_as_the_contact_settles_do():
    # the squeezed plate with a closed inclined notch and contact between its rows: the
    # joints' Newton method (penalty contact) against the active set on the same pairs
    notch = d.Crack(start=(0.06, 0.06), end=(0.09, 0.09))
    scene = squeezed_plate((notch,), 0.3, interfaces=(
        d.Interface(kind="contact", between="rows", friction=0.3),))
    scene = dataclasses.replace(scene, materials={"matrix": d.Material(
        E=3e10, nu=0.2, f_t=3e9, f_c=3e10, G_F=100.0)})
    cohesive = dataclasses.replace(scene, fracture=dataclasses.replace(scene.fracture,
                                                                       faces="cohesive"))
    a, b = d.solve(scene), d.solve(cohesive)
    for sa, sb in zip(a.steps, b.steps):
        ra, rb = sa.interfaces, sb.interfaces
        scale = np.abs(ra.normal_force).max()
        assert np.abs(sa.u - sb.u).max() < 1e-3 * np.abs(sa.u).max()
        assert np.abs(ra.normal_force - rb.normal_force).max() < 1e-3 * scale
        assert np.abs(ra.tangential_force - rb.tangential_force).max() < 1e-3 * scale


def test_free_faces_beside_softening_joints_are_one_pair_problem():
    # a strong joint leaves the free faces' run as it was (the crack breaks the plate);
    # at a weak one the crack stops and the joint softens
    f0 = top_force(d.solve(free_faces(plate(0.01, 0.01))))
    strong = d.solve(free_faces(plate(0.01, 0.01, interfaces=(joint("cols", 100 * F_T,
                                                                        1e13),))))
    assert np.abs(top_force(strong) - f0).max() < 1e-3 * f0.max()
    assert tips(strong)[:, 0].max() == pytest.approx(PW)
    weak = d.solve(free_faces(plate(0.01, 0.01, interfaces=(joint("cols", 0.1 * F_T,
                                                                      1e13),))))
    assert JOINT_X - 0.0015 <= tips(weak)[:, 0].max() < JOINT_X
    twins = weak.run.cracks.twins
    at_crack = np.abs(twins.points[:, 1] - PH / 2) < 0.01
    assert np.isin(weak.steps[-1].interfaces.state[at_crack], (OPEN, SLIP)).all()
    assert (np.diff(top_force(weak)[-5:]) > 0).all()


def test_a_wall_on_a_platen_cracking_nowhere_is_the_joints_run():
    # the Eindhoven wall J4D whose bricks may crack anywhere, to 0.4 mm in 8 steps (before
    # any brick reaches its strength): the one pair problem of faces and joints, with the top
    # beam's platen among its unknowns, gives the curve of the joints' own run on the same
    # wall without [fracture]
    scene = d.load_scene(Path(__file__).parent.parent / "bench" / "scenes"
                         / "eindhoven_J4D_cracking.toml")
    loads = tuple(dataclasses.replace(ld, value={"x": 4e-4}) if ld.kind == "displacement"
                  else ld for ld in scene.loads)
    cracking = dataclasses.replace(scene, loads=loads, steps=d.Steps(count=8))
    brick = cracking.materials["brick"]
    joints = dataclasses.replace(cracking, fracture=None, materials={
        **cracking.materials, "brick": d.Material(E=brick.E, nu=brick.nu)})
    a, b = d.solve(cracking), d.solve(joints)
    assert not a.run.cracks.cracks
    fa, fb = a.load_curve().load, b.load_curve().load
    assert np.abs(fa - fb).max() < 1e-8 * np.abs(fb).max()
    assert np.abs(fb).max() > 25e3  # past the first softening of the heel's bed joints
