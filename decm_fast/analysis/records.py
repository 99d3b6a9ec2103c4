"""Typed records of a run: one per load step, one for the contact interface, one per run."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..contact import ContactStep
from ..mesh import Pairs
from ..model import Loads, Model
from ..model.loads import place_nodes
from ..solvers import History
from .crack_records import CrackRun
from .equilibrium import Equilibrium


@dataclass(frozen=True)
class ControlReading:
    """One displacement control (``loads[load]``, on an edge, a segment or at a point) at a
    load step: the mean displacement of its nodes (m) and the resultant of the reactions
    on them (N, the force the structure needs there), per component x, y; the load-
    displacement curve of a displacement-controlled run is made of these."""

    load: int
    where: str
    displacement: tuple[float, float]
    force: tuple[float, float]


def control_readings(model: Model, u: np.ndarray, loads: Loads,
                     tables: tuple) -> tuple[ControlReading, ...]:
    """The reading of every displacement control of ``model``'s scene for the field ``u``
    under ``loads`` (material state ``tables``)."""
    out = []
    for i, ld in enumerate(model.scene.loads):
        if ld.kind != "displacement":
            continue
        nodes = place_nodes(model.mesh, ld)
        dofs = (2 * nodes[:, None] + np.arange(2)).ravel()
        r = model.reactions(u, loads, dofs=dofs, tables=tables).reshape(-1, 2)
        disp = u[dofs].reshape(-1, 2).mean(axis=0)
        out.append(ControlReading(i, ld.where, (float(disp[0]), float(disp[1])),
                                  (float(r[:, 0].sum()), float(r[:, 1].sum()))))
    return tuple(out)


@dataclass(frozen=True)
class LoadStep:
    """One load step: its number (from 1) and load factor, the loads it applied, the
    displacements it found, and the iterations it took (the solver's for a bonded scene,
    the contact iterations with relaxed twin nodes). ``tables`` is the model's material
    state then (:meth:`~decm_fast.model.Model.tables`), which the step's stresses and
    reactions use; ``contact`` holds the pairs at the end of the step. A run that remeshes
    (cracks) keeps each step's ``model``, since the mesh and its numbering change.
    ``equilibrium`` is the field's equilibrium check (every step of every run has one).
    ``controls`` reads every displacement control (:class:`ControlReading`): its
    displacement and its reaction."""

    step: int
    factor: float
    loads: Loads
    prescribed: np.ndarray
    u: np.ndarray
    iterations: int
    tables: tuple
    contact: ContactStep | None = None
    model: Model | None = None
    equilibrium: Equilibrium | None = None  # the field's equilibrium check
    controls: tuple[ControlReading, ...] = ()
    # a cracking run in a scene with contact or cohesive interfaces: their twin pairs at the
    # end of the step (``contact`` holds the crack faces' pairs there)
    interfaces: ContactStep | None = None


@dataclass(frozen=True)
class ContactRun:
    """The contact interface of a run: the twin pairs, their DOFs, and what solving them
    cost (condensing structural solves, factorizations of the reduced pair system,
    iterations answered by the bordered all-tied factorization)."""

    pairs: Pairs
    pair_dofs: int
    condensing_solves: int
    reduced_factorizations: int
    bordered_iterations: int


@dataclass
class Run:
    """What a run did: the method and its factorization backend, the ranks, the history of
    the run (the solver's for a bonded scene, the contact history otherwise), every load
    step, the timings by phase (seconds), the factorizations (element-level and global),
    and the difference from the monolithic reference on the same mesh when checked."""

    method: str
    backend: str
    ranks: int
    history: History
    steps: list
    factorizations: int
    global_factorizations: int = 0
    timings: dict = field(default_factory=dict)
    reference_error: float | None = None
    contact: ContactRun | None = None
    cracks: CrackRun | None = None  # the cracks' record

    @property
    def iterations(self) -> int:
        """Iterations summed over the load steps."""
        return int(sum(s.iterations for s in self.steps))

    @property
    def last(self) -> LoadStep:
        return self.steps[-1]
