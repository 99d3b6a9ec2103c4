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
from .factorization import factorize
from .history import DirectHistory, backward_error, max_row_sum
from .krylov import KrylovHistory, pcg
from .protocol import Solver, register
from .substructure import Substructure

log = logging.getLogger(__name__)


class SubstructuredSolver(Solver):
    """Elements condensed onto their twin nodes once; each solve condenses the loads, solves
    the twin-node problem (:meth:`interface_solve`) and recovers the interiors."""

    edges = False  # whether the substructure's coarse space holds the side averages

    def __init__(self, model, options, fixed=None, comm=None, progress=None):
        super().__init__(model, options, fixed, comm, progress)
        self._interface_factorizations = 0
        self._last = None  # the last solve's displacements, carried over a remesh
        self._last_mesh = None  # the mesh they are on
        self._guess = None
        self._remeshed: tuple = ()  # the elements remeshed since the last solve
        self._zero = None  # no loads, the layout :meth:`precondition` fills
        t0 = time.perf_counter()
        with one_blas_thread():
            self.sub = Substructure(model, fixed=self.fixed, comm=self.comm,
                                    edges=self.edges)
            self._factor_interface()
        self._count()
        self.timings["factor"] += time.perf_counter() - t0

    def _count(self):
        # element factorizations are summed over the ranks; the global ones are shared
        self.factorizations = self.comm.allreduce(self.sub.factorizations)
        self.global_factorizations = self.sub.coarse_factorizations \
            + self._interface_factorizations

    def solve(self, loads, prescribed):
        t0 = time.perf_counter()
        sub = self.sub
        with one_blas_thread():
            g = sub.condensed_rhs(loads, prescribed)
            t1 = time.perf_counter()
            x = self.interface_solve(g)
            t2 = time.perf_counter()
            u = sub.recover(x)
        self._last, self._last_mesh = u, self.model.mesh
        self._guess, self._remeshed = None, ()
        t3 = time.perf_counter()
        for name, dt in (("condense", t1 - t0), ("iterate", t2 - t1), ("recover", t3 - t2),
                         ("solve", t3 - t0)):
            self.timings[name] = self.timings.get(name, 0.0) + dt
        return u

    preconditions = True

    def precondition(self, r):
        """The interior solves and the interface solve of the factorized elements on ``r``
        taken as point loads: ``u_I = K_II^-1 (r_I - K_IB u_B)`` with ``u_B`` the interface
        operator's (approximate) inverse on ``r_B - K_BI K_II^-1 r_I``. For decm-fast that
        inverse is one BDDC application (:meth:`interface_precondition`): a fixed symmetric
        positive definite operator, as cheap as one CG iteration; for decm-direct the
        factorized interface, which makes it the exact inverse."""
        sub = self.sub
        if self._zero is None or len(self._zero.point_f) != len(r):
            self._zero = self.model.loads().zero()
        with one_blas_thread():
            g = sub.condensed_rhs(replace(self._zero, point_f=r), self._zero.point_f)
            x = self.interface_precondition(g) if sub.n_gamma else g
            return sub.recover(x)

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
        # elements (new keys) are factorized
        old = self.sub
        self._zero = None
        with one_blas_thread():
            self.sub = Substructure(self.model, fixed=self.fixed, comm=self.comm, reuse=old,
                                    edges=self.edges)
            self._factor_interface()
        self._count()
        self._remeshed = tuple(sorted(set(self._remeshed) | set(elements)))
        self._guess = self._carried()

    def _carried(self) -> np.ndarray | None:
        """The last solve's twin-node displacements carried to the new numbering: every
        element not remeshed since keeps its nodes (its local order is the same), and a
        twin node only a remeshed element knows starts from zero."""
        if self._last is None:
            return None
        gm_old, gm_new = self._last_mesh, self.model.mesh
        if gm_old.n_elements != gm_new.n_elements:
            return None
        keep = np.ones(gm_new.n_elements, dtype=bool)
        keep[list(self._remeshed)] = False
        if not np.array_equal(np.diff(gm_new.dof_start)[keep], np.diff(gm_old.dof_start)[keep]):
            return None  # a kept element gained node copies: start from zero
        return self.sub.carried(self._last, gm_old, keep)

    def _factor_interface(self):
        """Factorize what the interface solve needs, once per set of element operators."""

    def interface_solve(self, g: np.ndarray) -> np.ndarray:
        """The twin-node displacements for the condensed loads ``g``."""
        raise NotImplementedError


@register
class DecmFastSolver(SubstructuredSolver):
    """BDDC-preconditioned conjugate gradients on the twin-node problem."""

    name = "decm-fast"
    distributed = True
    description = "the same twin-node problem by conjugate gradients with a BDDC preconditioner"

    @property
    def edges(self):
        return self.options.coarse == "edges"

    def _factor_interface(self):
        if self.sub.n_gamma:
            self.sub.factor_coarse()

    def interface_precondition(self, g):
        return self.sub.precondition(g)

    def interface_solve(self, g):
        sub = self.sub
        self.history = KrylovHistory(method=self.name, tol=self.options.tol)
        if sub.n_gamma == 0:
            return g
        x = pcg(sub.apply, sub.precondition, g, self.options.tol, self.options.max_cycles,
                self.history, dot=sub.dot, progress=self.progress, x0=self._guess)
        log.info("%s: %d types for %d elements, %d twin-node DOFs, %d iterations (cond ~ "
                 "%.3g)", self.name, len(sub.types), len(sub.elements), sub.n_gamma,
                 self.history.iterations, self.history.condition)
        return x


@register
class DecmDirectSolver(SubstructuredSolver):
    """The condensed twin-node problem assembled and factorized (one process)."""

    name = "decm-direct"
    description = "the same twin-node problem, condensed, assembled and factorized"

    def _factor_interface(self):
        self.factor = None
        if self.sub.n_gamma:
            S = self.sub.assembled()
            self.factor = factorize(S)
            self._S, self._norm = S, max_row_sum(S)
            self._interface_factorizations += 1

    def interface_precondition(self, g):
        return g if self.factor is None else self.factor(g)

    def interface_solve(self, g):
        x = g if self.factor is None else self.factor(g)
        err = 0.0 if self.factor is None else backward_error(self._S, x, g, self._norm)
        self.history = DirectHistory(method=self.name, tol=self.options.tol, gaps=[err])
        return x
