"""The criterion at every tip of a run's cracks (Fig. 32, step 3), on the merged mesh.

Each growing tip is judged by its polygon (:func:`~.tips.check_tip`); a tip on a bonded
contour also by the bond ahead of it, which wins when it is the more critical (the
inclusion detaches). :func:`onset_fraction` finds where between two load states the
smallest d reaches 0.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..mesh import GridMesh
from .contours import bond_tractions
from .cracks import Branch, CrackSet
from .setup import FractureSetup
from .tips import AVERAGE_REACH, TIE, TipCheck, check_tip, locate, near_triangles, wrap_angle

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CheckedTip:
    """The criterion at one growing tip: its crack (an index of the run's cracks), the
    branch's index in that crack and the branch itself, and the check."""

    crack: int
    index: int
    branch: Branch
    check: TipCheck


def locate_in(mesh: GridMesh, q: np.ndarray) -> np.ndarray:
    """The triangle of ``mesh`` holding each point ``q`` (k, 2); -1 for none."""
    lo, hi = q.min(axis=0), q.max(axis=0)
    return locate(q, mesh.points, mesh.triangles, near_triangles(
        0.5 * (lo + hi), float(0.5 * (hi - lo).max()) + 1e-12, mesh.points, mesh.triangles,
        mesh.triangles_near(lo, hi)))


class TipCriterion:
    """The criterion at the tips of a run's cracks, with the scene's fracture data."""

    def __init__(self, setup: FractureSetup):
        self.setup = setup

    def material_at(self, mesh: GridMesh, q: np.ndarray) -> np.ndarray:
        """What lies at each point ``q`` (k, 2): 1 a material that cracks, 0 one that never
        cracks, -1 none (a hole, or outside)."""
        tri = locate_in(mesh, q)
        out = np.full(len(q), -1, dtype=np.int64)
        inside = tri >= 0
        out[inside] = np.isfinite(self.setup.f_t[mesh.tri_material[tri[inside]]])
        return out

    def check(self, mesh: GridMesh, cracks: CrackSet, stress: np.ndarray) -> list[CheckedTip]:
        """The criterion at every growing tip of ``cracks`` under the triangle stresses
        ``stress``."""
        s = self.setup
        out = []
        for ci, crack in enumerate(cracks.cracks):
            for bi, br in enumerate(crack.branches):
                if not br.active:
                    continue
                # the polygon, and the bond a radius along a contour; the traction rule's disc
                reach = (AVERAGE_REACH + 0.1 if s.rule == "traction" else 1.1) * s.radius
                near = mesh.triangles_near(br.tip - reach, br.tip + reach)
                chk = check_tip(br.tip, br.heading, s.radius, s.sides, s.rule, mesh.points,
                                mesh.triangles, stress, mesh.tri_material, s.f_t, s.a, near,
                                s.vertex_stress, front=s.cohesive, reach=s.reach)
                if br.contour >= 0:
                    chk = self._on_contour(mesh, stress, br, chk, near, cracks.tip_size)
                out.append(CheckedTip(ci, bi, br, chk))
        return out

    def _on_contour(self, mesh: GridMesh, stress: np.ndarray, br: Branch, chk: TipCheck,
                    near: np.ndarray, tip_size: float) -> TipCheck:
        """The criterion at a tip on a bonded contour: the bond against the material.

        The bond is judged a tip radius ahead along the contour, in the tip's sense, or in
        both for a tip that has just arrived. When it is the more critical (its d the
        smaller), the tip runs along the contour: the inclusion detaches. When both senses
        are critical together (d within ``TIE`` of the traction's size, about f_t + |d|),
        the tip branches both ways. Otherwise the material's criterion stands, but a
        direction into an inclusion that never cracks is taken along the contour, the sense
        nearer it."""
        path = self.setup.contours[br.contour]
        s0 = float(path.arc(br.tip[None, :])[0])
        senses = np.array([br.sense] if br.sense else [1, -1])
        db = bond_tractions(path, s0 + senses * self.setup.radius, 0.5 * tip_size,
                            mesh.points, mesh.triangles, stress, near)
        ahead = np.array([math.atan2(*(sg * path.at(s0 + sg * 1e-9 * path.perimeter)[1])[::-1])
                          for sg in senses])
        k = int(np.argmin(db))
        log.debug("tip on contour %d at %s: bond d %s Pa (senses %s), material d %.4g Pa",
                  br.contour, br.tip, db, senses, chk.d)
        if db[k] < chk.d:
            # critical together: within TIE of the traction's size (about f_t + |d|)
            both = np.flatnonzero(db <= db[k] + TIE * (path.f_t + abs(db[k])))
            follows = tuple(int(senses[j]) for j in [k] + [j for j in both if j != k])
            return replace(chk, d=float(db[k]), R=0.0, critical=(), direction=float(ahead[k]),
                           kink=float(wrap_angle(ahead[k] - br.heading)), follows=follows)
        step = br.tip + tip_size * np.array([math.cos(chk.direction),
                                             math.sin(chk.direction)])
        if not path.inside_cracks and self.material_at(mesh, step[None, :])[0] == 0:
            j = int(np.argmin(np.abs(wrap_angle(ahead - chk.direction))))
            return replace(chk, direction=float(ahead[j]),
                           kink=float(wrap_angle(ahead[j] - br.heading)), follows=(int(senses[j]),))
        return chk


def onset_fraction(smallest: Callable[[float], float]) -> float | None:
    """Where between two load states the smallest d reaches 0: the fraction of the way
    (to 2e-10), given ``smallest(x)``, the smallest d at the fraction ``x``; None where it
    is not positive at the start already."""
    lo, hi = 0.0, 1.0
    if not smallest(lo) > 0:
        return None
    for _ in range(32):  # to 2e-10 of the step
        mid = 0.5 * (lo + hi)
        if smallest(mid) > 0:
            lo = mid
        else:
            hi = mid
    return hi


__all__ = ["CheckedTip", "TipCriterion", "locate_in", "onset_fraction"]
