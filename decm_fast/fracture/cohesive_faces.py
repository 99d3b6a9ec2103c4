"""Cohesive crack faces (Hillerborg's fictitious crack) on the structure condensed onto the
crack face pairs: one load step settled by Newton's method with the pairs' states as an
active set.

The structure is the pair system ``S u + r = forces on the pairs`` in the pairs' own frames
(normal, tangent), which :class:`~decm_fast.contact.crack_faces.CrackFaceProblem` condenses
with every element factorization kept. A face pair is in one of two states:

- **tied**: its copies move together (normal and tangent), a new face before it yields
  (rigid until its traction reaches ``f_t``: the extrinsic law) or a face that closed again
  (contact: no compenetration, the tangent stuck, or slipping by Coulomb);
- **cohesive**: it carries Camacho and Ortiz's tractions of the softening curve
  (:class:`~decm_fast.contact.softening.Softening`, secant unloading to the origin below
  the largest effective opening reached), zero once past ``w_c``.

Within a state pattern the equilibrium is solved by Newton's method with the consistent
tangent of the softening law (a small dense saddle-point system: the ties by Lagrange
multipliers); between patterns the pair most past its law changes: a tied new face whose
effective traction exceeds ``f_t`` and a tied closed face in tension are released, a
cohesive face that overlaps is tied. Both loops are capped and raise
:class:`~decm_fast.errors.ConvergenceError` with the iterations' history.

The history (``delta_max``, whether a face has yielded) is the pairs'
:class:`~decm_fast.contact.pair_laws.PairLaws` of the last converged step; the settle returns
the step's trial values, which the caller commits once the step is done.

A closed face (one that had yielded) sticks, or slips by Coulomb with the force ``mu
|t_n|`` against its slip (:meth:`FaceSettle._newton`). This settle is the crack faces' own
where no interface is modelled; beside softening joints the faces are settled with the
joints by theirs (:mod:`decm_fast.contact.face_joints`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from ..contact.face_law import effective_traction
from ..contact.softening import Softening
from ..errors import ConvergenceError, Failure
from ..solvers.history import History
from .face_ties import (checked_solve, projected, redundant_bindings, tie_basis,
                        tie_eliminated)

log = logging.getLogger(__name__)

MAX_NEWTON = 60  # Newton iterations within one state pattern
# a residual under this many machine epsilons of |S| |u| sqrt(n) is round-off: the sum
# S u + r is computed no closer
ROUNDOFF = 100
STAGNANT = 0.5  # a Newton iteration that leaves this much of the residual has stagnated
MAX_FLIPS = 3  # changes of one pair straight back to its previous state, in one settle
# below this fraction of w_c an effective opening counts as this fraction: the secant
# T / delta of a face that has just yielded is finite (a stiff initial branch holding
# 1e-8 of G_F), and Camacho-Ortiz's tangent has no 0 / 0
DELTA_FLOOR = 1e-8


@dataclass
class FaceHistory(History):
    """The iterations of the cohesive face settles: ``gaps`` the largest scaled Newton
    correction of every iteration, ``per_step`` the Newton iterations of each settle and
    ``changes`` each state change (step, pair, "release" or "close", the measure)."""

    per_step: list = field(default_factory=list)
    changes: list = field(default_factory=list)
    measure = "largest Newton correction over the largest pair displacement"


@dataclass(frozen=True)
class FaceSystem:
    """The condensed structure at one load factor: ``S`` (n, n) dense, ``r`` the reactions
    with the pairs held at zero, ``held`` the unknowns a support or the control holds and
    their ``values``, and per pair the positions of its copies' normal and tangential
    unknowns (``an``, ``at`` of copy a, ``bn``, ``bt`` of copy b); ``bound`` the unknowns
    that are the multipliers of bindings (where three faces meet, a copy seen in a frame not
    its own: S is then a saddle point, :mod:`.face_ties`)."""

    S: np.ndarray
    r: np.ndarray
    held: np.ndarray
    values: np.ndarray
    an: np.ndarray
    at: np.ndarray
    bn: np.ndarray
    bt: np.ndarray
    bound: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


@dataclass(frozen=True)
class FaceTrial:
    """The faces at the end of a settle: the unknowns ``u``; per pair the normal opening
    ``w_n`` and slip ``w_t`` (m), the tractions ``t_n`` (tension positive) and ``t_t``
    (Pa), whether it is tied, its tangential offset (tied: where it sticks; open: its
    slip), and the history after the step (``delta_max``, ``yielded``)."""

    u: np.ndarray
    w_n: np.ndarray
    w_t: np.ndarray
    t_n: np.ndarray
    t_t: np.ndarray
    tied: np.ndarray
    offset_t: np.ndarray
    delta_max: np.ndarray
    yielded: np.ndarray


def face_tractions(law: Softening, beta: float, w_n, w_t, delta_max, loading=None,
                   smooth: bool = False, broken=None):
    """Camacho-Ortiz tractions of cohesive faces at the jumps ``(w_n, w_t)`` after the
    largest effective opening ``delta_max``, and their tangent: ``t_n, t_t`` (Pa) and
    ``D`` (k, 2, 2), ``d(t_n, t_t) / d(w_n, w_t)`` (Pa/m). On the envelope where the
    opening passes ``delta_max``, on the secant to the origin below it; the normal jump of
    a closed face (``w_n < 0``) does not count (the caller ties it).

    Within Newton's iterations (``loading`` given: the pairs on the envelope, the others
    on their secant; ``smooth``: a negative normal jump counts, as on the secant) the law
    has no kinks, and the settle judges both choices once the iterations converged;
    ``broken`` (with ``smooth``) are the pairs taken past ``w_c`` (traction-free), the
    others' curve going on straight past ``w_c`` (the kink to zero is the settle's choice
    too)."""
    wn = np.asarray(w_n, dtype=float) if smooth else np.maximum(w_n, 0.0)
    b2 = beta * beta
    delta = np.sqrt(wn * wn + b2 * w_t * w_t)
    floor = DELTA_FLOOR * law.w_c
    if loading is None:
        loading = delta >= delta_max
    d = np.maximum(np.where(loading, delta, delta_max), floor)
    T, slope = law.traction(d), law.slope(d)
    if smooth:
        w_c = law.w_c
        end = np.array([w_c * (1.0 - 1e-12)])
        past = (d >= w_c) if broken is None else ((d >= w_c) & ~broken)
        T = np.where(past, law.traction(end)[0] + law.slope(end)[0] * (d - w_c), T)
        slope = np.where(past, law.slope(end)[0], slope)
        if broken is not None:
            T, slope = np.where(broken, 0.0, T), np.where(broken, 0.0, slope)
    # a notch's faces have delta_max = inf: no traction, no stiffness
    with np.errstate(invalid="ignore"):
        q = T / d  # the secant T / delta
        dq = np.where(loading & (delta >= floor) & np.isfinite(d),
                      (slope * d - T) / (d * d), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(delta > 0, 1.0 / np.where(delta > 0, delta, 1.0), 0.0)
    t_n = q * wn
    t_t = b2 * q * w_t
    D = np.zeros((len(wn), 2, 2))
    D[:, 0, 0] = q * ((w_n > 0) | smooth) + dq * wn * wn * inv
    D[:, 0, 1] = dq * wn * b2 * w_t * inv
    D[:, 1, 0] = D[:, 0, 1]
    D[:, 1, 1] = b2 * q + dq * b2 * b2 * w_t * w_t * inv
    return t_n, t_t, D


class FaceSettle:
    """One load step of cohesive faces (module docstring): ``law`` the softening curve,
    ``beta`` the shear weight, ``area`` per pair (m^2), ``friction`` per pair (the Coulomb
    coefficient a closed face is checked against), ``tol`` the relative tolerance and
    ``max_changes`` the state changes one step may make."""

    def __init__(self, law: Softening, beta: float, area: np.ndarray, friction: np.ndarray,
                 tol: float, max_changes: int):
        self.law = law
        self.beta = beta
        self.area = np.asarray(area, dtype=float)
        self.friction = np.asarray(friction, dtype=float)
        self.tol = tol
        self.max_changes = max_changes

    def settle(self, sys: FaceSystem, delta_max: np.ndarray, yielded: np.ndarray,
               tied: np.ndarray, offset_t: np.ndarray, u0: np.ndarray | None, step: int,
               history: FaceHistory) -> FaceTrial:
        """The step's faces from the history (``delta_max``, ``yielded``), the tie pattern
        to start from (``tied``, ``offset_t``) and a first guess ``u0`` (None: zero)."""
        tied = tied.copy()
        yielded = yielded.copy()
        offset_t = offset_t.copy()
        # where each pair's slip stood when the step began: a face that closes in this step
        # sticks there (the iterates between are no path)
        start_t = offset_t.copy()
        u = np.zeros(len(sys.r)) if u0 is None else u0.copy()
        u[sys.held] = sys.values[sys.held]
        changes = 0
        last = None
        flips = np.zeros(len(tied), dtype=np.int64)  # per pair: changes straight back
        sense = np.zeros(len(tied))  # per tied pair: 0 sticking, +1 / -1 slipping that way
        # the pairs on the envelope: chosen before the iterations, judged after them
        w_n, w_t = u[sys.bn] - u[sys.an], u[sys.bt] - u[sys.at]
        loading = self._delta(w_n, w_t) >= delta_max
        w_c = self.law.w_c
        gone = delta_max >= w_c  # broken in an earlier step: for good
        broken = gone | (self._delta(w_n, w_t) >= w_c)
        while True:
            u, lam, tangent = self._newton(sys, u, tied, sense, offset_t, delta_max,
                                           loading, broken, step, history)
            w_n, w_t = u[sys.bn] - u[sys.an], u[sys.bt] - u[sys.at]
            delta = self._delta(w_n, w_t)
            slack = self.tol * w_c
            wrong = ~tied & ((loading & (delta < delta_max - slack))
                             | (~loading & (delta > delta_max + slack)))
            snap = ~tied & ~gone & ((~broken & loading & (delta > w_c + slack))
                                    | (broken & (delta < w_c - slack)))
            if wrong.any() or snap.any():
                broken = np.where(snap, ~broken, broken)
                changes += int(wrong.sum() + snap.sum())
                if changes > self.max_changes:
                    raise ConvergenceError(
                        f"step {step}: the cohesive crack faces still change between loading "
                        f"and unloading after {self.max_changes} changes", history,
                        Failure.MAX_CYCLES)
                loading = np.where(wrong, ~loading, loading)
                continue
            # the branches are consistent: past a limit point the state cannot stand (and
            # the ties' changes from it would chatter)
            if (~tied & loading & ~broken).any():
                self._stable(*tangent, step, history)
            t_n = np.where(tied, lam[0] / self.area, 0.0)
            t_t = np.where(tied, lam[1] / self.area, 0.0)
            free_n, free_t, _ = face_tractions(self.law, self.beta, w_n, w_t, delta_max)
            t_n = np.where(tied, t_n, free_n)
            t_t = np.where(tied, t_t, free_t)
            change = self._next_change(tied, yielded, sense, t_n, t_t, w_n, w_t, offset_t, u)
            if change is None:
                break
            p, kind, measure = change
            history.changes.append((step, p, kind, measure))
            undo = {"release": "close", "close": "release", "slip": "stick", "stick": "slip"}
            flips[p] += last == (p, undo[kind])
            if flips[p] > MAX_FLIPS:
                # a face at the edge of contact may open and close again once or twice as
                # its neighbours change (a prism's shear cracks failing together)
                raise ConvergenceError(
                    f"step {step}: cohesive crack face pair {p} is released and closed again "
                    f"{flips[p]} times (chattering)", history, Failure.CHATTERING)
            last = (p, kind)
            changes += 1
            if changes > self.max_changes:
                raise ConvergenceError(
                    f"step {step}: the cohesive crack faces still change state after "
                    f"{self.max_changes} changes", history, Failure.MAX_CYCLES)
            if kind == "release" and not yielded[p] and t_n[p] <= 0.0:
                # a new face yielding in compression (in shear) is a closed face from now
                # on, sticking where it is: Coulomb decides next whether it slips (released
                # to the curve, it would overlap and close again at once)
                yielded[p], sense[p], offset_t[p] = True, 0.0, w_t[p]
            elif kind == "release":
                # one face at a time: releasing every face past f_t together (tried, within
                # 0.8 of the worst) broke the snap-back bar of tests/test_cohesive_cracks.py
                # through in one step, a jump its check no longer saw
                tied[p], sense[p] = False, 0.0
                loading[p] = True
            elif kind == "close":
                tied[p] = True
                offset_t[p] = start_t[p]
            elif kind == "slip":  # from where it stuck, against the sense of its force
                sense[p] = 1.0 if t_t[p] > 0 else -1.0
            else:
                sense[p] = 0.0
                offset_t[p] = w_t[p]
        # a face that slipped sticks where it ended, and an open one's slip is kept: the
        # next step starts from there
        offset_t = np.where(tied & (sense == 0), offset_t, w_t)
        log.debug("step %d: cohesive faces settled, %d state changes, %d of %d pairs tied",
                  step, changes, int(tied.sum()), len(tied))
        delta = np.sqrt(np.maximum(w_n, 0.0) ** 2 + self.beta ** 2 * w_t ** 2)
        dmax = np.where(tied, delta_max, np.maximum(delta_max, delta))
        return FaceTrial(u, w_n, w_t, t_n, t_t, tied, offset_t, dmax, yielded | ~tied)

    @staticmethod
    def _stable(J_ff: np.ndarray, C: np.ndarray, ties: tuple, n_bound: int, step: int,
                history) -> None:
        """Raise where the converged state has passed a limit point of the controlled
        structure: the tangent on the ties' null space is no longer positive definite (a
        snap-back: the curve turns back under the scene's control, and a next solution
        would be a jump). With ``n_bound`` bindings the tangent is a saddle point whose
        bindings bring as many negative eigenvalues (its inertia is the reduced tangent's
        plus one positive and one negative per binding): the count beyond them is read."""
        sym = 0.5 * (J_ff + J_ff.T)
        basis = tie_basis(len(J_ff), *ties)
        if basis is not None:  # the ties' own basis: an SVD of C took a sixth of a run
            ev = np.linalg.eigvalsh(projected(sym, basis[0]))
        else:
            _, sv, vt = np.linalg.svd(C)
            rank = int((sv > 1e-12 * sv.max(initial=0.0)).sum())
            Z = vt[rank:].T
            ev = np.linalg.eigvalsh(Z.T @ sym @ Z)
        if len(ev) > n_bound and ev[n_bound] < -1e-9 * np.abs(ev).max():
            raise ConvergenceError(
                f"step {step}: the cohesive crack faces snap back under the scene's control "
                f"(the tangent of the structure with its faces has a negative eigenvalue, "
                f"{ev[n_bound]:.3g} N/m): the curve turns back here, and no control on a crack "
                "opening is built yet to follow it", history, Failure.DIVERGED)

    def _delta(self, w_n, w_t) -> np.ndarray:
        """Camacho-Ortiz's effective opening (a closed normal jump does not count)."""
        return np.sqrt(np.maximum(w_n, 0.0) ** 2 + self.beta ** 2 * w_t ** 2)

    def _next_change(self, tied, yielded, sense, t_n, t_t, w_n, w_t, offset_t, u):
        """The pair most past its state's law (pair, "release", "close", "slip" or
        "stick", measure), or None. A tied new face yields where its effective traction
        passes ``f_t`` (:func:`~decm_fast.contact.face_law.effective_traction`: in
        compression its shear less Coulomb's mu |t_n|; yielding there, it keeps the
        friction alone, brittle in shear by beta f_t); a tied face that had yielded opens in
        tension; a cohesive face that overlaps closes; a closed face (one that had yielded) slips
        where its tangential traction passes mu |t_n| (Coulomb), and sticks again where its
        slip turns back."""
        f_t = self.law.f_t
        none = np.full(len(tied), -np.inf)
        eff = effective_traction(t_n, t_t, self.beta, self.friction)
        fresh = np.where(tied & ~yielded, eff / f_t - 1.0, none)
        reopen = np.where(tied & yielded, t_n / f_t, none)
        uscale = max(float(np.abs(u).max(initial=0.0)), 1e-300)
        close = np.where(~tied, -w_n / uscale, none)
        stuck = tied & yielded & (sense == 0)
        slip = np.where(stuck, (np.abs(t_t) - self.friction * np.maximum(-t_n, 0.0)) / f_t,
                        none)
        back = np.where(tied & (sense != 0), -(w_t - offset_t) * sense / uscale, none)
        laws = np.stack([fresh, reopen, close, slip, back])
        kind, p = np.unravel_index(np.argmax(laws), laws.shape)
        if laws[kind, p] <= self.tol:
            return None
        return (int(p), ("release", "release", "close", "slip", "stick")[kind],
                float(laws[kind, p]))

    def _newton(self, sys: FaceSystem, u, tied, sense, offset_t, delta_max, loading, broken,
                step, history):
        """Equilibrium for one tie pattern: ``S u + r + B^T A t(B u) + C^T lam + N lam_n =
        0`` with the ties ``C u = o``; returns u and the ties' forces (normal, tangent) per
        pair (tension positive on the normal, zero where not tied), and the tangent on the
        free unknowns with the ties' rows (what :meth:`_stable` judges). A slipping pair
        (``sense`` +1 or -1) is tied normally only; its tangential force is ``mu |lam_n|``
        against its slip (``N lam_n``, linear in its normal tie's force: the system is not
        symmetric then)."""
        n, m = len(u), len(tied)
        tp = np.flatnonzero(tied)
        # one tie per tied pair and direction; one whose both copies are held carries the
        # support's force, not a tie's
        rows_i = np.concatenate([sys.bn[tp], sys.bt[tp]])
        rows_j = np.concatenate([sys.an[tp], sys.at[tp]])
        target = np.concatenate([np.zeros(len(tp)), offset_t[tp]])
        sliding = sense[tp] != 0
        live = ~sys.held[rows_i] | ~sys.held[rows_j]
        live[len(tp):] &= ~sliding  # a slipping pair's tangent is free
        rows_i, rows_j, target = rows_i[live], rows_j[live], target[live]
        # a junction's bindings that this pattern's ties imply: their multipliers held at 0
        out = np.zeros(n, dtype=bool)
        out[redundant_bindings(sys.S, sys.bound, sys.held,
                               np.where(sys.held[rows_i], -1, rows_i),
                               np.where(sys.held[rows_j], -1, rows_j))] = True
        u = u.copy()
        u[out] = 0.0
        n_bound = len(sys.bound) - int(out.sum())
        free = np.flatnonzero(~sys.held & ~out)
        pos = np.full(n, -1, dtype=np.int64)
        pos[free] = np.arange(len(free))
        k = len(rows_i)
        C = np.zeros((k, len(free)))
        ok = pos[rows_i] >= 0
        C[np.flatnonzero(ok), pos[rows_i[ok]]] += 1.0
        ok = pos[rows_j] >= 0
        C[np.flatnonzero(ok), pos[rows_j[ok]]] -= 1.0
        cp = np.flatnonzero(~tied)
        lam = np.zeros(k)
        corr = np.inf
        A = self.area[cp]
        idx = np.stack([sys.an[cp], sys.at[cp], sys.bn[cp], sys.bt[cp]], axis=1)
        # B maps the copies' (an, at, bn, bt) to the jumps (w_n, w_t)
        B = np.array([[-1.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.0]])

        def forces(v):
            """The structure's and the faces' forces at ``v``, and the faces' tangent."""
            w_n, w_t = v[sys.bn] - v[sys.an], v[sys.bt] - v[sys.at]
            t_n, t_t, D = face_tractions(self.law, self.beta, w_n[cp], w_t[cp],
                                         delta_max[cp], loading[cp], smooth=True,
                                         broken=broken[cp])
            R = sys.S @ v + sys.r
            np.add.at(R, idx, A[:, None] * (np.stack([t_n, t_t], axis=1) @ B))
            return R, D

        basis = tie_basis(len(free), pos[rows_i], pos[rows_j])  # one per pattern of ties
        R, D = forces(u)
        s_max = float(np.abs(sys.S).max(initial=0.0))
        g = np.inf
        for it in range(1, MAX_NEWTON + 1):
            J = sys.S.copy()
            Ke = A[:, None, None] * np.einsum("ia,kij,jb->kab", B, D, B)
            np.add.at(J, (idx[:, :, None], idx[:, None, :]), Ke)
            ut = u[rows_i] - u[rows_j]
            J_ff = J[np.ix_(free, free)]
            try:
                if sliding.any() or basis is None:
                    # Coulomb's columns, or a copy in two ties (where three faces meet):
                    # the whole saddle point, by LU
                    M = np.block([[J_ff, C.T], [C, np.zeros((k, k))]])
                    self._friction_columns(M, sys, pos, tp, sliding, sense, live, len(free))
                    x = checked_solve(M, np.concatenate([-R[free], target - ut]))
                    du, lam_full, M_lam = x[:len(free)], x[len(free):], M[:len(free), len(free):]
                else:
                    du, lam_full = tie_eliminated(J_ff, pos[rows_i], pos[rows_j], -R[free],
                                                  target - ut, basis)
                    M_lam = C.T
            except np.linalg.LinAlgError:
                raise ConvergenceError(
                    f"step {step}: with {m - len(tp)} of {m} cohesive crack face pairs "
                    "released, part of the structure is no longer held", history,
                    Failure.UNRESTRAINED) from None
            u, lam, R, D = self._line_search(forces, M_lam, free, u, du, lam, lam_full, R)
            uscale = max(float(np.abs(u).max(initial=0.0)), 1e-300)
            corr = float(np.abs(du).max(initial=0.0)) / uscale
            history.gaps.append(corr)
            # or the residual is round-off and no longer falls: on an ill-conditioned
            # tangent (a face just past f_t on its stiff first branch beside a slipping
            # one) the corrections of an exact residual are round-off amplified and never
            # fall under tol; while it still falls, the corrections decide (near a peak a
            # residual of round-off size can still move the field by far more than tol)
            g, g_last = float(np.linalg.norm(R[free] + M_lam @ lam)), g
            floor = ROUNDOFF * np.finfo(float).eps * s_max * uscale * np.sqrt(len(free))
            if corr <= self.tol or (g <= floor and g >= STAGNANT * g_last):
                break
        else:
            soft = bool((loading[cp] & ~broken[cp]).any())
            raise ConvergenceError(
                f"step {step}: the cohesive crack faces' Newton iterations did not converge "
                f"in {MAX_NEWTON} (last correction {corr:.3g} of the largest displacement)"
                + ("; faces are softening: past a snap-back under the scene's control there "
                   "is no equilibrium near the last one" if soft else ""),
                history, Failure.MAX_CYCLES)
        history.per_step.append(it)
        force = np.zeros((2, m))
        tie_pair = np.concatenate([tp, tp])[live]
        tie_dir = np.concatenate([np.zeros(len(tp), dtype=np.int64),
                                  np.ones(len(tp), dtype=np.int64)])[live]
        # C^T lam is the force term of the ties as B^T A t is the faces': lam = A t
        force[tie_dir, tie_pair] = lam
        slips = tp[sliding]
        force[1, slips] = -self.friction[slips] * sense[slips] * force[0, slips]
        return u, force, (J[np.ix_(free, free)], C, (pos[rows_i], pos[rows_j]), n_bound)

    @staticmethod
    def _line_search(forces, M_lam, free, u, du, lam, lam_full, R):
        """Newton's step ``(du, lam_full)`` from ``(u, lam)``, halved (to 1/64 at most)
        until the free unknowns' residual ``R + M_lam lam`` falls by Armijo's rule: on a
        softening branch the full step can overshoot the curve's kink region and cycle
        (Winkler's L-panel past its peak did). The ties are linear, so the full step meets
        them and a shorter one leaves that fraction of their residual to the next."""
        g0 = float(np.linalg.norm(R[free] + M_lam @ lam))
        alpha = 1.0
        while True:
            v = u.copy()
            v[free] += alpha * du
            lam_a = lam_full if alpha == 1.0 else lam + alpha * (lam_full - lam)
            R_a, D_a = forces(v)
            g = float(np.linalg.norm(R_a[free] + M_lam @ lam_a))
            if g <= (1.0 - 1e-4 * alpha) * g0 or alpha <= 1.0 / 64 or not g0 > 0:
                return v, lam_a, R_a, D_a
            alpha *= 0.5

    def _friction_columns(self, M, sys, pos, tp, sliding, sense, live, n_free) -> None:
        """The slipping pairs' tangential forces in the columns of their normal ties'
        forces: ``-mu s lam_n`` on copy b's tangent, ``+mu s lam_n`` on copy a's (``lam_n``
        negative in compression: the force opposes the slip)."""
        col_of = np.cumsum(live) - 1  # each live tie's column after the free unknowns
        i = np.flatnonzero(sliding & live[:len(tp)])  # slipping pairs' normal ties
        p = tp[i]
        mu_s = self.friction[p] * sense[p]
        for copy, sign in ((sys.bt[p], -1.0), (sys.at[p], 1.0)):
            ok = pos[copy] >= 0
            np.add.at(M, (pos[copy][ok], n_free + col_of[i][ok]), sign * mu_s[ok])


__all__ = ["FaceHistory", "FaceSettle", "FaceSystem", "FaceTrial", "face_tractions"]
