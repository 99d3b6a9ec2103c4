"""Pairs in frames of their own: the crack face pairs (each with its crack's normal) and the
twin pairs (each with its side's axis) condensed together, one frame per pair.

The structure is condensed onto the pairs' DOFs (:class:`~.problem.PairProblem`) and the
condensed system turned into the pairs' frames: each copy's DOFs (x, y) become the two axes
of the frame of its first pair, for a crack face pair (normal, tangent) with the tangent
``(n_y, -n_x)``, for a twin pair x and y. In that frame the ties and laws of the twin pairs
apply unchanged (the pair's ``axis`` is its normal, copy b lies on the side n points to).

Where three crack faces meet (a T junction, a branching point) or a crack face meets an
interface, a copy belongs to pairs of different frames. Such a copy keeps the frame of its
first pair; each other frame it is seen in gets two *private* unknowns, the copy's
displacement in that frame, bound to the copy's own by two multipliers:
``w_private - R_private R_own^T w_own = 0``. The pair system is then a symmetric saddle
point (factorized by LU, never by Cholesky), and every pair keeps its own frame: none is
left out. A problem with no such copy is the pair system it always was.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ..mesh import Pairs
from ..mesh.cracks import CrackFaces
from ..solvers.factorization import factorize_lu
from .problem import PairProblem

SAME_FRAME = 1e-12  # frames (unit axes) closer than this in every entry are one frame


def crack_frames(normals: np.ndarray) -> np.ndarray:
    """(k, 2, 2) the frames of crack face pairs: per pair the rows normal and tangent
    ``(n_y, -n_x)`` (normal axis 0)."""
    n = np.asarray(normals, dtype=float).reshape(-1, 2)
    return np.stack([n, np.column_stack([n[:, 1], -n[:, 0]])], axis=1)


def twin_frames(k: int) -> np.ndarray:
    """(k, 2, 2) the frames of twin pairs: x and y (their ``axis`` picks the normal)."""
    return np.broadcast_to(np.eye(2), (k, 2, 2)).copy()


def crack_pairs(faces: CrackFaces, friction, fixed: np.ndarray,
                junctions: bool = True) -> tuple[Pairs, np.ndarray, np.ndarray]:
    """The crack face pairs as contact pairs (normal axis 0, each in its own frame), their
    normals, and which of the faces' pairs they are (bool). ``friction``: one Coulomb
    coefficient, or one per face pair. Pairs whose copies a support or a driven edge holds
    are left out: the support takes their force. ``junctions=False``: where three faces
    meet, only the first pair of each copy is kept (runs with effective laws:
    :func:`junction_pairs`)."""
    held = fixed.reshape(-1, 2)
    keep = ~(held[faces.a].any(axis=1) | held[faces.b].any(axis=1))
    if not junctions:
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


def junction_pairs(scene) -> bool:
    """Whether every pair where three crack faces meet is in contact, each in its own frame:
    with linear materials, free faces or cohesive ones. With effective laws each copy keeps
    one pair, as before: with the junctions' pairs the prism with its platens on contact
    interfaces (``tests/test_effective_law.py``) stops at step 6, the active set not settling
    in 1000 changes (2026-12-25; the prism between friction platens, which failed so before,
    then runs)."""
    return not scene.effective_laws


def dependent_rows(M: np.ndarray) -> np.ndarray:
    """The rows of ``M`` (sorted) that the others span: a pivoted QR of ``M'`` keeps an
    independent set, its first pivots (pivots under 1e-10 of the largest count as zero)."""
    if not M.size:
        return np.arange(len(M))
    _, R, piv = sla.qr(M.T, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    rank = int((d > 1e-10 * d.max(initial=0.0)).sum())
    return np.sort(piv[rank:])


def join_pairs(first: Pairs, second: Pairs) -> Pairs:
    """The pairs of ``first`` then those of ``second``, every field alike."""
    return Pairs(**{name: (getattr(first, name) + getattr(second, name) if name == "sides"
                           else np.concatenate([getattr(first, name), getattr(second, name)]))
                    for name in first.__dataclass_fields__})


class CrackFaceProblem(PairProblem):
    """The structure condensed onto pairs in their own frames (``frames``, (k, 2, 2): per
    pair the two axes its DOFs are read along, :func:`crack_frames`, :func:`twin_frames`)."""

    def __init__(self, model, pairs: Pairs, frames: np.ndarray, options, comm=None,
                 remeshed=None):
        self.frames = np.asarray(frames, dtype=float).reshape(-1, 2, 2)
        self._frame = None
        self._layout = None
        super().__init__(model, pairs, options, comm, remeshed)

    # ------------------------------------------------------------------ the frames
    def _own_frames(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per occurrence of a copy in a pair (a sides, then b sides): its copy and pair; per
        copy of P (by its first DOF's position) the frame it keeps: its first pair's."""
        m = len(self.pairs)
        copy = np.concatenate([self.pairs.a, self.pairs.b])
        pair = np.concatenate([np.arange(m), np.arange(m)])
        first = np.full(int(copy.max(initial=-1)) + 1, m, dtype=np.int64)
        np.minimum.at(first, copy, pair)
        return copy, pair, first

    def _extend(self) -> None:
        """The private unknowns of the copies seen in a frame other than their own, and the
        pairs' DOFs moved onto them (once, at the first condensation)."""
        # the unknowns: the pair DOFs, one per platen, then the private frames' unknowns
        # and their multipliers
        n_p = len(self.P)
        self.n_frame = n_p + len(self.model.platens)
        copy, pair, first = self._own_frames()
        own = self.frames[first[copy]]
        extra = np.flatnonzero(np.abs(self.frames[pair] - own).max(axis=(1, 2)) > SAME_FRAME)
        # one private frame per (copy, frame): a copy seen twice in the same other frame
        # (two pairs along one face) has one
        key = np.round(self.frames[pair[extra]].reshape(-1, 4) / SAME_FRAME * 1e-3)
        _, which, inverse = np.unique(np.column_stack([copy[extra], key]), axis=0,
                                      return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        k = len(which)
        self.extra_copy = copy[extra[which]]
        self.extra_frame = self.frames[pair[extra[which]]]
        self.n = self.n_frame + 4 * k  # the private unknowns, then their multipliers
        m = len(self.pairs)
        for j, occ in enumerate(extra):
            p, side_b = pair[occ], occ >= m
            base = self.n_frame + 2 * inverse[j]
            ax = int(self.pairs.axis[p])
            if side_b:
                self.bn[p], self.bt[p] = base + ax, base + 1 - ax
            else:
                self.an[p], self.at[p] = base + ax, base + 1 - ax
        pad = np.zeros(4 * k)
        self.held = np.concatenate([self.held, pad.astype(bool)])
        self.held_full = np.concatenate([self.held_full, pad])
        self.held_const = np.concatenate([self.held_const, pad])
        self._layout = (first, k)

    @property
    def frame(self) -> sp.csr_matrix:
        """T with ``u_xy[P] = T u_frame``: per copy, its own frame's axes as columns."""
        if self._frame is None:
            n_p = len(self.P)
            pos = np.full(self.model.n_dofs, -1, dtype=np.int64)
            pos[self.P] = np.arange(n_p)
            first = self._layout[0] if self._layout is not None else self._own_frames()[2]
            copies = np.unique(self.P // 2)
            R = self.frames[first[copies]]  # rows: the frame's axes
            x, y = pos[2 * copies], pos[2 * copies + 1]
            # u_x = R[0, 0] w_0 + R[1, 0] w_1, u_y = R[0, 1] w_0 + R[1, 1] w_1
            rows = np.concatenate([x, x, y, y])
            cols = np.concatenate([x, y, x, y])
            vals = np.concatenate([R[:, 0, 0], R[:, 1, 0], R[:, 0, 1], R[:, 1, 1]])
            self._frame = sp.csr_matrix((vals, (rows, cols)), shape=(n_p, n_p))
        return self._frame

    @property
    def frame_full(self) -> sp.csr_matrix:
        """The frame of every unknown before the private ones: :attr:`frame` on the pair
        DOFs, the identity on the platens'."""
        k = len(self.model.platens)
        return sp.block_diag([self.frame, sp.identity(k)], format="csr") if k else self.frame

    def _binding(self, scale: float) -> sp.csr_matrix:
        """B (2k, n_frame + 2k): ``scale (w_private - R_private R_own^T w_own)`` per
        private frame."""
        first, k = self._layout
        n_p, n_f = len(self.P), self.n_frame
        pos = np.full(self.model.n_dofs, -1, dtype=np.int64)
        pos[self.P] = np.arange(n_p)
        c = self.extra_copy
        Q = np.einsum("kij,kjl->kil", self.extra_frame,
                      np.transpose(self.frames[first[c]], (0, 2, 1)))
        own = np.stack([pos[2 * c], pos[2 * c + 1]], axis=1)  # the copy's own positions
        rows = np.concatenate([2 * np.arange(k) + i for i in (0, 1)])
        priv = n_f + rows
        r4 = np.concatenate([np.repeat(2 * np.arange(k) + i, 2) for i in (0, 1)])
        c4 = np.concatenate([own.ravel(), own.ravel()])
        v4 = -np.concatenate([Q[:, 0, :].ravel(), Q[:, 1, :].ravel()])
        return scale * sp.csr_matrix((np.concatenate([np.ones(2 * k), v4]),
                                      (np.concatenate([rows, r4]), np.concatenate([priv, c4]))),
                                     shape=(2 * k, n_f + 2 * k))

    @property
    def multipliers(self) -> np.ndarray:
        """The unknowns that are the bindings' multipliers (the last ones; none without a
        private frame)."""
        k = self._layout[1] if self._layout is not None else 0
        return np.arange(self.n - 2 * k, self.n) if k else np.zeros(0, dtype=np.int64)

    @property
    def saddle(self) -> bool:
        """Whether some copy is seen in a frame not its own (the system has multipliers)."""
        return self._layout is not None and self._layout[1] > 0

    # ------------------------------------------------------------------ the condensation
    def _condense(self, groups: np.ndarray) -> None:
        if self._layout is None:
            self._extend()
        n = self.n
        self.n = self.n_frame
        try:
            super()._condense(groups)
        finally:
            self.n = n
        T = self.frame_full
        S = T.T @ self.S @ T
        if not self.saddle:
            self.S = S.tocsr() if self.sparse else np.asarray(S)
            return
        S = sp.csr_matrix(S)
        k = self._layout[1]
        B = self._binding(float(np.median(np.abs(S.diagonal()))) or 1.0)
        A = sp.block_diag([S, sp.csr_matrix((2 * k, 2 * k))])
        S = sp.bmat([[A, B.T], [B, None]], format="csr")
        self.S = S if self.sparse else S.toarray()

    def _groups(self, root, off, held):
        T, m, known, value = super()._groups(root, off, held)
        if self.saddle:  # the redundant bindings' multipliers (:meth:`_redundant`): zero
            dropped = self._redundant(root, T)
            known[T[dropped]] = True
            value[T[dropped]] = 0.0
        return T, m, known, value

    def _redundant(self, root, T) -> np.ndarray:
        """The multipliers of the bindings that the ties ``root`` (tie groups ``T``) make
        redundant. Around a cycle of ties (the copies of a junction, all tied) the bindings
        of the private frames are dependent, and a binding counted twice would leave the
        saddle point singular. The independent ones are found by a pivoted QR of the
        bindings in the tie groups (a few rows per junction); the others' multipliers are
        held at zero."""
        key = root.tobytes()
        if getattr(self, "_bound_key", None) != key:
            k = self._layout[1]
            B = self._binding(1.0).tocoo()  # rows: the bindings; columns: positions
            cols, Tb = np.unique(T.ravel()[B.col], return_inverse=True)
            Bg = np.zeros((2 * k, len(cols)))
            np.add.at(Bg, (B.row, Tb.ravel()), B.data)
            self._dropped = self.n_frame + 2 * k + dependent_rows(Bg)
            self._bound_key = key
        return self._dropped

    def _reduced_system(self) -> None:
        if self.saddle:  # the all-tied factorization of the bordered system is Cholesky's
            self._reduced_key, self.border = None, None
            return
        super()._reduced_system()

    def factorize(self, A):
        """The reduced system's factorization: LU for a saddle point."""
        return factorize_lu(A) if self.saddle else super().factorize(A)

    def _held_reactions(self, loads, prescribed) -> np.ndarray:
        r = self.frame_full.T @ super()._held_reactions(loads, prescribed)
        return np.concatenate([r, np.zeros(self.n - len(r))])

    def to_global(self, u_frame: np.ndarray) -> np.ndarray:
        """The pair DOFs' displacements in x, y from their values in the pairs' frames."""
        return self.frame @ u_frame[:len(self.P)]


__all__ = ["CrackFaceProblem", "crack_frames", "crack_pairs", "dependent_rows", "join_pairs",
           "junction_pairs", "twin_frames"]
