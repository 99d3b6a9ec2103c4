"""One structure, factorized once, solved for many loads and prescribed displacements.

The contact solver condenses the structure onto its twin pairs and re-solves it once per load
step; every method offers the same two calls here:

- ``solve(element_f, point_f, fixed_values) -> u``: the displacements for those loads, with
  ``fixed_values`` imposed on the model's fixed DOFs;
- ``solve_many(columns)``: the same for prescribed displacements only (no loads), one column
  of ``fixed_values`` each; the monolithic solver does them as one multi-right-hand side.

The Dirichlet/Neumann pattern (``model.fixed``) is fixed for the life of the object, so its
factorizations are never redone.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from .assembly import Model, _dofs
from .errors import ConvergenceError
from .factor import factorize


def global_load(model: Model, element_f, point_f) -> np.ndarray:
    gm = model.mesh
    dofs = np.concatenate([_dofs(ids) for ids in gm.local_to_global])
    return np.bincount(dofs, weights=np.concatenate(element_f), minlength=model.n_dofs) + point_f


class MonolithicLinear:
    """CHOLMOD on the assembled free-free block."""

    def __init__(self, model: Model):
        self.model = model
        K = model.global_stiffness()
        self.free = ~model.fixed
        self.K_ff = K[self.free][:, self.free]
        self.K_fx = K[self.free][:, ~self.free].tocsr()
        self.factor = factorize(self.K_ff)
        self.solves = 0

    def _solve(self, rhs):
        x = self.factor(rhs)
        x += self.factor(rhs - self.K_ff @ x)  # one step of iterative refinement
        return x

    def solve(self, element_f, point_f, fixed_values) -> np.ndarray:
        f = global_load(self.model, element_f, point_f)
        u = np.where(self.model.fixed, fixed_values, 0.0)
        u[self.free] = self._solve(f[self.free] - self.K_fx @ fixed_values[~self.free])
        self.solves += 1
        return u

    def solve_many(self, columns: np.ndarray) -> np.ndarray:
        """Columns (n_dofs, k) of prescribed values, no loads: displacements (n_dofs, k)."""
        U = np.where(self.model.fixed[:, None], columns, 0.0)
        U[self.free] = self._solve(-(self.K_fx @ columns[~self.free]))
        self.solves += columns.shape[1]
        return U


class FastLinear:
    """decm-fast (BDDC-CG) or decm-direct on the twin-node problem; elements set up once."""

    def __init__(self, model: Model, direct: bool, tol: float, max_cycles: int, comm=None):
        from .fast import KrylovHistory, pcg
        from .substructure import Substructure

        self._pcg, self._history = pcg, KrylovHistory
        self.model, self.direct, self.tol, self.max_cycles = model, direct, tol, max_cycles
        with threadpool_limits(limits=1, user_api="blas"):
            self.sub = Substructure(model, comm=comm)
            self.factor = factorize(self.sub.assembled()) if direct and self.sub.n_gamma else None
        self.solves = 0
        self.iterations = 0

    def solve(self, element_f, point_f, fixed_values) -> np.ndarray:
        sub = self.sub
        with threadpool_limits(limits=1, user_api="blas"):
            g = sub.condensed_rhs(element_f, point_f, fixed_values)
            if sub.n_gamma == 0:
                x = g
            elif self.direct:
                x = self.factor(g)
            else:
                h = self._history(tol=self.tol)
                x = self._pcg(sub.apply, sub.precondition, g, self.tol, self.max_cycles,
                              dot=sub.dot, history=h)
                self.iterations += h.iterations
            u = sub.recover(x)
        self.solves += 1
        return u

    def solve_many(self, columns: np.ndarray) -> np.ndarray:
        zero_f = [np.zeros_like(f) for f in self.model.element_f]
        zero_p = np.zeros(self.model.n_dofs)
        return np.column_stack([self.solve(zero_f, zero_p, columns[:, j])
                                for j in range(columns.shape[1])])


class DecmLinear:
    """The paper's stabilisation cycles; condensed elements set up once."""

    def __init__(self, model: Model, tol: float, inner_tol: float, max_cycles: int):
        from .stabilisation import Stabilisation, SweepLayout, primary_support_edge

        gm = model.mesh
        self.model, self.tol, self.inner_tol, self.max_cycles = model, tol, inner_tol, max_cycles
        self.stab = Stabilisation(model, SweepLayout(gm.rows, gm.cols,
                                                     primary_support_edge(model.scene)))
        self.solves = 0
        self.iterations = 0

    def solve(self, element_f, point_f, fixed_values) -> np.ndarray:
        self.stab.set_loads(element_f, point_f, fixed_values)
        history = self.stab.run(self.tol, self.inner_tol, self.max_cycles)
        self.iterations += history.iterations
        self.solves += 1
        return self.stab.displacement()

    def solve_many(self, columns: np.ndarray) -> np.ndarray:
        zero_f = [np.zeros_like(f) for f in self.model.element_f]
        zero_p = np.zeros(self.model.n_dofs)
        return np.column_stack([self.solve(zero_f, zero_p, columns[:, j])
                                for j in range(columns.shape[1])])


def linear_solver(model: Model, method: str, tol: float, inner_tol: float, max_cycles: int,
                  comm=None):
    if method == "monolithic":
        return MonolithicLinear(model)
    if method in ("decm-fast", "decm-direct"):
        return FastLinear(model, method == "decm-direct", tol, max_cycles, comm)
    if method == "decm":
        return DecmLinear(model, tol, inner_tol, max_cycles)
    raise ValueError(method)  # pragma: no cover - validated by the scene


def reactions(model: Model, u: np.ndarray, element_f, point_f, dofs=None) -> np.ndarray:
    """``K u - f`` on the global DOFs (only the elements touching ``dofs`` when given)."""
    gm = model.mesh
    r = np.zeros(model.n_dofs)
    want = None
    if dofs is not None:
        want = np.zeros(model.n_dofs, dtype=bool)
        want[dofs] = True
    for e, ids in enumerate(gm.local_to_global):
        d = _dofs(ids)
        if want is not None and not want[d].any():
            continue
        r[d] += model.element_K[e] @ u[d] - element_f[e]
    r -= point_f
    return r


__all__ = ["ConvergenceError", "DecmLinear", "FastLinear", "MonolithicLinear", "global_load",
           "linear_solver", "reactions", "sp"]
