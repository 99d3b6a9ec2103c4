"""A crack tip that reaches a contact or cohesive interface (a relaxed element side): it runs
along the interface or crosses it, whichever of the two criteria is the more critical there
(the model is the tip on a bonded contour, :meth:`.criterion.TipCriterion._on_contour`).

The interface is judged where the tip's next increment would reach it, by its twin pairs
there (within a tip radius of that point, on that side; the most critical of them), from
their state and tractions at the last solve (sigma tension positive, tau, per tributary
area):

- a pair that is open, slips or has debonded and no longer sticks has failed already
  (its d is minus infinity);
- a bonded cohesive pair: ``d = min(f_t - sigma, s - |tau|)``, with its tensile strength
  f_t and shear strength s (Mohr-Coulomb: ``s = c + mu max(0, -sigma)``); infinite
  strengths never fail;
- a sticking contact pair (or a debonded one, closed): ``d = mu max(0, -sigma) - |tau|``.

The material ahead has the tip's d (Leon's domain, :mod:`.tips`). Where the interface's d
is the smaller, the interface governs: the tip stops a tip size before the side
(``stopped = "interface"``) and the crack runs along the interface, whose pairs open or
debond by their own law in the settle (as the contour walk runs along a debonded contour).
Otherwise the material governs and the tip grows on across the side into the next element,
as across a bonded side: the crossing point's node has four copies, two twin pairs across
the side and two crack face pairs across the crack (:func:`~decm_fast.mesh.twins.
faces_across`), each pair in its own frame (:mod:`decm_fast.contact.pair_frames`). A tip
whose path runs beside a side within reach, without crossing it, stops there (a crack along
a relaxed side is the interface's own opening).

No crack starts within one increment of an interface either (:meth:`InterfaceRule.near`):
there the interface's own law decides.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ..scene import Scene
from .contours import segment_crossings
from .criterion import CheckedTip

log = logging.getLogger(__name__)

REACH = 1.5  # a tip whose next position comes within this many tip sizes of a side reaches it


@dataclass(frozen=True)
class InterfaceTractions:
    """The twin pairs of the interfaces at the last solve: where each is (``points``, and
    its side's two elements as ``sides`` (k, 4)), whether it has failed (open, slipping,
    or debonded and not sticking), whether it is bonded, its normal traction ``sigma``
    (tension positive) and tangential traction ``tau`` (Pa), and its strengths: tensile,
    shear (or cohesion), whether Mohr-Coulomb, friction."""

    points: np.ndarray
    sides: np.ndarray
    failed: np.ndarray
    bonded: np.ndarray
    sigma: np.ndarray
    tau: np.ndarray
    tensile: np.ndarray
    shear: np.ndarray
    mohr_coulomb: np.ndarray
    friction: np.ndarray

    def margin(self) -> np.ndarray:
        """Each pair's d (Pa): how far its tractions are inside its criterion."""
        compression = np.maximum(0.0, -self.sigma)
        coulomb = self.friction * compression - np.abs(self.tau)
        tensile = np.where(np.isfinite(self.tensile), self.tensile, np.inf)
        shear = np.where(self.mohr_coulomb, self.shear + self.friction * compression,
                         np.where(np.isfinite(self.shear), self.shear, np.inf))
        with np.errstate(invalid="ignore"):
            cohesive = np.minimum(tensile - self.sigma, shear - np.abs(self.tau))
        d = np.where(self.bonded, cohesive, coulomb)
        return np.where(self.failed, -np.inf, d)


@dataclass(frozen=True)
class Meeting:
    """A tip reaching an interface: where (``point``), on which side (its index), whether
    its path crosses the side (else it runs beside it), the interface's d there and the
    material's, and what the tip does (``"along"``: it stops there; ``"crosses"``)."""

    point: np.ndarray
    side: int
    crossing: bool
    d_interface: float
    d_material: float
    outcome: str


class InterfaceRule:
    """The relaxed sides of a scene, as the cracks meet them."""

    def __init__(self, scene: Scene, radius: float, increment: float, tip_size: float):
        self.segments, keys = scene.relaxed_segments()
        self.keys = np.array(keys, dtype=float).reshape(-1, 4)
        self.radius = radius
        self.increment = increment
        self.tip_size = tip_size
        self.extent = scene.grid.extent
        self.tol = 1e-9 * max(self.extent)
        self.lines = (scene.grid.x_lines(), scene.grid.y_lines())

    def __len__(self) -> int:
        return len(self.segments)

    def reaches(self, tip: CheckedTip) -> tuple[np.ndarray, int, bool] | None:
        """Where the tip's next increment reaches an interface (it crosses the side, or
        ends within :data:`REACH` tip sizes of it), which side, and whether it crosses;
        None where it does not."""
        if not len(self) or tip.check.follows:
            return None
        p = tip.branch.tip
        u = np.array([math.cos(tip.check.direction), math.sin(tip.check.direction)])
        q = p + (self.increment + REACH * self.tip_size) * u
        a, b = self.segments[:, 0], self.segments[:, 1]
        t, met = segment_crossings(p, q, a, b)
        if met.any():
            k = int(np.flatnonzero(met)[np.argmin(t[met])])
            return p + float(t[k]) * (q - p), k, True
        # a path beside a side (along it, say): its end within reach of the side
        end = p + self.increment * u
        d = b - a
        s = np.clip(((end - a) * d).sum(axis=1) / (d * d).sum(axis=1), 0.0, 1.0)
        near = a + s[:, None] * d
        dist = np.hypot(*(near - end).T)
        k = int(np.argmin(dist))
        if dist[k] <= REACH * self.tip_size:
            return near[k], k, False
        return None

    def judge(self, point: np.ndarray, side: int, crossing: bool,
              pairs: InterfaceTractions | None, d_material: float) -> Meeting:
        """The interface's criterion at ``point`` on ``side`` against the material's d."""
        d_if = -math.inf  # no pair there (none record yet): a contact side, open
        if pairs is not None and len(pairs.points):
            mine = np.flatnonzero(np.abs(pairs.sides - self.keys[side]).max(axis=1) < 0.5)
            if len(mine):
                dist = np.hypot(*(pairs.points[mine] - point).T)
                close = mine[dist <= max(self.radius, float(dist.min()) + self.tol)]
                d_if = float(pairs.margin()[close].min())
        outcome = "along" if d_if < d_material or not crossing else "crosses"
        return Meeting(point, side, crossing, d_if, d_material, outcome)

    def meet(self, tip: CheckedTip, meeting: Meeting, step: int) -> bool:
        """What the tip does at the interface: where it runs along it, stop a tip size
        before the side (True); where it crosses, nothing here (False: it grows on)."""
        br = tip.branch
        p = br.tip
        log.info("step %d: a tip at %s reaches the interface at %s (d %.4g Pa, material "
                 "%.4g Pa): %s", step, p.round(6).tolist(), meeting.point.round(6).tolist(),
                 meeting.d_interface, meeting.d_material,
                 "it runs along it" if meeting.outcome == "along" else "it crosses it")
        if meeting.outcome != "along":
            return False
        u = np.array([math.cos(tip.check.direction), math.sin(tip.check.direction)])
        seg = self.segments[meeting.side]
        along = seg[1] - seg[0]
        n = np.array([-along[1], along[0]]) / float(np.hypot(*along))
        # a tip size off the side, measured across it (a shallow path goes further)
        m = self.tip_size / max(abs(float(u @ n)), 0.2)
        back = meeting.point - m * u if meeting.crossing else p
        if float((back - p) @ u) > self.tol:
            br.add(back, step)
        br.stopped = "interface"
        return True

    def near(self, centroids: np.ndarray) -> np.ndarray:
        """Which of the points ``centroids`` (k, 2) lie within one increment of an interface
        (there no crack starts: the interface's law decides)."""
        X, Y = self.lines
        band = self.increment + self.tip_size
        c = np.clip(np.searchsorted(X, centroids[:, 0]) - 1, 0, len(X) - 2)
        r = np.clip(np.searchsorted(-Y, -centroids[:, 1]) - 1, 0, len(Y) - 2)
        # each element's relaxed sides: left, right, top, bottom
        rows, cols = len(Y) - 1, len(X) - 1
        relaxed = np.zeros((rows, cols, 4), dtype=bool)
        k = self.keys.astype(np.int64)
        vertical = k[:, 0] == k[:, 2]
        relaxed[k[vertical, 0], k[vertical, 1], 1] = True
        relaxed[k[vertical, 2], k[vertical, 3], 0] = True
        relaxed[k[~vertical, 0], k[~vertical, 1], 3] = True
        relaxed[k[~vertical, 2], k[~vertical, 3], 2] = True
        gap = np.column_stack([centroids[:, 0] - X[c], X[c + 1] - centroids[:, 0],
                               Y[r] - centroids[:, 1], centroids[:, 1] - Y[r + 1]])
        return (relaxed[r, c] & (gap <= band)).any(axis=1)


__all__ = ["InterfaceRule", "InterfaceTractions", "Meeting", "REACH"]
