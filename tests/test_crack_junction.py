"""A frame per pair: at a T junction of two closed cracks the three copies of the junction
node face each other across three faces of two normals, and every one of those pairs is in
contact (one frame per copy left one of them out)."""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

import decm_fast as d
from decm_fast.contact import OPEN, SLIP, STICK
from plates import L, squeezed_plate

CENTRE = np.array([L / 2, L / 2])


def t_junction(mu: float, method: str = "monolithic", angle: float = 30.0) -> d.Scene:
    """A crack at ``angle`` through the centre of a square plate squeezed along y, and a
    second one from its middle at right angles (a T); nothing grows."""
    a = math.radians(angle)
    t = np.array([math.cos(a), math.sin(a)])
    n = np.array([-t[1], t[0]])
    return squeezed_plate((d.Crack(start=tuple(CENTRE - 0.02 * t), end=tuple(CENTRE + 0.02 * t)),
                           d.Crack(start=tuple(CENTRE), end=tuple(CENTRE + 0.015 * n))),
                          mu, method)


def constrained(res, C: sp.csr_matrix) -> np.ndarray:
    """The field with the constraints ``C u = 0`` on the global DOFs (rows scaled as the
    stiffness), by one sparse saddle-point solve on the global stiffness."""
    model = res.model
    K, f = model.global_stiffness(), model.global_load(model.loads())
    fixed, up = model.fixed, model.prescribed()
    free = np.flatnonzero(~fixed)
    rhs = np.concatenate([f[free] - K[free][:, fixed] @ up[fixed], -(C[:, fixed] @ up[fixed])])
    x = spsolve(sp.bmat([[K[free][:, free], C[:, free].T], [C[:, free], None]]).tocsc(), rhs)
    u = up.copy()
    u[free] = x[:len(free)]
    return u


def kkt_on(res, closed: np.ndarray):
    """The frictionless reference with the normal gaps of the ``closed`` pairs tied (every
    pair's own normal)."""
    model, faces = res.model, res.run.cracks.faces
    p = np.flatnonzero(closed)
    rows = np.repeat(np.arange(len(p)), 4)
    cols = np.column_stack([2 * faces.b[p], 2 * faces.b[p] + 1, 2 * faces.a[p],
                            2 * faces.a[p] + 1]).ravel()
    vals = np.column_stack([faces.normal[p], -faces.normal[p]]).ravel() * \
        model.global_stiffness().diagonal().mean()
    return constrained(res, sp.csr_matrix((vals, (rows, cols)), shape=(len(p), model.n_dofs)))


def junction_pairs(faces) -> np.ndarray:
    return np.flatnonzero(np.abs(faces.points - CENTRE).max(axis=1) < 1e-6)


def test_every_pair_of_a_t_junction_is_a_contact_pair():
    res = d.solve(t_junction(0.0))
    faces, st = res.run.cracks.faces, res.steps[-1].contact
    j = junction_pairs(faces)
    # three copies, three faces: one pair across each, two of them with the main crack's
    # normal and one with the branch's
    assert len(j) == 3
    assert len(np.unique(np.concatenate([faces.a[j], faces.b[j]]))) == 3
    cos = np.abs(faces.normal[j] @ faces.normal[j].T)
    assert np.isclose(np.sort(cos.ravel()), [0, 0, 0, 0, 1, 1, 1, 1, 1]).all()
    assert len(st.state) == len(faces)  # every face pair has its record: none left out
    closed = st.state != OPEN
    assert closed[j].sum() >= 2
    # the frictionless answer is the QP's: the KKT solve with the same pairs closed, which
    # then opens none of the open ones and pulls on none of the closed ones
    u_ref = kkt_on(res, closed)
    scale = np.abs(u_ref).max()
    assert np.abs(res.u - u_ref).max() < 1e-8 * scale
    assert (faces.opening(u_ref)[~closed] >= -1e-9 * scale).all()
    assert (st.gap >= -1e-9 * np.abs(res.u).max()).all()  # no compenetration
    N = -st.normal_force
    assert (N[closed] >= -1e-9 * np.abs(N).max()).all()


@pytest.mark.parametrize("method", ["monolithic", "decm-fast"])
def test_coulomb_holds_at_the_junction(method):
    mu = 0.6
    res = d.solve(t_junction(mu, method))
    j = junction_pairs(res.run.cracks.faces)
    for step in res.steps:
        st = step.contact
        N, T = -st.normal_force, st.tangential_force
        scale = np.abs(N).max()
        closed = st.state != OPEN
        assert (st.gap >= -1e-9 * np.abs(step.u).max()).all()
        assert np.abs(N[~closed]).max(initial=0.0) == 0.0
        assert (N[closed] >= -1e-9 * scale).all()
        slip, stick = st.state == SLIP, st.state == STICK
        assert np.abs(np.abs(T[slip]) - mu * N[slip]).max(initial=0.0) <= 1e-8 * scale
        assert (np.abs(T[stick]) <= mu * N[stick] + 1e-8 * scale).all()
    assert (res.steps[-1].contact.state[j] != OPEN).any()  # the junction carries load


# ---------------------------------------------------------------- cohesive faces
# Cohesive faces settle the junction too, every pair in its own frame: where all three pairs
# of a junction are tied, the ties and the private frames' bindings close a cycle and some
# bindings are redundant (decm_fast.fracture.face_ties.redundant_bindings)
Y_JUNCTION = np.array([L / 2, 0.075])


def cohesive_cracks(shape: str, f_t: float, method: str = "monolithic",
                    count: int = 2) -> d.Scene:
    """The plate held at its bottom and pushed at its top to the right and down, with two
    cohesive initial cracks meeting at a junction: ``"t"``, the T of :func:`t_junction`
    (their tips would grow, so the strength stays far above the stresses); ``"y"``, a crack
    across the plate from side to side and a branch from its middle to the left side (no
    tip: the faces may yield, nothing grows)."""
    if shape == "t":
        a = math.radians(30.0)
        t = np.array([math.cos(a), math.sin(a)])
        n = np.array([-t[1], t[0]])
        ends = ((CENTRE - 0.02 * t, CENTRE + 0.02 * t), (CENTRE, CENTRE + 0.015 * n))
    else:
        ends = ((np.array([0.0, 0.06]), np.array([L, 0.09])), (Y_JUNCTION, np.array([0.0, 0.12])))
    return d.Scene(
        grid=d.Grid(rows=3, cols=3, size=(L / 3, L / 3)), mesh=d.MeshOptions(size=0.01),
        materials={"matrix": d.Material(E=3e10, nu=0.2, f_t=f_t, f_c=10 * f_t, G_F=100.0)},
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value={"x": 2e-5, "y": -1e-5}),),
        cracks=tuple(d.Crack(start=tuple(s), end=tuple(e), faces="cohesive") for s, e in ends),
        fracture=d.Fracture(crack_friction=0.6, tip_radius=0.004, nucleation=False,
                            faces="cohesive"),
        steps=d.Steps(count=count), solver=d.SolverOptions(method=method, check=False))


def tied_whole(res) -> np.ndarray:
    """The field with every face pair's copies moving as one (each copy tied to the first of
    the copies its pairs join: a junction's cycle of three ties counted once)."""
    from scipy.sparse.csgraph import connected_components
    model, faces = res.model, res.run.cracks.faces
    nodes = model.n_dofs // 2
    _, group = connected_components(sp.coo_matrix(
        (np.ones(len(faces.a)), (faces.a, faces.b)), shape=(nodes, nodes)), directed=False)
    first = np.full(group.max() + 1, nodes)
    np.minimum.at(first, group, np.arange(nodes))
    dep = np.flatnonzero(first[group] != np.arange(nodes))
    root, q = first[group[dep]], len(dep)
    rows = np.concatenate([np.arange(q), np.arange(q), q + np.arange(q), q + np.arange(q)])
    cols = np.concatenate([2 * dep, 2 * root, 2 * dep + 1, 2 * root + 1])
    vals = np.tile(np.concatenate([np.ones(q), -np.ones(q)]), 2) * \
        model.global_stiffness().diagonal().mean()
    return constrained(res, sp.csr_matrix((vals, (rows, cols)), shape=(2 * q, model.n_dofs)))


def test_intact_cohesive_faces_at_a_t_junction_hold_the_plate_as_one():
    res = d.solve(cohesive_cracks("t", 3e9))
    faces = res.run.cracks.faces
    j = junction_pairs(faces)
    assert len(j) == 3  # one pair across each face at the junction
    assert len(np.unique(np.concatenate([faces.a[j], faces.b[j]]))) == 3
    # each pair of the junction keeps a position of its own (its history is carried by it)
    from decm_fast.fracture.face_history import match_points
    tol = 1e-9 * L
    match, same = match_points(faces.points[j], faces.points, tol)
    assert same.all() and np.array_equal(match, j)
    st = res.steps[-1].contact
    assert (st.state == STICK).all() and not st.debonded.any()  # every face intact
    # every copy moves with the others of its node: one pair left out at the junction (one
    # frame per copy, before) let the plate open there by 0.2% of its largest displacement
    u_ref = tied_whole(res)
    assert np.abs(res.u - u_ref).max() < 1e-8 * np.abs(u_ref).max()


@pytest.mark.parametrize("method", ["monolithic", "decm-fast"])
def test_cohesive_faces_yield_round_a_junction_each_pair_by_its_law(method):
    res = d.solve(cohesive_cracks("y", 1e5, method, count=3))
    faces = res.run.cracks.faces
    j = np.flatnonzero(np.abs(faces.points - Y_JUNCTION).max(axis=1) < 1e-6)
    assert len(j) == 3
    for step in res.steps:
        st = step.contact
        assert len(st.state) == len(faces)
        scale = np.abs(step.u).max()
        assert (st.gap >= -1e-9 * scale).all()  # no face overlaps, the junction's included
        tied = st.state == STICK
        # an open face carries the softening curve's traction at most (f_t times its area)
        area = faces.length * step.model.thickness
        assert (st.normal_force[~tied] <= 1e5 * area[~tied] * (1 + 1e-9)).all()
    # the branch's faces open at the junction and the main crack's pair across from the
    # branch stays intact: the junction's pairs take different states
    st = res.steps[-1].contact
    assert (st.state[j] == OPEN).sum() == 2 and (st.state[j] == STICK).sum() == 1
    if method == "decm-fast":  # the same field as the monolithic run's
        ref = d.solve(cohesive_cracks("y", 1e5, "monolithic", count=3))
        assert np.abs(res.u - ref.u).max() < 1e-6 * np.abs(ref.u).max()
