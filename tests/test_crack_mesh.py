"""Cracks in the mesh: crack lines meshed as segments, faces split, twin nodes kept matched,
and the open crack against scikit-fem (same mesh) and Westergaard (exact field)."""

import math

import numpy as np
import pytest
from conftest import rel_max
from skfem import condense, solve
from test_kernels import skfem_stiffness

import decm_fast as d
from decm_fast.mesh import build_mesh
from decm_fast.mesh.cracks import CrackLayout, clip_segments, split_crack_nodes
from decm_fast.model import Model
from decm_fast.solvers import MonolithicSolver


def plate(n=3, L=0.2, sigma=1e6, E=3e10, nu=0.2, size=0.01):
    """A square plate in uniaxial tension along y (tractions on top and bottom, two points
    held), n x n elements."""
    return d.Scene(grid=d.Grid(rows=n, cols=n, size=(L / n, L / n)), mesh=d.MeshOptions(size=size),
                   materials={"matrix": d.Material(E=E, nu=nu)},
                   supports=(d.Support(point=(0.0, 0.0), fix=("x", "y")),
                             d.Support(point=(L, 0.0), fix=("y",))),
                   loads=(d.Load(kind="traction", edge="top", value=(0.0, sigma)),
                          d.Load(kind="traction", edge="bottom", value=(0.0, -sigma))),
                   solver=d.SolverOptions(method="monolithic", check=False))


def layout(a, b, tip_size, line_size=None):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return CrackLayout(lines=(np.array([a, b]),), tips=np.array([a, b]), tip_size=tip_size,
                       tip_zone=5 * tip_size, line_size=line_size or 2 * tip_size)


def cracked(scene, lay):
    gm = build_mesh(scene, lay)
    return gm, *split_crack_nodes(gm, gm.crack_edges)


def test_clip_segments_to_a_rectangle():
    seg = np.array([[[-1.0, 0.5], [2.0, 0.5]], [[0.2, 0.2], [0.4, 0.6]], [[2.0, 2.0], [3.0, 3.0]]])
    out = clip_segments(seg, np.array([0.0, 0.0]), np.array([1.0, 1.0]))
    assert out.tolist() == [[[0.0, 0.5], [1.0, 0.5]], [[0.2, 0.2], [0.4, 0.6]]]


def test_split_crack_inside_one_element():
    scene = plate(n=3)
    c = np.array([0.1, 0.1])
    gm0, gm, faces = cracked(scene, layout(c - [0.01, 0.005], c + [0.01, 0.005], 0.001))
    edges = gm0.crack_edges
    n_crack = len(np.unique(edges))
    # every crack node but the two tips has a copy, and one pair
    assert gm.n_nodes - gm0.n_nodes == n_crack - 2 == len(faces)
    # the crack stays in the middle element: only it changed, and only inside
    changed = [e for e in range(9) if gm.elements[e] is not gm0.elements[e]]
    assert changed == [4]
    for e in range(9):
        ids, m = gm.local_to_global[e], gm.elements[e]
        assert len(np.unique(ids)) == len(ids)
        assert np.allclose(gm.points[ids], m.points + gm.origins[e], rtol=0, atol=1e-15)
        for s in m.sides.values():  # side nodes keep their global ids
            assert np.array_equal(ids[s], gm0.local_to_global[e][s])
    # the merged triangles point to the copies, and each copy's triangles lie on its side
    t = np.array([math.cos(math.atan2(0.5, 1.0)), math.sin(math.atan2(0.5, 1.0))])
    assert np.allclose(np.abs(faces.normal @ t), 0.0, atol=1e-12)
    assert np.allclose(faces.length.sum(), math.hypot(0.02, 0.01), rtol=0.1)
    cen = gm.points[gm.triangles].mean(axis=1)
    for copy, sign in ((faces.a, -1.0), (faces.b, 1.0)):
        mine = np.isin(gm.triangles, copy).any(axis=1)
        side = (cen[mine] - c) @ faces.normal[0]
        assert (sign * side > 0).all()


def test_crack_across_sides_keeps_twin_nodes_matched():
    scene = plate(n=3)
    # from the left element into the right one, crossing two vertical sides
    gm0, gm, faces = cracked(scene, layout([0.05, 0.09], [0.15, 0.11], 0.002))
    xs = [0.2 / 3, 0.4 / 3]
    for x in xs:  # the crossing node is split into two copies, both on the side
        on = np.flatnonzero(np.isclose(gm.points[:, 0], x) & (np.abs(gm.points[:, 1] - 0.1)
                                                               < 0.011))
        y = gm.points[on, 1]
        assert len(y) - len(np.unique(y)) == 1
    # twin nodes: every global node of a side is used by both neighbours, copies included
    for e in (3, 4):
        right = gm.local_to_global[e][gm.elements[e].sides["right"]]
        left = gm.local_to_global[e + 1][gm.elements[e + 1].sides["left"]]
        assert np.array_equal(np.sort(right), np.sort(left))
    assert len(faces) == len(np.unique(gm0.crack_edges)) - 2


def test_open_crack_monolithic_equals_skfem_on_the_same_mesh():
    scene = plate(n=2, L=0.1, size=0.01)
    _, gm, faces = cracked(scene, layout([0.03, 0.05], [0.07, 0.055], 0.002))
    model = Model(scene, gm)
    u = MonolithicSolver(model, scene.solver).solve(model.loads(), model.prescribed())
    A = skfem_stiffness(gm.points, gm.triangles, gm.tri_material, scene)
    f = model.global_load(model.loads())
    fixed = np.flatnonzero(model.fixed)
    ref = solve(*condense(A, f, D=fixed))
    assert rel_max(u, ref) < 1e-10
    assert (faces.opening(u) > 0).all()  # tension opens the whole crack


@pytest.mark.parametrize("beta", [90.0, 45.0])
def test_crack_opening_against_westergaard(beta):
    """The relative displacement of the faces of a centre crack 2a in a plate 20a wide
    against the infinite plate: opening (4 sigma / E) sqrt(a^2 - x^2) times the normal
    load, sliding the same times the shear (plane stress)."""
    import westergaard as W

    a, L, sigma, E = 0.01, 0.2, 1e6, 3e10
    scene = plate(n=3, L=L, sigma=sigma, E=E)
    psi = math.radians(90.0 - beta)
    t = np.array([math.cos(psi), math.sin(psi)])
    c = np.array([L / 2, L / 2])
    _, gm, faces = cracked(scene, layout(c - a * t, c + a * t, a / 50, a / 25))
    model = Model(scene, gm)
    u = MonolithicSolver(model, scene.solver).solve(model.loads(), model.prescribed())
    x = (faces.points - c) @ t
    Sx, Sy, Txy = W.crack_frame_load(beta, 0.0)
    root = np.sqrt(np.maximum(a * a - x * x, 0.0))
    mid = np.abs(x) < 0.8 * a
    # the normal points to copy b; b - a along the normal is the opening
    open_exact = 4 * sigma * Sy / E * root
    assert rel_max(faces.opening(u)[mid], open_exact[mid]) < 0.04
    if Txy:
        # the faces slide along the crack's own tangent (the normal turned clockwise)
        sign = np.sign(faces.normal[0] @ np.array([-t[1], t[0]]))
        slide = sign * faces.sliding(u)
        assert rel_max(slide[mid], 4 * sigma * Txy / E * root[mid]) < 0.06


def test_face_normals_of_a_crack_turning_through_the_vertical():
    # edges at about 63 and 93 degrees: each pair's normal is normal to the crack there,
    # whichever way its edges point (signed tangents added at the bend would cancel)
    scene = plate(n=3)
    pts = np.array([[0.08, 0.08], [0.09, 0.1], [0.0895, 0.12]])
    lay = CrackLayout(lines=(pts,), tips=pts[[0, -1]], tip_size=0.001, tip_zone=0.005,
                      line_size=0.002)
    gm0 = build_mesh(scene, lay)
    gm, faces = split_crack_nodes(gm0, gm0.crack_edges)
    t = np.diff(pts, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    worst = np.abs(faces.normal @ t.T).min(axis=1)  # against the nearer of the two pieces
    assert worst.max() < math.sin(math.radians(16.0))
    assert np.allclose(np.linalg.norm(faces.normal, axis=1), 1.0)


def test_a_piece_an_element_loses_to_a_crack_gets_coarse_anchors():
    # a crack across the top-left corner of the middle element (tips in its neighbours):
    # the corner piece it cuts off holds one cross point only and hangs on the neighbours
    # through twin nodes; its own stiffness has rigid modes that the cross points miss
    from decm_fast.mesh.cracks import floating_anchors

    L = 0.2
    h = L / 3
    a, b = np.array([h - 0.006, 2 * h - 0.016]), np.array([h + 0.016, 2 * h + 0.006])
    scene = plate(L=L)
    gm, gs, faces = cracked(scene, CrackLayout(lines=(np.array([a, b]),), tips=np.array([a, b]),
                                               tip_size=0.001, tip_zone=0.005,
                                               line_size=0.002))
    all_dofs = gs.all_element_dofs
    count = np.bincount(all_dofs[::2] // 2, minlength=gs.n_nodes)
    shared = count >= 2
    anchored = gs.is_grid_node & shared
    extra = floating_anchors(gs, shared, anchored)
    # two anchors, twin nodes, on the corner piece: above the crack line, in the element
    assert extra.sum() == 2 and shared[extra].all()
    p = gs.points[extra]
    t = (b - a) / np.linalg.norm(b - a)
    above = (p - a) @ np.array([-t[1], t[0]])
    assert (above > 0).all()
    assert ((p >= [h - 1e-12, h]) & (p <= [2 * h, 2 * h + 1e-12])).all()
    # no anchors on an element the crack does not cut
    assert not extra[gs.local_to_global[gs.element_index(2, 2)]].any()
