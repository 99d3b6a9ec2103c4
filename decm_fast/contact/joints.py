"""Softening pairs at one load step: Lourenco-Rots joints (and any :class:`~.pair_laws.
PairLaws` softening pair) settled by Newton's method on the condensed pair system.

The structure is condensed onto its pairs once (:class:`~.problem.PairProblem`: every
element factorization is kept between iterations and load steps). Each pair is either

- **tied** (both directions): a rigid joint (no ``stiffness``) that has not yet yielded; its
  tractions are the ties' forces, checked against the law's tension cut-off and Coulomb
  surface once the step has converged. Those past a surface by more than ``tol`` leave
  their ties together and the iterations go on: the joint is rigid until it yields, as the
  brittle joints are;
- **a spring**: a compliant joint (``stiffness = {normal, shear}``) from the start, or a
  rigid one once it has yielded, with the elastic stiffness :data:`PENALTY` times the
  largest diagonal entry of S over its area (so the elastic part of its jump is under
  1/PENALTY of its elements' own displacement): its tractions are the return mapping of
  the law (``kernels/joints.py``) at its jumps, from the history of the step's start.
- **a closed face** (a crack face or contact pair in compression): its normal tied, its
  tangent tied where it sticks or its force ``mu lam_n`` of its own normal force where it
  slips, in the same linear solve; its cohesive shear a spring (:mod:`.face_contact`:
  the faces' contact sets, changed once the springs have converged). The opening control
  keeps the penalty contact of :mod:`.face_law` for faces.

One Newton iteration linearises every spring at the current jumps (its tangent, by
central differences of the return mapping) and solves the pair system with those springs
added to S (:meth:`~.problem.PairProblem.solve_linear`, one LU of the reduced pair
system: a softening tangent makes it indefinite). It stops where the law at the new jumps
equals its linearisation within ``tol`` of the force scale (the residual of the pair
system, which the linear solve meets exactly).

Snap-back: the sign of the reduced system's determinant is read at every iteration. A
converged step whose determinant is negative has passed a limit point of the controlled
structure, and so has a step whose iterations do not converge after meeting one with its
last pattern of ties (the first iterate after a tie leaves, overloaded, says nothing): either is
a :class:`~decm_fast.errors.ConvergenceError` naming the step and the snap-back, never a
jump returned as the curve.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import ConvergenceError, Failure
from ..kernels import joint_tractions
from .face_contact import MAX_ROUNDS, FaceSets, closed_shear, contact_tractions, slipping_forces
from .face_law import face_excess, face_law, yield_weights
from .laws import BONDED, OPEN, SLIP, STICK, ContactHistory, force_ratios
from .pair_laws import FACE, JOINT, PairLaws
from .problem import PairProblem, PairSolution

log = logging.getLogger(__name__)

MAX_ITER = 40  # Newton iterations of one solve with one pattern of ties
MAX_CUTS = 6  # halvings of a step that does not converge
# a rigid joint's elastic stiffness once it has yielded, as a multiple of the largest
# diagonal entry of S per its area: the LU of the pair system stays far from its precision
PENALTY = 1e3
MIN_STEP = 1.0 / 256  # the shortest damped Newton step


def spring_stiffness(prob: PairProblem, laws: PairLaws) -> tuple[np.ndarray, np.ndarray]:
    """``kn``, ``ks`` per pair (N/m^3): the law's, or the penalty of a rigid pair."""
    diag = float(np.abs(prob.S.diagonal()).max(initial=1.0))
    penalty = PENALTY * diag / laws.area
    return (np.where(np.isfinite(laws.kn), laws.kn, penalty),
            np.where(np.isfinite(laws.ks), laws.ks, penalty))


def jump_operator(prob: PairProblem, springs: np.ndarray) -> sp.csr_matrix:
    """``B`` (2 m x n): the jumps ``(w_n, w_t)`` of the ``springs`` pairs from the pair
    system's unknowns, rows ``2q`` (opening along the pair normal) and ``2q + 1`` (slip
    of b from a)."""
    p = np.flatnonzero(springs)
    m = len(p)
    s = prob.pairs.sign[p]
    rows = np.concatenate([2 * np.arange(m)] * 2 + [2 * np.arange(m) + 1] * 2)
    cols = np.concatenate([prob.bn[p], prob.an[p], prob.bt[p], prob.at[p]])
    vals = np.concatenate([s, -s, np.ones(m), -np.ones(m)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(2 * m, prob.n))


def law_at(laws: PairLaws, start: dict, kn, ks, p: np.ndarray, w_n, w_t, extend=False):
    """The tractions ``(n, 6)`` (sigma, tau and the history after them: a joint's
    kappa_1, kappa_2, wp_n, wp_t; a face's delta_max in the third column) and tangents
    ``(n, 4)`` of the pairs ``p`` at the jumps, from the history ``start``; ``extend``:
    the faces on their open branch (:func:`~.face_law.face_law`)."""
    m = len(p)
    out, tangent = np.zeros((m, 6)), np.zeros((m, 4))
    face = laws.kind[p] != JOINT  # faces, and contact pairs (face_law: faces cut through)
    if face.any():
        ext = extend if np.ndim(extend) == 0 else extend[face]
        out[face], tangent[face] = face_law(laws, start, kn, p[face], w_n[face], w_t[face], ext)
    if face.all():
        return out, tangent
    j = p[~face]
    o, t = np.zeros((len(j), 6)), np.zeros((len(j), 4))
    c = np.ascontiguousarray
    joint_tractions(c(laws.curve[j]), c(laws.f_t[j]), c(laws.G_F[j]), c(laws.cohesion[j]),
                    c(laws.G_F_II[j]), c(laws.friction[j]), c(laws.residual_friction[j]),
                    c(kn[j]), c(ks[j]), c(start["kappa_1"][j]), c(start["kappa_2"][j]),
                    c(start["wp_n"][j]), c(start["wp_t"][j]), c(w_n[~face]), c(w_t[~face]),
                    o, t)
    out[~face], tangent[~face] = o, t
    return out, tangent


def yield_excess(laws: PairLaws, start: dict, sol: PairSolution, tied: np.ndarray):
    """Per tied pair, how far its ties' tractions lie past the law's surfaces, relative to
    the strength (a joint's tension cut-off and Coulomb at the step's start, a face's
    effective traction, a brittle pair's strength ratio); -inf elsewhere."""
    sigma = -sol.lam_n / laws.area  # tension positive
    tau = np.abs(sol.lam_t) / laws.area
    with np.errstate(invalid="ignore", divide="ignore"):  # each kind reads its own columns
        f1 = (sigma - laws.f_t) / laws.f_t
        f2 = np.where(np.isfinite(laws.cohesion),
                      (tau + sigma * laws.friction - laws.cohesion) / laws.cohesion, -np.inf)
        excess = np.where(laws.kind == FACE, face_excess(laws, sigma, tau), np.fmax(f1, f2))
        brittle = force_ratios(sol.lam_n, sol.lam_t, laws.area, laws.f_t, laws.cohesion,
                               laws.mohr_coulomb, laws.friction) - 1.0
    excess = np.where(laws.brittle, np.nan_to_num(brittle, nan=-np.inf), excess)
    return np.where(tied, excess, -np.inf)


def settle_joints(prob: PairProblem, ps, step: int, factor: float, history: ContactHistory,
                  tol: float, max_cycles: int, thickness: float,
                  laws: PairLaws | None = None) -> tuple[PairSolution, int]:
    """Settle the softening pairs at this load factor (module docstring); ``laws``: the
    pairs' laws (default: ``prob.laws``), whose history is written once the step has
    converged. Returns the pairs' solution (forces of the springs included) and the
    Newton iterations it took.

    A step whose Newton iterations do not converge is cut: the pairs are settled at
    factors between the last one settled and this one, from half the step down to
    1/2^:data:`MAX_CUTS` of it, each from the history the one before left (the curve is
    then followed more finely; the step's result is at its own factor as always).

    Raises
    ------
    ConvergenceError
        When even the shortest cut does not converge, or a converged state has passed a
        limit point (snap-back), naming the step.
    """
    laws = prob.laws if laws is None else laws
    if ps.joint_history is not None and len(ps.joint_history["kappa_1"]) == len(laws):
        laws.commit(ps.joint_history)  # the pairs' own record (a resumed run's)
    last = ps.factor
    at, length, total, cuts = last, factor - last, 0, 0
    snapped = False
    while True:
        target = min(at + length, factor) if cuts else factor
        try:
            sol, it = settle_at(prob, ps, laws, step, target, history, tol, max_cycles)
        except ConvergenceError as e:
            if e.reason != Failure.MAX_CYCLES:
                raise
            snapped = snapped or "snaps back" in str(e)
            if cuts >= MAX_CUTS:
                raise ConvergenceError(
                    f"step {step} (factor {factor:.6g}): the softening joints did not "
                    f"converge even with the step cut to 1/{2 ** MAX_CUTS}, past factor "
                    f"{at:.6g}" + ("; the pair system's determinant turned negative: the "
                                   "curve snaps back under the scene's control there, and a "
                                   "jump would not be the curve" if snapped else ""),
                    history, Failure.MAX_CYCLES) from None
            total += MAX_ITER
            cuts += 1
            length = (factor - last) / 2 ** cuts
            log.info("joints: step %d: cut to 1/%d of the step at factor %.6g", step,
                     2 ** cuts, at)
            continue
        total += it
        ps.factor = at = target
        ps.joint_history = laws.history()
        if at >= factor:
            history.per_step.append(total)
            return sol, total


def settle_at(prob: PairProblem, ps, laws: PairLaws, step: int, factor: float,
              history: ContactHistory, tol: float,
              max_cycles: int) -> tuple[PairSolution, int]:
    """One Newton solve of the softening pairs at ``factor`` from the history of the last
    factor settled (:func:`settle_joints`)."""
    r0, held = prob.r0(factor), prob.held_values(factor)
    start = laws.history()
    kn, ks = spring_stiffness(prob, laws)
    tied = laws.rigid & ~start["yielded"]
    offset = np.zeros(len(laws))
    # from the last step's pairs (none, or another pair problem's after a remesh: zero)
    u = ps.u.copy() if ps.u is not None and len(ps.u) == prob.n else np.zeros(prob.n)
    fscale = max(float(np.abs(r0).max(initial=0.0)),
                 float((laws.area * np.where(np.isfinite(laws.f_t), laws.f_t, 0.0)).max()),
                 1e-300)
    negative = None  # the first iteration of these ties whose determinant was negative
    state = Linearised(prob, laws, start, kn, ks, r0, held, offset)
    sets = FaceSets.start(laws, start, ps.state, tied, prob.pairs.sign * (u[prob.bn] -
                                                                           u[prob.an]))
    now = state.at(u, tied, sets)
    it, since, rounds, seen, project, single, cycle = 0, 0, 0, {}, False, False, ""
    # the iterations are capped per pattern of ties: each release starts the count again
    # (a new crack's faces leave their ties one by one, a few iterations each), and a tie
    # leaves once, so the solve is bounded by the ties' number times the cap; the faces'
    # contact sets change at most MAX_ROUNDS times per pattern of ties
    while since < min(MAX_ITER, max_cycles):
        it += 1
        since += 1
        ties = state.ties(tied, sets)
        sol, sign = prob.solve_linear(*ties.pattern, *springs_linear(laws, now, u), r0, held,
                                      slip=ties.slip, gain=ties.gain)
        if sol is None:
            raise ConvergenceError(f"step {step}: the softening pair system is singular at "
                                   f"Newton iteration {it}", history, Failure.UNRESTRAINED)
        if sign < 0 and negative is None:
            negative = it
        du = sol.u - u
        if project:  # the first solve of new sets: its ties hold, the last iterate's do not
            alpha, trial, project = 1.0, state.at(sol.u, tied, sets), False
        else:  # the damped step: as far along the Newton direction as the residual falls
            alpha, trial = damped(lambda a, du=du: state.at(u + a * du, tied, sets), now)
        if alpha is None:
            # no shorter step descends: the tangent was taken on a surface. Along the
            # springs' elastic stiffness the return mapping contracts (a pair that
            # unloads elastically from a surface); where that does not descend either, the
            # full Newton step (a pair taken as elastic while it loads plastically lands
            # inside its branch)
            el, _ = prob.solve_linear(*ties.pattern,
                                      *springs_linear(laws, now, u, (kn, ks)), r0, held,
                                      slip=ties.slip, gain=ties.gain)
            if el is not None:
                de = el.u - u
                alpha, trial = damped(lambda a, de=de: state.at(u + a * de, tied, sets), now)
            if alpha is not None:
                sol, du = el, de
            else:
                alpha, trial = 1.0, state.at(sol.u, tied, sets)
        u, now = u + alpha * du, trial
        merit = now.merit
        history.gaps.append(merit / fscale)
        log.debug("joints: step %d, iteration %d: residual %.3g, step %.3g, %d tied, %d "
                  "closed, det %+d", step, it, merit / fscale, alpha, int(tied.sum()),
                  int(sets.closed.sum()), sign)
        if alpha < 1.0 or merit > tol * fscale:
            continue
        uscale = max(float(np.abs(u).max(initial=0.0)), 1e-300)
        changed = sets.update(laws, sol.gap, sol.slip_t, sol.lam_n, sol.lam_t, ~tied,
                              tol * fscale, tol * uscale, single)
        if changed:
            rounds += 1
            seen[sets.key()] = seen.get(sets.key(), 0) + 1
            if seen[sets.key()] > 2 and sets.demote():
                # they cycle one at a time too: the faces that changed twice keep the
                # penalty contact from now on (at a junction, ties that two closed faces
                # make redundant for the third)
                seen, single = {}, False
                log.debug("joints: step %d: %d faces keep the penalty contact", step,
                          int(sets.penalty.sum()))
            elif rounds > MAX_ROUNDS or seen[sets.key()] > 2:
                cycle = (f"; the crack faces' contact sets changed {rounds - 1} times"
                         if rounds > MAX_ROUNDS else
                         "; the crack faces' contact sets cycle, changed one at a time too")
                break
            # sets met before: from them on, one face at a time
            single = single or seen.get(sets.key(), 0) > 1
            log.debug("joints: step %d: %d faces change their contact sets", step, changed)
            since, project = 0, True
            now = state.at(u, tied, sets)
            continue
        over = yield_excess(laws, start, sol, tied)
        if (over > tol).any():
            # past the law: the tie most past it leaves, and the structure settles again
            # before the next is judged (releasing all of them at once releases some that
            # the first one's softening would unload, and Newton then finds no way back)
            worst = int(np.argmax(over))
            tied[worst] = False
            yields = np.arange(len(tied)) == worst
            yield_weights(laws, sol.lam_n, yields)
            sets.released(laws, yields, sol.lam_n)
            # an overloaded tie's determinant says nothing; the sets' count starts again
            since, negative, rounds, seen, single = 0, None, 0, {}, False
            log.debug("joints: step %d: a tie yields (%d past the law)", step,
                      int((over > tol).sum()))
            now = state.at(u, tied, sets)
            continue
        if sign < 0:
            raise ConvergenceError(
                f"step {step} (factor {factor:.6g}): the curve snaps back under the scene's "
                f"control (the softening pair system's determinant is negative at the "
                f"converged state): no neighbouring equilibrium follows the curve, and a "
                f"jump would not be the curve; use smaller steps before it or an "
                f"indirect control", history, Failure.DIVERGED)
        contact_tractions(sets, laws, now.p, now.out, sol)
        finish(laws, start, ps, sol, now.p, now.out, tied)
        sets.mark(ps.state)
        ps.u = u.copy()
        return sol, it
    snap = "" if negative is None else (
        f"; the pair system's determinant turned negative at iteration {negative}: the "
        f"curve snaps back under the scene's control")
    raise ConvergenceError(f"step {step} (factor {factor:.6g}): the softening joints did not "
                           f"converge in {it} Newton iterations{snap}{cycle}", history,
                           Failure.MAX_CYCLES)


def springs_linear(laws: PairLaws, now: Evaluation, u: np.ndarray,
                   stiffness: tuple | None = None) -> tuple[sp.csr_matrix, np.ndarray]:
    """The spring pairs' law linearised about ``u`` as the pair system takes it
    (``S_add``, ``r_add`` of :meth:`~.problem.PairProblem.solve_linear`): their tangent
    times their area, or with ``stiffness`` (``kn``, ``ks`` per pair) their elastic one."""
    p, B, out = now.p, now.B, now.out
    A2 = np.repeat(laws.area[p], 2)
    if stiffness is None:
        D = now.D
    else:
        D = np.zeros((len(p), 4))
        D[:, 0], D[:, 3] = stiffness[0][p], stiffness[1][p]
    blocks = A2.reshape(-1, 2)[:, :, None] * D.reshape(-1, 2, 2)
    K = sp.block_diag(list(blocks), format="csr") if len(p) else sp.csr_matrix((0, 0))
    f0 = A2 * out[:, :2].ravel() - K @ (B @ u)
    return (B.T @ K @ B).tocsr(), B.T @ f0


def damped(evaluate, now: Evaluation):
    """The Armijo step along a direction: ``(alpha, evaluate(alpha))`` for the longest
    ``alpha`` from 1, halved down to :data:`MIN_STEP`, that lowers the merit enough;
    ``(None, None)`` where none does, the shortest included: the shortest step that lowers
    the merit by less than Armijo's share is no step. Taken again and again (from a state
    already converged, whose merit round-off cannot lower: a released brittle tie that
    carried next to nothing), it never ended the solve."""
    alpha = 1.0
    trial = evaluate(alpha)
    while trial.merit > (1.0 - 1e-4 * alpha) * now.merit and alpha > MIN_STEP:
        alpha *= 0.5
        trial = evaluate(alpha)
    if trial.merit > (1.0 - 1e-4 * alpha) * now.merit:
        return None, None
    return alpha, trial


@dataclass
class Linearised:
    """What one step's Newton iterations read: the pair problem, the laws from the step's
    start, the springs' stiffnesses, the loads and held values at the step's factor."""

    prob: PairProblem
    laws: PairLaws
    start: dict
    kn: np.ndarray
    ks: np.ndarray
    r0: np.ndarray
    held: np.ndarray
    offset: np.ndarray

    def ties(self, tied: np.ndarray, sets: FaceSets | None) -> Ties:
        """The linear solve's ties and slipping forces: the tied pairs', and the closed
        faces' of ``sets`` (:mod:`.face_contact`)."""
        if sets is None:
            return Ties((tied, tied, self.offset), None, None)
        return Ties((tied | sets.closed, tied | sets.stick,
                     np.where(sets.stick, sets.ref, self.offset)),
                    sets.slip, sets.gain(self.laws))

    def at(self, u, tied, sets: FaceSets | None = None) -> Evaluation:
        """The spring pairs at ``u``: the law's tractions and tangents there, and the norm
        of the forces left out of equilibrium on the free tie groups (the springs' forces
        from the law, the slipping faces' from their normal forces; Newton's direction
        descends on it). ``sets``: the faces' contact sets (:mod:`.face_contact`); None:
        their contact a penalty (:mod:`.face_law`)."""
        p = np.flatnonzero(~tied)
        B = jump_operator(self.prob, ~tied)
        w = B @ u
        w_n, w_t = w[0::2], w[1::2]
        extend = False if sets is None else ~sets.penalty[p]
        out, D = law_at(self.laws, self.start, self.kn, self.ks, p, w_n, w_t, extend)
        ties = self.ties(tied, sets)
        if sets is not None and sets.closed.any():
            c = sets.closed[p]
            out[c], D[c] = closed_shear(self.laws, self.start, self.kn, p[c], w_t[c])
        R = self.prob.S @ u + self.r0 + B.T @ (np.repeat(self.laws.area[p], 2) *
                                               out[:, :2].ravel())
        if ties.slip is not None:
            R = slipping_forces(self.prob, *ties.pattern, ties.slip, ties.gain, R)
        free = self.prob.free_residual(*ties.pattern, self.held, R)
        return Evaluation(float(np.sqrt(free @ free)), p, B, out, D)


@dataclass(frozen=True)
class Ties:
    """What a linear solve ties (``pattern``: the normals, the tangents and their offsets)
    and the slipping faces with their gains (None: none)."""

    pattern: tuple
    slip: np.ndarray | None
    gain: np.ndarray | None


@dataclass(frozen=True)
class Evaluation:
    """The spring pairs at one iterate (:meth:`Linearised.at`)."""

    merit: float
    p: np.ndarray
    B: sp.csr_matrix
    out: np.ndarray
    D: np.ndarray


def finish(laws: PairLaws, start: dict, ps, sol: PairSolution, p: np.ndarray,
           new: np.ndarray, tied: np.ndarray) -> None:
    """Write the converged step: the history, the springs' forces into ``sol``, and the
    pairs' states (bonded: tied; stick: elastic; slip / open: softening in shear /
    tension)."""
    values = {k: v.copy() for k, v in start.items()}
    face = laws.kind[p] != JOINT  # faces and contact pairs
    for j, k in enumerate(("kappa_1", "kappa_2", "wp_n", "wp_t")):
        values[k][p[~face]] = new[~face, 2 + j]
    cut = laws.kind[p] == FACE  # a contact pair has no opening history
    values["delta_max"][p[cut]] = new[cut, 2]
    values["wp_t"][p[face]] = new[face, 5]
    values["yielded"] = ~tied & laws.rigid | start["yielded"]
    laws.commit(values)
    A = laws.area[p]
    sol.lam_n[p] = -A * new[:, 0]  # compression positive, on b
    sol.lam_t[p] = -A * new[:, 1]  # the force on b resists the slip
    state = np.full(len(laws), BONDED)
    soft_n = (values["kappa_1"] > start["kappa_1"]) | (values["delta_max"] > start["delta_max"])
    soft_t = values["wp_t"] != start["wp_t"]
    state[p] = STICK
    state[soft_t & ~tied] = SLIP
    state[soft_n & ~tied] = OPEN
    # a face: open while not in compression, else sticking or slipping by Coulomb (its
    # wp_t follows the slip while open, so its change tells nothing there)
    f = p[face]
    state[f] = np.where(new[face, 0] >= 0, OPEN, np.where(soft_t[f], SLIP, STICK))
    ps.state = state
    ps.debonded = ~tied


def inelastic_advance(laws: PairLaws, start: dict, p: np.ndarray,
                      out: np.ndarray) -> np.ndarray:
    """Per pair (rows ``2q``, ``2q + 1``, as the jumps), the inelastic part of a step's
    advance, from the law's history: a joint's plastic opening and slip, a face's largest
    opening and its friction slip; zero for the tied pairs and the elastic ones."""
    d = np.zeros(2 * len(laws))
    joint = laws.kind[p] == JOINT
    q = p[joint]
    d[2 * q] = out[joint, 4] - start["wp_n"][q]
    d[2 * q + 1] = out[joint, 5] - start["wp_t"][q]
    q = p[~joint]
    cut = laws.kind[q] == FACE  # a contact pair has no opening history
    with np.errstate(invalid="ignore"):  # a free face's opening history is inf
        d[2 * q[cut]] = out[~joint, 2][cut] - start["delta_max"][q[cut]]
    d[2 * q + 1] = out[~joint, 5] - start["wp_t"][q]
    return np.where(np.isfinite(d), d, 0.0)
