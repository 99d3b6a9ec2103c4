"""An independent oracle for frictionless contact: the convex QP

    min 1/2 u^T K u - f^T u   subject to   g(u) >= 0 at every pair,

with K the scikit-fem P1 stiffness on the same mesh (copies of the relaxed sides' nodes
separate) and g the pairs' normal gaps, solved by a primal-dual interior-point method of
its own (Mehrotra's predictor-corrector on the reduced normal equations). Its answer is
unique, so every settle must find it."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve
from test_contact_newton import random_grid
from test_kernels import skfem_stiffness

import decm_fast as d


def direction(M, C, s, z, r_d, r_p, r_c):
    """The Newton step (du, ds, dz) of the KKT conditions with ``s z = r_c`` as the target,
    through the reduced normal equations ``M = K + C^T (z / s) C``."""
    du = spsolve(M, -r_d + C.T @ ((z * (-r_p) - r_c) / s))
    ds = C @ du + r_p
    return du, ds, (-r_c - z * ds) / s


def longest(v, dv):
    """The longest step (at most 1) along ``dv`` keeping ``v`` nonnegative."""
    neg = dv < 0
    return min(1.0, float((-v[neg] / dv[neg]).min(initial=np.inf)))


def interior_point_qp(K, f, C, tol=1e-12, max_iter=200):
    """min 1/2 u'Ku - f'u s.t. C u >= 0 (K SPD); returns u and the multipliers."""
    m = C.shape[0]
    # K alone leaves the blocks free (frictionless contact holds them): the start ties every
    # pair by a penalty of the stiffness's size
    u = spsolve((K + K.diagonal().mean() * (C.T @ C)).tocsc(), f)
    # slacks and multipliers start strictly inside, at the scales of the unconstrained answer
    umax, scale = max(np.abs(u).max(), 1e-300), max(np.abs(f).max(), 1e-300)
    s = np.maximum(C @ u, 0.0) + 0.1 * umax
    z = np.full(m, 0.1 * scale)
    for _ in range(max_iter):
        r_d = K @ u - f - C.T @ z  # dual residual
        r_p = C @ u - s  # primal residual
        mu = s @ z / m
        if (np.abs(r_d).max() <= tol * scale and np.abs(r_p).max() <= tol * np.abs(u).max()
                and mu <= tol * scale * np.abs(u).max()):
            return u, z
        M = (K + C.T @ sp.diags(z / s) @ C).tocsc()
        du, ds, dz = direction(M, C, s, z, r_d, r_p, s * z)  # affine predictor
        a = min(longest(s, ds), longest(z, dz))
        sigma = (((s + a * ds) @ (z + a * dz)) / m / mu) ** 3
        du, ds, dz = direction(M, C, s, z, r_d, r_p, s * z + ds * dz - sigma * mu)
        a = 0.99 * min(longest(s, ds), longest(z, dz))
        u, s, z = u + a * du, s + a * ds, z + a * dz
    raise AssertionError("the interior-point method did not converge")


def qp_oracle(res):
    """The frictionless contact answer of ``res``'s scene at its last step, by the QP."""
    model, pairs = res.model, res.contact.pairs
    gm = model.mesh
    K = skfem_stiffness(gm.points, gm.triangles, gm.tri_material, model.scene)
    f = model.global_load(model.loads(res.steps[-1].factor))
    up = model.prescribed(res.steps[-1].factor)
    fixed = model.fixed
    free = np.flatnonzero(~fixed)
    an, _, bn, _ = pairs.dofs()
    m = len(pairs)
    C = sp.csr_matrix((np.concatenate([pairs.sign, -pairs.sign]),
                       (np.tile(np.arange(m), 2), np.concatenate([bn, an]))),
                      shape=(m, model.n_dofs))
    # pairs whose both copies the supports hold have nothing to decide
    live = np.asarray(np.abs(C[:, free]).sum(axis=1)).ravel() > 0
    C = C[live]
    Kff = K[free][:, free]
    g0 = C[:, fixed] @ up[fixed]
    assert np.abs(g0).max(initial=0.0) == 0.0  # the held copies move together
    u_f, z = interior_point_qp(Kff, f[free] - K[free][:, fixed] @ up[fixed], C[:, free])
    u = up.copy()
    u[free] = u_f
    return u, z


@pytest.mark.parametrize("n, seed", [(3, 5), (4, 2)])
@pytest.mark.parametrize("settle", ["align", "newton"])
def test_frictionless_contact_is_the_qp_answer(n, seed, settle):
    res = d.solve(random_grid(n, seed).with_solver(contact=settle))
    assert res.step_table()[-1]["counts"]["open"] > 5  # joints open: the QP is not trivial
    u_ref, z = qp_oracle(res)
    u = res.steps[-1].u
    assert np.abs(u - u_ref).max() <= 1e-7 * np.abs(u_ref).max()
    # the QP's multipliers are the normal forces of the closed pairs, none in tension
    assert (z >= -1e-9 * z.max()).all()
