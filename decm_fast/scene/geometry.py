"""Plane geometry of small polygons: inclusion contours, for the scene checks and the mesher."""

from __future__ import annotations

import numpy as np

from .. import kernels as K


def next_vertices(p: np.ndarray) -> np.ndarray:
    """Each vertex's successor around the polygon p (n, ...): ``np.roll(p, -1, axis=0)``
    without its overhead (a quarter of the checks of a scene of thousands of inclusions)."""
    return np.concatenate((p[1:], p[:1]))


def signed_area(p: np.ndarray) -> float:
    """Area of the polygon p (n, 2), positive when counter-clockwise."""
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, next_vertices(y)) - np.dot(next_vertices(x), y))


def orient(p, q, r) -> np.ndarray:
    """Twice the signed area of the triangles (p, q, r), arrays (..., 2): positive where r
    lies left of the line from p to q."""
    return ((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
            - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))


def shared_stretch(a0, a1, b0, b1) -> np.ndarray:
    """For pairs of collinear segments (a0[k], a1[k]) and (b0[k], b1[k]), arrays (m, 2): the
    length they share on their line, as a fraction of segment a (at most 0 where they
    meet at a point or not at all)."""
    e = a1 - a0
    L2 = (e * e).sum(axis=1)
    t0 = ((b0 - a0) * e).sum(axis=1) / L2
    t1 = ((b1 - a0) * e).sum(axis=1) / L2
    return np.minimum(1.0, np.maximum(t0, t1)) - np.maximum(0.0, np.minimum(t0, t1))


def segments_cross(a0, a1, b0, b1) -> np.ndarray:
    """Proper crossings between every segment of set a and every segment of set b."""
    A0, A1 = a0[:, None, :], a1[:, None, :]
    B0, B1 = b0[None, :, :], b1[None, :, :]
    d1, d2 = orient(A0, A1, B0), orient(A0, A1, B1)
    d3, d4 = orient(B0, B1, A0), orient(B0, B1, A1)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def self_intersects(p: np.ndarray, overlaps: bool = True) -> bool:
    """Whether two non-neighbouring edges of the polygon p cross, or (``overlaps``) two edges
    overlap along a line (collinear and sharing more than a point, which crashed Triangle).
    Edges are compared in blocks: memory stays at a few million pairs for any polygon."""
    n = len(p)
    a0, a1 = p, next_vertices(p)
    idx = np.arange(n)
    scale = float(np.ptp(p, axis=0).max()) if n else 1.0
    tol = 1e-12 * scale * scale
    block = max(1, 2_000_000 // max(n, 1))
    B0, B1 = a0[None, :, :], a1[None, :, :]
    for s in range(0, n, block):
        rows = idx[s:s + block]
        A0, A1 = a0[rows][:, None, :], a1[rows][:, None, :]
        d1, d2 = orient(A0, A1, B0), orient(A0, A1, B1)
        d3, d4 = orient(B0, B1, A0), orient(B0, B1, A1)
        step = np.abs(rows[:, None] - idx[None, :])
        near = (step <= 1) | (step == n - 1)  # neighbouring edges share a vertex
        if ((d1 * d2 < 0) & (d3 * d4 < 0) & ~near).any():
            return True
        line = (np.abs(d1) <= tol) & (np.abs(d2) <= tol) & (step != 0)
        if overlaps and line.any():
            i, j = np.nonzero(line)
            i = rows[i]
            # the stretch the two share on their line, longer than a point
            if (shared_stretch(a0[i], a1[i], a0[j], a1[j]) > 1e-9).any():
                return True
    return False


def contours_share_edge(pa: np.ndarray, pb: np.ndarray) -> bool:
    """Whether an edge of polygon pa and an edge of polygon pb lie on one line and share
    more than a point (:func:`self_intersects`' overlap, between two polygons). Edges are
    compared in blocks, as there."""
    a0, a1, b0, b1 = pa, next_vertices(pa), pb[None], next_vertices(pb)[None]
    scale = max(float(np.ptp(pa, axis=0).max()), float(np.ptp(pb, axis=0).max()))
    tol = 1e-12 * scale * scale
    block = max(1, 2_000_000 // len(pb))
    for s in range(0, len(pa), block):
        A0, A1 = a0[s:s + block, None], a1[s:s + block, None]
        i, j = np.nonzero((np.abs(orient(A0, A1, b0)) <= tol)
                          & (np.abs(orient(A0, A1, b1)) <= tol))
        i = i + s
        if len(i) and (shared_stretch(a0[i], a1[i], b0[0, j], b1[0, j]) > 1e-9).any():
            return True
    return False


def vertex_on_edge(p: np.ndarray, tol: float) -> tuple[int, int] | None:
    """The first vertex of the polygon p (n, 2) within ``tol`` of an edge it does not end,
    as ``(vertex, edge)`` (edge k runs from vertex k to the next), or None. Such a polygon
    touches itself without any two edges crossing or overlapping, so
    :func:`self_intersects` passes it; Triangle crashed the process meshing one (a
    segmentation fault). Vertices are compared in blocks, as there."""
    n = len(p)
    e = next_vertices(p) - p
    length2 = (e * e).sum(axis=1)
    length2[length2 == 0.0] = 1.0  # a repeated vertex (refused before): its edge is a point
    idx = np.arange(n)
    block = max(1, 1_000_000 // max(n, 1))
    for s in range(0, n, block):
        rows = idx[s:s + block]
        d = p[rows][:, None, :] - p[None, :, :]  # from each edge's start to each vertex
        t = np.clip((d * e[None]).sum(axis=2) / length2[None], 0.0, 1.0)
        r = d - t[..., None] * e[None]
        ends = (idx[None, :] == rows[:, None]) | (next_vertices(idx)[None, :] == rows[:, None])
        hit = ((r * r).sum(axis=2) <= tol * tol) & ~ends
        if hit.any():
            i, j = np.argwhere(hit)[0]
            return int(rows[i]), int(j)
    return None


def distance_to_contour(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from each point q (n, 2) to the contour of the polygon p."""
    return K.nearest_segment(np.ascontiguousarray(q, dtype=float),
                             np.ascontiguousarray(p, dtype=float),
                             np.ascontiguousarray(next_vertices(p), dtype=float))[0]


def points_in_polygon(q: np.ndarray, p: np.ndarray, strict=False) -> np.ndarray:
    """Even-odd test of the points q (n, 2) against polygon p; ``strict`` excludes the contour."""
    q = np.atleast_2d(q)
    x, y = p[None, :, 0], p[None, :, 1]
    xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    qx, qy = q[:, 0:1], q[:, 1:2]
    cond = (y > qy) != (yn > qy)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x + (qy - y) * (xn - x) / (yn - y)
    inside = (np.count_nonzero(cond & (qx < xc), axis=1) % 2).astype(bool)
    if strict:
        inside &= distance_to_contour(q, p) > 1e-12 * np.ptp(p, axis=0).max()
    return inside


def point_in_polygon(q: np.ndarray, p: np.ndarray, strict=False) -> bool:
    """:func:`points_in_polygon` for one point."""
    return bool(points_in_polygon(np.asarray(q, dtype=float)[None, :], p, strict)[0])


def polygons_overlap(pa: np.ndarray, pb: np.ndarray) -> bool:
    """Whether two polygons share area through crossing edges or vertices strictly inside."""
    if segments_cross(pa, next_vertices(pa), pb, next_vertices(pb)).any():
        return True
    return bool(points_in_polygon(pa, pb, strict=True).any()
                or points_in_polygon(pb, pa, strict=True).any())


def interior_point(poly: np.ndarray) -> np.ndarray:
    """A point strictly inside a simple polygon: the centroid of its largest triangle."""
    import triangle as tr

    n = len(poly)
    seg = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
    t = tr.triangulate({"vertices": poly, "segments": seg}, "pQ")
    p = t["vertices"][t["triangles"]]
    area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    return p[np.argmax(area)].mean(axis=0)

