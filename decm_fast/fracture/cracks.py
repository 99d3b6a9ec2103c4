"""The cracks of a run: where they started, the path of every tip, and how a tip grows.

A crack starts from a seed: an initial crack of the scene (``[[cracks]]``, the paper's
straight cracks at a random angle) or a nucleation segment. Each end of the seed that lies
inside the material is a tip; an end on the domain boundary is a crack mouth and does not
grow. Every tip traces a *branch*: the polyline from where it grew (the seed's end) to its
current position. A tip that reaches the domain boundary stops there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..mesh.cracks import CrackLayout
from .contours import segment_crossings


@dataclass
class Branch:
    """One tip's path: ``points`` from where it grew to the tip, the load step it was born
    in, and whether it still grows (``stopped`` says why not)."""

    points: list
    born: int
    stopped: str = ""
    # the bonded contour (an index of the run's contours) the tip lies on, -1 none, and the
    # way it runs along it: +1 counter-clockwise, -1 clockwise, 0 not yet chosen (arrived)
    contour: int = -1
    sense: int = 0
    # the load step each vertex after the first two was added in (an increment adds one,
    # or several along a contour)
    steps: list = field(default_factory=list)
    # whether the tip may branch in the material: once per lineage (the two branches of a
    # bifurcation grow on without branching again)
    may_fork: bool = True

    def add(self, q: np.ndarray, step: int) -> None:
        """Append the vertex ``q``, added in load step ``step``."""
        self.points.append(np.asarray(q, dtype=float))
        self.steps.append(step)

    @property
    def tip(self) -> np.ndarray:
        return self.points[-1]

    @property
    def active(self) -> bool:
        return not self.stopped

    @property
    def heading(self) -> float:
        """Direction (rad) of the branch's last piece: where the tip is going."""
        d = self.points[-1] - self.points[-2]
        return math.atan2(d[1], d[0])

    def path(self) -> np.ndarray:
        """(K, 2) the branch's vertices, from where it grew."""
        return np.array(self.points)


@dataclass
class Crack:
    """A crack: its seed segment (2, 2), where it came from (``"initial"`` or
    ``"nucleation"``), the step of its birth and its branches."""

    seed: np.ndarray
    origin: str
    born: int
    branches: list = field(default_factory=list)

    @property
    def tips(self) -> list:
        return [b for b in self.branches if b.active]

    def lines(self) -> list:
        """The crack as polylines: the seed, then each branch from its seed end on (a branch
        starts with its seed segment)."""
        return [self.seed] + [b.path()[1:] for b in self.branches if len(b.points) > 2]


def crack_ends(crack: Crack) -> list:
    """The ends of a crack: every branch's tip (growing or stopped) and the seed's ends no
    branch grew from (its mouths)."""
    starts = [b.points[1] for b in crack.branches]
    mouths = [p for p in crack.seed if not any(np.array_equal(p, s) for s in starts)]
    return [b.tip for b in crack.branches] + mouths


def on_boundary(p: np.ndarray, extent, tol: float) -> bool:
    return bool(p[0] <= tol or p[1] <= tol or p[0] >= extent[0] - tol or
                p[1] >= extent[1] - tol)


def seed_crack(start, end, origin: str, step: int, extent, tol: float,
               mouth_at_start: bool = False) -> Crack:
    """A crack from a seed segment; each end inside the domain gets a tip growing outwards,
    but for an end on the domain's boundary or, with ``mouth_at_start``, a start on another
    free surface (a hole's): a crack mouth."""
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    crack = Crack(np.array([a, b]), origin, step)
    for p, q, mouth in ((a, b, mouth_at_start), (b, a, False)):
        if not mouth and not on_boundary(p, extent, tol):
            # the branch starts with its seed: the heading of a new tip is the seed's direction
            crack.branches.append(Branch([q, p], step))
    return crack


def clip_to_domain(p: np.ndarray, q: np.ndarray, extent) -> tuple[np.ndarray, bool]:
    """The segment p -> q cut where it leaves the domain [0, W] x [0, H]: the end, and
    whether it was cut."""
    d = q - p
    t = 1.0
    for axis in (0, 1):
        if d[axis] > 0:
            t = min(t, (extent[axis] - p[axis]) / d[axis])
        elif d[axis] < 0:
            t = min(t, -p[axis] / d[axis])
    if t >= 1.0:
        return q, False
    return p + max(t, 0.0) * d, True


def avoid_lines(p: np.ndarray, q: np.ndarray, lines_x, lines_y, margin: float) -> np.ndarray:
    """Move the new tip ``q`` (reached from ``p``) off the element sides: a tip within
    ``margin`` of a side line goes on past it by ``margin``, so that no crack ends on a
    side (the side node would be split on one side only) and no crossing point falls
    within round-off of a tip."""
    d = q - p
    L = float(np.hypot(*d))
    u = d / L
    s = L
    for axis, lines in ((0, lines_x), (1, lines_y)):
        if abs(u[axis]) < 1e-12:
            continue
        for line in lines:
            # distance along the path from the tip's new position to the line
            t = (line - p[axis]) / u[axis]
            if abs(t - s) < margin / max(abs(u[axis]), 0.2):
                s = t + margin / max(abs(u[axis]), 0.2)
    return p + s * u


ALONG = math.radians(5.0)  # a path within this of an element side, and near it, runs on it


def snap_to_lines(p: np.ndarray, q: np.ndarray, lines_x, lines_y, margin: float):
    """The new tip ``q`` (reached from ``p``) moved onto an element side when the path runs
    within ``ALONG`` of the side's direction and starts within ``margin`` of it (on it, say):
    the crack then runs along the side, debonding its twin nodes, instead of a sliver's
    width beside it. None when no side is so near."""
    d = q - p
    u = d / float(np.hypot(*d))
    for axis, lines in ((1, lines_y), (0, lines_x)):  # horizontal lines fix y, vertical x
        if abs(u[axis]) > math.sin(ALONG) or not len(lines):
            continue
        line = np.asarray(lines, dtype=float)
        k = int(np.argmin(np.abs(line - p[axis])))
        if abs(line[k] - p[axis]) <= margin:
            out = q.copy()
            out[axis] = line[k]
            return out
    return None


@dataclass
class CrackSet:
    """All cracks of a run, and the layout the mesher needs."""

    cracks: list
    extent: tuple
    tip_size: float
    tip_zone: float
    line_size: float

    @property
    def branches(self) -> list:
        return [b for c in self.cracks for b in c.branches]

    @property
    def tips(self) -> list:
        """(crack index, branch) of every growing tip."""
        return [(i, b) for i, c in enumerate(self.cracks) for b in c.branches if b.active]

    def layout(self) -> CrackLayout:
        lines = tuple(ln for c in self.cracks for ln in c.lines())
        tips = np.array([b.tip for _, b in self.tips]).reshape(-1, 2)
        return CrackLayout(lines, tips, self.tip_size, self.tip_zone, self.line_size)

    def follow(self, branch: Branch, path, contour: int, sense: int, length: float,
               stops: np.ndarray, lines_x, lines_y, step: int) -> None:
        """Extend a tip by ``length`` along the bonded contour ``path`` (its index
        ``contour``) in ``sense``: through the contour's vertices, so that the crack's faces
        are the contour's segments. It stops where it meets another crack point on the
        contour (``stops``, arc parameters: ``stopped = "joined"``), and at a contour vertex
        on an element side (``"side"``: a crack along the side would follow there)."""
        s0 = float(path.arc(branch.tip[None, :])[0])
        points, joined = path.walk(s0, sense, length, stops, 0.5 * self.tip_size)
        tol = 1e-9 * max(self.extent)
        for k, q in enumerate(points):
            if np.abs(np.asarray(lines_x) - q[0]).min(initial=np.inf) <= tol or \
                    np.abs(np.asarray(lines_y) - q[1]).min(initial=np.inf) <= tol:
                points, joined = points[:k + 1], False
                branch.stopped = "side"
                break
        for q in points:  # the few vertices of one increment
            if np.abs(q - branch.tip).max() > tol:  # the walk may start on a vertex
                branch.add(q, step)
        branch.contour, branch.sense = contour, sense
        if joined:
            branch.stopped = "joined"

    def grow(self, branch: Branch, direction: float, length: float, lines_x, lines_y,
             step: int, material_at=None, contour_hit=None) -> None:
        """Extend a tip by ``length`` along ``direction`` in load step ``step``; at the
        domain boundary it stops (reaching it from within 1.5 ``length``).

        ``material_at(points)`` says what lies at each point: 1 a material that cracks, 0 one
        that never cracks (an inclusion without ``f_t``), -1 none (a hole). A tip that would
        run into a hole ends on its surface (``stopped = "surface"``); one that would run
        into a material that never cracks stops a tip size before its contour
        (``stopped = "material"``). The contour is found by bisection on the path.
        ``contour_hit(p, q)`` gives where the path first meets a bonded contour, ``(point,
        index)`` or None: the tip ends there, on the contour, to be judged by the bond. A
        tip that would cross a crack ends on it (``stopped = "joined"``)."""
        p = branch.tip
        u = np.array([math.cos(direction), math.sin(direction)])
        # a ligament to the boundary shorter than half an increment breaks with this one:
        # a tip left closer would judge a polygon mostly outside the material
        q, cut = clip_to_domain(p, p + 1.5 * length * u, self.extent)
        if not cut:
            q = p + length * u
        branch.contour, branch.sense = -1, 0
        # a tip that meets a crack stops on it: the crack is joined (a piece may come free)
        lines = [ln for c in self.cracks for ln in c.lines()]
        seg = np.concatenate([np.stack([ln[:-1], ln[1:]], axis=1) for ln in lines])
        t, met = segment_crossings(p, q, seg[:, 0], seg[:, 1])
        hit = None if contour_hit is None else contour_hit(p, q)
        if met.any():
            x = p + float(t[met].min()) * (q - p)
            if hit is None or np.hypot(*(x - p)) < np.hypot(*(hit[0] - p)):
                branch.add(x, step)
                branch.stopped = "joined"
                return
        if hit is not None:
            branch.add(hit[0], step)
            branch.contour = hit[1]
            return
        if material_at is not None:
            s = np.linspace(0.0, 1.0, 9)[1:]
            what = material_at(p[None, :] + s[:, None] * (q - p)[None, :])
            if (what != 1).any():
                lo, hi = 0.0, float(s[np.argmax(what != 1)])
                for _ in range(30):  # to the contour within 1e-9 of the step
                    mid = 0.5 * (lo + hi)
                    if material_at((p + mid * (q - p))[None, :])[0] == 1:
                        lo = mid
                    else:
                        hi = mid
                if material_at((p + hi * (q - p))[None, :])[0] < 0:
                    branch.add(p + lo * (q - p), step)
                    branch.stopped = "surface"
                else:
                    back = min(1.0, self.tip_size / max(float(np.hypot(*(q - p))), 1e-300))
                    branch.add(p + max(lo - back, 0.5 * lo) * (q - p), step)
                    branch.stopped = "material"
                return
        if cut:
            snapped = snap_to_lines(p, q, lines_x, lines_y, 0.5 * self.tip_size)
            branch.add(q if snapped is None else snapped, step)
            branch.stopped = "boundary"
            return
        snapped = snap_to_lines(p, q, lines_x, lines_y, 0.5 * self.tip_size)
        branch.add(snapped if snapped is not None else
                   avoid_lines(p, q, lines_x, lines_y, 0.5 * self.tip_size), step)
