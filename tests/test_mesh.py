"""Element meshes: twin nodes, sharing, refinement, regions, holes, pinned points, duals."""

import logging

import numpy as np
import pytest
from conftest import MATS, grid_scene, tri_area

import decm_fast as d
from decm_fast import kernels as K
from decm_fast.mesh import build_mesh
from decm_fast.scene import workloads


def edge_lengths(points, triangles):
    p = points[triangles]
    return np.linalg.norm(p - np.roll(p, -1, axis=1), axis=2)


def test_twin_nodes_coincide_and_merge():
    scene = grid_scene(2, 3, widths=(0.03, 0.05, 0.04), heights=(0.06, 0.02), mesh=0.005,
                       size=(0.03, 0.03))
    gm = build_mesh(scene)
    # every element's local nodes, moved to global coordinates, are exactly the global points
    for e, (m, ids) in enumerate(zip(gm.elements, gm.local_to_global)):
        assert np.abs(m.points + gm.origins[e] - gm.points[ids]).max() < 1e-15
    # twin sides: same global ids, in the same order
    C = gm.cols
    for r in range(gm.rows):
        for c in range(C - 1):
            a, b = r * C + c, r * C + c + 1
            right = gm.local_to_global[a][gm.elements[a].sides["right"]]
            left = gm.local_to_global[b][gm.elements[b].sides["left"]]
            assert np.array_equal(right, left)
    for r in range(gm.rows - 1):
        for c in range(C):
            a, b = r * C + c, (r + 1) * C + c
            bottom = gm.local_to_global[a][gm.elements[a].sides["bottom"]]
            top = gm.local_to_global[b][gm.elements[b].sides["top"]]
            assert np.array_equal(bottom, top)
    # merged: no two global points coincide, and every point belongs to a triangle
    q = np.round(gm.points / 1e-12).astype(np.int64)
    assert len(np.unique(q, axis=0)) == gm.n_nodes
    assert np.array_equal(np.unique(gm.triangles), np.arange(gm.n_nodes))


def test_identical_elements_share_one_mesh():
    gm = build_mesh(grid_scene(3, 4, mesh=0.006, radius=0.0125, inclusion_size=0.002))
    assert gm.n_distinct == 1
    assert all(m is gm.elements[0] for m in gm.elements)


def test_refinement_along_contours_and_coarsening_away():
    scene = grid_scene(1, 1, mesh=0.006, radius=0.0125, inclusion_size=0.0015)
    gm = build_mesh(scene)
    m = gm.elements[0]
    L = edge_lengths(m.points, m.triangles)
    c = m.points[m.triangles].mean(axis=1)
    r = np.linalg.norm(c - 0.025, axis=1)
    near = np.abs(r - 0.0125) < 0.001
    far = r > 0.021  # the corners of the element, 8 mm or more from the contour
    assert 0.6 * 0.0015 < np.median(L[near]) < 1.6 * 0.0015
    assert np.median(L[far]) > 2.0 * np.median(L[near])
    assert np.median(L[far]) < 1.5 * 0.006


def test_region_materials_and_area():
    scene = grid_scene(1, 1, mesh=0.004, radius=0.0125, inclusion_size=0.001)
    gm = build_mesh(scene)
    area = tri_area(gm.points, gm.triangles)
    stiff = scene.material_names.index("stiff")
    a_inc = area[gm.tri_material == stiff].sum()
    assert a_inc == pytest.approx(np.pi * 0.0125**2, rel=2e-3)  # polygon of 80 sides
    assert area.sum() == pytest.approx(0.05**2, rel=1e-12)
    c = gm.points[gm.triangles].mean(axis=1)
    inside = np.linalg.norm(c - 0.025, axis=1) < 0.0125
    assert np.array_equal(inside, gm.tri_material == stiff)


def test_void_inclusion_is_a_hole():
    mats = dict(MATS)
    scene = d.Scene(grid=d.Grid(1, 2, size=(0.05, 0.05)), mesh=d.MeshOptions(size=0.005,
                    inclusion_size=0.002), materials=mats,
                    inclusions=[d.Inclusion(shape="circle", center=(0.025, 0.025),
                                            radius=0.01, material="void")],
                    supports=[d.Support(edge="bottom")],
                    loads=[d.Load(kind="point", at=(0.0, 0.05), force=(1.0, 0.0))])
    gm = build_mesh(scene)
    area = tri_area(gm.points, gm.triangles)
    hole = 2 * np.pi * 0.01**2
    assert area.sum() == pytest.approx(2 * 0.05**2 - hole, rel=2e-3)
    for e in range(2):
        c = gm.points[gm.triangles[gm.tri_element == e]].mean(axis=1) - gm.origins[e]
        assert (np.linalg.norm(c - 0.025, axis=1) > 0.0099).all()


def test_pinned_points_become_nodes():
    pts = [(0.0123, 0.0377), (0.05, 0.0311), (0.0731, 0.05), (0.1, 0.1)]
    loads = [d.Load(kind="point", at=p, force=(1.0, 0.0)) for p in pts]
    gm = build_mesh(grid_scene(2, 2, mesh=0.006, loads=loads))
    for p in pts:
        assert np.abs(gm.points[gm.hard_nodes[p]] - p).max() < 1e-15
    # the point on the vertical side x = 0.05 is a twin node of both elements of row 0
    n = gm.hard_nodes[(0.05, 0.0311)]
    assert n in gm.local_to_global[2] and n in gm.local_to_global[3]


@pytest.mark.parametrize("inclusion", [
    d.Inclusion(shape="ellipse", center=(0.025, 0.02), semi_axes=(0.015, 0.006), angle=30.0,
                material="stiff"),
    # a brick along the bottom side: its lower edge lies on the element side
    d.Inclusion(shape="polygon", vertices=((0.01, 0.0), (0.04, 0.0), (0.04, 0.02), (0.01, 0.02)),
                material="stiff"),
    # touching all four sides (the paper's literal R = 25 mm)
    d.Inclusion(shape="circle", center=(0.025, 0.025), radius=0.025, material="stiff"),
])
def test_inclusion_shapes_mesh_with_quality(inclusion):
    scene = d.Scene(grid=d.Grid(2, 2, size=(0.05, 0.05)),
                    mesh=d.MeshOptions(size=0.005, inclusion_size=0.002), materials=MATS,
                    inclusions=[inclusion], supports=[d.Support(edge="bottom")])
    gm = build_mesh(scene)
    area = tri_area(gm.points, gm.triangles)
    assert area.sum() == pytest.approx(4 * 0.05**2, rel=1e-12)
    assert area.min() > 0
    assert (gm.tri_material == 1).any()


def test_voronoi_dual_warns_and_counts_obtuse(caplog):
    scene = grid_scene(1, 1, mesh=0.006, radius=0.0125, inclusion_size=0.0015)
    voro = d.Scene(**{**scene.__dict__, "mesh": d.MeshOptions(size=0.006, inclusion_size=0.0015,
                                                                dual="voronoi")})
    with caplog.at_level(logging.WARNING, logger="decm_fast"):
        gm = build_mesh(voro)
    assert gm.obtuse > 0
    assert any(f"{gm.obtuse} of" in r.getMessage() for r in caplog.records)
    with caplog.at_level(logging.WARNING, logger="decm_fast"):
        caplog.clear()
        build_mesh(scene)
    assert not caplog.records


@pytest.mark.parametrize("where", ["contour vertex", "contour edge", "inside inclusion"])
def test_pinned_point_on_an_inclusion_contour(where):
    # a duplicate vertex, or a vertex on a -Y segment, makes Triangle fail: the mesher must
    # reuse the contour vertex or split the contour edge
    R, c, half = 0.0125, 0.025, np.pi / 40  # the contour has 40 edges at inclusion_size 0.002
    p = {"contour vertex": (c + R, c),
         "contour edge": (c + R * np.cos(half) ** 2, c + R * np.cos(half) * np.sin(half)),
         "inside inclusion": (0.03, 0.03)}[where]
    scene = grid_scene(1, 2, mesh=0.006, radius=R, inclusion_size=0.002,
                       loads=[d.Load(kind="point", at=p, force=(1.0, 0.0))])
    gm = build_mesh(scene)
    n = gm.hard_nodes[p]
    assert np.abs(gm.points[n] - p).max() < 1e-12
    assert tri_area(gm.points, gm.triangles).sum() == pytest.approx(2 * 0.05**2, rel=1e-12)


def _touching_scene(case):
    import math

    import decm_fast as d

    mat = {"m": d.Material(E=2e7, nu=0.3), "s": d.Material(E=2e10, nu=0.3)}

    def rect(x0, y0, x1, y1, m="s"):
        return d.Inclusion(shape="polygon", vertices=((x0, y0), (x1, y0), (x1, y1), (x0, y1)),
                           material=m)

    c1, r, a = (0.015, 0.025), 0.008, 0.3
    incs = {
        # tangent circles, touching at a vertex of both polygons, and off the vertices
        "circles at a vertex": (d.Inclusion(shape="circle", center=c1, radius=r, material="s"),
                                d.Inclusion(shape="circle", center=(0.031, 0.025), radius=r,
                                            material="s")),
        "circles between vertices": (
            d.Inclusion(shape="circle", center=c1, radius=r, material="s"),
            d.Inclusion(shape="circle", center=(c1[0] + 2 * r * math.cos(a),
                                                c1[1] + 2 * r * math.sin(a)), radius=r,
                        material="s")),
        "rectangles sharing an edge": (rect(0.01, 0.02, 0.02, 0.03), rect(0.02, 0.02, 0.03, 0.03)),
        "rectangles sharing part of an edge": (rect(0.01, 0.02, 0.02, 0.03),
                                               rect(0.02, 0.025, 0.03, 0.035)),
        "a stiff rectangle against a void one": (rect(0.01, 0.02, 0.02, 0.03),
                                                 rect(0.02, 0.02, 0.03, 0.03, "void")),
    }[case]
    return d.Scene(grid=d.Grid(1, 1, size=(0.05, 0.05)),
                   mesh=d.MeshOptions(size=0.01, inclusion_size=0.003), materials=mat,
                   elements=d.Elements(material="m"), inclusions=incs,
                   supports=(d.Support(edge="bottom"),),
                   loads=(d.Load(kind="traction", edge="top", value=(0.0, 1e4)),))


@pytest.mark.parametrize("case", ["circles at a vertex", "circles between vertices",
                                  "rectangles sharing an edge",
                                  "rectangles sharing part of an edge",
                                  "a stiff rectangle against a void one"])
def test_touching_inclusions_are_meshed(case):
    """Inclusions touching at a point or along (part of) an edge are legitimate geometry:
    the shared vertices are one, a vertex on another contour's edge splits it, a shared edge
    is one segment. Before, Triangle crashed (segmentation fault) or dropped the vertices
    ("an input vertex is not part of any triangle")."""
    import decm_fast as d

    scene = _touching_scene(case)
    res = d.solve(scene, method="monolithic")
    assert res.steps[-1].equilibrium.residual < 1e-9
    gm = res.model.mesh
    m = gm.elements[0]
    area = np.abs(tri_area(m.points, m.triangles))
    names = list(scene.material_names)
    stiff = area[m.material == names.index("s")].sum()
    expected = sum(abs(_polygon_area(inc.contour(scene.mesh.inclusion_size)))
                   for inc in scene.inclusions if inc.material == "s")
    assert stiff == pytest.approx(expected, rel=1e-9)
    fast = d.solve(scene, method="decm-fast")
    assert np.abs(fast.u - res.u).max() < 1e-6 * np.abs(res.u).max()


def _polygon_area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * (x * np.roll(y, -1) - np.roll(x, -1) * y).sum()


def test_meshing_in_processes_gives_the_serial_meshes(monkeypatch):
    from decm_fast.mesh import pool

    scene = workloads.random(6, seed=1)  # 36 distinct elements and 84 sides
    monkeypatch.setattr(pool, "MIN_TASKS", 10**9)  # one process
    serial = build_mesh(scene)
    monkeypatch.setattr(pool, "MIN_TASKS", 8)
    if pool.processes_for(36) < 2:
        pytest.skip("one usable core: nothing runs in processes")
    forked = build_mesh(scene)
    assert forked.n_distinct == serial.n_distinct == 36
    assert np.array_equal(forked.points, serial.points)
    for a, b in zip(forked.elements, serial.elements):
        assert a.key == b.key and np.array_equal(a.triangles, b.triangles)
        assert np.array_equal(a.points, b.points)


def test_an_error_in_a_meshing_process_reaches_the_caller(monkeypatch):
    from decm_fast.mesh import pool

    monkeypatch.setattr(pool, "MIN_TASKS", 1)
    if pool.processes_for(4) < 2:
        pytest.skip("one usable core: nothing runs in processes")

    def work(i):
        if i == 3:
            raise d.SceneError("mesh.size", 1e-9, "too fine")
        return i

    assert pool.map_tasks(lambda i: i * i, 4) == [0, 1, 4, 9]
    with pytest.raises(d.SceneError, match="mesh.size"):
        pool.map_tasks(work, 4)


def test_sizing_away_from_the_contours_is_the_full_search():
    # points far from every contour take the element size without a distance search: the
    # same values, bit for bit, as the search over every contour segment gives
    from decm_fast.mesh.element import Sizing
    from decm_fast.scene.geometry import next_vertices

    t = np.linspace(0.0, 2 * np.pi, 65)[:-1]
    contours = [np.column_stack([0.02 + 0.006 * np.cos(t), 0.025 + 0.004 * np.sin(t)])]
    h = Sizing(contours, 0.004, 0.0008, 0.3)
    q = np.random.default_rng(4).uniform(0.0, 0.05, size=(3000, 2))
    a = np.concatenate(contours)
    d, _ = K.nearest_segment(q, a, np.ascontiguousarray(next_vertices(a)))
    assert np.array_equal(h(q), np.minimum(0.004, 0.0008 + 0.3 * d))
    assert (h(q) == 0.004).mean() > 0.3  # the shortcut is taken for many of them


def test_a_sliver_between_crack_lines_is_a_clear_error_not_a_runaway_mesh():
    """Two crack lines from one point to side points 6 um apart (a crack doubled on top of
    itself): the quality mesher refines the sliver without bound. The mesher names the
    feature instead of returning (or running out of memory on) a mesh of 10^5 nodes."""
    from decm_fast.mesh.cracks import CrackLayout

    scene = d.Scene(grid=d.Grid(rows=2, cols=1, size=(0.1, 0.05)), mesh=d.MeshOptions(size=0.01),
                    materials={"c": d.Material(E=3e10, nu=0.2)}, elements=d.Elements(material="c"),
                    supports=(d.Support(edge="bottom"),), loads=())
    a = [0.046036, 0.058677]
    lines = (np.array([a, [0.050543, 0.05]]), np.array([a, [0.050549, 0.05]]))
    layout = CrackLayout(lines, np.zeros((0, 2)), 0.002, 0.024, 0.02)
    with pytest.raises(d.MeshError, match=r"ran away.*\[0\.050543, 0\.0\] 5\.\d+e-06 m from"):
        build_mesh(scene, cracks=layout)
    # one of the two lines alone meshes as its sizing asks
    gm = build_mesh(scene, cracks=CrackLayout(lines[:1], np.zeros((0, 2)), 0.002, 0.024, 0.02))
    assert gm.n_triangles < 2000
