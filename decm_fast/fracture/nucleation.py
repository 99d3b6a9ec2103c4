"""Where a new crack starts (Fig. 32, step 3: the scan), and the crack started there.

The scan judges every triangle of every crackable material by its Mohr circle
(:func:`~.leon.scan`) and every bonded contour segment by its bond, away from the cracks
there are; the most critical candidate is the nucleus (:class:`Nucleus`), and a crack of
one increment starts there (:meth:`Nucleation.start`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import kernels as K
from ..mesh import GridMesh
from ..mesh.cracks import free_surface_edges
from .contours import BondSites, bond_sites
from .cracks import CrackSet, crack_ends, seed_crack
from .leon import scan
from .setup import FractureSetup
from .tips import TIE


@dataclass(frozen=True)
class Nucleus:
    """Where a crack would start: its d (Pa), the point, the crack line's direction (rad),
    and, for one on a bonded contour, that contour (-1: in a material) and the arc
    parameter of the point on it."""

    d: float
    point: np.ndarray
    direction: float
    contour: int = -1
    arc: float = 0.0


@dataclass(frozen=True)
class ContourSites:
    """One contour's bond sites for one mesh of its element (``key``, the element mesh's):
    the sites, their triangles as the element's own numbers (-1: none), and their arc
    parameters."""

    key: object
    sites: BondSites
    local: np.ndarray
    arc: np.ndarray


@dataclass(frozen=True)
class BondSiteSet:
    """Every bonded contour segment's midpoint as a bond site, with its contour and arc
    parameter."""

    sites: BondSites
    owner: np.ndarray
    arc: np.ndarray


class Nucleation:
    """The nucleation scan and the cracks it starts, with the scene's fracture data. It
    keeps the bond sites of each contour for the mesh of its element (they depend on the
    mesh only)."""

    def __init__(self, setup: FractureSetup):
        self.setup = setup
        self._site_cache: dict = {}  # contour -> its ContourSites
        self._sites_mesh: GridMesh | None = None  # the mesh of the last bond sites
        self._sites: BondSiteSet | None = None

    def find(self, mesh: GridMesh, cracks: CrackSet, stress: np.ndarray,
             off: np.ndarray) -> Nucleus | None:
        """Where a crack would start away from ``cracks`` under the triangle stresses
        ``stress``, or None; the triangles ``off`` (of pieces come off) carry nothing.

        Among the triangles within ``TIE`` of the smallest d (relative to that circle's
        radius), the one nearest their common centroid is taken, so that a uniform field
        nucleates in the middle of the critical region, not at whichever triangle comes
        first."""
        s = self.setup
        if not s.nucleation:
            return None
        on_bond = self._on_bonds(mesh, cracks, stress)
        d = scan(stress, mesh.tri_material, s.f_t, s.a)
        d[off] = np.inf  # the pieces come off carry nothing
        failing = np.flatnonzero(d < 0)  # the few triangles past the strength, if any
        if not len(failing):
            return on_bond
        cen = mesh.points[mesh.triangles[failing]].mean(axis=1)
        away = self.away(cracks, cen)
        failing, cen = failing[away], cen[away]
        if not len(failing):
            return on_bond
        df = d[failing]
        if on_bond is not None and on_bond.d < df.min():
            return on_bond
        k0 = int(np.argmin(df))
        sg = stress[failing[k0]]
        R = math.hypot(0.5 * (sg[0] - sg[1]), sg[2])
        near_set = np.flatnonzero(df <= df[k0] + TIE * max(R, 1e-300))
        mid = cen[near_set].mean(axis=0)
        j = int(near_set[np.argmin(((cen[near_set] - mid) ** 2).sum(axis=1))])
        k, point = int(failing[j]), cen[j]
        _, theta1, alpha = K.leon_planes(np.ascontiguousarray(stress[k:k + 1]),
                                         s.f_t[mesh.tri_material[k:k + 1]],
                                         s.a[mesh.tri_material[k:k + 1]])
        # the crack plane normal to the (tangency) plane normal: theta1 + alpha, + 90 deg
        return Nucleus(float(df[k0]), point, float(theta1[0] + alpha[0] + math.pi / 2))

    def away(self, cracks: CrackSet, q: np.ndarray) -> np.ndarray:
        """Which points ``q`` lie clear of ``cracks``: farther than the nucleation
        clearance from every end of a crack (its tips, growing or stopped, and its mouths:
        where the field is singular and the tip polygons judge it), and farther than half a
        tip radius from the lines themselves (a straight stretch, such as a long initial
        crack along a platen, disturbs only the field next to it).

        A kink between two increments is a point of the line: were it kept clear like an
        end, the kinks of a few cracks grown through a small specimen (one every increment)
        would together cover all of it, and the material between the cracks could then
        carry any stress without cracking again.

        With cohesive faces the lines are kept clear like the ends: the faces carry the
        stress across them but relieve none of the stress along them, which beside a
        process zone is the stress across it plus the T-stress (Westergaard's field), so
        the band along a cohesive crack would otherwise start parallel cracks a few
        millimetres from it (Winkler's L-panel did, 4 mm above its main crack, and that
        one curled round on itself)."""
        near = _to_lines(cracks, q)
        if near is None:
            return np.ones(len(q), dtype=bool)
        ends = np.array([p for c in cracks.cracks for p in crack_ends(c)])
        corner = np.sqrt(((q[:, None, :] - ends[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
        r = self.setup.radius
        line = (self.setup.clearance if self.setup.cohesive else 0.5) * r
        return (near > line) & (corner > self.setup.clearance * r)

    def _on_bonds(self, mesh: GridMesh, cracks: CrackSet, stress: np.ndarray):
        """Where a bonded contour fails first, away from the cracks, or None: the midpoint
        of the contour segment whose traction (from the matrix triangle just outside it)
        lies farthest outside the bond's domain. The crack then lies along that segment."""
        if not self.setup.contours:
            return None
        every = self._bond_sites(mesh, cracks.tip_size)
        sites = every.sites
        db = sites.distance(stress)
        failing = np.flatnonzero(db < 0)  # the few sites past the bond's strength, if any
        failing = failing[self.away(cracks, sites.point[failing])]
        if not len(failing):
            return None
        k = int(failing[np.argmin(db[failing])])
        t = sites.tangent[k]
        return Nucleus(float(db[k]), sites.point[k].copy(), math.atan2(t[1], t[0]),
                       int(every.owner[k]), float(every.arc[k]))

    def _bond_sites(self, mesh: GridMesh, tip_size: float) -> BondSiteSet:
        """Every bond site of ``mesh`` (:class:`BondSiteSet`). The sites' triangles depend on
        the mesh only: each contour's are found again only when its element was meshed
        again (they are kept as the element's own triangle numbers)."""
        if self._sites is not None and self._sites_mesh is mesh:
            return self._sites  # the checks and the onset's bisection share one mesh
        start = mesh.tri_start
        contours = self.setup.contours
        kept = []
        for ci, path in enumerate(contours):  # the bonded contours, one array op each
            m = mesh.elements[path.element]
            own = self._site_cache.get(ci)
            if own is None or own.key != m.key:
                cum = path.cumulative
                mid = 0.5 * (cum[:-1] + cum[1:])
                tris = np.arange(start[path.element], start[path.element + 1])
                site = bond_sites(path, mid, 0.5 * tip_size, mesh.points, mesh.triangles, tris)
                local = np.where(site.triangle >= 0, site.triangle - start[path.element], -1)
                own = self._site_cache[ci] = ContourSites(m.key, site, local, mid)
            kept.append(own)
        sites = BondSites(np.concatenate([k.sites.point for k in kept]),
                          np.concatenate([k.sites.tangent for k in kept]),
                          np.concatenate([np.where(k.local >= 0, k.local + start[c.element], -1)
                                          for k, c in zip(kept, contours)]),
                          np.concatenate([k.sites.f_t for k in kept]),
                          np.concatenate([k.sites.a for k in kept]))
        owner = np.concatenate([np.full(len(k.arc), ci) for ci, k in enumerate(kept)])
        self._sites_mesh = mesh
        self._sites = BondSiteSet(sites, owner, np.concatenate([k.arc for k in kept]))
        return self._sites

    def start(self, mesh: GridMesh, cracks: CrackSet, nucleus: Nucleus, step: int) -> None:
        """Start a crack of one increment centred on the nucleus's point, both ends growing;
        or, when the point lies within one increment of a free surface of ``mesh`` (the
        domain's boundary, a hole), one growing inwards from the nearest point of that
        surface (a centred seed could reach across a curved surface). One on a bonded
        contour lies along it. The crack joins ``cracks``, born in load step ``step``."""
        s = self.setup
        point, direction = nucleus.point, nucleus.direction
        h = 0.5 * s.increment
        t = np.array([math.cos(direction), math.sin(direction)])
        tol = s.tol
        if nucleus.contour >= 0:
            # along the contour segment it lies on, at most to the segment's ends, each end
            # a tip running along the contour
            path = s.contours[nucleus.contour]
            cum = path.cumulative
            k = min(int(np.searchsorted(cum, nucleus.arc, side="right")) - 1, len(cum) - 2)
            half = min(h, nucleus.arc - cum[k], cum[k + 1] - nucleus.arc)
            crack = seed_crack(path.at(nucleus.arc - half)[0], path.at(nucleus.arc + half)[0],
                               "nucleation", step, s.extent, tol)
            for br in crack.branches:
                br.contour = nucleus.contour
                br.sense = 1 if np.allclose(br.tip, crack.seed[1]) else -1
            cracks.cracks.append(crack)
            return
        a, b = point - h * t, point + h * t
        edges = free_surface_edges(mesh.triangles)
        if len(edges):
            # a crack's own faces are no surface to start from: the nucleus lies farther
            # than half a tip radius from every crack line (:meth:`away`), so the centred
            # seed (at most r long) never reaches one; and a seed from the
            # nearest face point along a direction nearly parallel to that face (the field
            # beside a crack gives its own direction again) would double the crack on top
            # of itself, a sliver the mesher refines without end (130,000 nodes in two
            # 100 x 50 mm elements of a prism), or an island a fraction of a millimetre
            # thick. The face edges are those on the crack lines, the two next to a tip
            # too (the tip's node is not split: its edges join a copy to the tip)
            on = _to_lines(cracks, 0.5 * (mesh.points[edges[:, 0]] + mesh.points[edges[:, 1]]))
            if on is not None:
                edges = edges[on > 1e-7 * max(s.extent)]
        mouth = False
        if len(edges):
            P = mesh.points
            dist, k = K.nearest_segment(np.ascontiguousarray(point[None, :]),
                                        np.ascontiguousarray(P[edges[:, 0]]),
                                        np.ascontiguousarray(P[edges[:, 1]]))
            if dist[0] <= s.increment:
                p0, p1 = P[edges[k[0], 0]], P[edges[k[0], 1]]
                e = p1 - p0
                f = float(np.clip((point - p0) @ e / (e @ e), 0.0, 1.0))
                on = p0 + f * e
                inward = t if t @ (point - on) >= 0 else -t
                a, b, mouth = on, on + s.increment * inward, True
        cracks.cracks.append(seed_crack(a, b, "nucleation", step, s.extent, tol,
                                        mouth_at_start=mouth))


def _to_lines(cracks: CrackSet, q: np.ndarray) -> np.ndarray | None:
    """Each point's distance to the nearest crack line, or None (no crack, no point)."""
    lines = [ln for c in cracks.cracks for ln in c.lines()]
    if not lines or not len(q):
        return None
    seg = np.concatenate([np.stack([ln[:-1], ln[1:]], axis=1) for ln in lines])
    near, _ = K.nearest_segment(np.ascontiguousarray(q), np.ascontiguousarray(seg[:, 0]),
                                np.ascontiguousarray(seg[:, 1]))
    return near


__all__ = ["BondSiteSet", "Nucleation", "Nucleus"]
