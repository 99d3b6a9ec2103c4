"""The solver protocol: every method is an object built from a model, factorized once,
solved many times, and updated element by element when the model changes.

- ``solve(loads, prescribed) -> u``: the displacements (n_dofs,) for those loads, with
  ``prescribed`` imposed on the solver's fixed DOFs; ``history`` then holds that solve's
  record;
- ``solve_many(columns, needed=None)``: the same for prescribed displacements only (no
  loads), one column (n_dofs, k) each; with ``needed`` (global DOFs), only the field of the
  elements holding those DOFs need be right (the caller reads their reactions);
- ``reactions(u, loads, dofs=None)``: ``K u - f`` on the global DOFs;
- ``update(elements)``: the named discrete elements changed (their stiffness or loads, in
  the model); refactorize or recondense those only, keep every other factorization, and
  return what was redone;
- ``remesh(model, elements)``: the run has a new model of the same scene, remeshed in the
  named elements only (a crack increment): move to it, factorizing the remeshed elements
  and keeping every other element's factorization.

The Dirichlet/Neumann pattern ``fixed`` (the model's supports and driven DOFs, plus any the
caller prescribes, such as contact pair DOFs) is fixed for the life of the object, or until
a ``remesh``, which takes the new model's (or the ones it is given).
"""

from __future__ import annotations

import logging
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..model import Loads, Model
from ..scene import SolverOptions
from .history import History
from .parallel import SerialComm

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Update:
    """What :meth:`Solver.update` redid: the elements named, the factorizations it computed
    for them (element-level; for the monolithic solver, its one matrix of the whole mesh),
    and the global ones it had to redo besides (the BDDC coarse problem where it was
    factorized whole rather than updated, the assembled interface)."""

    elements: tuple
    factorizations: int
    global_factorizations: int
    seconds: float


class Solver(ABC):
    """One method for the model's equations (see the module's docstring for the protocol).

    ``factorizations`` counts the factorizations the object has computed at element level
    (the monolithic solver: of its one matrix), ``global_factorizations`` those of global
    problems built from the elements (the BDDC coarse problem, each time it is factorized
    whole rather than updated; the assembled interface); both are cumulative. ``timings`` accumulates seconds by phase (``factor``: the set-up,
    ``solve``: the solves, ``update``: the updates).
    """

    name: str = ""
    distributed = False  # whether it runs over several MPI ranks
    # whether it solves a mesh whose twin nodes a crack along an element side has split
    debonded_sides = True
    # the equilibrium residual a field of this method may have, in units of its tol
    # (decm_fast.analysis.equilibrium): what its stopping test leaves, with a margin
    residual_factor = 1000.0
    description = ""

    def __init__(self, model: Model, options: SolverOptions, fixed: np.ndarray | None = None,
                 comm=None, progress=None):
        self.model = model
        self.options = options
        self.fixed = model.fixed if fixed is None else fixed
        self._fixed_by_model = fixed is None
        self.comm = comm or SerialComm()
        self.progress = progress
        self.factorizations = 0
        self.global_factorizations = 0
        self.history: History | None = None
        self.timings = {"factor": 0.0, "solve": 0.0}

    @abstractmethod
    def solve(self, loads: Loads, prescribed: np.ndarray) -> np.ndarray:
        """Displacements for ``loads`` with ``prescribed`` on the fixed DOFs."""

    def solve_many(self, columns: np.ndarray, needed: np.ndarray | None = None) -> np.ndarray:
        """Columns (n_dofs, k) of prescribed values, no loads: displacements (n_dofs, k).
        ``needed``: the DOFs whose elements' fields the caller reads; this default solves
        every field whole."""
        zero = self.model.loads().zero()
        return np.column_stack([self.solve(zero, columns[:, j])
                                for j in range(columns.shape[1])])

    def reactions(self, u: np.ndarray, loads: Loads | None, dofs=None) -> np.ndarray:
        """``K u - f`` on the global DOFs (only ``dofs`` when given)."""
        return self.model.reactions(u, loads, dofs)

    def update(self, elements) -> Update:
        """Refactorize or recondense the named elements only; see :class:`Update`."""
        elements = tuple(sorted({int(e) for e in elements}))
        t0 = time.perf_counter()
        before = self.factorizations, self.global_factorizations
        if elements:
            self._update(elements)
        seconds = time.perf_counter() - t0
        self.timings["update"] = self.timings.get("update", 0.0) + seconds
        done = Update(elements, self.factorizations - before[0],
                      self.global_factorizations - before[1], seconds)
        log.debug("%s: updated %d elements (%d factorizations, %d global) in %.3f s", self.name,
                 len(elements), done.factorizations, done.global_factorizations, seconds)
        return done

    # whether :meth:`precondition` applies an approximate inverse of the factorized model
    preconditions = False

    def precondition(self, r: np.ndarray) -> np.ndarray:
        """An approximate inverse of the stiffness this object factorized, applied to
        ``r`` (n_dofs,) on the free DOFs (zero on the fixed ones in and out): a fixed,
        symmetric positive definite operator, for conjugate gradients on a nearby model (the
        secant one of an effective law). Only for solvers with ``preconditions``."""
        raise NotImplementedError(f"{self.name} gives no preconditioner")

    @abstractmethod
    def _update(self, elements: tuple) -> None:
        """Redo what the named elements need, counting what it factorizes."""

    def remesh(self, model: Model, elements, fixed: np.ndarray | None = None) -> Update:
        """Move to ``model``, the same scene meshed again in ``elements`` only (its node
        numbering may differ); the fixed DOFs become the new model's, or ``fixed`` for a
        solver built with its own (elements whose DOF pattern that changes are factorized
        again too). See :class:`Update`."""
        if fixed is None and not self._fixed_by_model:
            raise ValueError(f"{self.name}: a solver built with its own fixed DOFs needs "
                             "them again to follow a remeshed model")
        elements = tuple(sorted({int(e) for e in elements}))
        t0 = time.perf_counter()
        before = self.factorizations, self.global_factorizations
        self.model, self.fixed = model, (model.fixed if fixed is None else fixed)
        self._remesh(elements)
        seconds = time.perf_counter() - t0
        self.timings["update"] = self.timings.get("update", 0.0) + seconds
        done = Update(elements, self.factorizations - before[0],
                      self.global_factorizations - before[1], seconds)
        log.info("%s: remeshed %d elements (%d factorizations, %d global) in %.3f s",
                 self.name, len(elements), done.factorizations, done.global_factorizations,
                 seconds)
        return done

    @abstractmethod
    def _remesh(self, elements: tuple) -> None:
        """Rebuild on ``self.model``, factorizing the named elements only."""


SOLVERS: dict = {}


def register(cls):
    """Make a :class:`Solver` class available under its ``name`` (a scene's ``method``)."""
    SOLVERS[cls.name] = cls
    return cls


def make_solver(model: Model, options: SolverOptions, fixed=None, comm=None,
                progress=None) -> Solver:
    """The solver the options name, built from ``model``. A method that does not run over
    several MPI ranks gets one process (each rank then runs it whole)."""
    cls = SOLVERS[options.method]
    comm = comm or SerialComm()
    if comm.size > 1 and not cls.distributed:
        if comm.rank == 0:
            log.warning("only %s run over MPI ranks; %s runs whole on each of the %d ranks",
                        ", ".join(n for n, c in SOLVERS.items() if c.distributed), cls.name,
                        comm.size)
        comm = SerialComm()
    return cls(model, options, fixed=fixed, comm=comm, progress=progress)
