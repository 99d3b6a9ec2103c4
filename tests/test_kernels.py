"""Cell Method kernels against scikit-fem's P1 elasticity on the same mesh, and invariants."""

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import grid_scene, in_numba_threads
from skfem import Basis, BilinearForm, ElementTriP1, ElementVector, MeshTri, asm
from skfem.helpers import ddot, sym_grad, trace

import decm_fast as d
from decm_fast import kernels as K
from decm_fast.mesh import build_mesh
from decm_fast.model import Model, constitutive, stiffness
from decm_fast.model.assembly import stiffness_arrays


def scene_D(scene):
    """Constitutive matrices of the scene's materials, in index order."""
    return constitutive(scene.material_table, scene.analysis.plane_strain)


def skfem_stiffness(points, triangles, material, scene):
    """P1 plane elasticity with scikit-fem, one basis per material, in our DOF order."""
    mesh = MeshTri(points.T.copy(), triangles.T.copy())
    e = ElementVector(ElementTriP1())
    A = None
    for k, name in enumerate(scene.material_names):
        sel = np.flatnonzero(material == k)
        if len(sel) == 0:
            continue
        m = scene.materials[name]
        mu = m.E / (2 * (1 + m.nu))
        lam = m.E * m.nu / ((1 + m.nu) * (1 - 2 * m.nu))
        if not scene.analysis.plane_strain:
            lam = 2 * lam * mu / (lam + 2 * mu)
        t = scene.analysis.thickness

        @BilinearForm
        def form(u, v, w, lam=lam, mu=mu, t=t):
            eu, ev = sym_grad(u), sym_grad(v)
            return t * (2 * mu * ddot(eu, ev) + lam * trace(eu) * trace(ev))

        part = asm(form, Basis(mesh, e, elements=sel))
        A = part if A is None else A + part
    basis = Basis(mesh, e)
    # scikit-fem numbers vector DOFs through nodal_dofs; map them onto ours (2n + c)
    perm = np.empty(2 * len(points), dtype=np.int64)
    perm[(2 * np.arange(len(points))[None, :] + np.arange(2)[:, None]).ravel()] = \
        basis.nodal_dofs.ravel()
    return sp.csr_matrix(A)[perm][:, perm]


@pytest.mark.parametrize("analysis", ["plane_stress", "plane_strain"])
def test_stiffness_equals_skfem_p1(analysis):
    scene = grid_scene(2, 2, mesh=0.008, radius=0.0125, inclusion_size=0.004,
                       analysis=d.Analysis(type=analysis, thickness=0.7))
    gm = build_mesh(scene)
    model = Model(scene, gm)
    ours = model.global_stiffness()
    ref = skfem_stiffness(gm.points, gm.triangles, gm.tri_material, scene)
    diff = abs(ours - ref).max()
    assert diff / abs(ref).max() < 1e-12
    assert len(np.unique(gm.tri_material)) == 2


def element_stiffness(m, D, parallel=True) -> sp.csr_matrix:
    """An element mesh's stiffness, by the parallel kernel or by the serial one."""
    if parallel:
        return stiffness(m.n_nodes, m.triangles, m.operators, m.material, D, 1.0)
    indptr, indices, data = stiffness_arrays(m.n_nodes, m.triangles, m.operators, m.material,
                                             D, 1.0)
    return sp.csr_matrix((data, indices, indptr), shape=(2 * m.n_nodes,) * 2)


@pytest.mark.parametrize("parallel", [True, False])
def test_element_stiffness_equals_skfem_p1(parallel):
    scene = grid_scene(1, 1, mesh=0.006, radius=0.0125, inclusion_size=0.003)
    m = build_mesh(scene).elements[0]
    ours = element_stiffness(m, scene_D(scene), parallel)
    ref = skfem_stiffness(m.points, m.triangles, m.material, scene)
    assert abs(ours - ref).max() / abs(ref).max() < 1e-12
    # sorted column indices, no duplicates: a canonical CSR
    assert ours.has_sorted_indices and ours.nnz == ref.nnz


def test_serial_and_parallel_assembly_agree_bit_for_bit():
    # the serial kernel sums every entry over its triangles in the same order as the
    # parallel one, so an element's stiffness does not depend on which one built it
    scene = grid_scene(1, 1, mesh=0.004, radius=0.0125, inclusion_size=0.002)
    m = build_mesh(scene).elements[0]
    par = element_stiffness(m, scene_D(scene), parallel=True)
    ser = element_stiffness(m, scene_D(scene), parallel=False)
    assert np.array_equal(par.indptr, ser.indptr) and np.array_equal(par.indices, ser.indices)
    assert np.array_equal(par.data, ser.data)
    # and so do the strain operators the element mesh keeps (serial) and the parallel ones
    for kept, fresh in zip(m.operators, K.triangle_operators(m.points, m.triangles)):
        assert np.array_equal(kept, fresh)


def rigid_modes(points):
    x, y = points[:, 0], points[:, 1]
    n = len(points)
    R = np.zeros((2 * n, 3))
    R[0::2, 0] = 1.0
    R[1::2, 1] = 1.0
    R[0::2, 2] = -y
    R[1::2, 2] = x
    return R


def test_rigid_body_modes_symmetry_positive_energy():
    scene = grid_scene(1, 1, mesh=0.008, radius=0.0125, inclusion_size=0.004)
    m = build_mesh(scene).elements[0]
    A = element_stiffness(m, scene_D(scene))
    R = rigid_modes(m.points)
    scale = abs(A).max() * np.abs(R).max()
    assert np.abs(A @ R).max() / scale < 1e-12
    assert abs(A - A.T).max() / abs(A).max() < 1e-15
    ev = np.linalg.eigvalsh(A.toarray())
    # exactly three zero eigenvalues (the rigid modes), the rest strictly positive
    assert np.all(ev[:3] < 1e-9 * ev[-1])
    assert ev[3] > 1e-9 * ev[-1]


def test_constitutive_matrices():
    D = K.constitutive_matrices(np.array([2.0e7]), np.array([0.3]), 0)[0]
    assert D[0, 0] == pytest.approx(2.0e7 / 0.91)
    assert D[0, 1] == pytest.approx(0.3 * 2.0e7 / 0.91)
    assert D[2, 2] == pytest.approx(2.0e7 / 2.6)
    Dp = K.constitutive_matrices(np.array([2.0e7]), np.array([0.3]), 1)[0]
    c = 2.0e7 / (1.3 * 0.4)
    assert Dp[0, 0] == pytest.approx(0.7 * c)
    assert Dp[2, 2] == pytest.approx(0.2 * c)


def test_tributary_weights_barycentric_and_voronoi():
    # an obtuse (157 degree) isosceles triangle: the paper's "sign error" of the Voronoi dual
    half = np.radians(157.0) / 2
    # counter-clockwise: apex, lower left, lower right
    pts = np.array([[0.0, 0.0], [-np.sin(half), -np.cos(half)], [np.sin(half), -np.cos(half)]])
    tri = np.array([[0, 1, 2]])
    area, _ = K.triangle_operators(pts, tri)
    bary = K.tributary_weights(pts, tri, area, 0)[0]
    voro = K.tributary_weights(pts, tri, area, 1)[0]
    assert np.allclose(bary, area[0] / 3)
    assert voro.sum() == pytest.approx(area[0], rel=1e-12)
    # closed form with unit legs: base angles 11.5 deg, base length 2 sin(78.5 deg)
    cot = lambda a: 1.0 / np.tan(np.radians(a))  # noqa: E731
    apex = 2 * cot(11.5) / 8
    base = ((2 * np.sin(np.radians(78.5))) ** 2 * cot(157.0) + cot(11.5)) / 8
    assert voro[0] == pytest.approx(apex, rel=1e-12)  # +6.29 A
    assert voro[1] == pytest.approx(base, rel=1e-12)  # -2.64 A: negative
    assert voro[2] == pytest.approx(base, rel=1e-12)
    assert base < 0


def test_voronoi_equals_barycentric_on_acute_mesh_totals():
    scene = grid_scene(1, 1, mesh=0.01)
    m = build_mesh(scene).elements[0]
    area, _ = K.triangle_operators(m.points, m.triangles)
    for dual in (0, 1):
        w = K.tributary_weights(m.points, m.triangles, area, dual)
        A = K.nodal_tributary_areas(m.n_nodes, m.triangles, w)
        assert A.sum() == pytest.approx(0.05 * 0.05, rel=1e-12)


def test_principal_stresses_match_eigen_decomposition():
    rng = np.random.default_rng(0)
    S = rng.normal(size=(50, 3)) * 1e4
    P = K.principal_stresses(S)
    for s, p in zip(S, P):
        T = np.array([[s[0], s[2]], [s[2], s[1]]])
        ev, vec = np.linalg.eigh(T)
        assert p[0] == pytest.approx(ev[1], abs=1e-8)
        assert p[1] == pytest.approx(ev[0], abs=1e-8)
        n = np.array([np.cos(p[2]), np.sin(p[2])])
        assert np.allclose(T @ n, p[0] * n, atol=1e-6)


def test_stress_of_linear_field_and_nodal_average():
    scene = grid_scene(1, 1, mesh=0.01)
    m = build_mesh(scene).elements[0]
    D = scene_D(scene)
    area, B = K.triangle_operators(m.points, m.triangles)
    exx, eyy, gxy = 1e-3, -2e-4, 5e-4
    x, y = m.points[:, 0], m.points[:, 1]
    u = np.column_stack([exx * x + gxy * y, eyy * y]).ravel()
    S = K.triangle_stresses(m.triangles, B, m.material, D, u, np.zeros((len(m.triangles), 3)))
    expect = D[0] @ np.array([exx, eyy, gxy])
    assert np.abs(S - expect).max() / np.abs(expect).max() < 1e-12
    N = K.nodal_average(m.n_nodes, m.triangles, S, area)
    assert np.abs(N - expect).max() / np.abs(expect).max() < 1e-12


def test_kernels_identical_for_one_and_two_threads(tmp_path):
    code = """
    from conftest import grid_scene
    from decm_fast import kernels as K
    from decm_fast.mesh import build_mesh
    from decm_fast.model import constitutive
    scene = grid_scene(2, 2, mesh=0.006, radius=0.0125, inclusion_size=0.003)
    gm = build_mesh(scene)
    D = constitutive(scene.material_table, False)
    u = np.random.default_rng(1).normal(size=2 * gm.n_nodes)
    area, B = K.triangle_operators(gm.points, gm.triangles)
    out["indptr"], out["indices"], out["data"] = K.assemble_csr(
        gm.n_nodes, gm.triangles, area, B, gm.tri_material, D, 1.0)
    out["stress"] = K.triangle_stresses(gm.triangles, B, gm.tri_material, D, u,
                                        np.zeros((len(gm.triangles), 3)))
    out["stress_at"] = K.triangle_stresses_at(gm.points, gm.triangles, gm.tri_material, D, u,
                                              np.zeros((len(gm.triangles), 3)))
    out["principal"] = K.principal_stresses(out["stress"])
    U = u[:, None].copy()
    F = K.triangle_forces(gm.points, gm.triangles, gm.tri_material, D, 1.0, U, 0,
                          len(gm.triangles))
    out["forces"] = np.zeros_like(U)
    K.gather_forces(*K.node_triangles(gm.n_nodes, gm.triangles), F, out["forces"])
    law = np.zeros(len(gm.triangles), dtype=np.int64)
    out["secant"] = K.secant_ratios(gm.triangles, B, 1e-2 * u, np.zeros((len(gm.triangles), 3)),
                                    law, np.array([0, 4]), np.array([0.0, 1e-4, 1e-3, 2e-3]),
                                    np.array([0.0, 2e6, 1e7, 1.5e7]))
    """
    one, two = (in_numba_threads(code, n, tmp_path) for n in (1, 2))
    for key in one:
        assert np.array_equal(one[key], two[key]), key
    # the operators made on the way give the stored operators' stresses bit for bit
    assert np.array_equal(one["stress_at"], one["stress"])


def test_cholmod_is_the_backend():
    # the tests must exercise CHOLMOD, not the SuperLU fallback
    assert d.FACTORIZATION_BACKEND == "cholmod"


def test_element_operators_report_the_pivot_ratio_of_their_dual_block():
    """The rank test of the dense Sdd (decm_fast.solvers.element_operators refuses a ratio below
    RCOND_MIN, as every sparse factorization does)."""
    from decm_fast.kernels.substructure import element_operators

    rng = np.random.default_rng(3)
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    for smallest in (1.0, 1e-15):
        S = np.eye(6)
        S[2:, 2:] = Q @ np.diag([4.0, 3.0, 2.0, smallest]) @ Q.T  # the dual block
        S = np.ascontiguousarray(0.5 * (S + S.T))
        Sdd = S[2:, 2:]
        L = np.linalg.cholesky(Sdd)
        expected = (np.diag(L) ** 2).min() / (np.diag(L) ** 2).max()
        *_, ratio = element_operators(S, 2, np.zeros((0, len(S) - 2)))
        assert ratio == pytest.approx(expected, rel=1e-9)
        assert (ratio < 1e-13) == (smallest < 1e-13)
    *_, ratio = element_operators(np.eye(3), 3, np.zeros((0, 0)))  # no dual DOFs
    assert ratio == 1.0


def test_reactions_element_by_element_equal_the_global_product():
    """Model.reactions (the element_products kernel, one stiffness per group of elements)
    against the assembled matrix: one field, two columns, and a few DOFs."""
    scene = grid_scene(3, 3, mesh=0.01, radius=0.012, inclusion_size=0.004)
    m = Model(scene, build_mesh(scene))
    u = np.random.default_rng(0).standard_normal(m.n_dofs)
    K, loads = m.global_stiffness(), m.loads(1.0)
    f = m.global_load(loads)
    scale = np.abs(K @ u).max()
    assert np.abs(m.reactions(u, loads) - (K @ u - f)).max() < 1e-13 * scale
    two = m.reactions(np.column_stack([u, 2 * u]), None)
    assert np.abs(two[:, 1] - 2 * (K @ u)).max() < 1e-13 * scale
    dofs = np.arange(0, m.n_dofs, 97)
    assert np.abs(m.reactions(u, loads, dofs) - (K @ u - f)[dofs]).max() < 1e-13 * scale


def test_nearest_segment_equals_the_search_over_every_pair():
    # the bounding-box test skips segments without changing a bit of the answer: points
    # far and near, on segments and at their ends, and equal distances (the first wins)
    rng = np.random.default_rng(11)
    t = np.linspace(0.0, 2 * np.pi, 97)[:-1]
    a = np.column_stack([0.02 + 0.01 * np.cos(t), 0.03 + 0.01 * np.sin(t)])
    b = np.roll(a, -1, axis=0)
    q = np.concatenate([rng.uniform(0.0, 0.06, size=(400, 2)), a, 0.5 * (a + b),
                        [[0.02, 0.03]]])  # the centre: every vertex at one distance
    dist, index = K.nearest_segment(np.ascontiguousarray(q), a, np.ascontiguousarray(b))
    d = b - a
    p = q[:, None, :] - a[None, :, :]
    L2 = (d * d).sum(axis=1)
    s = np.clip((p * d).sum(axis=2) / L2, 0.0, 1.0)
    e = p - s[:, :, None] * d
    d2 = e[:, :, 0] * e[:, :, 0] + e[:, :, 1] * e[:, :, 1]
    assert np.array_equal(index, d2.argmin(axis=1))
    assert np.array_equal(dist, np.sqrt(d2.min(axis=1)))


def test_triangle_areas_kernel_equals_the_numpy_formula():
    rng = np.random.default_rng(12)
    P = rng.uniform(size=(50, 2))
    T = rng.integers(0, 50, size=(80, 3))
    p = P[T]
    ref = 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                 - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    assert np.array_equal(K.triangle_areas(P, T), ref)


def test_forces_gathered_node_by_node_equal_the_serial_scatter_bit_for_bit():
    scene = grid_scene(2, 2, mesh=0.006, radius=0.0125, inclusion_size=0.003)
    gm = build_mesh(scene)
    D = constitutive(scene.material_table, False)
    U = np.random.default_rng(2).normal(size=(2 * gm.n_nodes, 2))
    F = K.triangle_forces(gm.points, gm.triangles, gm.tri_material, D, 1.0, U, 0,
                          len(gm.triangles))
    a, b = np.zeros_like(U), np.zeros_like(U)
    K.scatter_forces(gm.triangles, 0, F, a)
    K.gather_forces(*K.node_triangles(gm.n_nodes, gm.triangles), F, b)
    assert np.array_equal(a, b) and np.abs(a).max() > 0
