"""Exact contact of the closed crack faces in the softening settle (:mod:`.joints`): the
faces' normal tied, Coulomb's friction solved with its normal force.

A face pair (:data:`~.pair_laws.FACE`, and a :data:`~.pair_laws.CONTACT` pair) that has left
its tie is in one of three sets (:class:`FaceSets`):

- **open**: a spring of its cohesive law (:func:`~.face_law.face_law` with ``extend``:
  on its open branch whatever its jumps, so a face the Newton step closes meets no kink);
- **closed, sticking**: its normal jump tied at zero, its tangential jump tied where it
  stuck (``ref``: its slip at the step's start, or where it closed in the step); its
  cohesive shear (the curve in the sliding, :func:`closed_shear`) a spring;
- **closed, slipping**: its normal tied, its tangential force ``mu sense lam_n`` of its own
  normal force in the same linear solve (:meth:`~.problem.PairProblem.solve_linear` with
  a gain), besides its cohesive shear.

The sets are those of a primal-dual active set method: with them fixed, the step's Newton
iterations solve the smooth part (the springs); once they have converged, the faces that
break their set's conditions change set (:meth:`FaceSets.update`): an open face that
overlaps closes, a closed one in tension opens, a sticking one past Coulomb's cone slips in
the sense of its tie's force, a slipping one whose slip runs along its force sticks. All
at once; one at a time once the sets come back to sets met before; and the faces that
still cycle keep the penalty contact of :mod:`.face_law` for the rest of the solve
(:meth:`FaceSets.demote`: at a crack's branching point two closed faces' ties make the
third's redundant). A face closes sticking where the step started if it was closed or tied
then (an open iterate slides it without friction), else where it stands; a tie that yields
in compression closes at once (:meth:`FaceSets.released`).

Why: with the faces' contact a penalty, the released pairs of a brittle joint slipping at
the friction limit had no shear stiffness in the Newton step, which slid them past the
stick band to slip the other way: the Eindhoven wall J4D with brittle joints and cracking
bricks stopped in step 5 of 20 (to 1 mm); with the slipping forces solved with their
normal forces it runs to 1 mm at mu N. A face that had softened (its secant 3e4 times
softer than the penalty) and that a step closed was linearised on its open side and
overshot into the penalty; on the tied normal it meets no kink. Its cost: a wall whose
brittle joints the penalty settled (the coarse mid-brick wall, six steps, its scene check
taken out) takes 344-433
Newton iterations a step against 13-16, its sets changing and cycling; taking it only where
the penalty did not converge left the 20-step wall stopping in step 12 (the penalty's
field there moved 506 m). The opening control
(:mod:`.opening`) keeps the penalty contact: a closed face does not move at all, and the
control lost its grip on a cohesive bar whose faces closed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .face_law import branch, weights
from .laws import SLIP, STICK
from .pair_laws import CONTACT, JOINT, PairLaws
from .pair_system import slip_coupling

MAX_ROUNDS = 60  # changes of the sets in one solve: more, and they cycle


@dataclass
class FaceSets:
    """Per pair: ``closed`` (a face whose normal is tied), ``stick`` (closed, its tangent
    tied at ``ref``), ``ref`` (m), ``sense`` (+1, -1: the sense of a slipping face's
    friction force on b; its slip runs the other way) and ``penalty`` (faces whose contact
    stays the penalty of :mod:`.face_law`: :meth:`demote`), ``flips`` (the changes of
    set each face made since the last demotion), ``ref0`` the slips at the step's start
    and ``anchored`` the faces then closed or tied. Pairs that are no faces, and faces still tied,
    are in none of the sets."""

    closed: np.ndarray
    stick: np.ndarray
    ref: np.ndarray
    sense: np.ndarray
    penalty: np.ndarray
    flips: np.ndarray
    ref0: np.ndarray
    anchored: np.ndarray

    @classmethod
    def start(cls, laws: PairLaws, start: dict, state: np.ndarray | None, tied: np.ndarray,
              w_n: np.ndarray) -> FaceSets:
        """The sets at a step's start: closed where the last step left the face closed
        (``state`` sticking or slipping) or a contact pair touches at rest, all sticking
        where they stand; ``w_n``: every pair's normal jump."""
        face = (laws.kind != JOINT) & ~tied
        was = np.zeros(len(laws), dtype=bool) if state is None or len(state) != len(laws) \
            else (state == STICK) | (state == SLIP)
        rest = (w_n == 0) & (laws.kind == CONTACT) & ~laws.brittle
        closed = face & (w_n <= 0) & (was | rest | (w_n < 0))
        n = len(laws)
        return cls(closed, closed.copy(), start["wp_t"].copy(), np.ones(n),
                   np.zeros(n, dtype=bool), np.zeros(n, dtype=np.int64),
                   start["wp_t"].copy(), closed | tied)

    def released(self, laws: PairLaws, yields: np.ndarray, lam_n) -> None:
        """Faces whose ties ``yields`` (a mask) leave: those in compression (``lam_n`` > 0,
        their ties' normal force) closed, sticking where the step started (the cone then
        makes them slip); the others open."""
        now = yields & (laws.kind != JOINT) & (lam_n > 0) & ~self.penalty
        self.closed |= now
        self.stick |= now
        self.ref[now] = self.ref0[now]

    def demote(self) -> bool:
        """The faces that changed set twice or more leave the sets for the penalty contact
        (where the sets cycle: at a junction, two closed faces' ties make the third's
        redundant, and its forces, which the ties then split arbitrarily, swing it between
        its sets). Whether any did."""
        out = (self.flips >= 2) & ~self.penalty
        self.penalty |= out
        self.closed &= ~out
        self.stick &= ~out
        self.flips[:] = 0
        return bool(out.any())

    @property
    def slip(self) -> np.ndarray:
        return self.closed & ~self.stick

    def gain(self, laws: PairLaws) -> np.ndarray:
        """Each slipping face's tangential force per its normal force: ``mu sense``."""
        return laws.friction * self.sense

    def key(self) -> bytes:
        return self.closed.tobytes() + self.stick.tobytes() + self.sense[self.slip].tobytes()

    def mark(self, state: np.ndarray) -> None:
        """The closed faces' states in a step's record: sticking or slipping by their set
        (the record's faces otherwise open or closed by their traction)."""
        state[self.closed & self.stick] = STICK
        state[self.slip] = SLIP

    def update(self, laws: PairLaws, w_n, w_t, lam_n, lam_t, free: np.ndarray,
               fband: float, uband: float, single: bool) -> int:
        """Change the faces that break their set's conditions at a converged solution
        (module docstring): ``w_n``, ``w_t`` the pairs' jumps, ``lam_n``, ``lam_t`` the
        ties' forces on b (the normal's compression positive; the tangent's the friction
        alone), ``free`` the faces no tie holds. Within ``fband`` (N) and ``uband`` (m) of a
        condition a face keeps its set. All of them, or with ``single`` (where all at once
        came back to sets met before: two faces that close and open in turn, one sliding
        beside the other) the one most past its conditions. Returns how many changed."""
        mu = laws.friction
        face = free & (laws.kind != JOINT) & ~self.penalty
        cone = mu * np.maximum(lam_n, 0.0)
        past = np.stack([
            np.where(face & ~self.closed, -w_n / uband, -np.inf),  # overlaps: closes
            np.where(self.closed, -lam_n / fband, -np.inf),  # in tension: opens
            np.where(self.closed & self.stick, (np.abs(lam_t) - cone) / fband, -np.inf),
            np.where(self.slip, (w_t - self.ref) * self.sense / uband, -np.inf)])
        change = past > 1.0
        change[2:] &= ~change[1]  # a face that opens neither slips nor sticks
        if single and change.any():
            one = np.zeros_like(change)
            one.flat[np.argmax(np.where(change, past, -np.inf))] = True
            change = one
        closing, opening, slipping, sticking = change
        self.flips += change.any(axis=0)
        # a face closed or tied at the step's start sticks where the step started (open,
        # an iterate slides it without friction: sticking where it stands, a broken
        # joint's pairs carried a third less than mu N); one open then, where it stands
        self.ref[closing] = np.where(self.anchored, self.ref0, w_t)[closing]
        self.sense[slipping] = np.where(lam_t[slipping] < 0, -1.0, 1.0)
        self.closed = (self.closed | closing) & ~opening
        self.stick = (self.stick & ~slipping & ~opening) | closing | sticking
        return int(change.any(axis=0).sum())


def closed_shear(laws: PairLaws, start: dict, kn: np.ndarray, p: np.ndarray,
                 w_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The closed faces' ``p`` cohesive shear at their slips: the columns of
    :func:`~.face_law.face_law` (``t_n`` zero: the tie carries the normal; ``t_t`` the
    curve's ``(beta^2 / rho) T w_t / delta`` at ``delta = (beta / rho) |w_t|``; ``delta_max``
    and ``wp_t = w_t`` after it) and the tangent, its shear row alone. A contact pair has no
    cohesion: nothing."""
    dmax0 = np.where(laws.kind[p] == CONTACT, np.inf, start["delta_max"][p])
    a, c = weights(laws, p)
    br = branch(laws, p, dmax0, kn[p], np.zeros(len(p)), w_t)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(br.delta > 0, 1.0 / np.where(br.delta > 0, br.delta, 1.0), 0.0)
    out = np.zeros((len(p), 6))
    out[:, 1] = c * br.g * w_t
    out[:, 2] = np.maximum(dmax0, br.delta)
    out[:, 3], out[:, 4], out[:, 5] = start["kappa_2"][p], start["wp_n"][p], w_t
    tangent = np.zeros((len(p), 4))
    tangent[:, 3] = c * br.g + c * w_t * br.dg * a * a * w_t * inv
    return out, tangent


def contact_tractions(sets: FaceSets, laws: PairLaws, p: np.ndarray, out: np.ndarray,
                      sol) -> None:
    """The closed faces' tractions in ``out`` (the columns of :func:`closed_shear`, rows
    ``p``), their ties' forces in ``sol`` added: the normal's, and the friction's to the
    cohesive shear (Pa, tension and the slip's sense positive)."""
    c = sets.closed[p]
    q = p[c]
    out[c, 0] = -sol.lam_n[q] / laws.area[q]
    out[c, 1] -= sol.lam_t[q] / laws.area[q]


def slipping_forces(prob, closed, tied_t, offset_t, slip, gain,
                    R: np.ndarray) -> np.ndarray:
    """The pair system's net forces ``R`` (the springs' included) with the slipping faces'
    forces ``f = gain lam_n`` taken off: ``R - N f`` with ``f = D L (R - N f)``
    (:func:`~.pair_system.slip_coupling`), for the line search's residual."""
    if not slip.any():
        return R
    forces = prob.tie_forces(closed, tied_t, offset_t)
    N, DL = slip_coupling(prob.pairs, prob.at, prob.bt, prob.n, forces, closed, slip, gain)
    M = (sp.identity(N.shape[1]) + DL @ N).tocsc()
    f = np.atleast_1d(spla.spsolve(M, DL @ R))
    return R - N @ f
