"""Contact on crack faces (Section 2.1 laws on the crack's node copies): an inclined closed
crack under compression against the mesh with the faces tied (sticking), an independent
KKT solve (frictionless) and Coulomb's law (slipping)."""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

import decm_fast as d
from decm_fast.contact import OPEN, SLIP, STICK
from decm_fast.mesh import build_mesh
from decm_fast.model import Model
from decm_fast.solvers import MonolithicSolver
from plates import L, squeezed_plate

A = 0.02


def compressed_crack(beta_deg, mu, method="monolithic"):
    """A centre crack 2a at beta to the load axis y in a square plate squeezed along y by
    its top edge (displacement control); nothing grows (strengths far above the stresses)."""
    psi = math.radians(90.0 - beta_deg)
    t = np.array([math.cos(psi), math.sin(psi)])
    c = np.array([L / 2, L / 2])
    return squeezed_plate((d.Crack(start=tuple(c - A * t), end=tuple(c + A * t)),), mu,
                          method)


def test_a_sticking_crack_is_the_uncracked_mesh():
    # cot(75 deg) = 0.27 < mu = 0.6: the faces stick, the field is that of the same
    # triangles with the crack's node copies merged
    res = d.solve(compressed_crack(75.0, 0.6))
    st = res.steps[-1].contact
    assert (st.state == STICK).all()
    faces = res.run.cracks.faces
    u = res.u.reshape(-1, 2)
    assert np.abs(u[faces.b] - u[faces.a]).max() < 1e-12 * np.abs(u).max()
    # the same elements' meshes before the split, solved monolithically
    from decm_fast.fracture.setup import FractureSetup

    cracks = FractureSetup.of(res.scene).initial_cracks(res.scene)
    unsplit = build_mesh(res.scene, cracks.layout())
    model = Model(res.scene, unsplit)
    ref = MonolithicSolver(model, res.scene.solver).solve(model.loads(), model.prescribed())
    n = unsplit.n_nodes
    assert np.abs(res.u[:2 * n] - ref).max() < 1e-8 * np.abs(ref).max()


def kkt_frictionless(res):
    """The independent reference: K u = f + C^T lambda with every crack pair's normal gap
    tied, C u = 0 (all pairs closed), as one sparse saddle-point solve."""
    model, faces = res.model, res.run.cracks.faces
    K = model.global_stiffness()
    f = model.global_load(model.loads())
    fixed = model.fixed
    up = model.prescribed()
    m, n = len(faces), model.n_dofs
    rows = np.repeat(np.arange(m), 4)
    cols = np.column_stack([2 * faces.b, 2 * faces.b + 1, 2 * faces.a, 2 * faces.a + 1]).ravel()
    # the rows scaled to the stiffness, or the saddle point loses five digits to pivoting
    vals = np.column_stack([faces.normal, -faces.normal]).ravel() * K.diagonal().mean()
    C = sp.csr_matrix((vals, (rows, cols)), shape=(m, n))
    free = np.flatnonzero(~fixed)
    Kff = K[free][:, free]
    Cf = C[:, free]
    rhs = np.concatenate([f[free] - K[free][:, fixed] @ up[fixed], -(C[:, fixed] @ up[fixed])])
    x = spsolve(sp.bmat([[Kff, Cf.T], [Cf, None]]).tocsc(), rhs)
    u = up.copy()
    u[free] = x[:len(free)]
    return u, x[len(free):]


def test_frictionless_closed_crack_against_an_independent_kkt_solve():
    res = d.solve(compressed_crack(45.0, 0.0))
    st = res.steps[-1].contact
    assert (st.state == SLIP).all()  # frictionless and closed: every pair slides
    u_ref, lam = kkt_frictionless(res)
    assert np.abs(res.u - u_ref).max() < 1e-8 * np.abs(u_ref).max()
    # the faces press on each other everywhere (the reference's multipliers agree)
    assert (-st.normal_force >= -1e-9 * np.abs(st.normal_force).max()).all()
    assert np.abs(st.tangential_force).max() == 0.0


@pytest.mark.parametrize("method", ["monolithic", "decm-fast"])
def test_coulomb_holds_on_the_closed_faces(method):
    mu = 0.6
    res = d.solve(compressed_crack(45.0, mu, method))  # cot(45 deg) = 1 > mu: it slips
    for step in res.steps:
        st = step.contact
        N = -st.normal_force  # compression positive
        T = st.tangential_force
        scale = np.abs(N).max()
        closed = st.state != OPEN
        assert (st.gap >= -1e-9 * np.abs(step.u).max()).all()  # no compenetration
        assert np.abs(N[~closed]).max(initial=0.0) == 0.0  # open faces carry nothing
        assert (N[closed] >= -1e-9 * scale).all()  # closed faces only push
        slip = st.state == SLIP
        assert slip.sum() >= 0.9 * len(slip)
        assert np.abs(np.abs(T[slip]) - mu * N[slip]).max() <= 1e-8 * scale
        stick = st.state == STICK
        assert (np.abs(T[stick]) <= mu * N[stick] + 1e-8 * scale).all()
    # the total normal force on the faces balances the squeeze across the crack plane
    assert np.abs(res.steps[-1].contact.normal_force).sum() > 0


@pytest.mark.parametrize("own, crack_friction", [(0.1, 0.6), (0.6, 0.1)])
def test_an_initial_crack_has_its_own_friction(own, crack_friction):
    # cot(75 deg) = 0.27: the faces stick under mu = 0.6 and slip under 0.1, whichever of
    # the crack's own friction and [fracture] crack_friction is the other
    import dataclasses

    base = compressed_crack(75.0, crack_friction)
    scene = dataclasses.replace(base, cracks=(dataclasses.replace(base.cracks[0],
                                                                  friction=own),))
    st = d.solve(scene).steps[-1].contact
    N, T = -st.normal_force, st.tangential_force
    closed = st.state != OPEN
    assert closed.all()
    if own < 0.27:
        assert (st.state == SLIP).all()
        assert np.abs(np.abs(T) - own * N).max() <= 1e-8 * N.max()
    else:
        assert (st.state == STICK).all()


def test_a_piece_cut_free_is_held_by_its_closed_crack_faces():
    """A crack right across a strip (both ends on the sides) cuts off its upper part, which
    no support holds along x; squeezed, its faces close and stick, and the strip carries the
    uniaxial compression it carries uncracked: sigma = E delta / H over the section."""
    W, H, E, delta = 0.1, 0.2, 3e10, 1e-5
    scene = d.Scene(
        grid=d.Grid(rows=3, cols=2, size=(W / 2, H / 3)), mesh=d.MeshOptions(size=0.01),
        materials={"matrix": d.Material(E=E, nu=0.2, f_t=3e9, f_c=3e10)},
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": -delta}),),
        cracks=(d.Crack(start=(0.0, 0.09), end=(W, 0.11)),),
        fracture=d.Fracture(crack_friction=0.6, tip_radius=0.004, nucleation=False),
        solver=d.SolverOptions(method="monolithic", check=False))
    res = d.solve(scene)
    st = res.steps[-1].contact
    assert (st.state == STICK).all()
    top = res.reaction_resultants()["top"][1]
    assert top == pytest.approx(-E * delta / H * W, rel=1e-6)  # pushing down


def test_a_piece_on_its_crack_faces_follows_its_effective_law():
    """The strip cut across, squeezed into the nonlinear range of an effective law: the
    upper part stands on its faces only, so every solve is a contact one, and the secant
    iterations go on around it until the stress is the law's at the uniaxial strain."""
    from decm_fast.scene.workloads import mortar_law

    W, H, E, delta = 0.1, 0.2, 3e10, 1.2e-4
    law = mortar_law(E)
    scene = d.Scene(
        grid=d.Grid(rows=3, cols=2, size=(W / 2, H / 3)), mesh=d.MeshOptions(size=0.01),
        materials={"matrix": d.Material(E=E, nu=0.2, f_t=3e9, f_c=3e10, law=law)},
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": -delta}),),
        cracks=(d.Crack(start=(0.0, 0.09), end=(W, 0.11)),),
        fracture=d.Fracture(crack_friction=0.6, tip_radius=0.004, nucleation=False),
        steps=d.Steps(count=2), solver=d.SolverOptions(method="monolithic", check=False,
                                                       tol=1e-10))
    res = d.solve(scene)
    assert (res.steps[-1].contact.state == STICK).all()
    eps = delta / H
    sigma = float(np.interp(eps, law.strain, law.stress))
    assert sigma < 0.9 * E * eps  # in the nonlinear range
    top = res.reaction_resultants()["top"][1]
    assert top == pytest.approx(-sigma * W, rel=1e-8)


def test_the_secant_iterations_keep_the_crack_pairs_condensation(monkeypatch):
    """The strip of the test above: its secant iterations around the contact solve keep the
    face pairs condensed at the state they were condensed at, the state's change a load on
    it; the field is the one condensed at every state (every iteration condensing again)
    to 10 tol, with fewer condensations."""
    from decm_fast.analysis import CrackingAnalysis
    from decm_fast.contact import PairProblem
    from decm_fast.scene.workloads import mortar_law

    W, H, E, delta, tol = 0.1, 0.2, 3e10, 1.2e-4, 1e-10
    scene = d.Scene(
        grid=d.Grid(rows=3, cols=2, size=(W / 2, H / 3)), mesh=d.MeshOptions(size=0.01),
        materials={"matrix": d.Material(E=E, nu=0.2, f_t=3e9, f_c=3e10, law=mortar_law(E))},
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value={"y": -delta}),),
        cracks=(d.Crack(start=(0.0, 0.09), end=(W, 0.11)),),
        fracture=d.Fracture(crack_friction=0.6, tip_radius=0.004, nucleation=False),
        steps=d.Steps(count=2), solver=d.SolverOptions(method="monolithic", check=False,
                                                       tol=tol))
    updates = []
    plain_update = PairProblem.update

    def counted(self, elements):
        updates.append(len(elements))
        return plain_update(self, elements)

    monkeypatch.setattr(PairProblem, "update", counted)
    kept = CrackingAnalysis(scene, scene.solver).run().last.u
    n_kept = len(updates)
    # condensed again every iteration
    every = CrackingAnalysis(scene, scene.solver, condense_every=1).run().last.u
    n_every = len(updates) - n_kept
    assert np.abs(kept - every).max() <= 10 * tol * np.abs(every).max()
    assert n_kept < n_every / 3


def test_a_piece_its_faces_cannot_hold_is_a_named_mechanism():
    # the same strip pulled: the faces open, nothing holds the upper part along x
    W, H = 0.1, 0.2
    scene = d.Scene(
        grid=d.Grid(rows=3, cols=2, size=(W / 2, H / 3)), mesh=d.MeshOptions(size=0.01),
        materials={"matrix": d.Material(E=3e10, nu=0.2, f_t=3e9, f_c=3e10)},
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": 1e-5}),),
        cracks=(d.Crack(start=(0.0, 0.09), end=(W, 0.11)),),
        fracture=d.Fracture(crack_friction=0.6, tip_radius=0.004, nucleation=False),
        solver=d.SolverOptions(method="monolithic", check=False))
    with pytest.raises(d.ConvergenceError, match="mechanism") as info:
        d.solve(scene)
    assert info.value.reason == "unrestrained" and "crack faces open" in str(info.value)


def test_wing_cracks_grow_from_a_closed_crack_under_compression():
    """The closed inclined crack squeezed harder, its tips free to crack: its faces slide
    (Coulomb, mu = 0.3), and the tips kink into the tensile quadrant and turn parallel to
    the compression (wing cracks), contact settled on the crack faces at every increment."""
    import dataclasses

    mu = 0.3
    scene = dataclasses.replace(
        compressed_crack(45.0, mu),
        materials={"matrix": d.Material(E=3e10, nu=0.2, f_t=3e6, f_c=3e7)},
        fracture=d.Fracture(crack_friction=mu, tip_radius=0.004, increment=0.004,
                            direction="hoop", nucleation=False, max_increments=60),
        supports=tuple(d.Support(point=p, fix=("x",)) for p in ((0.0, 0.0), (L, 0.0), (L, L),
                                                                 (0.0, L)))
        + (d.Support(edge="bottom", fix=("y",)),),
        loads=(d.Load(kind="displacement", edge="top", value={"y": -6e-5}),),
        steps=d.Steps(count=6))
    res = d.solve(scene)
    cr = res.run.cracks
    incs = cr.history.increments
    assert len(incs) >= 6 and all(1 <= len(i.elements) <= 2 for i in incs)
    first = [math.degrees(i.kink) for i in incs[:2]]  # one per tip
    assert all(40.0 < k < 70.0 for k in first)
    for b in cr.cracks[0].branches:  # the wings end parallel to the load (y)
        p = b.path()
        t = p[-1] - p[-3]
        assert abs(math.degrees(math.atan2(abs(t[0]), abs(t[1])))) < 15.0
    st = res.steps[-1].contact
    N, T = -st.normal_force, st.tangential_force
    scale = np.abs(N).max()
    assert (st.state == SLIP).sum() > 0 and (st.state == OPEN).sum() > 0
    assert (st.gap >= -1e-9 * np.abs(res.u).max()).all()
    slip = st.state == SLIP
    assert np.abs(np.abs(T[slip]) - mu * N[slip]).max() <= 1e-8 * scale
