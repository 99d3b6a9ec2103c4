"""The twin-node interface of the substructured solvers: its DOFs, their numbering, the
role of every DOF of an element, and how the MPI ranks share the interface.

A twin-node DOF is a DOF that two or more discrete elements hold and no support fixes. On
several ranks each rank works on a rectangular block of elements
(:func:`~decm_fast.mesh.block_partition`); the numbering of the interface is global in any
case, and a rank sums its neighbours' contributions on the twin DOFs they share
(:meth:`TwinInterface.assemble`).
"""

from __future__ import annotations

import numpy as np

from ..mesh import block_partition

# The role of a DOF in its element: interior (condensed out), dual (a twin-node DOF the
# preconditioner's local solves take), primal (a twin-node DOF of the coarse space), fixed.
INTERIOR, DUAL, PRIMAL, FIXED = 0, 1, 2, 3


def dof_roles(twin: np.ndarray, primal: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """The role of every global DOF (int8), from the twin-node, primal and fixed DOFs (bool
    each); an element reads its DOFs' roles at its global DOFs."""
    code = np.full(len(twin), INTERIOR, dtype=np.int8)
    code[twin] = DUAL
    code[primal] = PRIMAL
    code[fixed] = FIXED
    return code


def node_holders(mesh) -> np.ndarray:
    """How many elements hold each node (read from every element's global DOFs in its local
    order, the elements one after the other, in one whole-array operation)."""
    return np.bincount(mesh.all_element_dofs[::2] // 2, minlength=mesh.n_nodes)


class TwinInterface:
    """The twin-node DOFs of a mesh, numbered globally, and this rank's share of them.

    ``twin`` says per global DOF whether it is a twin-node DOF. ``gamma_dofs`` are those
    DOFs (ascending) and ``gamma_of`` their index per global DOF (-1: none; int32, as every
    index array a substructure keeps, which halves the largest of them: 56 MB at 64 x 64).
    ``part`` gives each element's rank, ``mine`` this rank's elements; ``local`` are this
    rank's twin DOFs (its numbering of the interface), ``owned`` which of them it owns (None
    on one process), ``shared`` the positions in ``local`` it shares with each neighbouring
    rank.
    """

    def __init__(self, mesh, twin: np.ndarray, comm):
        self.comm = comm
        if comm.size > 1:
            self.part = block_partition(mesh.rows, mesh.cols, comm.size)
            self.mine = np.flatnonzero(self.part == comm.rank)
        else:
            self.part = np.zeros(mesh.n_elements, dtype=np.int64)
            self.mine = np.arange(mesh.n_elements)
        self.gamma_of = np.full(len(twin), -1, dtype=np.int32)
        self.gamma_dofs = np.flatnonzero(twin)
        self.gamma_of[self.gamma_dofs] = np.arange(len(self.gamma_dofs))
        self.n_gamma = len(self.gamma_dofs)
        self._distribute(mesh)

    def _distribute(self, mesh) -> None:
        """This rank's twin-node DOFs, which it owns, and what it shares with whom."""
        comm = self.comm
        if comm.size == 1:
            self.local = np.arange(self.n_gamma)
            self.owned = None
            self.shared = {}
            return
        # (twin DOF, rank) pairs over all elements: the mesh is known on every rank
        g = self.gamma_of[mesh.all_element_dofs]
        rank_of = np.repeat(self.part, np.diff(mesh.dof_start))
        pairs = np.unique(g[g >= 0] * comm.size + rank_of[g >= 0])
        dof, rank = pairs // comm.size, pairs % comm.size
        self.local = np.unique(dof[rank == comm.rank])
        owner = np.full(self.n_gamma, comm.size, dtype=np.int64)
        np.minimum.at(owner, dof, rank)
        self.owned = owner[self.local] == comm.rank
        mine = np.isin(dof, self.local)
        self.shared = {}
        for q in np.unique(rank[mine & (rank != comm.rank)]):
            g = np.sort(dof[mine & (rank == q)])
            self.shared[int(q)] = np.searchsorted(self.local, g)

    def assemble(self, v: np.ndarray) -> np.ndarray:
        """Add the neighbouring ranks' contributions on shared twin DOFs (in place)."""
        if self.shared:
            recv = self.comm.exchange({q: v[idx] for q, idx in self.shared.items()})
            for q, idx in self.shared.items():
                v[idx] += recv[q]
        return v

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        """Global dot product of two assembled twin-node vectors (each DOF counted once)."""
        if self.owned is None:
            return float(np.dot(a, b))
        return self.comm.allreduce(float(np.dot(a[self.owned], b[self.owned])))
