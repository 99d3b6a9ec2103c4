"""``decm-fast``: the twin-node problem by BDDC-preconditioned conjugate gradients, and
``decm-direct``: the same condensed problem assembled and factorized.

Both solve exactly the problem the paper's stabilisation solves (continuity of displacements
and equilibrium of forces at every twin node, each element factorized once), so they return
the same answer; they converge where the paper's sweeps do not, and in a number of
iterations that does not grow with the number of elements.

The work is many small dense products and small factorizations, batched over the elements:
threaded BLAS only adds overhead there (measured 2.7x slower at 32 x 32), while the elements
themselves run in parallel threads. So BLAS runs single-threaded inside these solvers.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from ..threads import one_blas_thread
from .bddc import BDDC
from .carry_over import CarryOver
from .factorization import factorize
from .history import DirectHistory, backward_error, max_row_sum
from .krylov import KrylovHistory, pcg
from .protocol import Solver, register
from .schur import SchurComplement
from .substructure import Substructure

log = logging.getLogger(__name__)

# decm-fast's solves of many columns with one operator go direct from this many columns on
# (:meth:`DecmFastSolver.many_interface_solve`), up to this many twin-node DOFs (beyond,
# the assembled operator's factorization would outweigh the iterations it saves)
MANY_COLUMNS = 32
MANY_DIRECT_DOFS = 200_000


class SubstructuredSolver(Solver):
    """Elements condensed onto their twin nodes once (:class:`~.substructure.Substructure`);
    each solve condenses the loads, solves the twin-node problem (:meth:`interface_solve`
    on the operator :class:`~.schur.SchurComplement`) and recovers the interiors."""

    edges = False  # whether the substructure's coarse space holds the side averages

    def __init__(self, model, options, fixed=None, comm=None, progress=None):
        super().__init__(model, options, fixed, comm, progress)
        self._carry = CarryOver()  # the last solve's field, for the guess after a remesh
        self._zero = None  # no loads, the layout :meth:`precondition` fills
        t0 = time.perf_counter()
        with one_blas_thread():
            self.sub = Substructure(model, fixed=self.fixed, comm=self.comm,
                                    edges=self.edges)
            self.schur = SchurComplement(self.sub)
            self._factor_interface()
        self._count()
        self.timings["factor"] += time.perf_counter() - t0

    def _count(self):
        # element factorizations are summed over the ranks; the global ones are shared
        # (:meth:`_factor_interface` counts those)
        self.factorizations = self.comm.allreduce(self.sub.factorizations)

    def solve(self, loads, prescribed):
        t0 = time.perf_counter()
        schur = self.schur
        with one_blas_thread():
            g = schur.condensed_rhs(loads, prescribed)
            t1 = time.perf_counter()
            x = self.interface_solve(g)
            t2 = time.perf_counter()
            u = schur.recover(x)
        self._carry.solved(u, self.model.mesh)
        t3 = time.perf_counter()
        for name, dt in (("condense", t1 - t0), ("iterate", t2 - t1), ("recover", t3 - t2),
                         ("solve", t3 - t0)):
            self.timings[name] = self.timings.get(name, 0.0) + dt
        return u

    def solve_many(self, columns: np.ndarray, needed: np.ndarray | None = None) -> np.ndarray:
        """One solve per column; with ``needed``, each column's interiors are recovered in
        the elements holding those DOFs only (a condensation onto pairs reads the reactions
        there: the other elements' interior solves, most of a solve, are left out)."""
        if needed is None:
            return super().solve_many(columns, needed)
        t0 = time.perf_counter()
        schur, sub = self.schur, self.sub
        holds = np.zeros(self.model.mesh.n_elements, dtype=bool)
        owner = np.repeat(np.arange(len(sub.dof_start) - 1), np.diff(sub.dof_start))
        holds[owner[np.isin(sub.all_dofs, needed)]] = True
        todo = holds[sub.elements]
        zero = self.model.loads().zero()
        out = np.empty_like(columns)
        with one_blas_thread():
            solve = self.many_interface_solve(columns.shape[1])
            for j in range(columns.shape[1]):
                g = schur.condensed_rhs(zero, columns[:, j])
                out[:, j] = schur.recover(solve(g), todo)
        self._carry.solved(out[:, -1], self.model.mesh)
        self.timings["solve"] = self.timings.get("solve", 0.0) + time.perf_counter() - t0
        return out

    preconditions = True

    def precondition(self, r):
        """The interior solves and the interface solve of the factorized elements on ``r``
        taken as point loads: ``u_I = K_II^-1 (r_I - K_IB u_B)`` with ``u_B`` the interface
        operator's (approximate) inverse on ``r_B - K_BI K_II^-1 r_I``. For decm-fast that
        inverse is one BDDC application (:meth:`interface_precondition`): a fixed symmetric
        positive definite operator, as cheap as one CG iteration; for decm-direct the
        factorized interface, which makes it the exact inverse."""
        schur = self.schur
        if self._zero is None or len(self._zero.point_f) != len(r):
            self._zero = self.model.loads().zero()
        with one_blas_thread():
            g = schur.condensed_rhs(replace(self._zero, point_f=r), self._zero.point_f)
            x = self.interface_precondition(g) if schur.n_gamma else g
            return schur.recover(x)

    def interface_precondition(self, g: np.ndarray) -> np.ndarray:
        """An approximate inverse of the twin-node operator on ``g``."""
        raise NotImplementedError

    def _update(self, elements):
        with one_blas_thread():
            self.sub.update(elements)
            self._factor_interface()
        self._count()

    def _remesh(self, elements):
        # the new substructure takes over the old one's element types: only the remeshed
        # elements (new keys) are factorized; its operator takes over the condensed loads
        self._zero = None
        with one_blas_thread():
            self.sub = Substructure(self.model, fixed=self.fixed, comm=self.comm,
                                    reuse=self.sub, edges=self.edges)
            self.schur = SchurComplement(self.sub, reuse=self.schur)
            self._factor_interface()
        self._count()
        self._carry.remesh(self.sub, elements)

    def _factor_interface(self):
        """Factorize what the interface solve needs, once per set of element operators,
        counting it in ``global_factorizations``."""

    def interface_solve(self, g: np.ndarray) -> np.ndarray:
        """The twin-node displacements for the condensed loads ``g``."""
        raise NotImplementedError

    def many_interface_solve(self, count: int):
        """The interface solve for ``count`` right-hand sides with one operator (a
        condensation onto pairs): :meth:`interface_solve` unless a solver has a cheaper
        way for many."""
        return self.interface_solve


@register
class DecmFastSolver(SubstructuredSolver):
    """BDDC-preconditioned conjugate gradients on the twin-node problem: ``pcg`` with the
    operator :class:`~.schur.SchurComplement` and the preconditioner :class:`~.bddc.BDDC`."""

    name = "decm-fast"
    distributed = True
    description = "the same twin-node problem by conjugate gradients with a BDDC preconditioner"

    @property
    def edges(self):
        return self.options.coarse == "edges"

    def _factor_interface(self):
        previous, self.bddc = getattr(self, "bddc", None), None
        self._many = None  # the assembled operator's factorization, for many columns
        if self.schur.n_gamma:
            # its coarse problem factorized, or the last factorization updated (low rank)
            self.bddc = BDDC(self.sub, previous)
            self.global_factorizations += int(self.bddc.factor.factorized)

    def many_interface_solve(self, count):
        """With :data:`MANY_COLUMNS` columns or more on one process, the twin-node operator
        assembled and factorized once per set of element operators, its solves direct: a
        condensation onto face pairs solves one column per pair DOF (some 200 in Winkler's
        L-panel), each a conjugate-gradient run of about 14 BDDC applications, and those
        runs were two thirds of the panel's time (68 of 99 s, Python's profiler)."""
        n = self.schur.n_gamma
        if count < MANY_COLUMNS or self.comm.size > 1 or not n or n > MANY_DIRECT_DOFS:
            return self.interface_solve
        if self._many is None:
            self._many = factorize(self.schur.assembled())
            self.global_factorizations += 1
        return self._many

    def interface_precondition(self, g):
        return self.bddc.precondition(g)

    def interface_solve(self, g):
        schur = self.schur
        self.history = KrylovHistory(method=self.name, tol=self.options.tol)
        if schur.n_gamma == 0:
            return g
        x = pcg(schur.apply, self.bddc.precondition, g, self.options.tol,
                self.options.max_cycles, self.history, dot=schur.dot, progress=self.progress,
                x0=self._carry.guess)
        log.info("%s: %d types for %d elements, %d twin-node DOFs, %d iterations (cond ~ "
                 "%.3g)", self.name, len(self.sub.types), len(self.sub.elements),
                 schur.n_gamma, self.history.iterations, self.history.condition)
        return x


@register
class DecmDirectSolver(SubstructuredSolver):
    """The condensed twin-node problem assembled and factorized (one process)."""

    name = "decm-direct"
    description = "the same twin-node problem, condensed, assembled and factorized"

    def _factor_interface(self):
        self.factor = None
        if self.schur.n_gamma:
            S = self.schur.assembled()
            self.factor = factorize(S)
            self._S, self._norm = S, max_row_sum(S)
            self.global_factorizations += 1

    def interface_precondition(self, g):
        return g if self.factor is None else self.factor(g)

    def interface_solve(self, g):
        x = g if self.factor is None else self.factor(g)
        err = 0.0 if self.factor is None else backward_error(self._S, x, g, self._norm)
        self.history = DirectHistory(method=self.name, tol=self.options.tol, gaps=[err])
        return x
