"""The secant iterations of a cracking run (Section 2.3 with the faces of Section 2.1).

The free secant iterations come first (:class:`~decm_fast.solvers.secant.SecantIteration`).
While crack faces touch, secant iterations follow around the contact solve: the contact
pairs are condensed through the solver, so it is factorized at the state each contact solve
uses, and the state follows the contact field until it changes by less than tol. They are
the same loop as the free ones (:func:`~decm_fast.solvers.secant.iterate`), with the
contact solve as the inner solve (:class:`FaceSecant`). Where a piece stands on its crack
faces only, every solve is a contact one.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..contact.crack_faces import ContactField, displacement_scale
from ..model import Model
from ..scene import SolverOptions
from ..solvers.secant import Measured, SecantIteration, SecantSteps, iterate, state_change
from .crack_state import CrackState

# the secant iterations around a crack contact solve keep the pairs' condensation this many
# iterations at most; from then on they condense the pairs at every state (the contact
# states may flip between initial-stiffness steps where the moduli have fallen far from
# those condensed, and the iterations never settle)
CONDENSE_EVERY = 25

# contact(u, iterate): the field with contact on the crack faces, from the free field ``u``
# (None: a piece stands on its faces only) and, where the condensation is kept, the secant
# iterate whose moduli the model has (:meth:`~decm_fast.contact.CrackFaceContact.solve`)
ContactSolve = Callable[[np.ndarray | None, np.ndarray | None], ContactField]


def secant_solve(state: CrackState, options: SolverOptions, contact: ContactSolve,
                 factor: float, step: int, condense_every: int = CONDENSE_EVERY
                 ) -> ContactField:
    """The field of load factor ``factor`` in load step ``step`` on the state's model, its
    effective laws at their secant state: the free secant iterations on the run's solver,
    then, while faces touch, those around the contact solve (:class:`FaceSecant`). Faces
    that open again give the free iterations back."""
    model = state.model
    if pair_solves(state):  # every solve is a pair one (a piece stands on its faces only,
        # or the interfaces' twin pairs are in the problem), the pairs' problem following
        # the elements whose state changed
        secant = None
        field = contact(None, None)
        u = field.u
    else:
        # the residual of a structure whose loaded pieces have all come off is judged
        # against a thousandth of the largest force of the run, not its own (none)
        secant = SecantIteration(state.solver, options.secant, options.tol,
                                 options.max_secant, force_floor=1e-3 * state.secant_force)
        u = secant.solve(lambda: model.loads(factor), model.prescribed(factor))
        state.secant_force = max(state.secant_force, secant.force_scale)
        state.secant_iterations += secant.history.iterations
        field = contact(u, None)
        if field.contact is None:
            return field
    steps = FaceSecant(state, model, model.loads(factor).delta_T, options.tol, field, contact,
                       secant, step, condense_every)
    iterate(u, steps, options.max_secant)
    if steps.opened:  # the faces opened: the free iterations
        return secant_solve(state, options, contact, factor, step, condense_every)
    return steps.field


def pair_solves(state: CrackState) -> bool:
    """Whether every solve of the state is a pair solve, with no free solve before it: a
    piece stands on its crack faces only, or the scene's interfaces are relaxed (their twin
    pairs settled with the faces; the run then has no solver of the joined structure)."""
    return bool(state.pieces.free) or state.twins is not None


class FaceSecant(SecantSteps):
    """The fixed point of field -> its moduli -> the contact field of that state,
    accelerated as the free iterations are; the state is the moduli of the iterate x, the
    field returned always a contact solve's own. The pairs stay condensed at the state they
    were condensed at, the state's change a load on it (initial-stiffness steps), for
    ``condense_every`` iterations, then are condensed at every state; not under a
    temperature change, whose loads follow the state."""

    def __init__(self, state: CrackState, model: Model, delta_T, tol: float,
                 field: ContactField, contact: ContactSolve, secant: SecantIteration | None,
                 step: int, condense_every: int):
        self.state = state
        self.model = model
        self.delta_T = delta_T
        self.tol = tol
        self.field = field  # the contact field of the iterate now
        self.contact = contact
        self.secant = secant  # the free iterations before, None where a piece stands free
        self.step = step
        self.condense_every = condense_every
        self.changes: list = []  # the state's change measured at each iterate
        self.opened = False  # the faces opened: the free iterations take over

    @property
    def history(self):
        """The free iterations' history (the run's, where there were none)."""
        return self.state.history if self.secant is None else self.secant.history

    def measure(self, k: int, x: np.ndarray) -> Measured:
        model, u = self.model, self.field.u
        self.changes.append(state_change(model, model.secant_moduli(u, self.delta_T)[:, 1]))
        corrected = self.state.contact.corrected
        if self.changes[-1] <= self.tol and (not corrected or float(
                np.abs(u - x).max()) <= self.tol * displacement_scale(u)):
            if self.secant is not None:
                self.secant.factorize_state()
            return Measured(True)
        # the map changes after condense_every iterations: condensed at every state from then
        return Measured(False, restart=k - 1 == self.condense_every)

    def correction(self, k: int, x: np.ndarray) -> np.ndarray:
        return self.field.u - x

    def moved(self, k: int, x: np.ndarray, d: np.ndarray, x_next: np.ndarray) -> bool:
        model = self.model
        model.set_secant(model.secant_moduli(x_next, self.delta_T)[:, 1], self.tol)
        self.state.secant_iterations += 1
        frozen = not self.delta_T and k < self.condense_every
        pairs = pair_solves(self.state)
        self.field = self.contact(None if pairs else self.field.u, x_next if frozen else None)
        if self.field.contact is None and not pairs:
            if self.secant is not None:
                self.secant.factorize_state()
            self.opened = True
            return False
        return True

    def exhausted(self, iterations: int) -> str:
        if self.secant is not None:
            self.secant.history.changes.extend(self.changes)
        return (f"step {self.step}: the secant state with the crack faces in contact still "
                f"changes by {self.changes[-1]:.3g} after {iterations} iterations")


__all__ = ["CONDENSE_EVERY", "FaceSecant", "secant_solve"]
