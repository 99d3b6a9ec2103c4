"""The last solve's field carried over a remesh, as the first guess of the next solve.

A crack increment remeshes one or two elements and renumbers the mesh; the twin-node
displacements of the last solve still hold on every other element (its nodes and their
local order are the same), and the new twin nodes between remeshed elements take the last
field interpolated at their place: from zero, the increments whose tip zone reached a side
took a fifth more iterations.
"""

from __future__ import annotations

import numpy as np

from .interface import DUAL, PRIMAL
from .substructure import Substructure


def carried(sub: Substructure, u: np.ndarray, mesh, kept: np.ndarray) -> np.ndarray:
    """Twin-node values (this rank's numbering) of ``sub`` from ``u``, a field on ``mesh``:
    an earlier mesh of the model in which the ``kept`` elements (bool per element) had the
    same nodes in the same local order. A twin DOF of a kept element takes its value
    there; the others, new twin nodes on the sides between remeshed elements, take ``u``
    interpolated at their place in the earlier mesh, or zero where it has none."""
    start, tw = sub.dof_start, sub.interface
    twin = (sub.all_codes == DUAL) | (sub.all_codes == PRIMAL)
    pos = np.flatnonzero(twin & np.repeat(kept, np.diff(start)))
    e = np.searchsorted(start, pos, side="right") - 1
    was = mesh.all_element_dofs[mesh.dof_start[e] + (pos - start[e])]
    x = np.zeros(tw.n_gamma)
    set_ = np.zeros(tw.n_gamma, dtype=bool)
    g = tw.gamma_of[sub.all_dofs[pos]]
    x[g] = u[was]
    set_[g] = True
    new = tw.gamma_dofs[~set_]
    nodes = np.unique(new // 2)
    if len(nodes):
        at = mesh.side_values(u, sub.model.mesh.points[nodes], np.flatnonzero(~kept))
        row = np.searchsorted(nodes, new // 2)
        val = at[row, new % 2]
        x[np.flatnonzero(~set_)] = np.where(np.isfinite(val), val, 0.0)
    return x[tw.local]


class CarryOver:
    """What a substructured solver keeps of its last solve for the solves after a remesh:
    the field, its mesh, the elements remeshed since, and the first guess they give
    (``guess``, None: start from zero)."""

    def __init__(self):
        self.u: np.ndarray | None = None
        self.mesh = None
        self.remeshed: tuple = ()
        self.guess: np.ndarray | None = None

    def solved(self, u: np.ndarray, mesh) -> None:
        """A solve found ``u`` on ``mesh``: the next solve starts afresh."""
        self.u, self.mesh = u, mesh
        self.guess, self.remeshed = None, ()

    def remesh(self, sub: Substructure, elements: tuple) -> None:
        """The model was remeshed in ``elements``: the guess for ``sub``, its new
        substructure."""
        self.remeshed = tuple(sorted(set(self.remeshed) | set(elements)))
        self.guess = self._guess(sub)

    def _guess(self, sub: Substructure) -> np.ndarray | None:
        """The last solve's twin-node displacements carried to the new numbering: every
        element not remeshed since keeps its nodes (its local order is the same), and a
        twin node only remeshed elements know takes the field at its place (:func:`carried`).
        None where a kept element changed its nodes: start from zero."""
        if self.u is None:
            return None
        gm_old, gm_new = self.mesh, sub.model.mesh
        if gm_old.n_elements != gm_new.n_elements:
            return None
        keep = np.ones(gm_new.n_elements, dtype=bool)
        keep[list(self.remeshed)] = False
        if not np.array_equal(np.diff(gm_new.dof_start)[keep], np.diff(gm_old.dof_start)[keep]):
            return None  # a kept element gained node copies: start from zero
        return carried(sub, self.u, gm_old, keep)
