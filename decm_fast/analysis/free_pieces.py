"""The pieces the cracks cut free: found after every remesh, held by their crack faces or
reported as a mechanism, and (``loose_pieces = "remove"``) come off.

A piece can only come free when a crack reaches a free surface. One that no support holds
may still stand on its closed crack faces (a wedge in compression, sliding with
friction): the contact solve carries it. If the faces open, or no face touches it, it is a
mechanism (:class:`LoosePiece`), by name; or it comes off: its nodes are held where they
started, so that it carries nothing, and every later mesh holds its parts too.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import ConvergenceError, Failure
from ..fracture.criterion import locate_in
from ..mesh import Pairs
from ..mesh.cracks import triangle_pieces
from ..model import Model
from ..solvers import History
from .crack_records import CrackHistory, Removal

log = logging.getLogger(__name__)


class LoosePiece(ConvergenceError):
    """The cracks cut out a piece that neither a support nor its crack faces hold;
    ``nodes``: the copies of the crack face pair whose change let it go, where the contact
    solve said (the piece is one of theirs)."""

    def __init__(self, message: str, history, reason: Failure, nodes: tuple = ()):
        super().__init__(message, history, reason)
        self.nodes = nodes


@dataclass(frozen=True)
class FreePiece:
    """A piece the cracks cut out that no support holds: where it lies (its extent and
    elements, in words), its nodes, triangles and elements."""

    where: str
    nodes: np.ndarray
    triangles: np.ndarray
    elements: tuple


def free_pieces(model: Model, twins: Pairs | None = None) -> list[FreePiece]:
    """The pieces of ``model``'s mesh that no support holds (:class:`FreePiece`): closed
    crack faces may still hold them. The copies of a twin pair (``twins``: the scene's
    contact and cohesive interfaces) are one piece: the interface's pairs hold them."""
    gm = model.mesh
    T = gm.triangles
    count, label = triangle_pieces(T, gm.n_nodes)
    if twins is not None and len(twins) and count > 1:
        links = coo_matrix((np.ones(len(twins)), (label[twins.a], label[twins.b])),
                           shape=(count, count))
        count, joined = connected_components(links, directed=False)
        label = joined[label]
    if count == 1:
        return []
    fixed = model.fixed.reshape(-1, 2)
    free = []
    for piece in range(count):  # the few pieces
        nodes = np.flatnonzero(label == piece)
        p = gm.points[nodes]
        # the rigid motions (x, y, rotation) seen by the piece's fixed DOFs
        rows = [np.column_stack([np.ones(len(p)), np.zeros(len(p)), -p[:, 1]])[fixed[nodes, 0]],
                np.column_stack([np.zeros(len(p)), np.ones(len(p)), p[:, 0]])[fixed[nodes, 1]]]
        A = np.concatenate(rows)
        if len(A) and np.linalg.matrix_rank(A / max(np.abs(A).max(), 1e-300)) == 3:
            continue
        tris = np.flatnonzero(np.isin(T[:, 0], nodes))
        elements = np.unique(gm.tri_element[tris])
        free.append(FreePiece(
            f"x {p[:, 0].min():.6g}..{p[:, 0].max():.6g}, y {p[:, 1].min():.6g}.."
            f"{p[:, 1].max():.6g} m, in elements "
            f"{[list(divmod(int(e), gm.cols)) for e in elements]}", nodes, tris,
            tuple(int(e) for e in elements)))
    return free


@dataclass
class PieceState:
    """The pieces of a cracking run: where those lie that no support holds (``free``; closed
    crack faces may hold them) and the cracks and stopped tips they were found for
    (``surfaces``), a point in each triangle of the pieces come off (``removed``) and those
    pieces by load step (``removals``); rebuilt with every model (a checkpoint keeps only
    the first four), the free pieces themselves and the model's triangles come off."""

    free: list[str] = field(default_factory=list)
    surfaces: tuple | None = None
    removed: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    removals: list[Removal] = field(default_factory=list)
    pieces: list[FreePiece] = field(default_factory=list)
    off: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __getstate__(self) -> dict:
        return {**self.__dict__, "pieces": [], "off": np.zeros(0, dtype=np.int64)}

    def update(self, model: Model, surfaces: tuple, twins: Pairs | None = None) -> None:
        """Find the free pieces of a new ``model`` whose cracks and stopped tips are
        ``surfaces`` (a piece comes free only where a crack reaches a free surface: a tip
        stopping there, a crack starting from one, a new crack); the pieces come off are
        held again on it. ``twins``: the twin pairs of the interfaces, which hold the
        pieces they join."""
        if surfaces != self.surfaces or len(self.removed) or self.free:
            free = free_pieces(model, twins)
            off = self._come_off(model, free)
            for piece in off:
                model.hold(piece.nodes)
            self.off = np.concatenate([p.triangles for p in off] + [np.zeros(0, np.int64)])
            held = {id(p) for p in off}
            self.pieces = [p for p in free if id(p) not in held]
            self.free = [p.where for p in self.pieces]
            self.surfaces = surfaces

    def _come_off(self, model: Model, free: list) -> list:
        """The free pieces that hold a point of a piece removed before (a piece come off
        may since have been cut again: each of its parts is off)."""
        if not len(self.removed) or not free:
            return []
        gm = model.mesh
        tri = locate_in(gm, self.removed)
        hit = np.zeros(len(gm.triangles), dtype=bool)
        hit[tri[tri >= 0]] = True
        return [p for p in free if hit[p.triangles].any()]

    def driven(self, model: Model) -> bool:
        """Whether a free piece holds a driven DOF: it carries the load, and cannot come
        off."""
        driven = (model.prescribed(1.0) != 0).reshape(-1, 2).any(axis=1)
        return any(driven[p.nodes].any() for p in self.pieces)

    def remove(self, model: Model, why: str, step: int, every: bool = False,
               near: tuple = ()) -> set:
        """A piece nothing holds comes off in load step ``step`` (``loose_pieces =
        "remove"``; none holds a driven DOF): its nodes are held where they started, so it
        carries nothing. The piece is the smallest of those holding a copy in ``near`` (the
        crack face pair whose change let it go, as the contact solve names it); where the
        solve names none (a slip that does not settle), the smallest of all goes first (a
        spall) and the solve is tried again, so that a larger piece its faces do hold (a
        column between the platens, held by friction) stays. ``every``: all of them (no
        crack face at all). Returns the elements the pieces lie in."""
        gm = model.mesh
        elements = set()
        free = sorted(range(len(self.pieces)), key=lambda i: len(self.pieces[i].triangles))
        named = [i for i in free if np.isin(near, self.pieces[i].nodes).any()]
        going = free if every else (named or free)[:1]
        for piece in (self.pieces[i] for i in going):
            log.warning("a piece the cracks cut out comes off (%s): %s", why, piece.where)
            model.hold(piece.nodes)
            self.off = np.concatenate([self.off, piece.triangles])
            cen = gm.points[gm.triangles[piece.triangles]].mean(axis=1)
            self.removed = np.concatenate([self.removed, cen])
            elements.update(piece.elements)
        self.removals.append(Removal(step, tuple(self.free[i] for i in going)))
        self.free = [self.free[i] for i in free if i not in going]
        self.pieces = [self.pieces[i] for i in free if i not in going]
        return elements

    def mechanism(self, run: CrackHistory, why: str, reason: Failure = Failure.UNRESTRAINED,
                  history: History | None = None, nodes: tuple = ()) -> LoosePiece:
        """The error of the first free piece, which nothing holds (``why``), with the
        ``history`` of the solve that failed (by default the run's, ``run``)."""
        return LoosePiece(
            f"the cracks cut out a piece that nothing holds (a mechanism): {self.free[0]}; "
            f"{why}", run if history is None else history, reason, nodes)


__all__ = ["FreePiece", "LoosePiece", "PieceState", "free_pieces"]
