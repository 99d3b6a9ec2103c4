"""Contact at one load step by a damped semismooth Newton method on the condensed pair
system (``[solver] contact = "newton"``): every pair changes at once, and the slipping
forces are solved with their own normal forces.

Per pair, with the normal force ``lam_n`` on b (positive in compression), the normal gap
``g`` (positive open), the tangential force ``lam_t`` on b, the slip ``s`` of b from a,
``s_ref`` where the slip stood at the start of the step (for a pair that closes during the
step: where it closes) and ``c = fscale / uscale``, the contact laws are the roots of the
complementarity functions of Hüeber, Stadler & Wohlmuth (2008), here in projection form:

    C_n = lam_n - max(0, lam_n - c g)                                   (open / closed)
    C_t = lam_t - proj_[-b, b](lam_t - c (s - s_ref)),  b = mu max(0, lam_n - c g)

Their semismooth Newton step is an active-set step: a pair is closed where
``lam_n - c g > 0``; a closed pair sticks where ``z = lam_t - c (s - s_ref)`` lies within
``[-b, b]`` and slips otherwise, its force in the sense of ``z``. In 2D, for given sets and
senses, the linearised conditions are the laws themselves: ``g = 0`` on the closed pairs,
``s = s_ref`` on the sticking ones, ``lam_t = mu sense lam_n`` on the slipping ones, no force
on the open ones. So one iteration solves that linear problem exactly: the slipping forces
are unknowns of one non-symmetric system with the displacements
(:meth:`~.problem.PairProblem.solve` with a gain), factorized once per iteration. The
fixed point of ``settle_active_set`` (each slipping force set to mu N of the last iterate)
can diverge where friction forces feed normal forces with a gain above one (a cracked
prism: 1e304 N); this solve cannot.

Globalisation and stopping:

- **stopping:** the iterations end when the solution of the current sets meets every law
  within ``tol`` of its scale (overlap and slip reversal against the largest displacement,
  tension, Coulomb excess and the slipping forces' balance against the largest force): the
  acceptance test of every settle. It is also the hysteresis: pairs whose force or gap is
  within ``tol`` of a set's edge do not keep the iterations going;
- **damping:** the next sets are read at a damped iterate, from the last iterate towards
  the new solution, the step halved (down to :data:`MIN_STEP`) until the sum of squares of
  the complementarity functions falls (Armijo, 1e-4); so many pairs that open at once and
  overlap again one iteration later no longer swing the sets back and forth;
- **a cap on cycles:** the same sets met :data:`MAX_REPEATS` times, or :data:`MAX_NEWTON`
  iterations, end the Newton iterations;
- **fallback:** then, or where the sets leave a rigid-body motion free, the pair-at-a-time
  settle (:func:`~.settle.settle_step`) goes on from the sets that came closest (the
  smallest largest violation), with their slipping forces, and judges what nothing holds.

A large interface (:data:`~.splitting.SPLIT_MIN_PAIRS` pairs or more) starts each step
from the sets a splitting method reaches (:mod:`.splitting`): Newton then polishes them in a
few iterations instead of swinging thousands of pairs at once.

Debonding, which cannot be undone, is decided outside the Newton loop: once the contact
laws hold, the cohesive pair most past its strength debonds (the paper's nodal relaxation,
one pair at a time) and the Newton iterations resume from the sets reached.
"""

from __future__ import annotations

import logging

import numpy as np

from ..threads import one_blas_thread
from . import laws
from .laws import BONDED, OPEN, SLIP, STICK, ContactHistory, PairChange
from .problem import PairProblem, PairSolution
from .settle import PairStates, restore_all, saved_all, scales, settle_step
from .splitting import splitting_start

log = logging.getLogger(__name__)

MAX_NEWTON = 100  # Newton iterations since the step's start or last debonding
MAX_REPEATS = 3  # the same sets met this many times: they cycle
MIN_STEP = 1.0 / 64  # the shortest damped step
# the slipping pairs' regularising spring, of the largest diagonal entry of S, where the
# sets leave a piece free along sliding joints: it shows in the slipping forces' balance
# against mu N as about SPRING x (pair stiffness x slip / largest force), far below tol
SPRING = 1e-11


def coupled_solve(prob: PairProblem, state: np.ndarray, offset_t: np.ndarray,
                  sense: np.ndarray, r0: np.ndarray, held: np.ndarray,
                  spring: float = 0.0) -> PairSolution | None:
    """The pairs under given sets, each slipping pair's tangential force ``mu sense lam_n``
    of its own normal force in the same solve (one non-symmetric system in the
    displacements and the slipping forces: :meth:`~.problem.PairProblem.solve` with a
    gain); None where the sets leave a rigid-body motion free. ``spring``: the slipping
    pairs' regularising stiffness, as a fraction of the largest diagonal entry of S."""
    k = spring * float(np.abs(prob.S.diagonal()).max(initial=0.0)) if spring else 0.0
    return prob.solve(state, offset_t, np.zeros(len(state)), r0, held,
                      gain=prob.pairs.friction * sense, spring=k)


def violations(sol: PairSolution, state: np.ndarray, sense: np.ndarray, ref: np.ndarray,
               live: np.ndarray, friction: np.ndarray, uscale: float,
               fscale: float) -> np.ndarray:
    """Per pair, the scaled violation of its contact laws by the solution of its sets
    (overlap, tension, Coulomb excess, slip along the friction force, and a slipping force
    off mu N): the acceptance test of every settle; -inf where none applies."""
    closed = live & (state != OPEN)
    slip = state == SLIP
    over = np.where(live & (state == OPEN), -sol.gap / uscale, -np.inf)
    tension = np.where(closed, -sol.lam_n / fscale, -np.inf)
    excess = np.where(live & (state == STICK),
                      (np.abs(sol.lam_t) - friction * np.maximum(sol.lam_n, 0.0)) / fscale,
                      -np.inf)
    wrong = np.where(slip, (sol.slip_t - ref) * sense / uscale, -np.inf)
    # the slipping force left off mu N by an inexact solve of the slipping forces
    balance = np.where(slip, np.abs(sol.lam_t - friction * sense * sol.lam_n) / fscale,
                       -np.inf)
    return np.stack([over, tension, excess, wrong, balance]).max(axis=0)


def residual(x: tuple, ref: np.ndarray, live: np.ndarray, friction: np.ndarray,
             c: float) -> np.ndarray:
    """The complementarity functions at ``x = (lam_n, lam_t, gap, slip)``, per pair and
    direction, in force units: ``lam_n - max(0, lam_n - c gap)`` and
    ``lam_t - proj_[-b, b](lam_t - c (slip - ref))`` with ``b = mu max(0, lam_n - c gap)``.
    Zero where the pair meets its laws exactly."""
    lam_n, lam_t, gap, slip = x
    a = lam_n - c * gap
    b = friction * np.maximum(a, 0.0)
    z = lam_t - c * np.where(np.isnan(ref), 0.0, slip - ref)
    out = np.stack([lam_n - np.maximum(a, 0.0), lam_t - np.clip(z, -b, b)])
    return np.where(live, out, 0.0)


def iterate(sol: PairSolution) -> tuple:
    """The pairs' part of a solution that the complementarity functions read."""
    return sol.lam_n, sol.lam_t, sol.gap, sol.slip_t


def sets_at(x: tuple, state: np.ndarray, sense: np.ndarray, ref: np.ndarray,
            live: np.ndarray, friction: np.ndarray, c: float, band: float) -> tuple:
    """The sets (and slipping senses) the iterate ``x = (lam_n, lam_t, gap, slip)`` gives:
    closed where ``a = lam_n - c gap > 0``, sticking where ``z = lam_t - c (slip - ref)``
    lies in the cone ``|z| <= mu a``, slipping in the sense of ``z`` otherwise. A pair
    that closes takes its slip reference where it stands (``ref`` is updated in place).

    Hysteresis: a pair leaves its set only once it is past the set's edge by ``band``
    (force units: tol times the force scale, what the acceptance test lets pass). A pair
    that slips on the cone without moving (its copies tied by its neighbours) has
    ``|z| = mu a`` exactly: read as sticking, its force then exceeded the cone by 2.4%,
    and the shear wall's sets swung between the two for a hundred iterations."""
    lam_n, lam_t, gap, slip_t = x
    a = lam_n - c * gap
    was_open = state == OPEN
    closed = live & np.where(was_open, a > band, a >= -band)
    closing = closed & was_open
    ref[closing] = slip_t[closing]  # it closes where it stands
    z = lam_t - c * np.where(np.isnan(ref), 0.0, slip_t - ref)
    cone = friction * np.maximum(a, 0.0)
    stick = closed & np.where(state == SLIP, np.abs(z) < cone - band,
                              np.abs(z) <= cone + band)
    new = np.where(~live, state, np.where(closed, np.where(stick, STICK, SLIP), OPEN))
    # a slipping pair keeps its sense unless z turned past the band
    keep = (state == SLIP) & (np.abs(z) <= band)
    turned = np.where(z < 0, -1.0, 1.0)
    return new, np.where(new == SLIP, np.where(keep, sense, turned), sense)


def settle_newton(prob: PairProblem, ps: PairStates, step: int, factor: float,
                  history: ContactHistory, tol: float, max_cycles: int,
                  thickness: float) -> tuple[PairSolution, int]:
    """Settle the pairs at this load factor by the damped semismooth Newton method (module
    docstring); returns the pairs' solution and the iterations it took. It ends where
    :func:`~.settle.settle_step` ends: every law within ``tol``, the slipping forces at
    mu N."""
    pairs = prob.pairs
    # a large interface starts from the sets a splitting method reaches (splitting.py)
    history.splitting_per_step.append(splitting_start(prob, ps, factor))
    r0 = prob.r0(factor)
    held = prob.held_values(factor)
    live = ~pairs.cohesive | ps.debonded
    mu = pairs.friction
    # where each closed pair's slip stood at the start of the step (a pair that closes
    # during the step: where it closes); sticking holds it there, slipping runs from it
    ref = np.where(ps.state == SLIP, ps.slip_ref, ps.offset_t)
    ref[ps.state == OPEN] = np.nan
    # the sense of each slipping pair's force on b (its slip runs the other way)
    sense = ps.sense.copy()
    it = 0
    carried = 0.0
    seen = {}
    run = 0  # the iteration the current Newton run started after
    x = None  # the damped iterate (lam_n, lam_t, gap, slip)
    # where a first step with no solution is shortened from: the last step's iterate, which
    # met every law (damping every first step from it took 3-10 times more iterations)
    anchor = ps.last
    best = (np.inf, saved_all(ps), len(history.changes))  # the closest sets, to hand over
    # the last damped step: from, towards, its length; the c and violations it was read with
    last = None
    state_old, sense_old = ps.state.copy(), sense.copy()  # the sets it was taken from
    mark = len(history.changes)  # where the changes to the current sets begin
    with one_blas_thread():
        while it < max_cycles and it - run < MAX_NEWTON:
            it += 1
            offset = np.where(np.isnan(ref), 0.0, ref)
            tangent = np.where(ps.state == BONDED, ps.offset_t, offset)
            sol = coupled_solve(prob, ps.state, tangent, sense, r0, held)
            if sol is None or not np.isfinite(sol.u).all():
                # a piece the sets leave free only along sliding joints: it takes the
                # position of least energy of a spring far too weak to show in the laws
                sol = coupled_solve(prob, ps.state, tangent, sense, r0, held, SPRING)
                if sol is not None:
                    log.debug("newton: step %d, iteration %d: a piece held by sliding "
                              "joints alone", step, it)
            if sol is None or not np.isfinite(sol.u).all():
                # the sets leave a piece free (every pair of a brick open or slipping): read
                # them again at half the last damped step, until that step is too short
                if last is None or last[2] <= MIN_STEP:
                    log.info("newton: step %d, iteration %d: the sets hold no solution; one "
                             "change at a time from the closest sets met", step, it)
                    break
                x_old, hat, alpha, c, v, band = last
                alpha *= 0.5
                x = tuple(a + alpha * (b - a) for a, b in zip(x_old, hat))
                last = (x_old, hat, alpha, c, v, band)
                del history.changes[mark:]
                new, sense = sets_at(x, state_old, sense_old.copy(), ref, live, mu, c, band)
                history.changes.extend(PairChange(step, it, int(q), int(state_old[q]),
                                                  int(new[q]), float(v[q]))
                                       for q in np.flatnonzero(new != state_old))
                ps.state = new
                log.debug("newton: step %d, iteration %d: the sets hold no solution; step "
                          "%.3g", step, it, alpha)
                continue
            uscale, fscale, carried = scales(sol, r0, carried)
            v = violations(sol, ps.state, sense, ref, live, mu, uscale, fscale)
            worst = max(float(v.max(initial=0.0)), 0.0)
            history.gaps.append(worst)
            # the sets as the one-at-a-time settle would carry them: the sticking offsets,
            # the slipping forces and senses of this solve
            ps.offset_t = np.where(ps.state == STICK, offset, ps.offset_t)
            ps.friction_force = np.where(ps.state == SLIP, sol.lam_t, ps.friction_force)
            ps.sense = np.where(ps.state == SLIP, sense, ps.sense)
            ps.slip_ref = np.where(ps.state == SLIP, ref, ps.slip_ref)
            if worst < best[0]:
                best = (worst, saved_all(ps), len(history.changes))
            if worst <= tol:
                debond = laws.next_debonding(ps.state, sol.lam_n, sol.lam_t, pairs, thickness)
                if debond is None:
                    ps.friction_force = np.where(ps.state == SLIP, sol.lam_t, 0.0)
                    ps.slip_ref = np.where(ps.state == SLIP, sol.slip_t, ps.slip_ref)
                    ps.last = iterate(sol)
                    history.per_step.append(it)
                    return sol, it
                p = debond[0]  # a cohesive pair past its strength, for good
                history.changes.append(PairChange(step, it, p, BONDED, STICK, debond[1]))
                ps.debonded[p] = live[p] = True
                ps.state[p] = STICK
                ref[p] = sol.slip_t[p]
                x, seen, run, last = None, {}, it, None
                anchor = iterate(sol)  # it meets every law but that pair's strength
                best = (np.inf, saved_all(ps), len(history.changes))
                continue
            # the damped step: from the last iterate towards this solution, as far as the
            # complementarity residual falls
            c = fscale / uscale
            hat = iterate(sol)
            alpha = 1.0
            x_old = x
            if x is not None:
                phi0 = float((residual(x, ref, live, mu, c) ** 2).sum())
                while alpha > MIN_STEP:
                    trial = tuple(a + alpha * (b - a) for a, b in zip(x, hat))
                    if (residual(trial, ref, live, mu, c) ** 2).sum() <= \
                            (1.0 - 1e-4 * alpha) * phi0:
                        break
                    alpha *= 0.5
                x = tuple(a + alpha * (b - a) for a, b in zip(x, hat))
            else:
                x = hat
            # a first step is shortened back towards the anchor, if any
            x_old = anchor if x_old is None else x_old
            last = None if x_old is None else (x_old, hat, alpha, c, v, tol * fscale)
            state_old, sense_old = ps.state.copy(), sense.copy()
            band = tol * fscale
            new, sense = sets_at(x, ps.state, sense, ref, live, mu, c, band)
            if alpha < 1.0 and (new == state_old).all() and \
                    (sense[new == SLIP] == sense_old[new == SLIP]).all():
                # the damped iterate keeps the sets whose solution breaks a law: it would
                # only creep towards that solution, so read the sets at the solution itself
                new, sense = sets_at(hat, state_old, sense_old.copy(), ref, live, mu, c, band)
            key = (new.tobytes(), sense[new == SLIP].tobytes())
            seen[key] = seen.get(key, 0) + 1
            log.debug("newton: step %d, iteration %d: largest violation %.3g, step %.3g; "
                      "%d open, %d stick, %d slip", step, it, worst, alpha,
                      int((new == OPEN).sum()), int((new == STICK).sum()),
                      int((new == SLIP).sum()))
            if seen[key] > MAX_REPEATS:
                log.info("newton: step %d: the sets cycle; one change at a time from the "
                         "closest sets met", step)
                break
            changed = np.flatnonzero(new != ps.state)
            mark = len(history.changes)
            history.changes.extend(PairChange(step, it, int(q), int(ps.state[q]), int(new[q]),
                                              float(v[q])) for q in changed)
            ps.state = new
    # the pair-at-a-time settle takes over from the sets that came closest (their slipping
    # forces balance; sticking pairs hold the step's start)
    restore_all(ps, best[1])
    del history.changes[best[2]:]
    sol, more = settle_step(prob, ps, step, factor, history, tol, max_cycles, thickness)
    ps.last = iterate(sol)
    history.per_step[-1] += it
    return sol, it + more
