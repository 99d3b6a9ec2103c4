"""The reference: one global mesh (twin nodes merged), assembled and factorized by CHOLMOD."""

from __future__ import annotations

import logging
import time

import numpy as np

from ..errors import SingularMatrixError
from .factorization import factorize
from .history import DirectHistory, backward_error, max_row_sum
from .protocol import Solver, register

log = logging.getLogger(__name__)


@register
class MonolithicSolver(Solver):
    """CHOLMOD on the assembled free-free block of the merged mesh."""

    name = "monolithic"
    description = "one global mesh (twin nodes merged) factorized by CHOLMOD: the reference"

    def __init__(self, model, options, fixed=None, comm=None, progress=None):
        super().__init__(model, options, fixed, comm, progress)
        self.free = ~self.fixed
        self._factorize()

    def _factorize(self):
        t0 = time.perf_counter()
        K = self.model.global_stiffness()
        self.K_ff = K[self.free][:, self.free]
        self.K_fx = K[self.free][:, ~self.free].tocsr()
        t1 = time.perf_counter()
        self.timings["assemble"] = self.timings.get("assemble", 0.0) + t1 - t0
        try:
            self.factor = factorize(self.K_ff)
        except SingularMatrixError as e:
            raise SingularMatrixError("the assembled stiffness is singular: some part of the "
                                      f"domain is not held by the supports ({e})") from None
        self.norm = max_row_sum(self.K_ff)
        self.factorizations += 1
        self.timings["factor"] += time.perf_counter() - t1
        log.info("monolithic: %d DOFs (%d free) factorized", self.model.n_dofs,
                 int(self.free.sum()))

    def _solve_free(self, rhs: np.ndarray) -> np.ndarray:
        x = self.factor(rhs)
        # one step of iterative refinement: with stiffness contrasts of 1e6 the Cholesky
        # round-off otherwise shows as a 1e-7 defect in the equilibrium of the reactions
        x += self.factor(rhs - self.K_ff @ x)
        self.history = DirectHistory(method=self.name, tol=self.options.tol,
                                     gaps=[backward_error(self.K_ff, x, rhs, self.norm)])
        return x

    def solve(self, loads, prescribed):
        t0 = time.perf_counter()
        f = self.model.global_load(loads)
        u = np.where(self.fixed, prescribed, 0.0)
        u[self.free] = self._solve_free(f[self.free] - self.K_fx @ prescribed[~self.free])
        self.timings["solve"] += time.perf_counter() - t0
        return u

    preconditions = True

    def precondition(self, r):
        """The factorized stiffness's exact inverse on the free DOFs."""
        z = np.zeros_like(r)
        z[self.free] = self.factor(r[self.free])
        return z

    def solve_many(self, columns, needed=None):
        """All columns in one multi-right-hand-side solve (every field whole)."""
        t0 = time.perf_counter()
        U = np.where(self.fixed[:, None], columns, 0.0)
        U[self.free] = self._solve_free(-(self.K_fx @ columns[~self.free]))
        self.timings["solve"] += time.perf_counter() - t0
        return U

    def _update(self, elements):
        # the global matrix has no element-level factorization to keep: reassemble it with
        # the changed elements and factorize it again
        self._factorize()

    def _remesh(self, elements):
        self.free = ~self.fixed
        self._factorize()
