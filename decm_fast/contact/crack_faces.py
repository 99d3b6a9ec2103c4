"""Contact on crack faces: the Section 2.1 laws on the node copies facing each other across a
crack (open, Mode I; closed with Coulomb friction, Mode II).

A crack face pair has the normal of its crack, not of an element side. The structure is
condensed onto the pairs' DOFs as for twin pairs (:class:`~.problem.PairProblem`), and the
condensed system turned into each pair's own frame: for a copy with crack normal n, the
DOFs (x, y) become (normal, tangent) with the tangent ``(n_y, -n_x)``. In that frame the
ties and laws of the twin pairs apply unchanged (axis 0 is the normal, copy b lies on the
side n points to).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..mesh import Pairs
from ..mesh.cracks import CrackFaces
from .problem import PairProblem


def crack_pairs(faces: CrackFaces, friction,
                fixed: np.ndarray) -> tuple[Pairs, np.ndarray, np.ndarray]:
    """The crack face pairs as contact pairs (normal axis 0, each in its own frame), their
    normals, and which of the faces' pairs they are (bool). ``friction``: one Coulomb
    coefficient, or one per face pair. Pairs whose copies a support or a driven edge holds
    are left out: the support takes their force."""
    held = fixed.reshape(-1, 2)
    keep = ~(held[faces.a].any(axis=1) | held[faces.b].any(axis=1))
    # where three faces meet (a crack's junction, a branching point) a copy faces two
    # others across faces of different normals, and one frame per copy cannot serve both:
    # a pair is kept when it is the first of both its copies, the others left out
    idx = np.flatnonzero(keep)
    first = np.full(int(max(faces.a.max(initial=-1), faces.b.max(initial=-1))) + 1,
                    len(faces.a))
    np.minimum.at(first, faces.a[idx], idx)
    np.minimum.at(first, faces.b[idx], idx)
    keep[idx] = (first[faces.a[idx]] == idx) & (first[faces.b[idx]] == idx)
    n = int(keep.sum())
    pairs = Pairs(a=faces.a[keep], b=faces.b[keep], axis=np.zeros(n, dtype=np.int64),
                  sign=np.ones(n), length=faces.length[keep],
                  friction=np.broadcast_to(np.asarray(friction, dtype=float),
                                           faces.a.shape)[keep].copy(),
                  tensile=np.full(n, np.nan), shear=np.full(n, np.nan),
                  mohr_coulomb=np.zeros(n, dtype=bool),
                  cohesive=np.zeros(n, dtype=bool), points=faces.points[keep],
                  sides=[("crack", "crack")] * n)
    return pairs, faces.normal[keep], keep


class CrackFaceProblem(PairProblem):
    """The structure condensed onto the crack face pairs, in each pair's frame."""

    def __init__(self, model, pairs: Pairs, normals: np.ndarray, options, comm=None,
                 remeshed=None):
        self.normals = np.asarray(normals, dtype=float)
        self._frame = None
        super().__init__(model, pairs, options, comm, remeshed)

    @property
    def frame(self) -> sp.csr_matrix:
        """T with ``u_xy[P] = T u_frame``: per copy, the columns (normal, tangent)."""
        if self._frame is None:
            n_p = len(self.P)
            pos = np.full(self.model.n_dofs, -1, dtype=np.int64)
            pos[self.P] = np.arange(n_p)
            rows, cols, vals = [], [], []
            for copies in (self.pairs.a, self.pairs.b):
                nx, ny = self.normals[:, 0], self.normals[:, 1]
                x, y = pos[2 * copies], pos[2 * copies + 1]
                # the x row takes (n_x, t_x) = (n_x, n_y); the y row (n_y, t_y) = (n_y, -n_x)
                rows += [x, x, y, y]
                cols += [x, y, x, y]
                vals += [nx, ny, ny, -nx]
            rows, cols, vals = (np.concatenate(v) for v in (rows, cols, vals))
            # a copy in two pairs (where two crack faces meet) appears twice: keep one
            key = rows * n_p + cols
            _, first = np.unique(key, return_index=True)
            self._frame = sp.csr_matrix((vals[first], (rows[first], cols[first])),
                                        shape=(n_p, n_p))
        return self._frame

    def _condense(self, groups: np.ndarray) -> None:
        super()._condense(groups)
        T = self.frame
        S = T.T @ self.S @ T
        self.S = S.tocsr() if self.sparse else np.asarray(S)

    def _held_reactions(self, loads, prescribed) -> np.ndarray:
        return self.frame.T @ super()._held_reactions(loads, prescribed)

    def to_global(self, u_frame: np.ndarray) -> np.ndarray:
        """The pair DOFs' displacements in x, y from their values in the pairs' frames."""
        return self.frame @ u_frame
