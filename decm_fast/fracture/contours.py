"""Bonded inclusion contours: where a crack may detach an inclusion from its matrix.

An inclusion with a ``bond`` has a contour of its own strength (Leon's domain of the bond's
``f_t`` and ``f_c``). The plane of the contour is fixed, so the bond is judged by the traction
on it, not by a Mohr circle: the signed distance of the point ``(sigma_n, |tau|)`` from the
bond's parabola (:func:`~decm_fast.kernels.leon_tractions`), taken on the matrix side.

A crack runs along a contour as the chords of the contour polygon the mesher uses (the
scene's ``inclusion_size``), so that its faces are the contour's own segments: the path
is walked by arc length on that polygon (:class:`ContourPath`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import kernels as K
from ..mesh.element import ElementGeometry
from ..scene import Scene
from .leon import leon_a
from .tips import locate

# The bond's compressive strength when the scene gives none: ten times its tensile one, a
# usual ratio for cementitious interfaces (it sets only the parabola's opening).
BOND_F_C_RATIO = 10.0


@dataclass(frozen=True)
class ContourPath:
    """One bonded contour in global coordinates: a closed counter-clockwise polygon, the
    discrete element and inclusion it belongs to, the bond's Leon domain ``(f_t, a)``, and
    whether the inclusion's own material cracks."""

    points: np.ndarray  # (n, 2)
    element: int
    inclusion: int
    f_t: float
    a: float
    inside_cracks: bool

    @property
    def cumulative(self) -> np.ndarray:
        """(n + 1,) arc length at each vertex, the last the perimeter."""
        e = np.roll(self.points, -1, axis=0) - self.points
        return np.concatenate([[0.0], np.cumsum(np.hypot(e[:, 0], e[:, 1]))])

    @property
    def perimeter(self) -> float:
        return float(self.cumulative[-1])

    def distance(self, q: np.ndarray):
        """Distance of each point ``q`` (k, 2) from the contour, and the edge nearest it."""
        p = np.ascontiguousarray(self.points)
        return K.nearest_segment(np.ascontiguousarray(q, dtype=float).reshape(-1, 2), p,
                                 np.ascontiguousarray(np.roll(p, -1, axis=0)))

    def arc(self, q: np.ndarray) -> np.ndarray:
        """Arc-length parameter of points ``q`` (k, 2) on (or near) the contour."""
        _, k = self.distance(q)
        p0 = self.points[k]
        e = np.roll(self.points, -1, axis=0)[k] - p0
        L = np.hypot(e[:, 0], e[:, 1])
        t = np.clip(((q.reshape(-1, 2) - p0) * e).sum(axis=1) / (L * L), 0.0, 1.0)
        return self.cumulative[k] + t * L

    def at(self, s):
        """The points at arc lengths ``s`` (modulo the perimeter; (k, 2), or (2,) for a
        scalar) and the unit tangents of their edges (counter-clockwise)."""
        cum = self.cumulative
        x = np.asarray(s, dtype=float) % cum[-1]
        k = np.minimum(np.searchsorted(cum, x, side="right") - 1, len(self.points) - 1)
        p0, p1 = self.points[k], np.roll(self.points, -1, axis=0)[k]
        L = (cum[k + 1] - cum[k])[..., None]
        t = (p1 - p0) / L
        return p0 + (x - cum[k])[..., None] * t, t

    def walk(self, s0: float, sense: int, length: float, stops: np.ndarray,
             snap: float = 0.0) -> tuple:
        """The path from arc ``s0`` along ``sense`` (+1 counter-clockwise) for ``length``:
        the contour vertices passed and the end point, and whether it ended on one of the
        ``stops`` (arc parameters of other crack points on this contour) instead. An end
        within ``snap`` of a vertex is moved onto it (no sliver in the mesh)."""
        per = self.perimeter
        ahead = ((np.asarray(stops, dtype=float) - s0) * sense) % per
        ahead = ahead[ahead > 1e-9 * per]
        joined = len(ahead) and ahead.min() <= length + snap
        run = float(ahead.min()) if joined else length
        cum = self.cumulative[:-1]
        passed = ((cum - s0) * sense) % per
        if not joined:
            gap = np.abs(passed - run)
            if gap.min() <= snap:
                run = float(passed[np.argmin(gap)])
        order = np.argsort(passed)
        inner = order[(passed[order] > 1e-9 * per) & (passed[order] < run - 1e-9 * per)]
        points = [self.points[k] for k in inner]  # the few vertices of one increment
        points.append(self.at(s0 + sense * run)[0])
        return points, bool(joined)


def segment_crossings(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Where the segment p -> q meets the segments a -> b ((k, 2) each): the fractions
    ``t`` along p -> q, and which segments it meets beyond its start (``t`` in (0, 1],
    within round-off of their ends)."""
    d, e = q - p, b - a
    den = d[0] * e[:, 1] - d[1] * e[:, 0]
    w = a - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den
        u = (w[:, 0] * d[1] - w[:, 1] * d[0]) / den
    eps = 1e-9
    ok = (np.abs(den) > 0) & (t > 1e-6) & (t <= 1 + eps) & (u >= -eps) & (u <= 1 + eps)
    return np.minimum(t, 1.0), ok


def first_crossing(paths: list, p: np.ndarray, q: np.ndarray, snap: float = 0.0):
    """Where the segment p -> q first meets one of the contours ``paths``: ``(point,
    index)``, or None. A start on a contour (a tip leaving it) is not a crossing. A point
    within ``snap`` of a contour vertex that the segment sees is moved onto it: the mesh
    would otherwise need a sliver there."""
    if not paths:
        return None
    a = np.concatenate([c.points for c in paths])
    b = np.concatenate([np.roll(c.points, -1, axis=0) for c in paths])
    owner = np.repeat(np.arange(len(paths)), [len(c.points) for c in paths])
    t, ok = segment_crossings(p, q, a, b)
    if not ok.any():
        return None
    k = np.flatnonzero(ok)[np.argmin(t[ok])]
    x = p + t[k] * (q - p)
    for v in (a[k], b[k]):
        if 0 < np.hypot(*(v - x)) <= snap:
            seen = first_crossing([paths[owner[k]]], p, p + (v - p) * (1 - 1e-6))
            if seen is None:
                return v.copy(), int(owner[k])
    return x, int(owner[k])


def contour_paths(scene: Scene) -> list:
    """Every bonded contour of the scene, one per inclusion and discrete element it lies
    in, with its polygon exactly as the mesher takes it."""
    g = scene.grid
    xl, yl = g.x_lines(), g.y_lines()
    names = scene.material_names
    table = scene.material_table
    out = []
    bonded = [i for i, inc in enumerate(scene.inclusions) if inc.bond is not None]
    if not bonded:
        return out
    for r in range(g.rows):
        for c in range(g.cols):
            here = [i for i in bonded if scene.inclusions[i].elements == "all"
                    or (r, c) in scene.inclusions[i].elements]
            if not here:
                continue
            geo = ElementGeometry(scene, g.widths[c], g.heights[r],
                                  scene.element_material(r, c), here)
            origin = np.array([xl[c], yl[r + 1]])
            for i, poly in zip(here, geo.contours):
                inc = scene.inclusions[i]
                b = inc.bond
                f_c = b.f_c if b.f_c is not None else BOND_F_C_RATIO * b.f_t
                mat = table[names.index(inc.material)]
                out.append(ContourPath(poly + origin, r * g.cols + c, i, b.f_t,
                                       leon_a(b.f_t, f_c),
                                       bool(mat.crackable and scene.fracture is not None)))
    return out


@dataclass(frozen=True)
class BondSites:
    """Points of bonded contours where the bond is judged: the point, the contour's unit
    tangent there (counter-clockwise) and the matrix triangle just outside (-1: none), with
    the bond's Leon domain ``(f_t, a)`` of each."""

    point: np.ndarray  # (k, 2)
    tangent: np.ndarray  # (k, 2)
    triangle: np.ndarray  # (k,)
    f_t: np.ndarray
    a: np.ndarray

    def distance(self, stress: np.ndarray) -> np.ndarray:
        """(k,) the bond's signed distance at each site under the triangle stresses
        ``stress``: from the traction on the contour's plane; ``inf`` where no triangle."""
        d = np.full(len(self.triangle), math.inf)
        ok = self.triangle >= 0
        if ok.any():
            sg = stress[self.triangle[ok]]
            t = self.tangent[ok]
            nx, ny = t[:, 1], -t[:, 0]  # outward: the polygon is counter-clockwise
            tx, ty = sg[:, 0] * nx + sg[:, 2] * ny, sg[:, 2] * nx + sg[:, 1] * ny
            d[ok] = K.leon_tractions(np.ascontiguousarray(tx * nx + ty * ny),
                                     np.ascontiguousarray(tx * t[:, 0] + ty * t[:, 1]),
                                     np.ascontiguousarray(self.f_t[ok]),
                                     np.ascontiguousarray(self.a[ok]))
        return d


def bond_sites(path: ContourPath, s: np.ndarray, offset: float, points: np.ndarray,
               triangles: np.ndarray, candidates: np.ndarray) -> BondSites:
    """The sites at arc parameters ``s`` of ``path``, each judged from the triangle (of
    ``candidates``) holding the point ``offset`` outside the contour."""
    p, t = path.at(np.atleast_1d(s))
    n = np.column_stack([t[:, 1], -t[:, 0]])
    tri = locate(p + offset * n, points, triangles, candidates)
    k = len(p)
    return BondSites(p, t, tri, np.full(k, path.f_t), np.full(k, path.a))


def bond_tractions(path: ContourPath, s: np.ndarray, offset: float, points: np.ndarray,
                   triangles: np.ndarray, stress: np.ndarray,
                   candidates: np.ndarray) -> np.ndarray:
    """The signed distance of the bond at arc parameters ``s``: from the traction on the
    contour of the stress of the matrix triangle ``offset`` outside it (``inf`` where no
    triangle is found there)."""
    return bond_sites(path, s, offset, points, triangles, candidates).distance(stress)


__all__ = ["BOND_F_C_RATIO", "BondSites", "ContourPath", "bond_sites", "bond_tractions",
           "contour_paths", "first_crossing", "segment_crossings"]
