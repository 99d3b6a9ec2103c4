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


def kkt_on(res, closed: np.ndarray):
    """The frictionless reference with the normal gaps of the ``closed`` pairs tied (one
    sparse saddle-point solve on the global stiffness, every pair's own normal)."""
    model, faces = res.model, res.run.cracks.faces
    K, f = model.global_stiffness(), model.global_load(model.loads())
    fixed, up = model.fixed, model.prescribed()
    p = np.flatnonzero(closed)
    rows = np.repeat(np.arange(len(p)), 4)
    cols = np.column_stack([2 * faces.b[p], 2 * faces.b[p] + 1, 2 * faces.a[p],
                            2 * faces.a[p] + 1]).ravel()
    vals = np.column_stack([faces.normal[p], -faces.normal[p]]).ravel() * K.diagonal().mean()
    C = sp.csr_matrix((vals, (rows, cols)), shape=(len(p), model.n_dofs))
    free = np.flatnonzero(~fixed)
    rhs = np.concatenate([f[free] - K[free][:, fixed] @ up[fixed], -(C[:, fixed] @ up[fixed])])
    x = spsolve(sp.bmat([[K[free][:, free], C[:, free].T], [C[:, free], None]]).tocsc(), rhs)
    u = up.copy()
    u[free] = x[:len(free)]
    return u


def junction_pairs(faces) -> np.ndarray:
    return np.flatnonzero(np.abs(faces.points - CENTRE).max(axis=1) < 1e-9)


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
