"""Secant iterations for materials with an effective law (Section 2.3).

Each triangle of such a material has the secant modulus ``E_s = sigma(eps_eq) / eps_eq`` of
its equivalent strain (:mod:`decm_fast.model.laws`). The secant iterations solve
``K(E_s(u)) u = f``: from ``u_k``, the moduli ``E_s(u_k)`` give the secant stiffness, its
residual ``r_k = f - K(E_s(u_k)) u_k`` (the law's internal forces against the loads) and a
correction ``d_k``; Anderson's acceleration (:class:`Anderson`) makes ``u_{k+1}`` of the
last iterates and corrections (plainly ``u_k + d_k``). The first correction of a load step
keeps the state the step starts from. How the correction is found is the option:

- ``refactorize``: ``d_k = K(E_s(u_k))^-1 r_k``, the elements whose moduli changed by more
  than ``tol`` factorized again through the solver's ``update`` (the others keep theirs);
- ``initial``: ``d_k = K_0^-1 r_k`` with the stiffness first factorized (initial-stiffness
  iterations: no factorization at all; more iterations, each one solve);
- ``frozen``: ``d_k`` from conjugate gradients on ``K(E_s(u_k))`` itself, matrix-free,
  to a forcing term of ``ETA`` of its residual, preconditioned by the model the solver
  factorized (for decm-fast one BDDC application with the interior solves,
  :meth:`~decm_fast.solvers.Solver.precondition`). The preconditioner is factorized again
  at the state then (a refresh) only once the CG iterations per decade of residual, over a
  window of ``REFRESH_WINDOW`` corrections, have grown by half over the first window after
  the last factorization.

Every iteration is converged to ``tol`` on three measures: the largest change of ``E_s / E``
in a triangle, the residual relative to the internal forces, and the displacement error
estimated from the last correction and the contraction the corrections show
(``|d_k| rho / (1 - rho)``, ``rho = |d_k| / |d_{k-1}|``: a linearly converging iteration's
distance to its limit). The history keeps all three per iteration, with the linear solver's
iterations and the elements factorized.

The loop itself (:func:`iterate`: test, correct, mix, at most ``max_secant`` times) is
shared with the secant iterations around a crack-contact solve, whose inner solve is the
contact field of the state (:mod:`decm_fast.analysis.crack_secant`); each kind gives its
test and its inner solve (:class:`SecantSteps`).
"""

from __future__ import annotations

import logging
import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, Failure
from ..model import Loads
from ..threads import one_blas_thread
from .history import History
from .krylov import KrylovHistory, pcg
from .protocol import Solver

log = logging.getLogger(__name__)

# the largest contraction factor the error estimate assumes (a slower iteration than this
# still stops on its corrections, ten times too late at worst)
MAX_CONTRACTION = 0.9
# the corrections Anderson's acceleration combines (0: plain secant iterations)
ANDERSON_DEPTH = 5
# a residual that grows by this factor restarts the acceleration from a plain step
RESTART_GROWTH = 2.0
# frozen: each correction's CG stops at this fraction of its residual (an inexact Newton's
# forcing term: on 8 x 8, 0.1 took 78 CG iterations in all; corrections solved down to a
# hundredth of the secant residual, nearly exact, took 293, for the
# same 23-27 secant iterations)
ETA = 0.1
# the frozen preconditioner is refreshed when CG needs this many times the iterations per
# decade it needed in the first window after the last factorization
REFRESH_GROWTH = 1.5
# the corrections whose CG counts are compared at once
REFRESH_WINDOW = 3


@dataclass
class SecantHistory(History):
    """Secant iterations of one load step: ``gaps`` the estimated relative displacement
    error after each iteration, ``residuals`` the relative residual ``|f - K(E_s) u| /
    |K(E_s) u|`` (2-norms, free DOFs over all) and ``changes`` the largest change of
    ``E_s / E`` measured at the start of each; ``linear`` the linear solver's iterations
    for each correction (CG's, or the stabilisation cycles; 0 for a direct solve);
    ``factorized`` the elements factorized again before it; ``refreshes`` the frozen
    preconditioner's refactorizations."""

    option: str = ""
    residuals: list = field(default_factory=list)
    changes: list = field(default_factory=list)
    linear: list = field(default_factory=list)
    factorized: list = field(default_factory=list)
    refreshes: int = 0
    # frozen: each window's CG iterations per decade, and the first window's after the
    # last factorization it was compared with (None for that first window itself)
    windows: list = field(default_factory=list)
    seconds: float = 0.0

    measure = "estimated relative displacement error (secant iterations)"

    @property
    def converged(self) -> bool:
        return bool(self.gaps) and self.final_gap <= self.tol and \
            self.residuals[-1] <= self.tol and self.changes[-1] <= self.tol

    def as_dict(self) -> dict:
        return {**super().as_dict(), "option": self.option, "residuals": list(self.residuals),
                "changes": list(self.changes), "linear_iterations": list(self.linear),
                "factorized": list(self.factorized), "refreshes": self.refreshes,
                "cg_per_decade_windows": [list(w) for w in self.windows]}

    def report(self) -> list:
        return [("secant iterations", f"{self.iterations} ({self.option}; "
                 f"{sum(self.linear)} linear iterations, {sum(self.factorized)} element "
                 f"factorizations, {self.refreshes} refreshes)"),
                ("final secant error", f"{self.final_gap:.2e}, residual "
                 f"{self.residuals[-1] if self.residuals else 0.0:.2e} (tol {self.tol:g})")]

    def failure_report(self) -> list:
        rows = super().failure_report()
        if self.residuals:
            rows.append("  last residuals: " + ", ".join(f"{g:.2e}" for g in self.residuals[-8:]))
            rows.append("  last E_s changes: " + ", ".join(f"{g:.2e}" for g in self.changes[-8:]))
        return rows


class SecantIteration:
    """The secant iterations of a model's effective laws, on one solver kept for the run.

    The model's secant state (:meth:`~decm_fast.model.Model.set_secant`) is where the last
    step left it: a load step starts from the previous one's secant state and field."""

    def __init__(self, solver: Solver, option: str, tol: float, max_iterations: int,
                 progress=None, force_floor: float = 0.0):
        """``force_floor`` (N): the residual is never judged against a smaller force (2-norm)
        than this; a structure that no longer carries anything (every piece that did has
        come off) has no force of its own to judge it against. ``force_scale`` is the
        largest it was judged against, for the next solve's floor."""
        if option == "frozen" and not solver.preconditions:
            raise ValueError(f"secant = 'frozen' needs a preconditioner; {solver.name} gives "
                             "none")
        self.solver = solver
        self.option = option
        self.tol = tol
        self.max_iterations = max_iterations
        self.progress = progress
        self.force_floor = force_floor
        self.force_scale = 0.0
        self.history: SecantHistory | None = None
        self._factored = self._keys()  # the element states the solver factorized
        self._per_decade: float | None = None  # CG iterations per decade after a refresh
        self._window: list = []  # (CG iterations, decades) of the last corrections

    def _keys(self) -> list:
        model = self.solver.model
        return [model.element_key(e) for e in range(model.n_elements)]

    def _behind(self) -> list:
        """The elements whose state the solver has not factorized."""
        return [e for e, (a, b) in enumerate(zip(self._keys(), self._factored)) if a != b]

    def factorize_state(self) -> int:
        """Factorize the elements whose secant state the solver has not factorized (for a
        solve that needs the solver's own stiffness to be the model's: contact condensed
        through it); returns how many."""
        return self._refactorize()

    def _refactorize(self) -> int:
        behind = self._behind()
        done = self.solver.update(behind) if behind else None
        self._factored = self._keys()
        return 0 if done is None else len(done.elements)

    def solve(self, loads, prescribed: np.ndarray, u0: np.ndarray | None = None
              ) -> np.ndarray:
        """The field of ``loads`` with ``prescribed`` on the fixed DOFs, from ``u0`` (the
        previous step's field; zero by default). ``loads`` is a :class:`Loads`, or a
        callable that gives the loads in the model's state now: thermal loads follow the
        secant stiffness (``B' D_s eps_0``), so they are read again after every change."""
        solver, model = self.solver, self.solver.model
        t0 = time.perf_counter()
        self.history = SecantHistory(method=f"secant/{solver.name}", tol=self.tol,
                                     option=self.option)
        u = np.zeros(model.n_dofs) if u0 is None else np.array(u0, dtype=float)
        u[solver.fixed] = prescribed[solver.fixed]
        steps = _FreeSteps(self, loads if callable(loads) else (lambda: loads), t0)
        u = iterate(u, steps, self.max_iterations)
        h = self.history
        h.seconds = time.perf_counter() - t0
        log.info("secant (%s, %s): %d iterations, %d linear, %d element factorizations, "
                 "residual %.2e", self.option, solver.name, h.iterations, sum(h.linear),
                 sum(h.factorized), h.residuals[-1] if h.residuals else 0.0)
        return u

    def _correction(self, r: np.ndarray, zero: Loads, residual: float, state) -> tuple:
        """The correction for the residual ``r`` (zero on the fixed DOFs) of the state
        ``state`` (:meth:`~decm_fast.model.Model.triangle_constitutive`), the linear
        iterations it took and the elements a refresh factorized after it."""
        solver = self.solver
        if self.option != "frozen":
            d = solver.solve(Loads(zero.element_f, r, 0.0), zero.point_f)
            hist = solver.history
            return d, (0 if hist is None else hist.iterations), 0
        fixed = solver.fixed

        model = solver.model

        def apply(v):
            out = model.stiffness_product(v, state)
            out[fixed] = 0.0
            return out

        # a correction need not be exact: the secant iterations around it take the next
        # step anyway (an inexact Newton's forcing term); nor below what the residual has
        # left to lose before the tolerance
        eta = min(0.5, max(ETA, 0.1 * self.tol / max(residual, 1e-300)))
        hist = KrylovHistory(method=f"frozen/{solver.name}", tol=eta)
        with one_blas_thread():
            d = pcg(apply, solver.precondition, r, eta, solver.options.max_cycles, hist,
                    dot=np.dot)
        d[fixed] = 0.0
        n = hist.iterations
        decades = -math.log10(max(hist.final_gap, 1e-300)) if n else 0.0
        refactorized = 0
        # the CG count per decade of residual, over windows of a few corrections (one
        # correction of a few iterations is too coarse a count); the first window is the
        # one after the last factorization that solves a state other than the factorized one
        if decades > 0 and self._behind():
            self._window.append((n, decades))
            if len(self._window) == REFRESH_WINDOW:
                per_decade = sum(w[0] for w in self._window) / sum(w[1] for w in self._window)
                self._window = []
                self.history.windows.append((per_decade, self._per_decade))
                if self._per_decade is None:
                    self._per_decade = per_decade
                elif per_decade > REFRESH_GROWTH * self._per_decade:
                    refactorized = self._refactorize()
                    self.history.refreshes += 1
                    log.info("secant: the frozen preconditioner refreshed (%d elements; "
                             "%.1f CG iterations per decade, %.1f after the last "
                             "factorization)", refactorized, per_decade, self._per_decade)
                    self._per_decade = None
        return d, n, refactorized


def state_change(model, moduli: np.ndarray) -> float:
    """The largest change of ``E_s / E`` in a triangle from the model's secant state now to
    ``moduli`` (the convergence test on the state every secant iteration makes)."""
    return float(np.abs(moduli - model.secant_state()).max(initial=0.0))


@dataclass(frozen=True)
class Measured:
    """What a secant iteration measured at its iterate: whether the iterations have
    converged there, and whether Anderson's acceleration starts again from a plain step."""

    converged: bool
    restart: bool = False


class SecantSteps(ABC):
    """One kind of secant iteration, as :func:`iterate` drives it: the convergence test at
    an iterate, the inner solve that gives its correction, and what follows the next
    iterate. Two kinds: the free iterations of :class:`SecantIteration` (the correction a
    linear solve of the residual) and those around a crack-contact solve
    (:mod:`decm_fast.analysis.crack_secant`: the correction the contact field's
    difference from the iterate)."""

    # the iterates mixed with one BLAS thread (long vectors, few products: threads only
    # wait); the mixing's dot products then sum in one order
    one_thread = False

    @property
    @abstractmethod
    def history(self) -> History:
        """What an error at the cap carries."""

    @abstractmethod
    def measure(self, k: int, x: np.ndarray) -> Measured:
        """Iteration ``k``'s (from 1) test at the iterate ``x``."""

    @abstractmethod
    def correction(self, k: int, x: np.ndarray) -> np.ndarray:
        """The inner solve: the correction of ``x``."""

    def moved(self, k: int, x: np.ndarray, d: np.ndarray, x_next: np.ndarray) -> bool:
        """Iteration ``k`` went from ``x`` by the correction ``d`` to ``x_next``; False ends
        the iterations there (the steps say why)."""
        return True

    @abstractmethod
    def exhausted(self, iterations: int) -> str:
        """Why the iterations stop at the cap of ``iterations``, in words."""


def iterate(x: np.ndarray, steps: SecantSteps, max_iterations: int) -> np.ndarray:
    """The secant iterations from ``x``: tested at every iterate, corrected by the inner
    solve, the next iterate mixed of the last ones (:class:`Anderson`), at most
    ``max_iterations`` times. Returns the iterate at which they converged, or the one at
    which ``steps.moved`` ended them; at the cap, a :class:`ConvergenceError` with the
    steps' history."""
    mixer = Anderson(ANDERSON_DEPTH)
    for k in range(1, max_iterations + 1):
        measured = steps.measure(k, x)
        if measured.converged:
            return x
        if measured.restart:
            mixer.restart()
        d = steps.correction(k, x)
        if steps.one_thread:
            with one_blas_thread():
                x_next = mixer.next(x, d)
        else:
            x_next = mixer.next(x, d)
        if not steps.moved(k, x, d, x_next):
            return x_next
        x = x_next
    raise ConvergenceError(steps.exhausted(max_iterations), steps.history, Failure.MAX_CYCLES)


class _FreeSteps(SecantSteps):
    """The free iterations of one :meth:`SecantIteration.solve`: at ``u_k`` the moduli give
    the state (from the second iteration on) and the residual, and the correction solves
    for it (by the option's linear solve)."""

    one_thread = True

    def __init__(self, it: SecantIteration, loads_now, t0: float):
        self.it = it
        self.model = it.solver.model
        self.loads_now = loads_now
        self.loads = loads_now()
        self.f = self.model.global_load(self.loads)
        self.zero = self.loads.zero()
        self.t0 = t0
        self.threshold = it.tol if it.option == "refactorize" else 0.0
        self.previous = None  # |d| of the last correction
        # this iteration's measures: the state's products (Model.triangle_constitutive), the
        # residual (and its vector), the change of the state, the elements factorized and
        # the linear solver's iterations
        self.constitutive = None
        self.r = np.zeros(0)
        self.residual = 0.0
        self.change = 0.0
        self.factorized = 0
        self.linear = 0

    @property
    def history(self) -> SecantHistory:
        return self.it.history

    def measure(self, k: int, u: np.ndarray) -> Measured:
        it, model, h = self.it, self.model, self.it.history
        moduli = model.secant_moduli(u, self.loads.delta_T)[:, 1]
        change = state_change(model, moduli)
        factorized = 0
        # the first correction keeps the state the step starts from: the moduli of a
        # field with only the new prescribed values (the strain all at the driven edge)
        # would start it far from the answer
        if k > 1:
            if model.set_secant(moduli, self.threshold) and self.loads.delta_T:
                self.loads = self.loads_now()
                self.f = model.global_load(self.loads)
            if it.option == "refactorize":
                factorized = it.factorize_state()
        # the products of this state, matrix-free: at 16 x 16 elements one costs a tenth
        # of assembling the secant stiffness
        self.constitutive = model.triangle_constitutive()
        ku = model.stiffness_product(u, self.constitutive)
        r = self.f - ku
        r[it.solver.fixed] = 0.0
        scale = max(float(np.linalg.norm(ku)), float(np.linalg.norm(self.f)))
        it.force_scale = max(it.force_scale, scale)
        scale = max(scale, it.force_floor, 1e-300)
        residual = float(np.linalg.norm(r)) / scale
        if not (math.isfinite(residual) and math.isfinite(change)):
            raise ConvergenceError(f"secant iterations: a non-finite residual at iteration "
                                   f"{k}", h, Failure.NON_FINITE)
        if k > 1 and h.gaps[-1] <= it.tol and residual <= it.tol and change <= it.tol:
            h.residuals[-1], h.changes[-1] = residual, change
            return Measured(True)
        self.r, self.residual, self.change, self.factorized = r, residual, change, factorized
        return Measured(False, bool(h.residuals) and residual > RESTART_GROWTH *
                        min(h.residuals))

    def correction(self, k: int, u: np.ndarray) -> np.ndarray:
        d, self.linear, refreshed = self.it._correction(self.r, self.zero, self.residual,
                                                        self.constitutive)
        self.factorized += refreshed
        return d

    def moved(self, k: int, u: np.ndarray, d: np.ndarray, u_next: np.ndarray) -> bool:
        h = self.it.history
        umax = max(float(np.abs(u + d).max()), 1e-300)
        size = float(np.abs(d).max()) / umax
        previous = self.previous
        rho = MAX_CONTRACTION if previous is None or previous == 0.0 else \
            min(size / previous, MAX_CONTRACTION)
        # the first correction has no contraction to go by: it counts in full
        estimate = size if previous is None else size * rho / (1.0 - rho)
        self.previous = size
        h.gaps.append(estimate)
        h.residuals.append(self.residual)
        h.changes.append(self.change)
        h.linear.append(self.linear)
        h.factorized.append(self.factorized)
        if self.it.progress is not None:
            self.it.progress(k, estimate)
        log.debug("secant %d: residual %.2e, E_s change %.2e, correction %.2e (%d linear "
                  "iterations, %d factorized)", k, self.residual, self.change, size,
                  self.linear, self.factorized)
        return True

    def exhausted(self, iterations: int) -> str:
        h = self.it.history
        h.seconds = time.perf_counter() - self.t0
        return (f"secant iterations did not reach tol = {self.it.tol:g} in {iterations} "
                f"iterations (error {h.final_gap:.3g}, residual {h.residuals[-1]:.3g})")


class Anderson:
    """Anderson's acceleration of a fixed-point iteration ``x <- x + d(x)``: the next
    iterate combines the last ``depth`` ones so that their corrections cancel as far as
    they can, in the least-squares sense (type II, Walker and Ni 2011). Plain secant
    iterations contract by 0.6-0.7 per iteration where the moduli fall to a fifth of E;
    the combination takes the same iterate and correction, nothing else."""

    def __init__(self, depth: int):
        self.depth = depth
        self.restart()

    def restart(self) -> None:
        """Forget the iterates: the next step is a plain one."""
        self._dx: list = []
        self._dd: list = []
        self._last = None

    def next(self, x: np.ndarray, d: np.ndarray) -> np.ndarray:
        """The iterate after ``x``, whose correction is ``d``."""
        if self._last is not None:
            x0, d0 = self._last
            self._dx.append(x - x0)
            self._dd.append(d - d0)
            if len(self._dx) > self.depth:
                del self._dx[0], self._dd[0]
        self._last = (x.copy(), d.copy())
        if not self._dd or self.depth == 0:
            return x + d
        # the small least-squares problem by its normal equations, scaled: the columns are
        # few and long (a least-squares solver's QR of them cost as much as a correction)
        G = np.array([[np.dot(a, b) for b in self._dd] for a in self._dd])
        rhs = np.array([np.dot(a, d) for a in self._dd])
        s = 1.0 / np.sqrt(np.maximum(np.diag(G), 1e-300))
        gamma = s * np.linalg.lstsq(G * s[:, None] * s[None, :], rhs * s, rcond=1e-12)[0]
        out = x + d
        for g, dx, dd in zip(gamma, self._dx, self._dd):
            out -= g * (dx + dd)
        return out
