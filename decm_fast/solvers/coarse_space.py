"""The coarse space of the BDDC preconditioner (Dohrmann 2003): which twin-node values every
element's local problem shares with the others.

Its DOFs are the primal twin-node DOFs, chosen once for the life of a substructure: the
grid's cross points, the twin nodes where stiff inclusions reach an element side
(:func:`stiff_contact`) and two anchors of each piece that cracks cut free; then, by
default, the averages of both displacement components over the dual DOFs of every side two
elements share (Dohrmann's edge constraints, :func:`edge_averages`: with them the
iterations stay flat where vertices alone let them grow with contrast and grid).
"""

from __future__ import annotations

import numpy as np

from ..mesh.cracks import floating_anchors
from .interface import DUAL, PRIMAL

# A twin node touching material this many times stiffer than its element's own material
# becomes a coarse (primal) DOF, next to the cross points.
STIFF_CONTACT = 10.0


class CoarseSpace:
    """The coarse DOFs of a substructure: its primal DOFs, then its edges' averages.

    ``primal_dofs`` are the primal twin-node DOFs (global DOF numbers) and ``primal_of``
    their index per global DOF (-1: none; int32). ``edge_index`` gives, per entry of the
    mesh's element-ordered DOFs, the local index (int32) of the edge whose average that DOF
    enters in its element (-1: none); ``edge_ids`` the edges' global ids, element after
    element, each element's in its local order, from ``edge_start`` (n_elements + 1). A
    coarse DOF is a primal DOF's index, or ``n_primal`` plus an edge's id. ``pieces`` keeps
    the pieces of the cracked element meshes for the next remesh.
    """

    def __init__(self, primal: np.ndarray, codes: np.ndarray, mesh, twice: np.ndarray | None,
                 pieces: dict):
        """``primal`` (bool per global DOF), ``codes`` the role of every entry of the mesh's
        element-ordered DOFs; ``twice`` says per node whether exactly two elements hold it
        (None: no edge averages)."""
        self.primal_of = np.full(len(primal), -1, dtype=np.int32)
        self.primal_dofs = np.flatnonzero(primal)
        self.primal_of[self.primal_dofs] = np.arange(len(self.primal_dofs))
        self.n_primal = len(self.primal_dofs)
        self.pieces = pieces
        ne = mesh.n_elements
        self.edge_index, self.edge_ids, self.edge_start, self.n_edges = \
            edge_averages(mesh.all_element_dofs, codes, mesh.dof_start, twice) \
            if twice is not None else \
            (np.full(len(codes), -1, dtype=np.int32), np.zeros(0, np.int64),
             np.zeros(ne + 1, np.int64), 0)
        self.n_coarse = self.n_primal + self.n_edges


def primal_nodes(model, twin_nodes: np.ndarray, fixed: np.ndarray, pieces: dict) -> np.ndarray:
    """The nodes whose twin-node DOFs are primal (bool per node): the cross points, the
    nodes of stiff contacts, and the anchors of the pieces that cracks cut free.

    ``twin_nodes`` says per node whether two or more elements hold it. ``pieces`` (element
    mesh key -> its pieces) keeps those of the cracked meshes met before; it gains the new
    ones."""
    gm = model.mesh
    # a piece that cracks cut off an element hangs on its neighbours by twin nodes only:
    # two of them join the coarse space, or its local problem keeps its rigid modes
    anchored = (twin_nodes & gm.is_grid_node) | fixed[0::2] | fixed[1::2]
    anchors = floating_anchors(gm, twin_nodes, anchored, pieces)
    return gm.is_grid_node | stiff_contact(model) | anchors


def cracked_pieces(mesh, reuse: dict | None) -> dict:
    """The pieces of the cracked element meshes kept from ``reuse`` (a coarse space's
    :attr:`~CoarseSpace.pieces` before a remesh), of the meshes still in use."""
    if reuse is None:
        return {}
    keys = {m.key for m in mesh.elements if len(m.crack_edges)}
    return {k: v for k, v in reuse.items() if k in keys}


def pattern_sizes(code: np.ndarray, glob: np.ndarray) -> tuple[int, int, int]:
    """An element's twin-node DOFs, primal DOFs and coarse DOFs (the primal ones and its
    edges' averages), from its DOF roles ``code`` and its edge index ``glob``."""
    p = int((code == PRIMAL).sum())
    return p + int((code == DUAL).sum()), p, p + int(glob.max(initial=-1)) + 1


def edge_constraints(glob: np.ndarray, q: int) -> np.ndarray:
    """The edge averages as rows (q, len(glob)): row j averages the DOFs with ``glob == j``."""
    C = np.zeros((q, len(glob)))
    on = np.flatnonzero(glob >= 0)
    C[glob[on], on] = 1.0
    size = C.sum(axis=1, keepdims=True)
    return np.ascontiguousarray(C / np.where(size > 0, size, 1.0))


def edge_averages(all_dofs: np.ndarray, codes: np.ndarray, start: np.ndarray,
                  twice: np.ndarray) -> tuple:
    """The edges of the coarse space: every set of dual DOFs that the same two elements share,
    one per displacement component (the inner nodes of a side, less its primal nodes).

    ``all_dofs`` and ``codes`` are every element's global DOFs and roles in its local order,
    the elements one after the other from ``start``; ``twice`` says per node whether exactly
    two elements hold it. Returns, per entry of ``all_dofs``, the local index (int32) of its
    edge in its element (-1 off the edges); the edges' global ids, element after element, each
    element's in its local order; where each element's begin there (n_elements + 1); and
    the number of edges. An element's edges are in the order of their global ids, which
    sort by the neighbour's index: the same order for every element with the same
    neighbours, so translated copies keep one type.
    """
    ne = len(start) - 1
    elem = np.repeat(np.arange(ne, dtype=np.int64), np.diff(start))
    pos = np.flatnonzero((codes == DUAL) & twice[all_dofs // 2])
    glob = np.full(len(all_dofs), -1, dtype=np.int32)
    if not len(pos):
        return glob, np.zeros(0, np.int64), np.zeros(ne + 1, np.int64), 0
    d = all_dofs[pos]
    # each DOF twice, from two elements: consecutive once sorted, the lower element first
    order = np.argsort(d, kind="stable")
    a, b = order[0::2], order[1::2]
    key = (elem[pos[a]] * ne + elem[pos[b]]) * 2 + d[a] % 2
    uniq, gid = np.unique(key, return_inverse=True)
    n_edges = len(uniq)
    g = np.empty(len(pos), dtype=np.int64)
    g[a], g[b] = gid, gid
    # per element, its edges in the order of their ids
    pair, local_of = np.unique(elem[pos] * n_edges + g, return_inverse=True)
    pair_elem = pair // n_edges
    first = np.searchsorted(pair_elem, pair_elem)
    glob[pos] = (np.arange(len(pair)) - first)[local_of]
    return glob, pair % n_edges, np.searchsorted(pair_elem, np.arange(ne + 1)), n_edges


def stiff_contact(model) -> np.ndarray:
    """Nodes where stiff inclusions reach the twin sides (per node, bool).

    Where a stiff inclusion touches an element side, stiff material joins the elements
    through a few twin nodes. Coarse DOFs on the cross points alone do not see that path,
    and the BDDC condition number grows with the contrast and with the grid; making those
    nodes primal removes that growth.
    """
    gm = model.mesh
    out = np.zeros(gm.n_nodes, dtype=bool)
    seen: dict = {}
    for e, (m, ids) in enumerate(zip(gm.elements, gm.local_to_global)):
        key = model.element_key(e)
        if key not in seen:
            E = np.array([mat.E for mat in model.table(e)])
            stiff = E[m.material] > STIFF_CONTACT * E[m.base_material]
            local = np.zeros(m.n_nodes, dtype=bool)
            local[m.triangles[stiff].ravel()] = True
            local[m.n_boundary:] = False  # only the side nodes matter
            seen[key] = np.flatnonzero(local)
        out[ids[seen[key]]] = True
    return out
