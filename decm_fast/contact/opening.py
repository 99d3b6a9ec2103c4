"""The indirect control of the softening joints (``[steps] control = { kind = "opening",
increment = ... }``): the load factor is an unknown of each step, and the step advances the
joints' jumps instead, arc-length style.

The jumps ``w`` of every pair (its opening and slip, one vector of 2 per pair) are linear in
the pair system's unknowns, ``w = J u``. A step from the jumps ``w0`` of the last step's end
solves the equilibrium of :mod:`.joints` together with Crisfield's linearised constraint

    ``c . (J u - w0) = increment``,  ``c = d / |d|``,

``d`` the inelastic part of the jumps' advance of the step before: the plastic opening and
slip of the joints that softened in it, the faces' largest opening and friction slip
(:func:`~.joints.inelastic_advance`; where nothing softened, the whole advance; the first
step: the jumps' growth per unit load factor at the start, so that the load first rises).
Along the whole advance, which the elastic pairs' jumps share, the control turned back on
the wall J6D: the structure unloaded and was pushed the other way, its elastic jumps still
"advancing"; a softened pair's jump grows only by softening on. Each Newton iteration
solves the pair system at the current factor for two right-hand sides with one LU (the
residual's and the load's rate, :meth:`~.problem.PairProblem.solve_linear`), and the
constraint, linear in ``u``, gives the factor's change exactly. Past a limit point the
factor falls while the jumps go on advancing along ``d``: the curve is followed through
the snap-back that the displacement control refuses (:func:`~.joints.settle_joints`).

A step whose iterations do not converge is taken again with half the increment, down to
the floor of :class:`CrackControl` (1/:data:`STALL` of the first increment; at least
1/2^:data:`~.joints.MAX_CUTS` of it); a step that would pass the full load (factor 1) is
settled at the full load by the scene's own control instead, which ends the run.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError, Failure, UnsupportedError
from .joints import MAX_CUTS, MAX_ITER, Linearised, damped, finish, inelastic_advance, \
    jump_operator, settle_at, spring_stiffness, springs_linear, yield_excess
from .face_law import yield_weights
from .laws import ContactHistory
from .pair_laws import CONTACT, PairLaws
from .pair_memory import same_points
from .problem import PairProblem, PairSolution

log = logging.getLogger(__name__)

# a tied pair this close to its surface (relative excess) yields at the first controlled
# step: the elastic step before ends with it on the surface
ONSET = 1e-6
FEW = 4  # Newton iterations of a step under which the next step's advance doubles
STALL = 2 ** 12  # the shortest advance a cut takes, as a fraction of the first increment


@dataclass
class OpeningStep:
    """One step under the opening control: the pairs' solution, the Newton iterations, the
    load factor it reached and the jumps' advance it took (m, along the last direction)."""

    solution: PairSolution
    iterations: int
    factor: float
    advance: float


@dataclass
class Advanced:
    """A converged step of :func:`advance_at`, not yet written to the pairs' history."""

    solution: PairSolution
    iterations: int
    factor: float
    u: np.ndarray
    start: dict
    springs: np.ndarray  # the pairs the law acts on (not tied)
    out: np.ndarray  # their tractions and history after the step
    tied: np.ndarray


@dataclass(frozen=True)
class Jumps:
    """The pairs' jumps after a solve of load step ``step`` (two entries per pair: the twin
    pairs' then the face pairs'), at the pairs' places then (the twin pairs'
    :func:`~.pair_memory.twin_points`, the face pairs' points)."""

    step: int
    twin_points: np.ndarray
    face_points: np.ndarray
    w: np.ndarray
    every: np.ndarray | None = None  # every pair's, the controlled or not

    def at(self, twin_points: np.ndarray, face_points: np.ndarray, tol: float,
           every: bool = False) -> np.ndarray:
        """The jumps at the pairs now (``every``: of every pair, else of the controlled
        ones): a pair at the place of one then takes its jumps, a new one (a face a
        remesh added) none."""
        n_t = len(self.twin_points)
        last = (self.every if every else self.w).reshape(-1, 2)
        out = np.zeros((len(twin_points) + len(face_points), 2))
        j, on = same_points(twin_points, self.twin_points, tol)
        out[:len(twin_points)][on] = last[:n_t][j[on]]
        j, on = same_points(face_points, self.face_points, tol)
        out[len(twin_points):][on] = last[n_t:][j[on]]
        return out.ravel()


@dataclass
class CrackControl:
    """The opening control of a cracking run with cohesive faces: the next step's advance
    (``increment``), the largest and the shortest it may take, and the pairs' jumps after
    the solves (:meth:`observe`): at the end of the last steps (``ends``), after the last
    solve (``latest``) and after the first solve of its step (``first``).

    A step's first solve advances the jumps by the increment along the last step's advance
    (:meth:`advance`), carried to the pairs by place, so that a step after a remesh advances
    along it too. The step's cracks then grow at the advance it reached: each solve after a
    change holds the jumps' advance over the step at the first solve's (:meth:`hold`), and
    the factor falls as the cracks weaken the structure, where under the scene's control a
    solve at the step's factor would find no equilibrium (the snap-back of a crack that
    runs)."""

    increment: float
    largest: float
    floor: float
    ends: list = field(default_factory=list)
    latest: Jumps | None = None
    first: Jumps | None = None
    elastic: bool = False  # the step elastic to the first yield has been taken

    @classmethod
    def of(cls, control) -> CrackControl:
        """The control of ``[steps] control`` (a :class:`~decm_fast.scene.Control`)."""
        return cls(control.increment, control.max_increment or control.increment,
                   control.increment / STALL)

    def observe(self, jumps: Jumps) -> None:
        """Every solve's jumps: the last solve of a step is that step's end."""
        if self.latest is None or self.latest.step < jumps.step:
            if self.latest is not None:
                self.ends = [*self.ends[-1:], self.latest]
            self.first = jumps
        self.latest = jumps

    def _ended(self, step: int) -> list:
        """The ends of the (up to two) steps before ``step``."""
        return [e for e in [*self.ends, self.latest] if e is not None and e.step < step][-2:]

    def direction(self, step: int, twin_points: np.ndarray, face_points: np.ndarray,
                  tol: float) -> np.ndarray | None:
        """The advance of the step before ``step`` at the pairs now (class docstring); None
        where nothing moved yet."""
        ends = self._ended(step)
        if len(ends) < 2:  # the first step (after the constant loads' solve at factor 0)
            return np.zeros(2 * (len(twin_points) + len(face_points))) \
                if ends and self.elastic else None
        d = ends[-1].at(twin_points, face_points, tol) - ends[-2].at(twin_points, face_points,
                                                                     tol)
        # at rest: settle_opening first takes the load elastically to the first yield
        return d if np.any(d) or self.elastic else None

    def advance(self, prob: PairProblem, ps, step: int, history: ContactHistory, tol: float,
                max_cycles: int, twin_points: np.ndarray, face_points: np.ndarray,
                same: float, controlled: np.ndarray, factor: float) -> OpeningStep:
        """A step's first solve (:func:`settle_opening`) from ``ps`` (the last step's end on
        the pairs now, at ``twin_points`` and ``face_points``; ``same``: the distance within
        which two places are one; ``controlled``: the pairs advanced). While every pair
        is tied the step is elastic, to the first yield or to the scene's own ``factor``
        of the step, whichever comes first. The next step's advance is kept."""
        ps.direction = self.direction(step, twin_points, face_points, same)
        taken = settle_opening(prob, ps, step, self.increment, history, tol, max_cycles,
                               floor=self.floor, controlled=controlled, cap=factor)
        if taken.advance > 0.0:  # not an elastic step
            self.increment = next_increment(taken, self.increment, self.largest)
        self.elastic = self.elastic or ps.direction is not None
        return taken

    def hold(self, prob: PairProblem, ps, step: int, history: ContactHistory, tol: float,
             max_cycles: int, twin_points: np.ndarray, face_points: np.ndarray,
             same: float, controlled: np.ndarray, factor: float) -> OpeningStep | None:
        """A solve of step ``step`` after its cracks changed: the jumps' advance over the
        step, along its direction, held at what the step's first solve reached
        (:func:`hold_opening`); None where the step has no direction (nothing moved yet:
        the scene's control settles it)."""
        d = self.direction(step, twin_points, face_points, same)
        ends = self._ended(step)
        if d is None or not np.any(d) or not ends or self.first is None or \
                self.first.step != step:
            return None
        w0 = ends[-1].at(twin_points, face_points, same)
        c = d / np.linalg.norm(d)
        target = float(c @ (self.first.at(twin_points, face_points, same) - w0))
        ps.direction = d
        start = self.latest.at(twin_points, face_points, same, every=True)
        out = hold_opening(prob, ps, step, target, w0, history, tol, max_cycles, controlled,
                           start)
        log.info("opening control: step %d held at an advance of %.4g m: factor %.6g (%d "
                 "Newton iterations)", step, target, out.factor, out.iterations)
        return out


def next_increment(taken: OpeningStep, increment: float, largest: float) -> float:
    """The next step's advance: the cut one where this step had to be cut, twice this one
    (up to ``largest``) where it converged in :data:`FEW` Newton iterations or fewer."""
    if taken.advance < increment:
        return max(taken.advance, 1e-300)
    if taken.iterations <= FEW:
        return min(2.0 * increment, largest)
    return increment


def all_jumps(prob: PairProblem, controlled: np.ndarray | None = None):
    """``J`` (2 n_pairs x n): every pair's opening and slip from the pair system's
    unknowns (rows ``2p``, ``2p + 1``); ``controlled``: the pairs the control advances, the
    others' rows zero."""
    J = jump_operator(prob, np.ones(len(prob.pairs), dtype=bool))
    if controlled is None:
        return J
    return sp.diags(np.repeat(controlled, 2).astype(float)) @ J


def settle_opening(prob: PairProblem, ps, step: int, increment: float,
                   history: ContactHistory, tol: float, max_cycles: int,
                   laws: PairLaws | None = None, floor: float = 0.0,
                   controlled: np.ndarray | None = None, cap: float = 1.0) -> OpeningStep:
    """One step of the opening control (module docstring) from the pairs' state ``ps`` (its
    ``u``, ``factor``, the joints' history and ``ps.direction``, the last advance of the
    jumps, which this step replaces).

    ``floor``: the shortest advance a cut may take (the stagnation test: a path whose
    steps have been cut below it stalls, and the run stops rather than crawl).
    ``controlled``: the pairs whose jumps the control advances (default every one);
    ``cap``: the largest factor of a step elastic to the first yield.

    Raises
    ------
    ConvergenceError
        When even the shortest cut does not converge (1/2^MAX_CUTS of the increment, or
        ``floor``), a cut would go below ``floor``, or the load has no grip on the
        controlled jumps (every pair tied: the jumps do not move).
    """
    laws = prob.laws if laws is None else laws
    if laws is None or (controlled is None and (laws.kind == CONTACT).any()):
        raise UnsupportedError("the opening control takes softening pairs only: give every "
                               "relaxed interface G_F", history)
    if ps.joint_history is not None and len(ps.joint_history["kappa_1"]) == len(laws):
        laws.commit(ps.joint_history)
    J = all_jumps(prob, controlled)
    every = np.ones(len(laws), dtype=bool) if controlled is None else controlled
    if ps.u is None or len(ps.u) != prob.n:
        # the state the control starts from: the constant loads' (a pre-compression),
        # settled at the last factor by the scene's own control
        settle_at(prob, ps, laws, step, ps.factor, history, tol, max_cycles)
        ps.joint_history = laws.history()
    start = laws.history()
    if ps.direction is None and (laws.rigid & ~start["yielded"])[every].all():
        # every pair tied: the structure is linear until the first one yields, and the
        # load alone moves it there (its jumps are zero: nothing for the control to take)
        # (no further than ``cap``: a cracking run's cracks may start before any pair yields)
        onset = elastic_onset(prob, ps, laws, start, history)
        reached, onset = onset <= cap, min(onset, cap)
        sol, it = settle_at(prob, ps, laws, step, onset, history, tol, max_cycles)
        ps.factor = onset
        ps.joint_history = laws.history()
        # none yet: the step after the first yield takes the first
        ps.direction = np.zeros(J.shape[0]) if reached else None
        history.per_step.append(it)
        log.info("opening control: step %d: elastic, to factor %.6g%s", step, onset,
                 " (the first yield)" if reached else "")
        return OpeningStep(sol, it, onset, 0.0)
    u0 = ps.u.copy()
    w0 = J @ u0
    total = 0
    # halvings: down to the floor (a step at the largest advance may need more than the
    # settle's MAX_CUTS), and no fewer than MAX_CUTS
    cuts = MAX_CUTS if floor <= 0.0 else max(MAX_CUTS, math.ceil(math.log2(increment / floor)))
    for cut in range(cuts + 1):
        advance = increment / 2 ** cut
        if advance < floor:
            raise ConvergenceError(
                f"step {step} (opening control): the path stalls at factor {ps.factor:.6g}: "
                f"its steps have been cut below {floor:.3g} m (1/{STALL} of the first "
                f"increment) and still do not converge; the joints' states change back and "
                f"forth there (a bifurcation the control does not resolve)", history,
                Failure.MAX_CYCLES)
        try:
            done = advance_at(prob, ps, laws, J, u0, w0, step, advance, history, tol,
                              max_cycles)
        except ConvergenceError as e:
            if e.reason != Failure.MAX_CYCLES:
                raise
            total += MAX_ITER
            log.info("opening control: step %d: cut to 1/%d of the increment", step,
                     2 ** (cut + 1))
            continue
        total += done.iterations
        if done.factor > 1.0:
            # the full load lies within this step: take it there by the scene's control
            try:
                sol, it = settle_at(prob, ps, laws, step, 1.0, history, tol, max_cycles)
            except ConvergenceError as e:
                if e.reason not in (Failure.MAX_CYCLES, Failure.DIVERGED):
                    raise
                log.info("opening control: step %d: the full load is past a limit point "
                         "of the scene's control; the step ends at factor %.6g", step,
                         done.factor)
            else:
                total += it
                w = J @ ps.u
                ps.direction, ps.factor = w - w0, 1.0
                ps.joint_history = laws.history()
                history.per_step.append(total)
                return OpeningStep(sol, total, 1.0, float(np.linalg.norm(w - w0)))
        finish(laws, done.start, ps, done.solution, done.springs, done.out, done.tied)
        w = J @ done.u
        d = inelastic_advance(laws, done.start, done.springs, done.out) * \
            np.repeat(every, 2)
        # the next step advances the jumps of the pairs that softened in this one, along
        # their inelastic advance; the total jumps' advance included the elastic pairs,
        # and along it the control turned back (J6D: unloaded and pushed the wall the
        # other way); where nothing softened, the total advance
        ps.u, ps.factor, ps.direction = done.u.copy(), done.factor, d if d.any() else w - w0
        ps.joint_history = laws.history()
        history.per_step.append(total)
        return OpeningStep(done.solution, total, done.factor, advance)
    raise ConvergenceError(f"step {step} (opening control): the softening joints did not "
                           f"converge even with the increment cut to 1/{2 ** cuts} "
                           f"({increment / 2 ** cuts:.3g} m), from factor "
                           f"{ps.factor:.6g}", history, Failure.MAX_CYCLES)


def hold_opening(prob: PairProblem, ps, step: int, target: float, w0: np.ndarray,
                 history: ContactHistory, tol: float, max_cycles: int,
                 controlled: np.ndarray | None = None,
                 start: np.ndarray | None = None) -> OpeningStep:
    """The step's equilibrium with the jumps' advance from ``w0`` along ``ps.direction``
    held at ``target`` (:meth:`CrackControl.hold`), the factor found, from the pairs' state
    ``ps`` (its unknowns where they are the pairs' now; else unknowns with every pair's
    jumps ``start``, the last solve's carried to the pairs now, so that closed faces start
    closed; ``controlled``: the pairs advanced). No cuts: the advance is the step's own."""
    laws = prob.laws
    J = all_jumps(prob, controlled)
    if ps.u is not None and len(ps.u) == prob.n:
        u0 = ps.u
    elif start is not None:
        u0 = with_jumps(all_jumps(prob), start)
    else:
        u0 = np.zeros(prob.n)
    done = advance_at(prob, ps, laws, J, u0.copy(), w0, step, target, history, tol,
                      max_cycles, release=True)
    finish(laws, done.start, ps, done.solution, done.springs, done.out, done.tied)
    ps.u, ps.factor = done.u.copy(), done.factor
    history.per_step.append(done.iterations)
    return OpeningStep(done.solution, done.iterations, done.factor, target)


def with_jumps(J, w: np.ndarray) -> np.ndarray:
    """Pair unknowns whose jumps ``J u`` are ``w``: the least-norm ones, by least squares
    (each pair's jumps involve its own copies, but a junction's copies are shared)."""
    return spla.lsqr(J.tocsr(), w, atol=1e-14, btol=1e-14)[0]


def elastic_onset(prob: PairProblem, ps, laws: PairLaws, start: dict,
                  history: ContactHistory) -> float:
    """The load factor, between the last one and 1, where the first tied pair reaches its
    law's surface (its excess 0, :func:`~.joints.yield_excess`): every pair tied, the ties'
    forces are affine in the factor, and the onset is found by bisection (1 if none
    yields)."""
    tied = laws.rigid & ~start["yielded"]
    offset, zero = np.zeros(len(laws)), sp.csr_matrix((prob.n, prob.n))
    ends = []
    for f in (ps.factor, 1.0):
        sol, _ = prob.solve_linear(tied, tied, offset, zero, np.zeros(prob.n), prob.r0(f),
                                   prob.held_values(f))
        if sol is None:
            raise ConvergenceError("the tied pair system is singular: a rigid-body motion is "
                                   "free (opening control)", history,
                                   Failure.UNRESTRAINED)
        ends.append(sol)
    a, b = ends

    def excess(f: float) -> float:
        t = (f - ps.factor) / (1.0 - ps.factor) if ps.factor < 1.0 else 1.0
        sol = PairSolution(a.u, a.lam_n + t * (b.lam_n - a.lam_n),
                           a.lam_t + t * (b.lam_t - a.lam_t), a.gap, a.slip_t)
        return float(yield_excess(laws, start, sol, tied).max(initial=-np.inf))

    lo, hi = ps.factor, 1.0
    if excess(hi) <= 0.0:
        return 1.0
    for _ in range(60):  # to the factor's last bits
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) <= 0.0 else (lo, mid)
    return lo


def advance_at(prob: PairProblem, ps, laws: PairLaws, J, u0: np.ndarray, w0: np.ndarray,
               step: int, advance: float, history: ContactHistory, tol: float,
               max_cycles: int, release: bool = False) -> Advanced:
    """Newton's method on the pairs' equilibrium and the opening constraint, from the last
    step's end (:func:`settle_opening`); writes nothing to the pairs' history.
    ``release``: the tied pairs past their surface at the start yield at once (a solve
    again within a step, whose first solve took them there)."""
    start = laws.history()
    kn, ks = spring_stiffness(prob, laws)
    tied = laws.rigid & ~start["yielded"]
    offset = np.zeros(len(laws))
    dr0 = prob.r0(1.0) - prob.r0(0.0)
    dheld = prob.held_values(1.0) - prob.held_values(0.0)
    u, lam = u0.copy(), ps.factor
    d = ps.direction
    c = None if d is None or not np.any(d) else d / np.linalg.norm(d)
    fscale = max(float(np.abs(prob.r0(1.0)).max(initial=0.0)),
                 float((laws.area * np.where(np.isfinite(laws.f_t), laws.f_t, 0.0)).max()),
                 1e-300)

    def state(at: float) -> Linearised:
        return Linearised(prob, laws, start, kn, ks, prob.r0(at), prob.held_values(at), offset)

    if c is None or release:
        # the first controlled step: the pairs at their surface (where the elastic step
        # ended) yield now, or the jumps would have nothing to advance
        sol, _ = prob.solve_linear(tied, tied, offset, sp.csr_matrix((prob.n, prob.n)),
                                   np.zeros(prob.n), prob.r0(lam), prob.held_values(lam))
        if sol is not None:
            at_surface = yield_excess(laws, start, sol, tied) > -ONSET
            yield_weights(laws, sol.lam_n, at_surface)
            tied &= ~at_surface
    now = state(lam).at(u, tied)
    taken = {}

    def pick(ua, du):
        """The factor's change that meets the constraint from ``ua`` along ``du``."""
        nonlocal c
        if c is None:  # the first step: along the jumps' growth with the load
            g = J @ du
            norm = float(np.linalg.norm(g))
            if norm == 0.0:
                raise ConvergenceError(
                    f"step {step} (opening control): the jumps do not move with the load "
                    f"(every pair is tied: rigid joints that hold)", history,
                    Failure.NO_GRIP)
            c = g / norm
        rate = float(c @ (J @ du))
        if rate == 0.0 or abs(rate) <= 1e-14 * float(np.linalg.norm(J @ du)):
            raise ConvergenceError(f"step {step} (opening control): the load has no grip "
                                   f"on the controlled jumps at Newton iteration "
                                   f"{taken['it']}", history, Failure.NO_GRIP)
        return (advance - float(c @ (J @ ua - w0))) / rate

    for it in range(1, min(MAX_ITER, max_cycles) + 1):
        taken["it"] = it
        r0, held = prob.r0(lam), prob.held_values(lam)
        sol, _ = prob.solve_linear(tied, tied, offset, *springs_linear(laws, now, u), r0,
                                   held, (dr0, dheld, pick))
        if sol is None:
            raise ConvergenceError(f"step {step}: the softening pair system is singular at "
                                   f"Newton iteration {it} (opening control)", history,
                                   Failure.UNRESTRAINED)

        def along(a, sol=sol):
            return state(lam + a * sol.dfactor).at(u + a * (sol.u - u), tied)

        alpha, trial = damped(along, now)
        if alpha is None:  # as the displacement control's settle does (joints.settle_at)
            el, _ = prob.solve_linear(tied, tied, offset,
                                      *springs_linear(laws, now, u, (kn, ks)), r0, held,
                                      (dr0, dheld, pick))
            if el is not None:
                alpha, trial = damped(lambda a, el=el: along(a, el), now)
            if alpha is not None:
                sol = el
            else:
                alpha, trial = 1.0, along(1.0)
        du, dlam = sol.u - u, sol.dfactor
        u, lam, now = u + alpha * du, lam + alpha * dlam, trial
        merit = now.merit
        history.gaps.append(merit / fscale)
        log.debug("opening: step %d, iteration %d: residual %.3g, factor %.6g, step %.3g",
                  step, it, merit / fscale, lam, alpha)
        if alpha < 1.0 or merit > tol * fscale:
            continue
        over = yield_excess(laws, start, sol, tied)
        if (over > tol).any():
            yield_weights(laws, sol.lam_n, over > tol)
            tied &= ~(over > tol)
            now = state(lam).at(u, tied)
            continue
        return Advanced(sol, it, lam, u, start, now.p, now.out, tied)
    raise ConvergenceError(f"step {step} (opening control): the softening joints did not "
                           f"converge in {it} Newton iterations", history, Failure.MAX_CYCLES)
