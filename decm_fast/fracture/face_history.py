"""The cohesive crack faces' history and records: what a pair carries from one load step
to the next (:class:`FaceMemory`, carried to a new mesh by position), each step's record
(:class:`FaceStepRecord`, with the energy each pair dissipated), and which pairs lie on a
notch (:func:`notch_shares`)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .. import kernels as K
from ..contact.softening import FaceCohesion
from .cohesive_faces import FaceTrial


def match_points(points: np.ndarray, old: np.ndarray, tol: float):
    """For each point of ``points`` the nearest of ``old``, and whether it is the same point (within tol)."""
    if not len(old):
        return np.zeros(len(points), dtype=np.int64), np.zeros(len(points), dtype=bool)
    d = np.abs(points[:, None, :] - old[None, :, :]).max(axis=2)
    j = d.argmin(axis=1)
    return j, d[np.arange(len(j)), j] <= tol



@dataclass(frozen=True)
class FaceMemory:
    """Cohesive faces after a solve: per pair its position, largest effective opening
    ``delta_max`` (m), whether it has yielded, whether it is tied and its tangential offset
    then, and the load step it was solved in; ``u`` the pair system's unknowns (the next
    solve's first guess on the same pairs); ``beta`` the shear weight each face yielded
    with (faces on Leon's parabola, :func:`~decm_fast.contact.face_law.yield_weights`;
    None: the run's own for every face)."""

    points: np.ndarray
    delta_max: np.ndarray
    yielded: np.ndarray
    tied: np.ndarray
    offset_t: np.ndarray
    step: int
    u: np.ndarray | None = None
    beta: np.ndarray | None = None

    @classmethod
    def intact(cls, points: np.ndarray, step: int) -> FaceMemory:
        n = len(points)
        return cls(points.copy(), np.zeros(n), np.zeros(n, dtype=bool),
                   np.ones(n, dtype=bool), np.zeros(n), step)

    def carried(self, points: np.ndarray, tol: float, step: int,
                intact: FaceMemory | None = None) -> FaceMemory:
        """The history at ``points``: a pair's own where it is at the same position; a new
        pair between two old ones on a straight piece of face (a face meshed again) takes
        their history interpolated; any other new pair is a new face, as ``intact`` has it
        (default: intact)."""
        # what a new face is: intact, or a notch's
        out = FaceMemory.intact(points, step) if intact is None else intact
        if self.beta is not None:  # a new face's weight is set as it yields
            out = replace(out, beta=np.full(len(points), np.nan))
        if not len(self.points) or not len(points):
            return out
        j, same = match_points(points, self.points, tol)
        dm, y, t, o, b = out.delta_max, out.yielded, out.tied, out.offset_t, out.beta
        dm[same], y[same] = self.delta_max[j[same]], self.yielded[j[same]]
        t[same], o[same] = self.tied[j[same]], self.offset_t[j[same]]
        if b is not None:
            b[same] = self.beta[j[same]]
        if len(self.points) >= 2:
            for i in np.flatnonzero(~same):  # the few pairs of remeshed faces
                d = np.hypot(*(self.points - points[i]).T)
                p, q = np.argsort(d)[:2]
                seg = self.points[q] - self.points[p]
                L2 = float(seg @ seg)
                s = float((points[i] - self.points[p]) @ seg) / L2 if L2 > 0 else -1.0
                rel = points[i] - self.points[p]
                off = abs(float(seg[0] * rel[1] - seg[1] * rel[0])) / np.sqrt(L2) \
                    if L2 > 0 else np.inf
                if 0.0 < s < 1.0 and off <= 1e-6 * np.sqrt(L2) and self.yielded[p] \
                        and self.yielded[q]:
                    dm[i] = (1 - s) * self.delta_max[p] + s * self.delta_max[q]
                    y[i], t[i] = True, self.tied[p] and self.tied[q]
                    o[i] = (1 - s) * self.offset_t[p] + s * self.offset_t[q]
                    if b is not None:
                        b[i] = (1 - s) * self.beta[p] + s * self.beta[q]
        return out


@dataclass(frozen=True)
class FaceStepRecord:
    """The cohesive faces at the end of a load step (what :mod:`~decm_fast.analysis.
    crack_records` reads): per face pair kept, its position, normal opening and slip (m),
    tractions (Pa), largest effective opening, area (m^2), whether it is tied and whether
    it has yielded; ``w_c`` the curve's end opening, ``dissipated`` per pair (J)."""

    step: int
    points: np.ndarray
    w_n: np.ndarray
    w_t: np.ndarray
    t_n: np.ndarray
    t_t: np.ndarray
    delta_max: np.ndarray
    area: np.ndarray
    tied: np.ndarray
    yielded: np.ndarray
    w_c: float
    dissipated: np.ndarray

    def states(self) -> np.ndarray:
        """Per pair: ``"intact"`` (tied, never opened), ``"cohesive"`` (open and still
        carrying), ``"open"`` (past ``w_c``, or a notch: traction-free) or ``"closed"``
        (opened once, tied again)."""
        out = np.full(len(self.points), "cohesive", dtype=object)
        out[self.tied & ~self.yielded] = "intact"
        out[self.tied & self.yielded] = "closed"
        out[~self.tied & (self.delta_max >= self.w_c)] = "open"
        return out


def face_step_record(step: int, points: np.ndarray, trial: FaceTrial, area: np.ndarray,
                     cohesion: FaceCohesion, before: FaceStepRecord | None = None,
                     tol: float = 0.0) -> FaceStepRecord:
    """The faces' record of a settle; each pair has dissipated the energy under the curve
    to its ``delta_max`` less what the secant to the origin gives back,
    ``A (G(delta_max) - t(delta_max) delta_max / 2)``. With a mode II energy of its own
    (:class:`~decm_fast.contact.softening.FaceCohesion`) that energy is weighted by the
    mode mix: the part a pair spent by the last step's record ``before`` (matched by
    position within ``tol``) is kept, and what its ``delta_max`` grew by since is counted at
    the mix of its jumps now; exact where a pair's mix does not change within a step."""
    law = cohesion.law
    dm = trial.delta_max
    cut = ~np.isfinite(dm)  # a notch's faces: cut through, they dissipate nothing
    dm = np.where(cut, 0.0, dm)
    spent = law.energy(dm) - 0.5 * law.traction(dm) * dm
    if cohesion.own_sliding:
        so_far = np.zeros(len(dm))
        if before is not None and len(before.points):
            j, same = match_points(points, before.points, tol)
            old = np.where(np.isfinite(before.delta_max[j]), before.delta_max[j], 0.0)
            was = law.energy(old) - 0.5 * law.traction(old) * old
            a = before.area[j]
            so_far = np.where(same & (a > 0), before.dissipated[j] / np.where(a > 0, a, 1.0),
                              0.0)
            spent = np.where(same, np.maximum(spent - was, 0.0), spent)
        spent = so_far + cohesion.mode_factor(trial.w_n, trial.w_t) * spent
    return FaceStepRecord(step, points.copy(), trial.w_n, trial.w_t, trial.t_n, trial.t_t,
                          trial.delta_max, area.copy(), trial.tied, trial.yielded, law.w_c,
                          area * spent)


def notch_shares(points: np.ndarray, start: np.ndarray, end: np.ndarray,
                 tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Which face pairs at ``points`` lie on a notch (segments ``start``, ``end``, within
    ``tol``), and per pair the part of its face that is cohesive: 1 off the notches, 0 on
    them; where a crack grew from a notch's end, the pair there has its face on both, the
    part towards its nearest cohesive neighbour in proportion to the distances to its
    nearest neighbours on either side."""
    cut = np.zeros(len(points), dtype=bool)
    share = np.ones(len(points))
    if not (len(start) and len(points)):
        return cut, share
    dist, which = K.nearest_segment(np.ascontiguousarray(points), start, end)
    cut = dist <= tol
    ends = np.concatenate([start[which], end[which]], axis=1).reshape(-1, 2, 2)
    at_end = cut & (np.abs(points[:, None, :] - ends).max(axis=2) <= tol).any(axis=1)
    for i in np.flatnonzero(at_end):  # a notch's two ends: a few pairs
        d = np.hypot(*(points - points[i]).T)
        d[i] = np.inf
        d_cut, d_off = d[cut].min(initial=np.inf), d[~cut].min(initial=np.inf)
        if np.isfinite(d_off):
            cut[i] = False
            share[i] = d_off / (d_off + d_cut) if np.isfinite(d_cut) else 1.0
    share[cut] = 0.0
    return cut, share


__all__ = ["FaceMemory", "FaceStepRecord", "face_step_record", "match_points", "notch_shares"]
