"""Cracks together with interfaces, one pair problem (issue 28, section 3): the twin pairs of
contact and cohesive interfaces and the crack face pairs condensed and settled together; a
crack tip reaching a joint runs along it where the joint is the weaker, crosses it where the
material is; every contact law holds at every step."""

import dataclasses
import math

import numpy as np
import pytest

import decm_fast as d
from decm_fast.contact import BONDED, OPEN, SLIP, STICK
from plates import L, squeezed_plate

H = 0.1  # the strip: two elements side by side, the joint between them at x = H / 2
JOINT = H / 2
TIP_SIZE = 0.004 / 10  # r / 10


def strip(interface: d.Interface, method: str = "monolithic", steps: int = 4) -> d.Scene:
    """A notch from the left edge at mid-height, the strip pulled up by its top edge (held
    in x) over a clamped base: the crack runs right, towards the joint."""
    return d.Scene(
        grid=d.Grid(rows=1, cols=2, size=(H / 2, H)), mesh=d.MeshOptions(size=0.01),
        materials={"matrix": d.Material(E=3e10, nu=0.2, f_t=3e6, f_c=3e7)},
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value={"x": 0.0, "y": 2e-5}),),
        interfaces=(interface,),
        cracks=(d.Crack(start=(0.0, H / 2), end=(0.03, H / 2)),),
        fracture=d.Fracture(tip_radius=0.004, increment=0.004, nucleation=False,
                            max_increments=40),
        steps=d.Steps(count=steps), solver=d.SolverOptions(method=method, check=False))


def cohesive(strength: float) -> d.Interface:
    return d.Interface(kind="cohesive", between="cols", friction=0.6,
                       tensile_strength=strength, shear_strength=strength)


CONTACT = d.Interface(kind="contact", between="cols", friction=0.6)


def check_laws(res, spec: d.Interface) -> None:
    """Every contact law at every step, on the crack faces and on the joint's pairs: no
    compenetration, open pairs carry nothing, closed ones only push, Coulomb on the
    sticking and slipping ones, and a bonded pair within its strengths."""
    thickness = res.model.thickness
    for step in res.steps:
        umax = np.abs(step.u).max()
        recs = [r for r in (step.contact, step.interfaces) if r is not None]
        # one settle for both: its tolerance is on the largest force of either
        scale = max([np.abs(np.concatenate([r.normal_force, r.tangential_force])).max(
            initial=0.0) for r in recs] + [1e-300])
        for rec in recs:
            N, T = -rec.normal_force, rec.tangential_force  # compression positive
            closed = rec.state != OPEN
            assert (rec.gap[closed] >= -1e-9 * umax).all()  # no compenetration
            assert (rec.gap[~closed] >= -1e-6 * umax).all()
            assert np.abs(N[~closed]).max(initial=0.0) == 0.0
            assert np.abs(T[~closed]).max(initial=0.0) == 0.0
            contact = closed & (rec.state != BONDED)
            assert (N[contact] >= -1e-9 * scale).all()
            mu = 0.6
            slip, stick = rec.state == SLIP, rec.state == STICK
            assert np.abs(np.abs(T[slip]) - mu * N[slip]).max(initial=0.0) <= 1e-8 * scale
            assert (np.abs(T[stick]) <= mu * N[stick] + 1e-8 * scale).all()
        twins = res.run.cracks.twins
        rec = step.interfaces
        if spec.kind == "cohesive" and rec is not None and len(rec.state) == len(twins):
            area = twins.length * thickness
            bonded = rec.state == BONDED
            sigma, tau = rec.normal_force / area, rec.tangential_force / area
            assert (sigma[bonded] <= spec.tensile_strength * (1 + 1e-8)).all()
            assert (np.abs(tau[bonded]) <= spec.shear_strength * (1 + 1e-8)).all()


def crack_points(res) -> np.ndarray:
    return np.concatenate([b.path() for c in res.run.cracks.cracks for b in c.branches])


@pytest.mark.parametrize("interface", [cohesive(0.3e6), CONTACT], ids=["weak", "contact"])
def test_a_crack_reaching_a_weak_joint_runs_along_it(interface):
    res = d.solve(strip(interface))
    (crack,) = res.run.cracks.cracks
    (branch,) = crack.branches
    # the tip stopped a tip size before the joint: the joint, not the matrix, is what opens
    assert branch.stopped == "interface"
    assert JOINT - 1.5 * TIP_SIZE <= branch.tip[0] < JOINT
    assert crack_points(res)[:, 0].max() < JOINT
    last = res.steps[-1].interfaces
    twins = res.run.cracks.twins
    at_crack = np.abs(twins.points[:, 1] - H / 2) < 0.01
    # the joint's pairs at the crack's height have opened (a weak joint has debonded there)
    assert (last.state[at_crack] == OPEN).all()
    if interface.kind == "cohesive":
        assert last.debonded[at_crack].all()
    check_laws(res, interface)


def test_a_crack_reaching_a_strong_joint_crosses_it():
    spec = cohesive(30e6)
    res = d.solve(strip(spec))
    (crack,) = res.run.cracks.cracks
    (branch,) = crack.branches
    pts = branch.path()
    # it crossed into the next element and ran on to the right edge
    assert branch.stopped == "boundary" and branch.tip[0] == pytest.approx(H)
    assert (pts[:, 0] > JOINT + TIP_SIZE).sum() >= 5
    # the crossing point on the joint: four copies, two twin pairs across the joint (still
    # bonded, the joint being strong) and two crack face pairs across the crack, one in
    # each element
    faces, twins = res.run.cracks.faces, res.run.cracks.twins
    on_joint = np.flatnonzero(np.abs(faces.points[:, 0] - JOINT) < 1e-9)
    assert len(on_joint) == 2
    cross = faces.points[on_joint[0]]
    copies = np.unique(np.concatenate([faces.a[on_joint], faces.b[on_joint]]))
    assert len(copies) == 4
    at = np.flatnonzero(np.abs(twins.points - cross).max(axis=1) < 1e-9)
    assert len(at) == 2
    assert set(np.concatenate([twins.a[at], twins.b[at]])) == set(copies)
    last = res.steps[-1].interfaces
    assert (last.state == BONDED).all()
    assert (res.steps[-1].contact.state[on_joint] == OPEN).all()  # the crack opens there
    check_laws(res, spec)


def test_the_weak_joint_by_decm_fast_is_the_monolithic_run():
    spec = cohesive(0.3e6)
    a = d.solve(strip(spec))
    b = d.solve(strip(spec, method="decm-fast"))
    # the same path to a fraction of a tip size (the kinks of a straight mode I path
    # differ by hundredths of a degree with the solves' round-off), stopped the same way
    pa, pb = crack_points(a), crack_points(b)
    assert pa.shape == pb.shape and np.abs(pa - pb).max() < 0.25 * TIP_SIZE
    assert [br.stopped for c in b.run.cracks.cracks for br in c.branches] == ["interface"]
    assert (a.steps[-1].interfaces.state == b.steps[-1].interfaces.state).all()
    check_laws(b, spec)


def compressed_crack(interface: d.Interface | None) -> d.Scene:
    """A crack at 45 deg inside the middle element of a 3 x 3 plate squeezed along y, every
    row joined by ``interface``; nothing grows."""
    A = 0.02
    t = np.array([math.cos(math.radians(45.0)), math.sin(math.radians(45.0))])
    c = np.array([L / 2, L / 2])
    return squeezed_plate((d.Crack(start=tuple(c - A * t), end=tuple(c + A * t)),), 0.6,
                          interfaces=() if interface is None else (interface,))


def test_sticking_joints_beside_a_slipping_crack_are_the_bonded_plate():
    # the rows pressed together with friction stick: the field is that of the plate with
    # no joint, the crack slipping by Coulomb in both
    spec = d.Interface(kind="contact", between="rows", friction=0.6)
    res = d.solve(compressed_crack(spec))
    ref = d.solve(compressed_crack(None))
    for step in res.steps:
        assert (step.interfaces.state == STICK).all()
        assert (step.contact.state == SLIP).all()
    n = len(ref.u)  # the twin copies come after the nodes they copy
    assert np.abs(res.u[:n] - ref.u).max() < 1e-7 * np.abs(ref.u).max()
    check_laws(res, spec)


def test_cracks_beside_interfaces_refuse_what_is_not_built():
    base = strip(CONTACT)
    with pytest.raises(d.SceneError, match=r"solver.method = 'decm': cracks together"):
        dataclasses.replace(base, solver=d.SolverOptions(method="decm"))
    with pytest.raises(d.SceneError, match=r"cracks\[0\] = .*reaches the relaxed side"):
        dataclasses.replace(base, cracks=(d.Crack(start=(0.0, H / 2), end=(0.06, H / 2)),))


def test_the_interface_criterion_of_each_kind_of_pair():
    from decm_fast.fracture.interfaces import InterfaceTractions

    # bonded brittle, bonded Mohr-Coulomb, sticking contact, open, slipping
    inf = np.inf
    t = InterfaceTractions(
        points=np.zeros((5, 2)), sides=np.zeros((5, 4)),
        failed=np.array([False, False, False, True, True]),
        bonded=np.array([True, True, False, False, False]),
        sigma=np.array([1e5, -2e5, -3e5, 0.0, -1e5]),
        tau=np.array([4e5, 1e5, 1e5, 0.0, 6e4]),
        tensile=np.array([3e5, 2e5, np.nan, np.nan, np.nan]),
        shear=np.array([5e5, 1e5, np.nan, np.nan, np.nan]),
        mohr_coulomb=np.array([False, True, False, False, False]),
        friction=np.full(5, 0.6))
    d_if = t.margin()
    assert d_if[0] == pytest.approx(min(3e5 - 1e5, 5e5 - 4e5))
    assert d_if[1] == pytest.approx(min(2e5 + 2e5, 1e5 + 0.6 * 2e5 - 1e5))
    assert d_if[2] == pytest.approx(0.6 * 3e5 - 1e5)
    assert (d_if[3:] == -inf).all()
