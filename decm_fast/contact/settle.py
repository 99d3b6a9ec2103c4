"""Contact at one load step: the pairs settled one change at a time (Section 2.1).

A step starts from the previous step's states and forces, computes the relative
displacements of all pairs, then changes **one pair at a time**:

- among the contact laws the largest scaled violation goes first, whatever its kind: an
  open pair that compenetrates is aligned (Mode II: tied normal to the interface and, while
  it sticks, along it); a closed pair in tension opens (Mode I, no force); a sticking pair
  past Coulomb slips, with the tangential force at mu |n| opposing the slip; a slipping pair
  whose slip reverses sticks again (judged only once the friction forces balance);
- once the contact laws hold, the cohesive pair most past its strength debonds, for good.

The balancing tangential force of the slipping pairs follows the reaction by bisection,
``f <- (f + mu |n| sign) / 2``, until ``|reaction - balancing| <= tol``. All relative
displacements are recomputed after every change. The constrained pair problem is solved
exactly, which is the fixed point the paper's bisection between imposed displacement and
balancing force converges to.

A pair that keeps changing state (chattering), or a step that does not settle, raises
:class:`~decm_fast.errors.ConvergenceError` with the per-pair history.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError
from ..threads import one_blas_thread
from . import laws
from .laws import BONDED, OPEN, SLIP, STATE_NAMES, STICK, ContactHistory, PairChange
from .problem import PairProblem, PairSolution

MAX_CHANGES = 40  # changes of one pair within one step: beyond, it does not settle
MAX_FLIPS = 3  # changes of one pair straight back to its previous state, nothing else moving


class Unrestrained(ConvergenceError):
    """The contact states left a rigid-body motion free; ``pair`` is the pair whose change
    did it (its copies lie on the piece let go, or next to it), -1 when the first solve
    already was."""

    def __init__(self, message: str, history, pair: int):
        super().__init__(message, history, "unrestrained")
        self.pair = pair


@dataclass
class PairStates:
    """What the pairs carry from one iteration and one step to the next."""

    state: np.ndarray  # per pair: BONDED, STICK, SLIP or OPEN
    debonded: np.ndarray  # per pair: a cohesive pair that broke
    offset_t: np.ndarray  # tangential offset of a sticking pair (its slip when it stuck)
    friction_force: np.ndarray  # the balancing tangential force of a slipping pair
    slip_ref: np.ndarray  # where each slipping pair's current slip started

    @classmethod
    def at_rest(cls, pairs) -> PairStates:
        """Closed, nothing has slipped; cohesive pairs bonded."""
        n = len(pairs)
        return cls(np.where(pairs.cohesive, BONDED, STICK), np.zeros(n, dtype=bool),
                   np.zeros(n), np.zeros(n), np.zeros(n))


@dataclass(frozen=True)
class ContactStep:
    """The pairs at the end of a load step: state and debonding, normal gap, slip, normal
    force (negative in compression) and tangential force, per pair."""

    state: np.ndarray
    debonded: np.ndarray
    gap: np.ndarray
    slip: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray

    @property
    def counts(self) -> dict:
        """Pairs in each state, and how many debonded."""
        out = {name: int((self.state == s).sum()) for s, name in enumerate(STATE_NAMES)}
        out["debonded"] = int(self.debonded.sum())
        return out


def settle_step(prob: PairProblem, ps: PairStates, step: int, factor: float,
           history: ContactHistory, tol: float, max_cycles: int,
           thickness: float) -> tuple[PairSolution, int]:
    """Change the pairs one at a time until every law holds at this load factor; returns
    the pairs' solution and the iterations it took."""
    pairs = prob.pairs
    n_p = len(pairs)
    r0 = prob.r0(factor)
    held = prob.held_values(factor)
    it = 0
    changes, flips = np.zeros(n_p, dtype=np.int64), np.zeros(n_p, dtype=np.int64)
    last = (-1, -1, -1)  # the previous change: pair, from, to
    # the iterations work on small dense and sparse systems, where BLAS threads cost more in
    # waking up than they save (a 6 x 6 wall: 23.6 s with two, 9.0 s with one)
    with one_blas_thread():
        while True:
            it += 1
            sol = prob.solve(ps.state, ps.offset_t, ps.friction_force, r0, held)
            if sol is None:
                raise Unrestrained(
                    f"step {step}: with {int((ps.state == OPEN).sum())} of {n_p} pairs open, "
                    "part of the structure is no longer held (the contact constraints left a "
                    "rigid-body motion free)", history, int(last[0]))
            uscale = max(float(np.abs(sol.u).max(initial=0.0)), 1e-300)
            # forces are judged against the interface forces (the reactions with the pairs
            # held, only while the interface carries nothing yet)
            fscale = max(float(np.abs(sol.lam_n).max(initial=0.0)),
                         float(np.abs(sol.lam_t).max(initial=0.0))) or \
                max(float(np.abs(r0).max(initial=0.0)), 1e-300)
            # the balancing tangential forces of slipping pairs follow the reactions, by
            # bisection; a slip reversal is judged only once they balance, since a force left
            # over from an earlier normal force can push a pair at the friction limit backwards
            target = pairs.friction * np.maximum(sol.lam_n, 0.0) * np.sign(ps.friction_force)
            slip = ps.state == SLIP
            miss = float((np.abs(ps.friction_force - target) * slip).max(initial=0.0))
            balanced = miss <= tol * fscale
            change, worst = laws.next_change(ps.state, ps.debonded, sol.gap, sol.lam_n,
                                             sol.lam_t, sol.slip_t, ps.slip_ref, pairs,
                                             thickness, uscale, fscale, tol,
                                             reversals=balanced)
            history.gaps.append(max(worst, miss / fscale))
            if change is None:
                if balanced:
                    break
                ps.friction_force[slip] = 0.5 * (ps.friction_force[slip] + target[slip])
            else:
                p, new, measure = change
                history.changes.append(PairChange(step, it, int(p), int(ps.state[p]), new,
                                                  float(measure)))
                _apply(ps, sol, pairs, p, new)
                # a pair that undoes its own change while nothing else moved flips back and
                # forth (chattering); one that keeps changing as its neighbours settle does not
                flips[p] += last == (p, new, ps.state[p])
                last = (p, int(ps.state[p]), new)
                ps.state[p] = new
                changes[p] += 1
                if changes[p] > MAX_CHANGES or flips[p] > MAX_FLIPS:
                    raise ConvergenceError(
                        f"step {step}: pair {p} at {pairs.points[p].round(6).tolist()} changed "
                        f"state {changes[p]} times, {flips[p]} of them straight back "
                        "(chattering); its history is in .history", history, "chattering")
            if it >= max_cycles:
                raise ConvergenceError(f"step {step}: the contact state did not settle in "
                                       f"{max_cycles} iterations", history, "max_cycles")
    history.per_step.append(it)
    ps.slip_ref = np.where(ps.state == SLIP, sol.slip_t, ps.slip_ref)
    return sol, it


def _apply(ps: PairStates, sol: PairSolution, pairs, p: int, new: int) -> None:
    """What a pair's change sets besides its state: debonding, the sticking offset, the
    slipping force and where the slip starts."""
    if ps.state[p] == BONDED:
        ps.debonded[p] = True
    if new == STICK:
        ps.offset_t[p] = sol.slip_t[p]
    elif new == SLIP:
        ps.friction_force[p] = pairs.friction[p] * max(sol.lam_n[p], 0.0) * np.sign(
            sol.lam_t[p])
        ps.slip_ref[p] = sol.slip_t[p]


def step_record(ps: PairStates, sol: PairSolution) -> ContactStep:
    """The pairs at the end of a step, copied."""
    return ContactStep(state=ps.state.copy(), debonded=ps.debonded.copy(), gap=sol.gap.copy(),
                       slip=sol.slip_t.copy(), normal_force=-sol.lam_n.copy(),
                       tangential_force=sol.lam_t.copy())
