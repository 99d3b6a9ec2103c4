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

While other pairs change, a slipping pair's force is held within mu times its current
normal force: left at the value of an earlier, larger normal force, it would push the faces
apart. A change that leaves a rigid-body motion free is undone and held back until another
pair changes (:func:`settle_step`); only one still due when nothing else can change ends the
step as :class:`Unrestrained`.

A pair that keeps changing state (chattering), or a step that does not settle, raises
:class:`~decm_fast.errors.ConvergenceError` with the per-pair history.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError, Failure
from ..threads import one_blas_thread
from . import laws
from .laws import BONDED, OPEN, SLIP, STATE_NAMES, STICK, ContactHistory, PairChange
from .problem import PairProblem, PairSolution

log = logging.getLogger(__name__)

MAX_CHANGES = 40  # changes of one pair within one step: beyond, it does not settle
MAX_FLIPS = 3  # changes of one pair straight back to its previous state, nothing else moving
TOKEN = 1e-9  # the force, relative to the interface's, that keeps a slip's sense


class Unrestrained(ConvergenceError):
    """The contact states left a rigid-body motion free; ``pair`` is the pair whose change
    did it (its copies lie on the piece let go, or next to it), -1 when the first solve
    already was."""

    def __init__(self, message: str, history, pair: int):
        super().__init__(message, history, Failure.UNRESTRAINED)
        self.pair = pair


@dataclass
class PairStates:
    """What the pairs carry from one iteration and one step to the next."""

    state: np.ndarray  # per pair: BONDED, STICK, SLIP or OPEN
    debonded: np.ndarray  # per pair: a cohesive pair that broke
    offset_t: np.ndarray  # tangential offset of a sticking pair (its slip when it stuck)
    friction_force: np.ndarray  # the balancing tangential force of a slipping pair
    slip_ref: np.ndarray  # where each slipping pair's current slip started
    # the sense (+1, -1) of a slipping pair's force on b: kept apart from the force, which
    # is zero at zero normal force and would lose it (a Mohr-Coulomb bed joint's pair then
    # went on slipping with no friction under 42 N of compression)
    sense: np.ndarray
    # the forces, gaps and slips (lam_n, lam_t, gap, slip) the pairs settled at in the last
    # step: where the Newton settle damps its first step of the next from
    last: tuple | None = None
    # the pair system's unknowns at the last step's end: where the softening settle
    # (joints.py) starts its Newton iterations from
    u: np.ndarray | None = None
    factor: float = 0.0  # the load factor the softening pairs last settled at
    # the softening laws' history at the last step's end (PairLaws.history), carried here
    # so that a checkpoint's pair states resume the joints where they were
    joint_history: dict | None = None
    # the pairs' jumps' advance over the last step of an opening control (opening.py): the
    # direction its next step's constraint advances along
    direction: np.ndarray | None = None

    @classmethod
    def at_rest(cls, pairs) -> PairStates:
        """Closed, nothing has slipped; cohesive pairs bonded."""
        n = len(pairs)
        return cls(np.where(pairs.cohesive, BONDED, STICK), np.zeros(n, dtype=bool),
                   np.zeros(n), np.zeros(n), np.zeros(n), np.ones(n))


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
    the pairs' solution and the iterations it took.

    A change that leaves a rigid-body motion free (the last sticking pair of a piece that
    would slip, the last closed one that would open) is undone and held back while the
    other pairs change: a later change may hold the piece again (a piece between two
    platens, every platen pair slipping, is held by the one still sticking, whose force
    then balances the others). The step raises :class:`Unrestrained`, naming that pair,
    only when nothing else is left to change and the held-back change is still due."""
    pairs = prob.pairs
    n_p = len(pairs)
    r0 = prob.r0(factor)
    held = prob.held_values(factor)
    it = 0
    changes, flips = np.zeros(n_p, dtype=np.int64), np.zeros(n_p, dtype=np.int64)
    refused, refusals = np.zeros(n_p, dtype=bool), np.zeros(n_p, dtype=np.int64)
    last = (-1, -1, -1)  # the previous change: pair, from, to
    pending = None  # the change made since the last solve: (PairChange, the pair's values)
    good = None  # the last solve that held everything
    carried = 0.0  # the largest interface force of the step's solves
    # the iterations work on small dense and sparse systems, where BLAS threads cost more in
    # waking up than they save (a 6 x 6 wall: 23.6 s with two, 9.0 s with one)
    with one_blas_thread():
        while True:
            it += 1
            sol = prob.solve(ps.state, ps.offset_t, ps.friction_force, r0, held)
            if sol is None:
                if pending is None:
                    raise Unrestrained(
                        f"step {step}: with {int((ps.state == OPEN).sum())} of {n_p} pairs "
                        "open, part of the structure is no longer held (the contact "
                        "constraints left a rigid-body motion free)", history, int(last[0]))
                change, saved = pending
                _restore(ps, change.pair, saved)
                history.refused.append(change)
                refusals[change.pair] += 1
                refused[change.pair] = True
                sol, pending = good, None
            elif pending is not None:
                change, _ = pending
                p, new = change.pair, change.new
                history.changes.append(change)
                # a pair that undoes its own change while nothing else moved flips back and
                # forth (chattering); one that keeps changing as its neighbours settle does not
                flips[p] += last == (p, new, change.old)
                last = (p, change.old, new)
                changes[p] += 1
                if changes[p] > MAX_CHANGES or flips[p] > MAX_FLIPS:
                    raise ConvergenceError(
                        f"step {step}: pair {p} at {pairs.points[p].round(6).tolist()} changed "
                        f"state {changes[p]} times, {flips[p]} of them straight back "
                        "(chattering); its history is in .history", history, Failure.CHATTERING)
                # the changes held back may be made now; one refused too often stays back
                refused = refusals > MAX_CHANGES
                pending = None
            good = sol
            uscale, fscale, carried = scales(sol, r0, carried)
            # the balancing tangential forces of slipping pairs follow the reactions, by
            # bisection; a slip reversal is judged only once they balance, since a force left
            # over from an earlier normal force can push a pair at the friction limit backwards
            target = pairs.friction * np.maximum(sol.lam_n, 0.0) * ps.sense
            slip = ps.state == SLIP
            miss = float((np.abs(ps.friction_force - target) * slip).max(initial=0.0))
            balanced = miss <= tol * fscale
            change, worst, waiting = laws.next_change(
                ps.state, ps.debonded, sol.gap, sol.lam_n, sol.lam_t, sol.slip_t, ps.slip_ref,
                pairs, thickness, uscale, fscale, tol, reversals=balanced, refused=refused)
            history.gaps.append(max(worst, miss / fscale))
            if change is None:
                # a slipping pair whose opening is held back is held closed in tension: it
                # carries no friction, and the force left over from an earlier compression
                # (ten times mu N on a cracked prism) would push the piece it holds off. It
                # keeps a token force, for the sense of its slip
                stale = slip & refused & (sol.lam_n <= 0) & \
                    (np.abs(ps.friction_force) > 2 * TOKEN * fscale)
                if waiting is not None and stale.any():
                    ps.friction_force[stale] = ps.sense[stale] * TOKEN * fscale
                    continue
                if waiting is not None:
                    q, measure = waiting
                    raise Unrestrained(
                        f"step {step}: pair {q} at {pairs.points[q].round(6).tolist()} must "
                        f"change state (scaled violation {measure:.3g}), and that leaves part "
                        "of the structure no longer held (a rigid-body motion free), whatever "
                        "the other pairs do", history, q)
                if balanced:
                    break
                ps.friction_force[slip] = 0.5 * (ps.friction_force[slip] + target[slip])
            else:
                # a slipping pair's force never exceeds its friction limit at the normal
                # force now: left at the value of an earlier, larger normal force while other
                # pairs change, it pushes the faces apart, and the changes then cascade (a
                # prism between platens opened its crack faces and a platen one by one). A
                # pair in tension keeps its force (and its sign, which the balancing
                # follows): the tension law opens it
                limit = np.where(sol.lam_n > 0, pairs.friction * sol.lam_n, np.inf)
                ps.friction_force[slip] = np.clip(ps.friction_force[slip], -limit[slip],
                                                  limit[slip])
                p, new, measure = change
                pending = (PairChange(step, it, int(p), int(ps.state[p]), new, float(measure)),
                           _saved(ps, p))
                _apply(ps, sol, pairs, p, new)
                ps.state[p] = new
            if it >= max_cycles:
                raise ConvergenceError(f"step {step}: the contact state did not settle in "
                                       f"{max_cycles} iterations", history, Failure.MAX_CYCLES)
    history.per_step.append(it)
    ps.slip_ref = np.where(ps.state == SLIP, sol.slip_t, ps.slip_ref)
    return sol, it


MAX_ACTIVE_SET = 60  # all-at-once iterations before the one-at-a-time settle takes over
# slipping forces this many times the largest reaction of the pairs held diverge: set to
# mu N at once they may feed each other (a gain above one through the normal forces; on a
# cracked prism they reached 1e304 N in 60 iterations)
DIVERGING = 1e3


def settle_active_set(prob: PairProblem, ps: PairStates, step: int, factor: float,
                      history: ContactHistory, tol: float, max_cycles: int,
                      thickness: float) -> tuple[PairSolution, int]:
    """The contact laws settled by changing **every** pair that violates one at once (a
    primal-dual active set, ``[solver] contact = "active-set"``), each slipping pair's
    force set to mu times its normal force at every iteration (a fixed point on the
    Coulomb bound); cohesive pairs debond one at a time once the contact laws hold.

    It ends where :func:`settle_step` ends (every law within ``tol``, the slipping forces
    balanced), usually in a few iterations where the pair-at-a-time settle takes one per
    change. Where the changes of one iteration leave a rigid-body motion free, where the
    states return to a set met before (a cycle), or after :data:`MAX_ACTIVE_SET`
    iterations, the settle goes on one pair at a time from the last states that held
    (:func:`settle_step`), which judges what nothing holds. Friction makes the answer
    depend on the path, so it may end in another admissible state than ``"align"``."""
    pairs = prob.pairs
    r0 = prob.r0(factor)
    held = prob.held_values(factor)
    contact = ~pairs.cohesive
    seen = set()
    it = 0
    carried = 0.0
    before, n_changed = None, 0  # the states before the changes not solved yet, how many
    bound = DIVERGING * max(float(np.abs(r0).max(initial=0.0)), 1e-300)
    good = None  # the last states whose slipping forces were within the bound
    with one_blas_thread():
        while it < MAX_ACTIVE_SET:
            it += 1
            sol = prob.solve(ps.state, ps.offset_t, ps.friction_force, r0, held)
            if sol is None:
                if before is not None:  # undo the changes that left a piece free
                    restore_all(ps, before)
                    del history.changes[len(history.changes) - n_changed:]
                break  # the pair-at-a-time settle judges what is free
            before = None
            if not np.isfinite(sol.u).all():
                if good is not None:
                    restore_all(ps, good)
                break
            uscale, fscale, carried = scales(sol, r0, carried)
            state = ps.state
            live = contact | ps.debonded
            closed = live & ((state == STICK) | (state == SLIP))
            slip = state == SLIP
            target = pairs.friction * np.maximum(sol.lam_n, 0.0) * ps.sense
            miss = float((np.abs(ps.friction_force - target) * slip).max(initial=0.0))
            balanced = miss <= tol * fscale
            if float(np.abs(ps.friction_force).max(initial=0.0)) <= bound:
                good = saved_all(ps)
            else:  # the slipping forces diverge: one change at a time from the last sane ones
                log.info("active set: slipping forces beyond %.3g N after %d iterations; one "
                         "change at a time", bound, it)
                if good is not None:
                    restore_all(ps, good)
                break
            over = (state == OPEN) & (-sol.gap / uscale > tol)
            tension = closed & (-sol.lam_n / fscale > tol)
            excess = live & (state == STICK) & (
                (np.abs(sol.lam_t) - pairs.friction * np.maximum(sol.lam_n, 0.0)) / fscale > tol)
            wrong = slip & balanced & (
                (sol.slip_t - ps.slip_ref) * np.sign(sol.lam_t) / uscale > tol)
            # a pair in tension opens, whatever else it does
            excess &= ~tension
            wrong &= ~tension
            _, worst, _ = laws.next_change(state, ps.debonded, sol.gap, sol.lam_n, sol.lam_t,
                                           sol.slip_t, ps.slip_ref, pairs, thickness, uscale,
                                           fscale, tol, reversals=balanced)
            history.gaps.append(max(worst, miss / fscale))
            changing = over | tension | excess | wrong
            if not changing.any():
                if not balanced:
                    ps.friction_force[slip] = target[slip]
                    continue
                debond = laws.next_debonding(state, sol.lam_n, sol.lam_t, pairs, thickness)
                if debond is None:
                    history.per_step.append(it)
                    ps.slip_ref = np.where(ps.state == SLIP, sol.slip_t, ps.slip_ref)
                    return sol, it
                p = debond[0]  # a cohesive pair past its strength, for good
                changing = np.zeros(len(state), dtype=bool)
                changing[p] = True
                new = np.full(len(state), STICK)
            else:
                new = np.select([over, tension, excess, wrong], [STICK, OPEN, SLIP, STICK],
                                default=-1)
            key = (np.where(changing, new, state).tobytes())
            if key in seen:  # back to a set met before: the sets cycle
                break
            seen.add(key)
            before = saved_all(ps)
            idx = np.flatnonzero(changing)
            n_changed = len(idx)
            history.changes.extend(PairChange(step, it, int(p), int(state[p]), int(new[p]),
                                              float("nan")) for p in idx)
            ps.debonded |= changing & (state == BONDED)
            to_stick = changing & (new == STICK)
            ps.offset_t[to_stick] = sol.slip_t[to_stick]
            to_slip = changing & (new == SLIP)
            ps.sense[to_slip] = sense_of(sol.lam_t[to_slip])
            ps.friction_force[to_slip] = (pairs.friction * np.maximum(sol.lam_n, 0.0)
                                          * ps.sense)[to_slip]
            ps.slip_ref[to_slip] = sol.slip_t[to_slip]
            staying = slip & ~changing
            ps.friction_force[staying] = target[staying]
            ps.state = np.where(changing, new, state)
    # the pair-at-a-time settle takes over from the last states that held
    sol, more = settle_step(prob, ps, step, factor, history, tol, max_cycles, thickness)
    history.per_step[-1] += it
    return sol, it + more


def saved_all(ps: PairStates) -> tuple:
    return (ps.state.copy(), ps.debonded.copy(), ps.offset_t.copy(), ps.friction_force.copy(),
            ps.slip_ref.copy(), ps.sense.copy())


def restore_all(ps: PairStates, saved: tuple) -> None:
    ps.state, ps.debonded, ps.offset_t, ps.friction_force, ps.slip_ref, ps.sense = saved


def scales(sol: PairSolution, r0: np.ndarray, carried: float) -> tuple:
    """The scales the laws are judged by: the largest pair displacement, and the largest
    interface force (the reactions with the pairs held, only while the interface carries
    nothing yet), never less than a millionth of ``carried``, the largest the interface
    carried in this step: a pair slipping on a vanishing normal force, the last closed one
    of an unloaded interface, would otherwise judge its friction balance against its own
    vanishing force and never balance. Returns both and the new ``carried``."""
    uscale = max(float(np.abs(sol.u).max(initial=0.0)), 1e-300)
    fscale = max(float(np.abs(sol.lam_n).max(initial=0.0)),
                 float(np.abs(sol.lam_t).max(initial=0.0))) or \
        max(float(np.abs(r0).max(initial=0.0)), 1e-300)
    carried = max(carried, fscale)
    return uscale, max(fscale, 1e-6 * carried), carried


def _saved(ps: PairStates, p: int) -> tuple:
    """What a change of pair ``p`` may set: its state, debonding, sticking offset, slipping
    force, slip start and sense."""
    return (ps.state[p], ps.debonded[p], ps.offset_t[p], ps.friction_force[p], ps.slip_ref[p],
            ps.sense[p])


def _restore(ps: PairStates, p: int, saved: tuple) -> None:
    (ps.state[p], ps.debonded[p], ps.offset_t[p], ps.friction_force[p], ps.slip_ref[p],
     ps.sense[p]) = saved


def _apply(ps: PairStates, sol: PairSolution, pairs, p: int, new: int) -> None:
    """What a pair's change sets besides its state: debonding, the sticking offset, the
    slipping force and where the slip starts."""
    if ps.state[p] == BONDED:
        ps.debonded[p] = True
    if new == STICK:
        ps.offset_t[p] = sol.slip_t[p]
    elif new == SLIP:
        ps.sense[p] = sense_of(sol.lam_t[p])
        ps.friction_force[p] = pairs.friction[p] * max(sol.lam_n[p], 0.0) * ps.sense[p]
        ps.slip_ref[p] = sol.slip_t[p]


def sense_of(force):
    """The sense (+1, -1) of a tangential force; +1 for none."""
    return np.where(np.asarray(force) < 0, -1.0, 1.0)


def step_record(ps: PairStates, sol: PairSolution) -> ContactStep:
    """The pairs at the end of a step, copied."""
    return ContactStep(state=ps.state.copy(), debonded=ps.debonded.copy(), gap=sol.gap.copy(),
                       slip=sol.slip_t.copy(), normal_force=-sol.lam_n.copy(),
                       tangential_force=sol.lam_t.copy())

