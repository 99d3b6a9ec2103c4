"""One discrete element, meshed by itself with Triangle.

Quality Delaunay triangles, inclusion contours as segments, region attributes for the
materials, and switch ``Y`` so that no point is added on a segment: the points on the
element's sides are exactly the ones handed in (shared with the neighbours, see
:mod:`.grid`), which is what keeps twin nodes matched.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import triangle as tr

from .. import kernels as K
from ..errors import MeshError
from ..scene import VOID, Scene
from ..scene.geometry import next_vertices

SIDES = ("bottom", "right", "top", "left")
CRACK_MARKER = 3  # Triangle segment marker of crack segments (1: the sides, 2: contours)


@dataclass(frozen=True, eq=False)
class ElementMesh:
    """Triangulation of one discrete element, in element coordinates (origin bottom-left).

    ``sides[name]`` lists the local nodes of a side ordered by increasing x (bottom, top) or
    increasing y (left, right), corners included. The first ``n_boundary`` nodes are the
    side nodes, in counter-clockwise order from the bottom-left corner. ``hard`` holds the
    local nodes of the interior points the scene pinned (point loads and supports). ``key``
    is a digest of everything the mesh depends on: elements equal up to translation share
    one mesh object, and with it one stiffness.
    """

    points: np.ndarray
    triangles: np.ndarray
    material: np.ndarray
    sides: dict
    n_boundary: int
    hard: np.ndarray
    key: str
    base_material: int = 0  # the element's own material (its inclusions excepted)
    # (k, 2) local node pairs of the edges along crack lines (before the faces are split)
    crack_edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))

    def __getstate__(self):
        # the derived arrays (cached properties) are computed again on first use, not sent
        # to the meshing processes' callers or kept in a checkpoint
        derived = {k for k, v in type(self).__dict__.items() if isinstance(v, cached_property)}
        return {k: v for k, v in self.__dict__.items() if k not in derived}

    def __setstate__(self, state):
        self.__dict__.update(state)

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @cached_property
    def operators(self) -> tuple:
        """The triangles' signed areas (M,) and strain-displacement operators ``B``
        (M, 3, 6), in element coordinates: computed once per mesh object, which every
        element equal up to translation shares. In the calling thread: the elements'
        stiffnesses and loads are built in a thread pool."""
        return K.triangle_operators_serial(self.points, self.triangles)


class Sizing:
    """Target edge length at element-local points: ``size``, refined along the contours to
    ``inc_size`` and growing away from them by ``grading`` (a plain object, not a closure,
    so that the geometries made in other processes come back)."""

    def __init__(self, contours, size, inc_size, grading):
        self.size, self.inc_size, self.grading = size, inc_size, grading
        self.a = np.ascontiguousarray(np.concatenate(contours)) if contours else None
        self.b = np.ascontiguousarray(np.concatenate([next_vertices(c) for c in contours])) \
            if contours else None
        if contours:
            self.lo, self.hi = self.a.min(axis=0), self.a.max(axis=0)

    def __call__(self, q):
        q = np.ascontiguousarray(q, dtype=float)
        out = np.full(len(q), self.size)
        if self.a is None:
            return out
        # a point whose distance to the contours' bounding box already gives more than
        # ``size`` gets ``size``: the size grows with the distance, so the true distance
        # would give it too, the same value (the margin is far above the round-off of either
        # distance; most of an element lies that far out)
        gap = np.maximum(np.maximum(self.lo - q, q - self.hi), 0.0)
        near = np.flatnonzero(
            self.inc_size + self.grading * np.sqrt(gap[:, 0] ** 2 + gap[:, 1] ** 2)
            <= self.size * (1.0 + 1e-9))
        d, _ = K.nearest_segment(np.ascontiguousarray(q[near]), self.a, self.b)
        out[near] = np.minimum(self.size, self.inc_size + self.grading * d)
        return out


def sizing(contours, size, inc_size, grading) -> Sizing:
    """Target edge length as a function of element-local points: refined along contours."""
    return Sizing(contours, size, inc_size, grading)


def on_side(pts, w, h, tol):
    """Which side each local point lies on: 0 bottom, 1 right, 2 top, 3 left, -1 none."""
    side = np.full(len(pts), -1)
    side[np.abs(pts[:, 1]) <= tol] = 0
    side[np.abs(pts[:, 0] - w) <= tol] = 1
    side[np.abs(pts[:, 1] - h) <= tol] = 2
    side[np.abs(pts[:, 0]) <= tol] = 3
    return side


def along_a_side(pieces: np.ndarray, w: float, h: float, tol: float) -> np.ndarray:
    """Which segments (k, 2, 2) lie along a side of the element [0, w] x [0, h], both ends
    on the same side line (a corner lies on two: :func:`on_side` gives it one)."""
    x, y = pieces[..., 0], pieces[..., 1]
    return ((np.abs(y) <= tol).all(axis=1) | (np.abs(y - h) <= tol).all(axis=1)
            | (np.abs(x) <= tol).all(axis=1) | (np.abs(x - w) <= tol).all(axis=1))


def triangle_areas(P, T):
    """Signed areas of the triangles T of the points P (positive counter-clockwise)."""
    return K.triangle_areas(np.ascontiguousarray(P, dtype=float),
                            np.ascontiguousarray(T, dtype=np.int64))


def count_obtuse(points: np.ndarray, triangles: np.ndarray) -> int:
    """Number of triangles with an angle above 90 degrees."""
    p = points[triangles]
    e = [p[:, (a + 1) % 3] - p[:, a] for a in range(3)]
    # the angle at vertex a is obtuse when the two edges leaving it have a negative dot product
    dots = [-(e[a] * e[(a + 2) % 3]).sum(1) for a in range(3)]
    return int((np.min(dots, axis=0) < 0).sum())


class ElementGeometry:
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
            self.centers.append(inc.inner_point(poly))
            self.contour_material.append(-1 if inc.material == VOID else names.index(inc.material))
        m = scene.mesh
        self.hfun = sizing(self.contours, m.size, m.inclusion_size, m.grading)
        self.touch = self._touch_params()

    def _touch_params(self):
        """Contour vertices on each side, as the side parameter (x or y)."""
        out = {s: [] for s in SIDES}
        for poly in self.contours:
            side = on_side(poly, self.w, self.h, self.tol)
            for k, name in enumerate(SIDES):
                sel = poly[side == k]
                out[name].extend(sel[:, 0] if k in (0, 2) else sel[:, 1])
        return out

    def side_sizing(self, name: str, hfun=None):
        """The wanted edge length along one of the element's sides, as a function of s
        (by the element's sizing, or ``hfun``)."""
        hfun = self.hfun if hfun is None else hfun
        # (s, 0), (s, h), (0, s) or (w, s): the side's line held, s along it
        along, line = {"bottom": (0, 0.0), "top": (0, self.h), "left": (1, 0.0)}.get(
            name, (1, self.w))

        def on_line(s):
            q = np.empty((len(s), 2))
            q[:, along] = s
            q[:, 1 - along] = line
            return hfun(q)

        return on_line


def _boundary(geo: ElementGeometry, params: dict):
    """The side points, counter-clockwise from the bottom-left corner, and each side's nodes."""
    w, h = geo.w, geo.h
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
    return boundary, sides


def _contours(geo: ElementGeometry, boundary: np.ndarray):
    """The planar straight-line graph: vertices, segments, region and hole points."""
    nb = len(boundary)
    vertices = [boundary]
    segments = [np.column_stack([np.arange(nb), (np.arange(nb) + 1) % nb])]
    n_vert = nb
    regions, holes = [], []
    for poly, mat, inner in zip(geo.contours, geo.contour_material, geo.centers):
        side = on_side(poly, geo.w, geo.h, geo.tol)
        idx = np.empty(len(poly), dtype=np.int64)
        on = side >= 0
        if on.any():
            # contour vertices on a side are boundary vertices already (they were fixed points)
            d = np.abs(poly[on][:, None, :] - boundary[None, :, :]).max(axis=2)
            j = d.argmin(axis=1)
            if (d[np.arange(len(j)), j] > geo.tol).any():  # pragma: no cover - construction
                raise RuntimeError("a contour vertex on a side has no boundary twin")
            idx[on] = j
        # a vertex that an earlier contour has too (inclusions touching at a point or along
        # an edge) is that vertex: Triangle drops duplicates, or crashes on them
        known = np.concatenate(vertices)
        for k in np.flatnonzero(~on) if len(known) > nb else ():  # the contour's own vertices
            dv = np.abs(known[nb:] - poly[k]).max(axis=1) if len(known) > nb else np.zeros(0)
            if len(dv) and dv.min() <= geo.tol:
                idx[k] = nb + int(dv.argmin())
                on[k] = True  # not a new vertex
        n_new = int((~on).sum())
        idx[~on] = n_vert + np.arange(n_new)
        vertices.append(poly[~on])
        n_vert += n_new
        seg = np.column_stack([idx, next_vertices(idx)])
        # a contour edge along a side duplicates boundary segments: drop it
        s0 = np.where(on, side, -1)
        s1 = next_vertices(s0)
        along = (s0 >= 0) & (s0 == s1)
        segments.append(seg[~along])
        if mat < 0:
            holes.append(inner)
        else:
            regions.append([inner[0], inner[1], mat + 1, 0.0])
    verts = np.concatenate(vertices)
    contour = np.concatenate(segments[1:]) if len(segments) > 1 else np.zeros((0, 2), int)
    if len(geo.contours) > 1 and len(contour):
        # touching contours: a vertex of one on an edge of another splits that edge, and an
        # edge the two share is one segment
        contour = _split_at_ends(verts, contour, geo.tol)
        contour = contour[contour[:, 0] != contour[:, 1]]
        _, first = np.unique(np.sort(contour, axis=1), axis=0, return_index=True)
        contour = contour[np.sort(first)]
    return verts, np.concatenate([segments[0], contour]), regions, holes


def _crack_segments(verts, segs, marks, pieces, tol):
    """Add the crack pieces as constrained segments (marked CRACK_MARKER). Their ends are
    pinned like the scene's points: one on an existing vertex (a side point where the crack
    crosses, a contour vertex) reuses it, one on a contour edge (a crack from a hole's
    surface) splits that edge."""
    verts, segs, marks, idx = _pin(verts, segs, marks, pieces.reshape(-1, 2), tol)
    seg = _split_at_ends(verts, idx.reshape(-1, 2), tol)
    seg = seg[seg[:, 0] != seg[:, 1]]
    return (verts, np.concatenate([segs, seg]),
            np.concatenate([marks, np.full(len(seg), CRACK_MARKER)]))


def _split_at_ends(verts: np.ndarray, seg: np.ndarray, tol: float) -> np.ndarray:
    """The segments ``seg`` split where an end of another lies inside them (a crack that
    stopped on another one; a contour touching another): Triangle must not get a vertex on
    a segment."""
    ends = np.unique(seg)
    a, b = verts[seg[:, 0]], verts[seg[:, 1]]
    e = b - a
    L2 = (e * e).sum(axis=1)
    w = verts[ends][None, :, :] - a[:, None, :]  # (segments, ends, 2)
    t = (w * e[:, None, :]).sum(axis=2) / L2[:, None]
    off = np.abs(w[..., 0] * e[:, None, 1] - w[..., 1] * e[:, None, 0]) / np.sqrt(L2)[:, None]
    inside = (off <= tol) & (t > 0) & (t < 1) & (ends[None, :] != seg[:, :1]) & \
        (ends[None, :] != seg[:, 1:])
    if not inside.any():
        return seg
    out = []
    for k in range(len(seg)):  # the few crack pieces of one element
        on = np.flatnonzero(inside[k])
        chain = [seg[k, 0]] + list(ends[on[np.argsort(t[k, on])]]) + [seg[k, 1]]
        out.extend(zip(chain[:-1], chain[1:]))
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def _pin(verts, segs, marks, hard, tol):
    """Add the pinned interior points. One on an existing vertex (or on a point pinned
    before it) reuses it, one on a contour edge splits that edge: Triangle fails on duplicate
    vertices and on vertices lying on -Y segments. Returns the vertices, segments, their
    markers and each pinned point's vertex."""
    hard_idx = np.empty(len(hard), dtype=np.int64)
    for k, q in enumerate(hard):  # a few points per element at most
        dv = np.abs(verts - q).max(axis=1)
        if dv.min() <= tol:
            hard_idx[k] = int(dv.argmin())
            continue
        hard_idx[k] = len(verts)
        ds, seg = K.nearest_segment(np.ascontiguousarray(q[None, :]),
                                    np.ascontiguousarray(verts[segs[:, 0]]),
                                    np.ascontiguousarray(verts[segs[:, 1]]))
        verts = np.concatenate([verts, q[None, :]])
        if ds[0] <= tol:
            a, b = segs[seg[0]]
            segs = np.concatenate([np.delete(segs, seg[0], axis=0),
                                   [[a, hard_idx[k]], [hard_idx[k], b]]])
            marks = np.concatenate([np.delete(marks, seg[0]), [marks[seg[0]]] * 2])
    return verts, segs, marks, hard_idx


def _edges_on(points: np.ndarray, edges: np.ndarray, pieces: np.ndarray,
              tol: float) -> np.ndarray:
    """The ``edges`` (node pairs of ``points``) whose midpoints lie on the crack ``pieces``:
    a side's or a contour's own segments where a crack runs along them."""
    mid = np.ascontiguousarray(0.5 * (points[edges[:, 0]] + points[edges[:, 1]]))
    d, _ = K.nearest_segment(mid, np.ascontiguousarray(pieces[:, 0]),
                             np.ascontiguousarray(pieces[:, 1]))
    return edges[d <= tol]


def _on_contours(geo: ElementGeometry, pieces: np.ndarray) -> np.ndarray:
    """Which crack pieces run along an inclusion contour (both ends and the midpoint on
    it): a crack detaching the inclusion, whose faces are the contour's own segments."""
    if not geo.contours or not len(pieces):
        return np.zeros(len(pieces), dtype=bool)
    a = np.ascontiguousarray(np.concatenate(geo.contours))
    b = np.ascontiguousarray(np.concatenate([next_vertices(c) for c in geo.contours]))
    q = np.concatenate([pieces[:, 0], pieces[:, 1], 0.5 * (pieces[:, 0] + pieces[:, 1])])
    d, _ = K.nearest_segment(np.ascontiguousarray(q), a, b)
    return (d.reshape(3, -1) <= geo.tol).all(axis=0)


def _triangulate(hfun, pslg: dict, mopt, n_bound: int, strict: bool = False):
    """Quality triangulation, then refinement until every triangle meets the sizing.

    ``strict`` (the elements a crack crosses or a tip zone reaches) constrains only the
    triangles too large, and lets a triangle on a side be as large as its side edge makes
    it (switch ``Y`` keeps the side points). Otherwise every triangle is held to its own
    area at each pass as well, which Triangle answers by splitting many of them: meshes
    12-35% finer than the sizing asks (the shipped scenes and their pinned figures use
    these), and near a crack tip, where the sizing falls off fast beside coarse sides, a
    mesh that grows by half at every pass (100,000 nodes in a 50 mm element).
    """
    q = f"q{mopt.min_angle:g}"
    area0 = math.sqrt(3) / 4 * mopt.size**2
    out = tr.triangulate(pslg, f"p{q}YAQa{area0:.17g}")
    floor_factor = 0.25 * math.tan(math.radians(mopt.min_angle))
    for _ in range(12):
        P = out["vertices"]
        T = out["triangles"]
        # the centroids, as P[T].mean(axis=1) sums and divides them, without its (n, 3, 2) copy
        c = (P[T[:, 0]] + P[T[:, 1]] + P[T[:, 2]]) / 3.0
        target = math.sqrt(3) / 4 * hfun(c) ** 2
        if strict:
            target = np.maximum(target, floor_factor * _side_edge2(P, T, n_bound))
        a = triangle_areas(P, T)
        bad = a > 1.4 * target
        if not bad.any():
            break
        # a negative area is no constraint
        limit = np.where(bad, target, -1.0) if strict else np.minimum(a, target)
        again = {"vertices": P, "segments": out["segments"], "triangles": T,
                 "segment_markers": out["segment_markers"], "triangle_max_area": limit}
        if "triangle_attributes" in out:
            again["triangle_attributes"] = out["triangle_attributes"]
        out = tr.triangulate(again, f"rp{q}YAQa")
        if strict and len(out["vertices"]) == len(P):  # what is left Triangle cannot split
            break  # (a side or a segment is in the way): it stays a little above its size
    _within_sizing(out, hfun, pslg)
    return out


RUNAWAY = 20  # a mesh this many times the triangles its sizing asks for has run away
RUNAWAY_MIN = 5000  # ... once it has at least this many


def _within_sizing(out: dict, hfun, pslg: dict) -> None:
    """Raise :class:`~decm_fast.errors.MeshError` where Triangle made far more triangles
    than the sizing asks for (the sum of each triangle's area over its target area): a
    feature of the input far below the sizing, which the quality bound resolves with
    ever smaller triangles (with switch ``Y`` it cannot split the segments instead)."""
    P, T = out["vertices"], out["triangles"]
    if len(T) < RUNAWAY_MIN:
        return
    c = (P[T[:, 0]] + P[T[:, 1]] + P[T[:, 2]]) / 3.0
    asked = float((triangle_areas(P, T) / (math.sqrt(3) / 4 * hfun(c) ** 2)).sum())
    if len(T) <= RUNAWAY * max(asked, 1.0):
        return
    V = np.asarray(pslg["vertices"], dtype=float)
    S = np.asarray(pslg["segments"], dtype=np.int64)
    # the smallest distance of an input vertex to a segment not ending at it
    a, b = V[S[:, 0]], V[S[:, 1]]
    ab = b - a
    w = V[:, None, :] - a[None]
    t = np.clip((w * ab[None]).sum(axis=2) / np.maximum((ab * ab).sum(axis=1), 1e-300),
                0.0, 1.0)
    dist = np.hypot(*np.moveaxis(w - t[..., None] * ab[None], 2, 0))
    dist[np.arange(len(V))[:, None] == S[None, :, 0]] = np.inf
    dist[np.arange(len(V))[:, None] == S[None, :, 1]] = np.inf
    i, k = np.unravel_index(int(np.argmin(dist)), dist.shape)
    raise MeshError(
        f"an element mesh ran away: {len(T)} triangles where its sizing asks for about "
        f"{asked:.0f}; its smallest feature is the point {V[i].round(6).tolist()} "
        f"{dist[i, k]:.3g} m from the segment {a[k].round(6).tolist()} - "
        f"{b[k].round(6).tolist()} (local coordinates)")


def _side_edge2(P, T, n_bound):
    """Squared length of the longest edge of each triangle that joins two side points."""
    on_side = T < n_bound
    out = np.zeros(len(T))
    for k in range(3):
        j = (k + 1) % 3
        L2 = ((P[T[:, j]] - P[T[:, k]]) ** 2).sum(axis=1)
        out = np.maximum(out, np.where(on_side[:, k] & on_side[:, j], L2, 0.0))
    return out


def mesh_element(geo: ElementGeometry, params: dict, hard, mopt, key: str,
                 crack=None) -> ElementMesh:
    """Mesh one element from its side parameters (shared with the neighbours), pinned
    interior points and the pieces of crack lines in it (an
    :class:`~.cracks.ElementCrack`, or None); ``key`` names everything the mesh depends on."""
    hard = np.asarray(hard, dtype=float).reshape(-1, 2)
    boundary, sides = _boundary(geo, params)
    verts, segs, regions, holes = _contours(geo, boundary)
    n_bound = len(boundary)
    marks = np.where(np.arange(len(segs)) < n_bound, 1, 2)
    hfun = geo.hfun
    along = on_contour = np.zeros((0, 2, 2))
    if crack is not None:
        # a piece along a side is that side's own segments (a crack between two elements
        # debonds their twin nodes there); only the others enter the element as segments
        side_piece = along_a_side(crack.pieces, geo.w, geo.h, geo.tol)
        along = crack.pieces[side_piece]
        # a piece along a contour is the contour's own segments too (its ends are pinned on
        # them, splitting them where they fall between the contour's vertices)
        rest = crack.pieces[~side_piece]
        contour_piece = _on_contours(geo, rest)
        on_contour = rest[contour_piece]
        verts, segs, marks = _crack_segments(verts, segs, marks, rest[~contour_piece],
                                             geo.tol)
        if len(on_contour):
            verts, segs, marks, _ = _pin(verts, segs, marks, on_contour.reshape(-1, 2),
                                         geo.tol)
        hfun = crack.sizing(geo.hfun)
    verts, segs, marks, hard_idx = _pin(verts, segs, marks, hard, geo.tol)
    n_in = len(verts)
    pslg = {"vertices": verts, "segments": segs,
            "segment_markers": marks.astype(np.int32).reshape(-1, 1)}
    if regions:
        pslg["regions"] = np.asarray(regions)
    if holes:
        pslg["holes"] = np.asarray(holes)
    out = _triangulate(hfun, pslg, mopt, n_bound, strict=crack is not None)
    P = np.ascontiguousarray(out["vertices"], dtype=float)
    if not np.array_equal(P[:n_in], verts):  # pragma: no cover - Triangle contract
        raise RuntimeError("Triangle did not keep the input vertices in order")
    T = np.ascontiguousarray(out["triangles"], dtype=np.int64)
    attr = out["triangle_attributes"][:, 0].astype(np.int64) if "triangle_attributes" in out \
        else np.zeros(len(T), dtype=np.int64)
    material = np.where(attr > 0, attr - 1, geo.material).astype(np.int64)
    used = np.zeros(len(P), dtype=bool)
    used[T.ravel()] = True
    if not used[:n_in].all():  # pragma: no cover - defensive
        raise RuntimeError("an input vertex is not part of any triangle: "
                           f"{verts[~used[:n_in]].tolist()}")
    on_crack = out["segments"][out["segment_markers"].ravel() == CRACK_MARKER]
    if len(along):
        nb = len(boundary)
        side_edges = np.column_stack([np.arange(nb), (np.arange(nb) + 1) % nb])
        on_crack = np.concatenate([on_crack, _edges_on(boundary, side_edges, along, geo.tol)])
    if len(on_contour):
        contour_edges = out["segments"][out["segment_markers"].ravel() == 2]
        on_crack = np.concatenate([on_crack, _edges_on(P, contour_edges, on_contour,
                                                       geo.tol)])
    if not used.all():
        # Triangle may leave unused points (in holes); drop them, keeping the input order.
        keep = np.flatnonzero(used)
        remap = np.full(len(P), -1)
        remap[keep] = np.arange(len(keep))
        P, T, on_crack = P[keep], remap[T], remap[on_crack]
    if (triangle_areas(P, T) <= 0).any():  # pragma: no cover - defensive
        raise RuntimeError("an element mesh has inverted or degenerate triangles")
    return ElementMesh(points=P, triangles=T, material=material, sides=sides,
                       n_boundary=len(boundary), hard=hard_idx, key=key,
                       base_material=geo.material,
                       crack_edges=np.ascontiguousarray(on_crack, dtype=np.int64).reshape(-1, 2))


def content_key(parts: tuple) -> str:
    """A digest of everything a mesh depends on."""
    return hashlib.sha1(repr(parts).encode()).hexdigest()
