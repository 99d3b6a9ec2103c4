"""Dynamic relaxation (``method = "dynamic-relaxation"``): a static solution reached as the
steady state of a damped explicit run, the way DEM codes (UDEC, YADE) solve statics. The
paper says the DECM needs none of it; this method lets the claim be measured
(``bench/test_dynamics_bench.py``).

The run is fictitious: masses and damping are chosen for speed, not physics.

- **Masses.** Each DOF's mass is its Gershgorin row sum ``sum_j |K_ij|`` times
  ``MASS_FACTOR / 4``, element by element (the absolute element stiffnesses summed on the
  DOFs). Then ``omega_max^2 <= max_i sum_j |K_ij| / m_i < 4``, so a unit step is stable
  everywhere, and every DOF's own frequency is about the same (the point of the scaling).
- **Damping.** Mass-proportional, ``c = 2 omega_0``, critical for the lowest mode, whose
  frequency is the Rayleigh quotient ``du' K du / du' M du`` of the last increment, read
  every step (Underwood's adaptive dynamic relaxation).
- **Steady state.** The iterations stop when the residual ``|f - K u|`` on the free DOFs is
  ``tol`` times that of the start (``u`` = the prescribed values); ``max_cycles`` bounds
  them, and a run that reaches it raises ``ConvergenceError`` with the residuals.

Each iteration is one element-by-element product (:class:`~decm_fast.model.forces.
ElementForces`): no factorization at all.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from .. import kernels
from ..errors import ConvergenceError, Failure
from ..model.forces import ElementForces
from ..threads import one_blas_thread
from .krylov import KrylovHistory
from .protocol import Solver, register

log = logging.getLogger(__name__)

MASS_FACTOR = 1.1  # the masses' margin over the Gershgorin bound of a unit step
CHECK_EVERY = 10  # iterations between two reads of the residual


@dataclass
class RelaxationHistory(KrylovHistory):
    """Dynamic relaxation: ``gaps`` are the relative residuals ``|f - K u| / |r0|`` every
    :data:`CHECK_EVERY` iterations, ``iterations`` the time steps taken."""

    steps: int = 0
    measure = "relative residual"

    @property
    def iterations(self) -> int:
        return self.steps

    def report(self) -> list:
        return [("relaxation steps", f"{self.steps:,}"),
                ("final residual", f"{self.final_gap:.2e} (tol {self.tol:g})")]


@register
class DynamicRelaxationSolver(Solver):
    """The steady state of a damped explicit run (module docstring)."""

    name = "dynamic-relaxation"
    description = ("the static answer as the steady state of a damped explicit run "
                   "(DEM codes' way): no factorization")

    def __init__(self, model, options, fixed=None, comm=None, progress=None):
        super().__init__(model, options, fixed, comm, progress)
        self._build()

    def _build(self) -> None:
        t0 = time.perf_counter()
        self.forces = ElementForces(self.model)
        self.free = ~self.fixed
        rows = self.forces.absolute_row_sums()
        self.mass = np.where(rows > 0, 0.25 * MASS_FACTOR * rows, 1.0)
        self.timings["factor"] += time.perf_counter() - t0

    def solve(self, loads, prescribed):
        # one BLAS thread: the dot products between the kernels would otherwise leave
        # OpenBLAS's threads spinning on the cores the next kernel needs (3.9 ms a step
        # instead of 0.2 on the 16 x 16 grid)
        with one_blas_thread():
            return self._solve(loads, prescribed)

    def _solve(self, loads, prescribed):
        t0 = time.perf_counter()
        f = self.model.global_load(loads)
        n = self.model.n_dofs
        u = np.where(self.fixed, prescribed, 0.0)
        held = np.flatnonzero(self.fixed).astype(np.int64)
        f_at = np.flatnonzero(self.free & (f != 0))  # the loaded free DOFs
        f_val = f[f_at]
        inv_m = np.where(self.free, 1.0 / self.mass, 0.0)
        v = np.zeros(n)
        v_new = np.empty(n)
        zero = np.zeros(n)
        f_int = self.forces(u)
        r0 = float(np.linalg.norm((f - f_int)[self.free]))
        history = RelaxationHistory(method=self.name, tol=self.options.tol)
        self.history = history
        if r0 == 0.0:
            self.timings["solve"] += time.perf_counter() - t0
            return u
        omega0 = 0.0
        f_prev = f_int.copy()
        limit = self.options.max_cycles
        for k in range(1, limit + 1):
            c = 2.0 * omega0
            kernels.leapfrog_velocity(v, inv_m, f_int, f_int, f_at, f_val, held, zero, v_new,
                                      1.0, c, 0.0)
            u += v_new
            v, v_new = v_new, v
            f_prev, f_int = f_int, self.forces(u, f_prev)
            # Rayleigh quotient of the increment: its lowest mode dominates as the others die
            num = float(v @ (f_int - f_prev))
            den = float(self.mass @ (v * v))
            if den > 0.0 and num > 0.0:
                omega0 = min(math.sqrt(num / den), 2.0)
            if k % CHECK_EVERY == 0:
                rel = float(np.linalg.norm((f - f_int)[self.free])) / r0
                history.gaps.append(rel)
                history.steps = k
                if self.progress is not None:
                    self.progress(k, rel)
                if not math.isfinite(rel):
                    raise ConvergenceError("dynamic relaxation met values that are not "
                                           f"finite at step {k}", history, Failure.NON_FINITE)
                if rel <= self.options.tol:
                    break
        else:
            history.steps = limit
            raise ConvergenceError(f"dynamic relaxation did not reach tol = "
                                   f"{self.options.tol:g} in {limit} steps (max_cycles); "
                                   f"residual {history.final_gap:.3e}", history, Failure.MAX_CYCLES)
        log.info("dynamic relaxation: %d steps, residual %.3e", history.steps,
                 history.final_gap)
        self.timings["solve"] += time.perf_counter() - t0
        return u

    def _update(self, elements):
        self._build()

    def _remesh(self, elements):
        self._build()
