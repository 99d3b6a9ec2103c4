"""Cracks in the mesh: crack lines as constrained segments, and the crack faces split apart.

The mesher takes the crack lines of a :class:`CrackLayout` (global polylines) as constrained
segments of the elements they cross, and refines every tip neighbourhood (Section 2.2: the
tip polygon samples the stress at radius r, so the mesh there is finer than r). The points
where a crack crosses an element side become fixed side points, shared by both neighbours,
so twin nodes stay matched.

After numbering, :func:`split_crack_nodes` gives every node on a crack line one copy per
crack face: the triangles around a node are grouped by the edges they share, a crack edge
separating two groups; each group gets its own copy. A crack tip (one crack edge, its
triangles joined all around) is not split, nor is a node where a crack ends on a bonded
side without crossing it. This works on the merged mesh, so a crack that crosses from one
discrete element to the next splits the side node there into the two faces, each copy
still shared by both elements.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .. import kernels as K
from .element import content_key

GRADING = 0.25  # growth of the edge length away from a crack tip or line


@dataclass(frozen=True, eq=False)
class CrackLayout:
    """Where the cracks are, for the mesher: ``lines`` (global polylines (K, 2)), the
    ``tips`` (t, 2) whose neighbourhood within ``tip_zone`` is meshed at ``tip_size``,
    and the edge length ``line_size`` along the crack faces."""

    lines: tuple
    tips: np.ndarray
    tip_size: float
    tip_zone: float
    line_size: float

    @property
    def segments(self) -> np.ndarray:
        """(k, 2, 2) every straight piece of every line."""
        if not self.lines:
            return np.zeros((0, 2, 2))
        return np.concatenate([np.stack([ln[:-1], ln[1:]], axis=1) for ln in self.lines])

    def key(self) -> tuple:
        return (self.segments.round(12).tobytes(), np.asarray(self.tips).round(12).tobytes(),
                self.tip_size, self.tip_zone, self.line_size)


@dataclass(frozen=True, eq=False)
class ElementCrack:
    """The crack pieces inside one element (local coordinates, (k, 2, 2)) and its sizing."""

    pieces: np.ndarray
    tips: np.ndarray  # local coordinates of the tips near the element
    tip_size: float
    tip_zone: float
    line_size: float

    def key(self) -> tuple:
        return (self.pieces.round(12).tobytes(), self.tips.round(12).tobytes(), self.tip_size,
                self.tip_zone, self.line_size)

    def sizing(self, base):
        """The element's sizing ``base`` refined along the pieces and around the tips."""
        a = np.ascontiguousarray(self.pieces[:, 0])
        b = np.ascontiguousarray(self.pieces[:, 1])
        tips = self.tips

        def h(q):
            q = np.ascontiguousarray(q, dtype=float)
            out = base(q)
            if len(a):
                out = np.minimum(out, self.line_size + GRADING * K.nearest_segment(q, a, b)[0])
            if len(tips):
                d = np.sqrt(((q[:, None, :] - tips[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
                out = np.minimum(out, self.tip_size
                                 + GRADING * np.maximum(d - self.tip_zone, 0.0))
            return out

        return h

    def side_sizing(self, base):
        """The sizing the element's sides take: refined only within the tip zones and at
        the crossings of the crack lines. Grading beyond would change the side points, and
        with them the neighbour's mesh, at every increment of a tip anywhere near."""
        inner = self.sizing(base)
        a = np.ascontiguousarray(self.pieces[:, 0])
        b = np.ascontiguousarray(self.pieces[:, 1])
        tips = self.tips

        def h(q):
            q = np.ascontiguousarray(q, dtype=float)
            near = np.zeros(len(q), dtype=bool)
            if len(a):
                near |= K.nearest_segment(q, a, b)[0] <= 2 * self.line_size
            if len(tips):
                d = np.sqrt(((q[:, None, :] - tips[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
                near |= d <= self.tip_zone
            return np.where(near, inner(q), base(q))

        return h


JUNCTION_OFFSET = 1e-6  # of the extent: far above the histories' match (1e-9), below any h

def clip_segments(segments: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The parts of ``segments`` (k, 2, 2) inside the rectangle [lo, hi] (Liang-Barsky),
    as (m, 2, 2); pieces shorter than 1e-12 of the rectangle are dropped."""
    p, d = segments[:, 0], segments[:, 1] - segments[:, 0]
    t0, t1 = np.zeros(len(p)), np.ones(len(p))
    keep = np.ones(len(p), dtype=bool)
    for axis in (0, 1):
        for bound, sign in ((lo[axis], -1.0), (hi[axis], 1.0)):
            # the segment is inside where sign * (p + t d - bound) <= 0
            num = sign * (bound - p[:, axis])
            den = sign * d[:, axis]
            parallel = np.abs(den) <= 1e-300
            keep &= ~(parallel & (num < 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(parallel, 0.0, num / np.where(parallel, 1.0, den))
            t0 = np.where(~parallel & (den < 0), np.maximum(t0, t), t0)
            t1 = np.where(~parallel & (den > 0), np.minimum(t1, t), t1)
    ext = float(np.max(hi - lo))
    keep &= (t1 - t0) * np.linalg.norm(d, axis=1) > 1e-12 * ext
    out = np.stack([p + t0[:, None] * d, p + t1[:, None] * d], axis=1)[keep]
    # snap to the sides within round-off, so that crossing points match the side points
    tol = 1e-9 * ext
    for axis in (0, 1):
        for bound in (lo[axis], hi[axis]):
            near = np.abs(out[..., axis] - bound) <= tol
            out[..., axis][near] = bound
    return out


def element_cracks(layout: CrackLayout, origins: np.ndarray, sizes: np.ndarray) -> dict:
    """The :class:`ElementCrack` of every element a crack line crosses or a tip's
    neighbourhood reaches (the tip polygon samples whichever element it falls in, so that
    element is refined too): flat index -> it."""
    segs = layout.segments
    tips = np.asarray(layout.tips, dtype=float).reshape(-1, 2)
    out = {}
    if not len(segs) and not len(tips):
        return out
    smin, smax = segs.min(axis=1), segs.max(axis=1)
    reach = layout.tip_zone
    lo_all, hi_all = origins, origins + sizes
    # the elements a segment's box or a tip's zone meets, all at once; then those few one by
    # one (their pieces and tips)
    seg_hit = ((smax[None] >= lo_all[:, None] - 1e-12)
               & (smin[None] <= hi_all[:, None] + 1e-12)).all(axis=2)
    gap = tips[None] - np.clip(tips[None], lo_all[:, None], hi_all[:, None])
    tip_hit = np.hypot(gap[..., 0], gap[..., 1]) <= reach
    for e in np.flatnonzero(seg_hit.any(axis=1) | tip_hit.any(axis=1)):
        e = int(e)
        lo, hi = origins[e], origins[e] + sizes[e]
        near = seg_hit[e]
        pieces = clip_segments(segs[near], lo, hi) if near.any() else np.zeros((0, 2, 2))
        tip_near = tips[tip_hit[e]]
        if not len(pieces) and not len(tip_near):
            continue
        out[e] = ElementCrack(pieces - lo, tip_near - lo, layout.tip_size, layout.tip_zone,
                              layout.line_size)
    return out


def side_crossings(crack: ElementCrack, w: float, h: float) -> dict:
    """Where the pieces meet the element's sides: side name -> parameters (x or y)."""
    p = crack.pieces.reshape(-1, 2)
    tol = 1e-9 * max(w, h)
    out = {"bottom": [], "right": [], "top": [], "left": []}
    for name, axis, val in (("bottom", 1, 0.0), ("top", 1, h), ("left", 0, 0.0),
                            ("right", 0, w)):
        on = np.abs(p[:, axis] - val) <= tol
        out[name] = list(p[on, 1 - axis])
    return out


@dataclass(frozen=True)
class CrackFaces:
    """Node copies facing each other across the cracks: per pair, copy ``a`` and copy ``b``
    (``b`` on the side the unit normal ``normal`` points to), the tributary ``length`` of
    crack face and the position."""

    a: np.ndarray
    b: np.ndarray
    normal: np.ndarray  # (n, 2)
    length: np.ndarray
    points: np.ndarray

    def __len__(self):
        return len(self.a)

    def opening(self, u: np.ndarray) -> np.ndarray:
        """Normal opening (b from a along the normal, positive open) of every pair."""
        du = u.reshape(-1, 2)[self.b] - u.reshape(-1, 2)[self.a]
        return (du * self.normal).sum(axis=1)

    def sliding(self, u: np.ndarray) -> np.ndarray:
        """Tangential relative displacement (b from a) of every pair, along the tangent
        ``(n_y, -n_x)`` (tangent and normal right-handed, as x and y)."""
        du = u.reshape(-1, 2)[self.b] - u.reshape(-1, 2)[self.a]
        return du[:, 0] * self.normal[:, 1] - du[:, 1] * self.normal[:, 0]


def split_crack_nodes(gm, crack_edges: np.ndarray, junctions: bool = True):
    """Split the nodes of the crack edges (global node pairs) into one copy per crack face.

    Returns the mesh with the copies (new node ids after the existing ones, each element's
    local mesh extended by its copies) and the :class:`CrackFaces` pairs: where three or
    more faces meet, one pair per face through the node (``junctions``; else one pair per
    copy, with the node's mean normal).
    """
    crack_edges = np.asarray(crack_edges, dtype=np.int64).reshape(-1, 2)
    n_nodes = gm.n_nodes
    if not len(crack_edges):
        return gm, _no_faces()
    # only the elements holding crack edges and their neighbours can hold crack nodes: the
    # triangles of those, not the whole mesh's
    near = _near_cracked(gm)
    T = np.concatenate([gm.local_to_global[e][gm.elements[e].triangles] for e in near])
    T_element = np.repeat(near, [len(gm.elements[e].triangles) for e in near])
    crack_nodes = np.unique(crack_edges)
    is_crack = np.zeros(n_nodes, dtype=bool)
    is_crack[crack_nodes] = True
    ekey = np.sort(crack_edges, axis=1)
    crack_key = np.unique(ekey[:, 0] * n_nodes + ekey[:, 1])
    # incidences (triangle, corner) of crack nodes
    tri, corner = np.nonzero(is_crack[T])
    node = T[tri, corner]
    inc = np.arange(len(tri))
    # each incidence sits on two edges of its triangle: (node, next) and (node, previous)
    recs = []
    for shift in (1, 2):
        other = T[tri, (corner + shift) % 3]
        lo, hi = np.minimum(node, other), np.maximum(node, other)
        recs.append((lo * n_nodes + hi, node, inc))
    key = np.concatenate([r[0] for r in recs])
    rn = np.concatenate([r[1] for r in recs])
    ri = np.concatenate([r[2] for r in recs])
    open_edge = ~np.isin(key, crack_key)
    key, rn, ri = key[open_edge], rn[open_edge], ri[open_edge]
    order = np.lexsort((rn, key))
    key, rn, ri = key[order], rn[order], ri[order]
    # two triangles share a non-crack edge: the incidences of its nodes there are one face
    same = (key[1:] == key[:-1]) & (rn[1:] == rn[:-1])
    i, j = ri[:-1][same], ri[1:][same]
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(len(inc), len(inc)))
    _, label = connected_components(graph, directed=False)
    # one copy per (node, face); the face of the node's first incidence keeps its id
    faces, face_first, inverse = np.unique(node * len(inc) + label, return_index=True,
                                           return_inverse=True)
    face_node = node[face_first]
    node_first = np.full(n_nodes, len(inc), dtype=np.int64)
    np.minimum.at(node_first, node, inc)
    extra = np.flatnonzero(face_first != node_first[face_node])
    extra = extra[np.lexsort((face_first[extra], face_node[extra]))]
    face_id = face_node.copy()
    face_id[extra] = n_nodes + np.arange(len(extra))
    T_new = T.copy()
    T_new[tri, corner] = face_id[inverse.ravel()]
    if not len(extra):
        return gm, _no_faces()
    copy_of_new = np.concatenate([np.arange(n_nodes), face_node[extra]])
    points = np.ascontiguousarray(gm.points[copy_of_new])
    base_copy = np.arange(n_nodes) if gm.copy_of is None else gm.copy_of
    copy_of = base_copy[copy_of_new]
    changed = np.unique(T_element[tri])
    rows = {int(e): T_new[T_element == e] for e in changed}
    elements, l2g = _local_copies(gm, rows, changed, points)
    edge_nodes = {k: _with_copies(v, copy_of_new, n_nodes) for k, v in gm.edge_nodes.items()}
    out = replace(gm, elements=elements, local_to_global=l2g, points=points,
                  edge_nodes=edge_nodes, copy_of=copy_of)
    faces = _faces(out, T_new, crack_edges, face_node[extra], face_id[extra], n_nodes)
    if not junctions:
        return out, faces
    return out, _with_junctions(faces, points, T, T_new, crack_edges, face_node[extra])


def _near_cracked(gm) -> np.ndarray:
    """The elements with crack edges and their eight neighbours in the grid."""
    cracked = np.array([e for e, m in enumerate(gm.elements) if len(m.crack_edges)])
    r, c = np.divmod(cracked, gm.cols)
    dr, dc = np.meshgrid([-1, 0, 1], [-1, 0, 1])
    rr, cc = r[:, None] + dr.ravel(), c[:, None] + dc.ravel()
    ok = (rr >= 0) & (rr < gm.rows) & (cc >= 0) & (cc < gm.cols)
    return np.unique(rr[ok] * gm.cols + cc[ok])


def _no_faces() -> CrackFaces:
    z = np.zeros(0, dtype=np.int64)
    return CrackFaces(z, z, np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)))


def _with_copies(nodes: np.ndarray, copy_of_new: np.ndarray, n_nodes: int) -> np.ndarray:
    """``nodes`` with every copy made of them, each right after its node."""
    rank = np.full(n_nodes, -1, dtype=np.int64)
    rank[nodes] = np.arange(len(nodes))
    found = np.flatnonzero(rank[copy_of_new] >= 0)
    return found[np.lexsort((found, rank[copy_of_new[found]]))]


def _local_copies(gm, rows: dict, changed, points):
    """Each changed element's local mesh with its copies (``rows[e]``: its triangles in
    global ids after the split): a local node whose triangles now point to several global
    copies keeps the first for itself and gets a new local node for each other one."""
    elements = list(gm.elements)
    l2g = list(gm.local_to_global)
    for e in map(int, changed):
        m = gm.elements[e]
        ids = gm.local_to_global[e]
        Tg = rows[e]
        lt = m.triangles.ravel()
        g = Tg.ravel()
        _, first, inv = np.unique(lt * len(points) + g, return_index=True,
                                      return_inverse=True)
        loc, glob = lt[first], g[first]
        # the node's own id when its triangles still use it, else the first copy
        own = glob == ids[loc]
        rank = np.lexsort((glob, ~own, loc))
        keep_first = np.zeros(len(loc), dtype=bool)
        keep_first[rank[np.r_[True, loc[rank][1:] != loc[rank][:-1]]]] = True
        new_ids = ids.copy()
        new_ids[loc[keep_first]] = glob[keep_first]
        extra = np.flatnonzero(~keep_first)
        local_of = np.where(keep_first, loc, 0)
        local_of[extra] = m.n_nodes + np.arange(len(extra))
        tri_local = local_of[inv.ravel()].reshape(-1, 3)
        pts = np.concatenate([m.points, m.points[loc[extra]]])
        sides = {name: _insert_copies(s, loc[extra], local_of[extra])
                 for name, s in m.sides.items()}
        key = content_key((m.key, tri_local.tobytes()))
        elements[e] = replace(m, points=pts, triangles=np.ascontiguousarray(tri_local),
                              sides=sides, key=key)
        l2g[e] = np.concatenate([new_ids, glob[extra]])
    return elements, l2g


def _insert_copies(side: np.ndarray, original: np.ndarray, copy: np.ndarray) -> np.ndarray:
    """A side's local nodes with the copies of its nodes, each right after its original."""
    pos = np.full(int(max(side.max(initial=0), original.max(initial=0))) + 1, -1)
    pos[side] = np.arange(len(side))
    rank = pos[original]
    on = rank >= 0
    if not on.any():
        return side
    merged = np.concatenate([side, copy[on]])
    order = np.concatenate([np.arange(len(side)), rank[on] + 0.5])
    return merged[np.argsort(order, kind="stable")]


def _faces(gm, T_new, crack_edges, originals, copies, n_nodes) -> CrackFaces:
    """The pairs of copies across the crack faces, with normal and tributary length."""
    P = gm.points
    a, b = crack_edges[:, 0], crack_edges[:, 1]
    d = P[b] - P[a]
    L = np.linalg.norm(d, axis=1)
    # the crack's direction at a node: the principal axis of the summed t t^T of its edges,
    # which does not depend on the edges' signs (adding signed tangents, each turned one
    # way, cancels where a path turns through that way's boundary)
    t = d / L[:, None]
    txx, txy, tyy = t[:, 0] * t[:, 0], t[:, 0] * t[:, 1], t[:, 1] * t[:, 1]
    acc = np.zeros((n_nodes, 3))
    length = np.zeros(n_nodes)
    for nodes in (a, b):
        np.add.at(acc, nodes, np.column_stack([txx, txy, tyy]))
        np.add.at(length, nodes, 0.5 * L)
    m = acc[originals]
    theta = 0.5 * np.arctan2(2 * m[:, 1], m[:, 0] - m[:, 2])
    n = np.column_stack([-np.sin(theta), np.cos(theta)])
    # the side of the crack a copy's triangles lie on: their centroids along the normal
    row = np.full(len(P), -1)
    row[copies] = np.arange(len(copies))
    T = T_new[(row[T_new] >= 0).any(axis=1)]  # the copies' triangles, in their order
    cen = P[T].mean(axis=1)
    side = np.zeros(len(copies))
    for k in range(3):
        r = row[T[:, k]]
        mine = r >= 0
        np.add.at(side, r[mine], ((cen[mine] - P[copies[r[mine]]]) * n[r[mine]]).sum(axis=1))
    flip = side < 0  # the copy lies on the -n side: it is copy a
    pa = np.where(flip, copies, originals)
    pb = np.where(flip, originals, copies)
    return CrackFaces(pa.astype(np.int64), pb.astype(np.int64), n, length[originals],
                      P[originals].copy())


def _with_junctions(faces: CrackFaces, P, T, T_new, crack_edges, originals) -> CrackFaces:
    """The pairs where three or more crack faces meet (a T junction, a branching point, a
    crack joined to another): one pair per crack edge through the node, between the copies
    of its two triangles, with that edge's normal and half its length, instead of one pair
    per copy with the node's mean normal (which left the faces of the third edge apart).

    Each such pair sits :data:`JUNCTION_OFFSET` of the mesh's extent along its own edge from
    the node: a position of its own, by which its history is carried (at the node, the two
    halves of a crack a branch leaves would have one position and one normal)."""
    junction = np.bincount(originals, minlength=len(P)) >= 2
    if not junction[originals].any():
        return faces
    n_all = len(P)
    edges = crack_edges[junction[crack_edges[:, 0]] | junction[crack_edges[:, 1]]]
    # every triangle edge by its key (lo, hi nodes before the split), with its triangle
    lo = np.minimum(T, np.roll(T, -1, axis=1)).ravel()
    hi = np.maximum(T, np.roll(T, -1, axis=1)).ravel()
    key = lo * n_all + hi
    order = np.argsort(key, kind="stable")
    ek = np.minimum(edges[:, 0], edges[:, 1]) * n_all + np.maximum(edges[:, 0], edges[:, 1])
    at = np.searchsorted(key[order], ek)
    two = (at + 1 < len(key)) & (key[order][np.minimum(at + 1, len(key) - 1)] == ek)
    edges, at = edges[two], at[two]
    t1, t2 = order[at] // 3, order[at + 1] // 3  # the triangles on the edge's two sides
    d = P[edges[:, 1]] - P[edges[:, 0]]
    L = np.linalg.norm(d, axis=1)
    n = np.column_stack([-d[:, 1], d[:, 0]]) / L[:, None]
    # one sense for parallel edges (the two of a straight crack through the node), as the
    # node normals of the other pairs have: n_y >= 0
    n[(n[:, 1] < -1e-12) | ((np.abs(n[:, 1]) <= 1e-12) & (n[:, 0] < 0))] *= -1
    a, b, normal, length, points = [], [], [], [], []
    offset = JUNCTION_OFFSET * float(np.ptp(P, axis=0).max())
    for end in (0, 1):
        x = edges[:, end]
        on = junction[x]
        c1 = T_new[t1[on], np.argmax(T[t1[on]] == x[on, None], axis=1)]
        c2 = T_new[t2[on], np.argmax(T[t2[on]] == x[on, None], axis=1)]
        below = ((P[T_new[t1[on]]].mean(axis=1) - P[x[on]]) * n[on]).sum(axis=1) < 0
        a.append(np.where(below, c1, c2))
        b.append(np.where(below, c2, c1))
        normal.append(n[on])
        length.append(0.5 * L[on])
        along = (1.0 - 2.0 * end) * d[on] / L[on, None]  # from the node along its edge
        points.append(P[x[on]] + offset * along)
    keep = ~junction[originals]  # the faces' pairs: one per copy, in the copies' order
    a, b = np.concatenate([faces.a[keep], *a]), np.concatenate([faces.b[keep], *b])
    split = a != b
    return CrackFaces(a[split], b[split], np.concatenate([faces.normal[keep], *normal])[split],
                      np.concatenate([faces.length[keep], *length])[split],
                      np.concatenate([faces.points[keep], *points])[split])


def free_surface_edges(triangles: np.ndarray) -> np.ndarray:
    """(k, 2) the edges that belong to one triangle only: the domain's boundary, holes, crack
    faces and relaxed sides."""
    e = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]],
                                triangles[:, [2, 0]]]), axis=1)
    n = int(triangles.max()) + 1
    uniq, count = np.unique(e[:, 0] * n + e[:, 1], return_counts=True)
    single = uniq[count == 1]
    return np.column_stack([single // n, single % n])


def triangle_pieces(triangles: np.ndarray, n_nodes: int) -> tuple[int, np.ndarray]:
    """The pieces of a triangulation (triangles joined by a node): their count, and the
    piece of each node."""
    T = triangles
    i, j = np.concatenate([T[:, 0], T[:, 1]]), np.concatenate([T[:, 1], T[:, 2]])
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n_nodes, n_nodes))
    return connected_components(graph, directed=False)


def floating_anchors(gm, shared: np.ndarray, anchored: np.ndarray,
                     cache: dict | None = None) -> np.ndarray:
    """Nodes to add to a substructured solver's coarse space where cracks cut an element
    into pieces: (N,) bool.

    A piece of an element that the cracks have cut off from the rest of it still hangs on
    its neighbours through twin nodes, but its own stiffness then has rigid modes that the
    element's cross points do not hold. Each piece of a cracked element (its connected
    triangles) that holds fewer than two ``anchored`` nodes (coarse nodes, or nodes a
    support holds) gets the two of its ``shared`` nodes (twin nodes) farthest apart.
    Elements without crack edges are left as they are.

    ``cache`` (element mesh key -> its pieces) keeps the pieces of the element meshes met
    before: a remesh changes one or two of the cracked elements."""
    out = np.zeros(gm.n_nodes, dtype=bool)
    cache = {} if cache is None else cache
    for e, m in enumerate(gm.elements):  # the cracked elements, a few
        if not len(m.crack_edges):
            continue
        if m.key not in cache:
            cache[m.key] = triangle_pieces(m.triangles, m.n_nodes)
        count, label = cache[m.key]
        g = gm.local_to_global[e]
        for piece in range(count):
            nodes = g[label == piece]
            if np.unique(nodes[anchored[nodes]]).size >= 2:
                continue
            cand = nodes[shared[nodes]]
            if len(cand) < 2:
                continue  # held by one twin node at most: a hinge the solver will refuse
            p = gm.points[cand]
            d2 = ((p[:, None, :] - p[None, :, :]) ** 2).sum(axis=2)
            a, b = np.unravel_index(int(np.argmax(d2)), d2.shape)
            out[cand[[a, b]]] = True
    return out
