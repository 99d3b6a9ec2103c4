"""Meshing of the discrete elements, and the twin nodes that join them.

Each discrete element is meshed by itself with Triangle (quality Delaunay, inclusion contours
as segments, region attributes for the materials, switch ``Y`` so that no point is added on
a segment). The points of every element side are generated once per *global* side, from the
sizes both neighbours want there, and handed to both elements: twin nodes therefore have
identical coordinates by construction, and their global numbering follows from the grid
structure rather than from a coordinate search.

Elements that are equal up to translation (same size, inclusions, side points, materials)
get the same :class:`ElementMesh` object, so later stages can share their work.
"""

from __future__ import annotations

import hashlib
import logging
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import triangle as tr

from . import kernels as K
from .scene import VOID, Scene, _distance_to_segments, _inner_point

log = logging.getLogger(__name__)

SIDES = ("bottom", "right", "top", "left")


@dataclass(frozen=True, eq=False)
class ElementMesh:
    """Triangulation of one discrete element, in element coordinates (origin bottom-left).

    ``sides[name]`` lists the local nodes of a side ordered by increasing x (bottom, top) or
    increasing y (left, right), corners included. The first ``n_boundary`` nodes are the
    side nodes, in counter-clockwise order from the bottom-left corner. ``hard`` holds the
    local nodes of the interior points the scene pinned (point loads and supports).
    """

    points: np.ndarray
    triangles: np.ndarray
    material: np.ndarray
    sides: dict
    n_boundary: int
    hard: np.ndarray
    key: str
    base_material: int = 0  # the element's own material (its inclusions excepted)

    @property
    def n_nodes(self) -> int:
        return len(self.points)


@dataclass
class GridMesh:
    """All discrete-element meshes, with twin nodes merged into a global numbering."""

    elements: list  # ElementMesh per flat element index row * cols + col (shared objects)
    origins: np.ndarray  # (n_elements, 2) bottom-left corners
    local_to_global: list  # per element: (n_local,) global node ids
    points: np.ndarray  # (N, 2) global coordinates, twin nodes merged
    edge_nodes: dict  # domain edge -> global node ids ordered along the edge
    hard_nodes: dict  # (x, y) of a scene point -> global node id
    rows: int
    cols: int
    n_distinct: int = 0
    obtuse: int = 0
    copy_of: np.ndarray = None  # node -> the merged node it copies (relaxed twin nodes)

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    # The merged triangle arrays are built on first use: the substructured solvers never
    # need them, and at 64 x 64 elements they are the largest arrays of a run.
    @cached_property
    def tri_start(self) -> np.ndarray:
        """(n_elements + 1,) range of each element's triangles in the merged arrays."""
        counts = np.array([len(m.triangles) for m in self.elements])
        return np.concatenate([[0], np.cumsum(counts)])

    @property
    def n_triangles(self) -> int:
        return int(self.tri_start[-1])

    @cached_property
    def triangles(self) -> np.ndarray:
        """(M, 3) global node ids, elements one after the other."""
        return np.ascontiguousarray(np.concatenate(
            [ids[m.triangles] for ids, m in zip(self.local_to_global, self.elements)]))

    @cached_property
    def tri_element(self) -> np.ndarray:
        """(M,) flat element index of each triangle."""
        return np.repeat(np.arange(len(self.elements)), np.diff(self.tri_start))

    @cached_property
    def tri_material(self) -> np.ndarray:
        """(M,) index of each triangle's material into ``Scene.material_names``."""
        return np.concatenate([m.material for m in self.elements])

    @property
    def n_grid_nodes(self) -> int:
        """Grid corner nodes come first in the numbering: ids 0 .. (rows+1)(cols+1) - 1."""
        return (self.rows + 1) * (self.cols + 1)

    @property
    def is_grid_node(self) -> np.ndarray:
        """(N,) bool: the node is a grid corner (or a copy of one, where twins separate)."""
        merged = np.arange(self.n_nodes) if self.copy_of is None else self.copy_of
        return merged < self.n_grid_nodes

    def element_index(self, row: int, col: int) -> int:
        return row * self.cols + col


# ---------------------------------------------------------------------------------------------


def _sizing(contours, size, inc_size, grading):
    """Target edge length as a function of element-local points: refined along contours."""
    if not contours:
        return lambda q: np.full(len(q), size)
    a = np.ascontiguousarray(np.concatenate(contours))
    b = np.ascontiguousarray(np.concatenate([np.roll(c, -1, axis=0) for c in contours]))

    def h(q):
        d = K.distance_to_segments(np.ascontiguousarray(q, dtype=float), a, b)
        return np.minimum(size, inc_size + grading * d)

    return h


def _side_params(length, fixed, hfun_list, n_sample=64):
    """Points along a side of ``length``: the fixed ones plus a graded subdivision between.

    ``hfun_list`` holds functions of the side parameter s giving the wanted edge length; the
    side takes the smallest. The count in each interval is the integral of 1/h.
    """
    knots = np.unique(np.concatenate([[0.0, length], np.asarray(fixed, dtype=float)]))
    out = [np.array([0.0])]
    for a, b in zip(knots[:-1], knots[1:]):
        s = np.linspace(a, b, n_sample)
        h = np.min([f(s) for f in hfun_list], axis=0)
        # Round to 9 digits: the two neighbours of a side compute their sizes from their own
        # contours, and round-off must not make translated copies of an element differ.
        h = _round_sig(h, 9)
        inv = 1.0 / h
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(s))])
        n = max(1, int(round(cum[-1])))
        inner = np.interp(cum[-1] * np.arange(1, n) / n, cum, s)
        out.append(inner)
        out.append(np.array([b]))
    return np.concatenate(out)


def _round_sig(x, digits):
    e = np.floor(np.log10(np.abs(x)))
    f = 10.0 ** (digits - 1 - e)
    return np.round(x * f) / f


def _on_side(pts, w, h, tol):
    """Which side each local point lies on: 0 bottom, 1 right, 2 top, 3 left, -1 none."""
    side = np.full(len(pts), -1)
    side[np.abs(pts[:, 1]) <= tol] = 0
    side[np.abs(pts[:, 0] - w) <= tol] = 1
    side[np.abs(pts[:, 1] - h) <= tol] = 2
    side[np.abs(pts[:, 0]) <= tol] = 3
    return side


class _ElementGeometry:
    """What the mesher needs to know about one element before the side points exist."""

    def __init__(self, scene: Scene, w: float, h: float, material: str, inclusions):
        self.w, self.h = w, h
        self.tol = 1e-9 * max(self.w, self.h)
        names = scene.material_names
        self.material = names.index(material)
        self.contours = []  # (n, 2) local CCW polygons
        self.centers = []  # a point inside each contour
        self.contour_material = []  # global material index, or -1 for a hole
        for i in inclusions:
            inc = scene.inclusions[i]
            poly = inc.contour(scene.mesh.inclusion_size)
            # put vertices within round-off of a side exactly on it
            for axis, val in ((1, 0.0), (0, self.w), (1, self.h), (0, 0.0)):
                near = np.abs(poly[:, axis] - val) <= self.tol
                poly[near, axis] = val
            self.contours.append(poly)
            self.centers.append(_inner_point(inc, poly))
            self.contour_material.append(-1 if inc.material == VOID else names.index(inc.material))
        m = scene.mesh
        self.hfun = _sizing(self.contours, m.size, m.inclusion_size, m.grading)
        self.touch = self._touch_params()

    def _touch_params(self):
        """Contour vertices on each side, as the side parameter (x or y)."""
        out = {s: [] for s in SIDES}
        for poly in self.contours:
            side = _on_side(poly, self.w, self.h, self.tol)
            for k, name in enumerate(SIDES):
                sel = poly[side == k]
                out[name].extend(sel[:, 0] if k in (0, 2) else sel[:, 1])
        return out


def _mesh_element(geo: _ElementGeometry, params: dict, hard, mopt, cache: dict,
                  cache_key: tuple) -> ElementMesh:
    """Mesh one element from its side parameters (shared with the neighbours).

    ``cache_key`` names everything the mesh depends on (geometry, side points, pinned
    points), so elements equal up to translation get the same mesh object.
    """
    if cache_key in cache:
        return cache[cache_key]
    key = hashlib.sha1(repr(cache_key).encode()).hexdigest()
    w, h = geo.w, geo.h
    hard = np.asarray(hard, dtype=float).reshape(-1, 2)

    pb, pr, pt, pl = (params[s] for s in SIDES)
    boundary = np.concatenate([
        np.column_stack([pb[:-1], np.zeros(len(pb) - 1)]),
        np.column_stack([np.full(len(pr) - 1, w), pr[:-1]]),
        np.column_stack([pt[::-1][:-1], np.full(len(pt) - 1, h)]),
        np.column_stack([np.zeros(len(pl) - 1), pl[::-1][:-1]]),
    ])
    nb = len(boundary)
    nB, nR, nT = len(pb) - 1, len(pr) - 1, len(pt) - 1
    sides = {
        "bottom": np.arange(0, nB + 1),
        "right": np.arange(nB, nB + nR + 1),
        "top": np.arange(nB + nR, nB + nR + nT + 1)[::-1].copy(),
        "left": np.concatenate([[0], np.arange(nb - 1, nB + nR + nT - 1, -1)]),
    }
    vertices = [boundary]
    segments = [np.column_stack([np.arange(nb), (np.arange(nb) + 1) % nb])]
    n_vert = nb
    regions, holes = [], []
    for poly, mat, inner in zip(geo.contours, geo.contour_material, geo.centers):
        side = _on_side(poly, w, h, geo.tol)
        idx = np.empty(len(poly), dtype=np.int64)
        on = side >= 0
        if on.any():
            # contour vertices on a side are boundary vertices already (they were fixed points)
            d = np.abs(poly[on][:, None, :] - boundary[None, :, :]).max(axis=2)
            j = d.argmin(axis=1)
            if (d[np.arange(len(j)), j] > geo.tol).any():  # pragma: no cover - construction
                raise RuntimeError("a contour vertex on a side has no boundary twin")
            idx[on] = j
        n_new = int((~on).sum())
        idx[~on] = n_vert + np.arange(n_new)
        vertices.append(poly[~on])
        n_vert += n_new
        seg = np.column_stack([idx, np.roll(idx, -1)])
        # a contour edge along a side duplicates boundary segments: drop it
        s0, s1 = np.where(on, side, -1), np.roll(np.where(on, side, -1), -1)
        along = (s0 >= 0) & (s0 == s1)
        segments.append(seg[~along])
        if mat < 0:
            holes.append(inner)
        else:
            regions.append([inner[0], inner[1], mat + 1, 0.0])
    # Pinned points: one on an existing vertex reuses it, one on a contour edge splits that
    # edge; Triangle fails on duplicate vertices and on vertices lying on -Y segments.
    segs = np.concatenate(segments)
    verts = np.concatenate(vertices)
    hard_idx = np.empty(len(hard), dtype=np.int64)
    new = []
    for k, q in enumerate(hard):
        dv = np.abs(verts - q).max(axis=1)
        if dv.min() <= geo.tol:
            hard_idx[k] = int(dv.argmin())
            continue
        hard_idx[k] = n_vert + len(new)
        new.append(q)
        ds = _distance_to_segments(q[None, :], verts[segs[:, 0]], verts[segs[:, 1]], each=True)[0]
        if ds.min() <= geo.tol:
            a, b = segs[int(ds.argmin())]
            segs = np.concatenate([np.delete(segs, int(ds.argmin()), axis=0),
                                   [[a, hard_idx[k]], [hard_idx[k], b]]])
    if new:
        verts = np.concatenate([verts, np.asarray(new)])
    n_in = len(verts)
    pslg = {"vertices": verts, "segments": segs}
    if regions:
        pslg["regions"] = np.asarray(regions)
    if holes:
        pslg["holes"] = np.asarray(holes)
    q = f"q{mopt.min_angle:g}"
    area0 = math.sqrt(3) / 4 * mopt.size**2
    out = tr.triangulate(pslg, f"p{q}YAQa{area0:.17g}")
    for _ in range(12):
        P = out["vertices"]
        T = out["triangles"]
        c = P[T].mean(axis=1)
        target = math.sqrt(3) / 4 * geo.hfun(c) ** 2
        a = _tri_areas(P, T)
        if (a <= 1.4 * target).all():
            break
        again = {"vertices": P, "segments": out["segments"], "triangles": T,
                 "triangle_max_area": np.minimum(a, target)}
        if "triangle_attributes" in out:
            again["triangle_attributes"] = out["triangle_attributes"]
        out = tr.triangulate(again, f"rp{q}YAQa")
    P = np.ascontiguousarray(out["vertices"], dtype=float)
    if not np.array_equal(P[:n_in], pslg["vertices"]):  # pragma: no cover - Triangle contract
        raise RuntimeError("Triangle did not keep the input vertices in order")
    T = np.ascontiguousarray(out["triangles"], dtype=np.int64)
    attr = out["triangle_attributes"][:, 0].astype(np.int64) if "triangle_attributes" in out \
        else np.zeros(len(T), dtype=np.int64)
    material = np.where(attr > 0, attr - 1, geo.material).astype(np.int64)
    used = np.zeros(len(P), dtype=bool)
    used[T.ravel()] = True
    if not used[:n_in].all():  # pragma: no cover - defensive
        raise RuntimeError("an input vertex is not part of any triangle")
    if not used.all():
        # Triangle may leave unused points (in holes); drop them, keeping the input order.
        keep = np.flatnonzero(used)
        remap = np.full(len(P), -1)
        remap[keep] = np.arange(len(keep))
        P, T = P[keep], remap[T]
    if (_tri_areas(P, T) <= 0).any():  # pragma: no cover - defensive
        raise RuntimeError("an element mesh has inverted or degenerate triangles")
    mesh = ElementMesh(points=P, triangles=T, material=material, sides=sides, n_boundary=nb,
                       hard=hard_idx, key=key, base_material=geo.material)
    cache[cache_key] = mesh
    return mesh


def _tri_areas(P, T):
    p = P[T]
    return 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                  - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))


def _side_sizing(geo: _ElementGeometry, name: str):
    """The element's wanted edge length along one of its sides, as a function of s."""
    if name == "bottom":
        return lambda s: geo.hfun(np.column_stack([s, 0 * s]))
    if name == "top":
        return lambda s: geo.hfun(np.column_stack([s, 0 * s + geo.h]))
    if name == "left":
        return lambda s: geo.hfun(np.column_stack([0 * s, s]))
    return lambda s: geo.hfun(np.column_stack([0 * s + geo.w, s]))


def _scene_points(scene: Scene):
    """Global points that must be mesh nodes: point loads and point supports."""
    pts = [tuple(ld.at) for ld in scene.loads if ld.kind == "point"]
    pts += [tuple(s.point) for s in scene.supports if s.point is not None]
    return list(dict.fromkeys(pts))


def build_mesh(scene: Scene) -> GridMesh:
    """Mesh every discrete element of ``scene`` and number the nodes globally."""
    g = scene.grid
    R, C = g.rows, g.cols
    xl, yl = g.x_lines(), g.y_lines()
    W, H = g.extent
    tol = 1e-9 * max(W, H)
    # geometry shared by elements of the same size, material and inclusions
    applies = {(r, c): [] for r in range(R) for c in range(C)}
    for i, inc in enumerate(scene.inclusions):
        for rc in (applies if inc.elements == "all" else inc.elements):
            applies[rc].append(i)
    geo_cache: dict = {}
    gkey = [[None] * C for _ in range(R)]
    for r in range(R):
        for c in range(C):
            key = (g.widths[c], g.heights[r], scene.element_material(r, c), tuple(applies[r, c]))
            if key not in geo_cache:
                geo_cache[key] = _ElementGeometry(scene, key[0], key[1], key[2], key[3])
            gkey[r][c] = key
    geos = [[geo_cache[gkey[r][c]] for c in range(C)] for r in range(R)]
    hard = {}  # (r, c) -> element-local points pinned inside

    # fixed parameters on every global side: contour touch points and scene points
    hfix = {(k, c): [] for k in range(R + 1) for c in range(C)}  # horizontal line k, column c
    vfix = {(r, k): [] for r in range(R) for k in range(C + 1)}  # row r, vertical line k
    for r in range(R):
        for c in range(C):
            t = geos[r][c].touch
            hfix[(r + 1, c)] += t["bottom"]
            hfix[(r, c)] += t["top"]
            vfix[(r, c)] += t["left"]
            vfix[(r, c + 1)] += t["right"]
    located = {}
    for p in _scene_points(scene):
        x, y = p
        kv = np.flatnonzero(np.abs(xl - x) <= tol)
        kh = np.flatnonzero(np.abs(yl - y) <= tol)
        c = int(min(np.searchsorted(xl, x, side="right") - 1, C - 1))
        r = int(min(np.searchsorted(-yl, -y, side="right") - 1, R - 1))
        c, r = max(c, 0), max(r, 0)
        if len(kv) and len(kh):
            located[p] = ("corner", int(kh[0]), int(kv[0]))
        elif len(kh):
            hfix[(int(kh[0]), c)].append(x - xl[c])
            located[p] = ("h", int(kh[0]), c, x - xl[c])
        elif len(kv):
            vfix[(r, int(kv[0]))].append(y - yl[r + 1])
            located[p] = ("v", r, int(kv[0]), y - yl[r + 1])
        else:
            hard.setdefault((r, c), []).append((x - xl[c], y - yl[r + 1]))
            located[p] = ("in", r, c, len(hard[(r, c)]) - 1)

    # side points depend only on the side's length, its fixed points and the geometry of
    # its neighbours: compute each distinct side once
    side_cache: dict = {}

    def side(length, fixed, adjacent):
        key = (length, tuple(sorted(set(fixed))), adjacent)
        if key not in side_cache:
            funs = [_side_sizing(geo_cache[gk], name) for gk, name in adjacent]
            side_cache[key] = _side_params(length, fixed, funs)
        return side_cache[key]

    hpar, vpar = {}, {}
    for (k, c), fixed in hfix.items():
        adj = ((gkey[k - 1][c], "bottom"),) if k >= 1 else ()
        adj += ((gkey[k][c], "top"),) if k < R else ()
        hpar[(k, c)] = side(g.widths[c], fixed, adj)
    for (r, k), fixed in vfix.items():
        adj = ((gkey[r][k - 1], "right"),) if k >= 1 else ()
        adj += ((gkey[r][k], "left"),) if k < C else ()
        vpar[(r, k)] = side(g.heights[r], fixed, adj)

    cache: dict = {}
    elements = []
    for r in range(R):
        for c in range(C):
            params = {"bottom": hpar[(r + 1, c)], "top": hpar[(r, c)],
                      "left": vpar[(r, c)], "right": vpar[(r, c + 1)]}
            pinned = tuple(hard.get((r, c), ()))
            # the side points themselves (not how they were made) decide the mesh
            ck = (gkey[r][c], *(params[s].tobytes() for s in SIDES), pinned, scene.mesh)
            elements.append(_mesh_element(geos[r][c], params, pinned, scene.mesh, cache, ck))

    # --- global numbering: grid corners, then side interiors, then element interiors
    corner_id = np.arange((R + 1) * (C + 1)).reshape(R + 1, C + 1)
    pts = [np.column_stack([np.tile(xl, R + 1), np.repeat(yl, C + 1)])]
    nid = corner_id.size
    hid, vid = {}, {}
    for (k, c), p in hpar.items():
        inner = np.arange(nid, nid + len(p) - 2)
        nid += len(inner)
        hid[(k, c)] = np.concatenate([[corner_id[k, c]], inner, [corner_id[k, c + 1]]])
        pts.append(np.column_stack([xl[c] + p[1:-1], np.full(len(inner), yl[k])]))
    for (r, k), p in vpar.items():
        inner = np.arange(nid, nid + len(p) - 2)
        nid += len(inner)
        # ordered by increasing y: from the bottom corner (line r + 1) to the top (line r)
        vid[(r, k)] = np.concatenate([[corner_id[r + 1, k]], inner, [corner_id[r, k]]])
        pts.append(np.column_stack([np.full(len(inner), xl[k]), yl[r + 1] + p[1:-1]]))
    origins = np.array([[xl[c], yl[r + 1]] for r in range(R) for c in range(C)])
    l2g = []
    for r in range(R):
        for c in range(C):
            m = elements[r * C + c]
            ids = np.empty(m.n_nodes, dtype=np.int64)
            ids[m.sides["bottom"]] = hid[(r + 1, c)]
            ids[m.sides["top"]] = hid[(r, c)]
            ids[m.sides["left"]] = vid[(r, c)]
            ids[m.sides["right"]] = vid[(r, c + 1)]
            n_in = m.n_nodes - m.n_boundary
            ids[m.n_boundary:] = np.arange(nid, nid + n_in)
            nid += n_in
            pts.append(m.points[m.n_boundary:] + origins[r * C + c])
            l2g.append(ids)
    points = np.ascontiguousarray(np.concatenate(pts))

    def join(chains):
        return np.concatenate([chains[0]] + [ch[1:] for ch in chains[1:]])

    edge_nodes = {
        "bottom": join([hid[(R, c)] for c in range(C)]),
        "top": join([hid[(0, c)] for c in range(C)]),
        "left": join([vid[(r, 0)] for r in range(R - 1, -1, -1)]),
        "right": join([vid[(r, C)] for r in range(R - 1, -1, -1)]),
    }
    hard_nodes = {}
    for p, loc in located.items():
        if loc[0] == "corner":
            hard_nodes[p] = int(corner_id[loc[1], loc[2]])
        elif loc[0] == "h":
            k, c, s = loc[1:]
            hard_nodes[p] = int(hid[(k, c)][np.argmin(np.abs(hpar[(k, c)] - s))])
        elif loc[0] == "v":
            r, k, s = loc[1:]
            hard_nodes[p] = int(vid[(r, k)][np.argmin(np.abs(vpar[(r, k)] - s))])
        else:
            r, c, j = loc[1:]
            e = r * C + c
            hard_nodes[p] = int(l2g[e][elements[e].hard[j]])
    gm = GridMesh(elements=elements, origins=origins, local_to_global=l2g, points=points,
                  edge_nodes=edge_nodes, hard_nodes=hard_nodes, rows=R, cols=C,
                  n_distinct=len(cache))
    if scene.mesh.dual == "voronoi":
        gm.obtuse = sum(count_obtuse(m.points, m.triangles) for m in elements)
        if gm.obtuse:
            log.warning("Voronoi dual: %d of %d triangles are obtuse; their circumcentres lie "
                        "outside them and give negative tributary areas (use dual = "
                        "'barycentric' for body, thermal and mass loads)",
                        gm.obtuse, gm.n_triangles)
    log.info("mesh: %d elements (%d distinct meshes), %d nodes, %d triangles",
             R * C, gm.n_distinct, gm.n_nodes, gm.n_triangles)
    return gm


def count_obtuse(points: np.ndarray, triangles: np.ndarray) -> int:
    """Number of triangles with an angle above 90 degrees."""
    p = points[triangles]
    e = [p[:, (a + 1) % 3] - p[:, a] for a in range(3)]
    # the angle at vertex a is obtuse when the two edges leaving it have a negative dot product
    dots = [-(e[a] * e[(a + 2) % 3]).sum(1) for a in range(3)]
    return int((np.min(dots, axis=0) < 0).sum())


__all__ = ["SIDES", "ElementMesh", "GridMesh", "build_mesh", "count_obtuse"]
