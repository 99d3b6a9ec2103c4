"""Invariance (shared/notes/cracks.md, section 2): the same cracking scene rotated by 90
degrees (rows and columns, widths and heights, supports and loads swapped) gives the path
rotated, within 1 degree on the first kink and one mesh size on the path.

The scene: a plate 0.1 m wide and 0.2 m tall (3 x 2 elements) pulled along y by its top
edge, with an edge crack 20 mm long from the left side at mid-height, inclined at 30 deg:
mixed mode, so the first increment kinks (by about -30 deg, to run normal to the load). The
rotated scene is the image under the proper rotation (x, y) -> (H - y, x), which maps
[0, W] x [0, H] onto [0, H] x [0, W]: bottom -> right, top -> left, left -> bottom, right ->
top, and displacement components (u_x, u_y) -> (-u_y, u_x). "One mesh size" is the scene's
``mesh.size`` (10 mm), the size away from the tips.

Measured (this scene; the rotated run's paths rotated back):

| rule | first kink, scene / rotated (deg) | difference | largest vertex distance |
|------|-----------------------------------|------------|-------------------------|
| hoop | -29.997 / -30.158                 | 0.16 deg   | 0.04 mm                 |
| pole, "split" (the default) | -29.318 / -29.176 | 0.14 deg | 0.40 mm             |
| pole, "nodal" | -29.318 / -29.176        | 0.14 deg   | 0.40 mm                 |
| pole, "triangle" | -29.504 / -28.050     | 1.45 deg   | 0.31 mm                 |

Both paths have 35 vertices and reach the right side; a run takes 3-5 s. The rotated path
runs near the vertical, where the crack faces' normals were once summed from signed edge
tangents and came out along the crack; they are the principal axis of the summed t t^T now,
and no crack face pair closes in either run (the second test).

- The pole rule's first kink scatters with the mesh: the critical circle is the constant
  stress of whichever triangle holds the critical vertex. Over 12 meshes of the unrotated
  scene (mesh.size 8/10/12 mm, min_angle 26-32 deg) the first kink has a standard deviation
  of 0.65 deg and a range of 2.6 deg (hoop: 0.08 deg and 0.3 deg). The rotated scene is not
  meshed as the rotated mesh (Triangle meshes it afresh: 9% of the nodes coincide), so its
  1.45 deg is within that scatter: the 1 deg bound on the pole rule with the triangle's
  stress fails by the mesh, not by the rotation. The nodal stress (the direction of "split",
  the default, and all of "nodal") scatters four times less and meets it; "split" grows at
  the same steps here, so its path is the nodal one.
"""

import math
from functools import cache

import numpy as np
import pytest

import decm_fast as d
from decm_fast.contact import OPEN

CONCRETE = d.Material(E=3e10, nu=0.2, f_t=3e6, f_c=30e6)
W, H = 0.1, 0.2
MESH = 0.01
# the seed: from the left side at mid-height, 20 mm at 30 deg; its tip lies in the middle row
SEED = (np.array([0.0, 0.1]),
        np.array([0.0, 0.1]) + 0.02 * np.array([math.cos(math.pi / 6), math.sin(math.pi / 6)]))
# the onset falls inside step 4 of 8 (at 1.1e-5 m of 2.2e-5 m), not on a step's end, so both
# runs grow under the same load (the pole rule depends on the stress level, not only its
# direction)
PULL = 2.2e-5

POLE_SCATTER = ("the pole rule's first kink scatters with the mesh (std 0.65 deg, range "
                "2.6 deg over 12 meshes); the rotated scene's mesh is not the rotated mesh")


def rotate(p):
    """(x, y) -> (H - y, x): [0, W] x [0, H] onto [0, H] x [0, W], counter-clockwise."""
    p = np.asarray(p, dtype=float)
    return np.stack([H - p[..., 1], p[..., 0]], axis=-1)


def rotate_back(q):
    q = np.asarray(q, dtype=float)
    return np.stack([q[..., 1], H - q[..., 0]], axis=-1)


def plate(rule, rotated=False, vertex="triangle"):
    """The plate pulled along y by its top edge, or its image under :func:`rotate`."""
    common = dict(mesh=d.MeshOptions(size=MESH), materials={"concrete": CONCRETE},
                  elements=d.Elements(material="concrete"), steps=d.Steps(count=8),
                  fracture=d.Fracture(direction=rule, tip_radius=0.005, nucleation=False,
                                      vertex_stress=vertex),
                  solver=d.SolverOptions(method="monolithic", check=False))
    if not rotated:
        return d.Scene(
            grid=d.Grid(rows=3, cols=2, size=(W / 2, H / 3)),
            supports=(d.Support(edge="bottom", fix=("y",)),
                      d.Support(point=(0.0, 0.0), fix=("x",)),
                      d.Support(point=(0.0, H), fix=("x",))),
            loads=(d.Load(kind="displacement", edge="top", value={"y": PULL}),),
            cracks=(d.Crack(start=tuple(SEED[0]), end=tuple(SEED[1])),), **common)
    start, end = rotate(SEED[0]), rotate(SEED[1])
    return d.Scene(
        grid=d.Grid(rows=2, cols=3, size=(H / 3, W / 2)),
        supports=(d.Support(edge="right", fix=("x",)),
                  d.Support(point=tuple(rotate((0.0, 0.0))), fix=("y",)),
                  d.Support(point=tuple(rotate((0.0, H))), fix=("y",))),
        loads=(d.Load(kind="displacement", edge="left", value={"x": -PULL}),),
        cracks=(d.Crack(start=tuple(start), end=tuple(end)),), **common)


def distance_to_polyline(points, line):
    """(n,) the distance of each point to the polyline ``line`` (k, 2)."""
    a, e = line[:-1], np.diff(line, axis=0)
    w = points[:, None, :] - a[None]
    t = np.clip((w * e[None]).sum(axis=2) / (e * e).sum(axis=1)[None], 0.0, 1.0)
    return np.linalg.norm(w - t[..., None] * e[None], axis=2).min(axis=1)


@cache
def grown(rule, rotated=False, vertex="triangle"):
    """The one branch's path (rotated back), the increments and the load steps of a run."""
    res = d.solve(plate(rule, rotated, vertex))
    (crack,) = res.run.cracks.cracks
    (branch,) = crack.branches
    assert branch.stopped == "boundary"
    path = rotate_back(branch.path()) if rotated else branch.path()
    return path, res.run.cracks.history.increments, res.run.steps


@pytest.mark.parametrize("rule, vertex", [
    ("hoop", "triangle"),
    ("pole", "split"),
    ("pole", "nodal"),
    pytest.param("pole", "triangle",
                 marks=pytest.mark.xfail(raises=AssertionError, reason=POLE_SCATTER)),
])
def test_rotated_scene_gives_the_rotated_path(rule, vertex):
    path, incs, _ = grown(rule, vertex=vertex)
    back, turned_incs, _ = grown(rule, rotated=True, vertex=vertex)
    # the same crack, from the same seed: the paths start together
    assert np.abs(back[:2] - path[:2]).max() < 1e-12
    # the first increment kinks (mixed mode), and by the same angle: the kink is measured
    # from the heading, which the rotation turns with the crack
    assert abs(math.degrees(incs[0].kink)) > 10.0
    assert abs(math.degrees(incs[0].kink - turned_incs[0].kink)) < 1.0
    # the paths as curves: every vertex of each within one mesh size of the other
    assert abs(len(path) - len(back)) <= 1
    assert distance_to_polyline(back, path).max() < MESH
    assert distance_to_polyline(path, back).max() < MESH


def closed_pairs(steps):
    return sum(int((st.contact.state != OPEN).sum()) for st in steps if st.contact is not None)


def test_rotated_scene_keeps_the_crack_faces_open():
    """The crack opens under the pull in both runs: no crack face pair closes, here or
    rotated (the same runs as the hoop case above)."""
    assert closed_pairs(grown("hoop")[2]) == 0
    assert closed_pairs(grown("hoop", rotated=True)[2]) == 0
