"""Relaxed twin nodes: the contact points of the DECM (Sections 2 and 2.1 of the paper).

On a contact or cohesive side the twin nodes are not merged: each element keeps its own
copy, and the two copies form a *pair* with an outward normal ``n`` (from copy ``a``, in the
upper or left element, to copy ``b``) and a tangent ``t``. Displacements are small, so the
normal is that of the undeformed (axis-aligned) side.

Node copies follow the bonded sides: two elements that meet at a node share its copy when a
bonded side joins them there, so a cross point of four elements with contact only between
the rows has two copies (upper and lower), and four when every side is relaxed.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..scene import Interface, Scene
from .grid import GridMesh


@dataclass
class Pairs:
    """Twin pairs of the relaxed sides, one entry per pair."""

    a: np.ndarray  # node of copy a (upper or left element)
    b: np.ndarray  # node of copy b
    axis: np.ndarray  # normal axis: 0 (x, vertical side) or 1 (y, horizontal side)
    sign: np.ndarray  # n = sign * e_axis points from a to b
    length: np.ndarray  # tributary length along the side (m)
    friction: np.ndarray
    tensile: np.ndarray  # cohesive strengths (Pa); inf: never breaks; nan: not cohesive
    shear: np.ndarray  # the shear strength, or the cohesion of a Mohr-Coulomb joint
    mohr_coulomb: np.ndarray  # bool: the shear strength grows by friction x compression
    cohesive: np.ndarray  # bool
    points: np.ndarray  # (n, 2) position
    sides: list  # ((ra, ca), (rb, cb)) per pair

    def __len__(self):
        return len(self.a)

    def select(self, keep: np.ndarray) -> Pairs:
        """The pairs selected by the bool mask ``keep``, every field alike."""
        return Pairs(**{f.name: ([v for v, k in zip(getattr(self, f.name), keep) if k]
                                 if f.name == "sides" else getattr(self, f.name)[keep])
                        for f in fields(self)})

    def dofs(self):
        """Normal and tangential DOFs of copies a and b: four (n,) arrays."""
        t_axis = 1 - self.axis
        return (2 * self.a + self.axis, 2 * self.a + t_axis, 2 * self.b + self.axis,
                2 * self.b + t_axis)


def split_twins(gm: GridMesh, scene: Scene) -> tuple[GridMesh, Pairs]:
    """Give the twin nodes of every contact or cohesive side one copy per element group.

    A side next to a void element joins nothing and has no pairs: it is free boundary."""
    void = np.zeros(gm.n_elements, dtype=bool) if gm.void is None else gm.void
    C = gm.cols
    relaxed = {k: v for k, v in scene.relaxed_sides().items()
               if not (void[k[0][0] * C + k[0][1]] or void[k[1][0] * C + k[1][1]])}
    l2g = gm.local_to_global
    # incidences: one per (element, local node); bonded sides join the incidences of a node
    inc_node = np.concatenate(l2g)
    starts = np.concatenate([[0], np.cumsum([len(x) for x in l2g])])
    links = []
    for r in range(gm.rows):
        for c in range(C):
            e = r * C + c
            if void[e]:  # absent: no incidences to join
                continue
            if c + 1 < C and not void[e + 1] and ((r, c), (r, c + 1)) not in relaxed:
                links.append((starts[e] + gm.elements[e].sides["right"],
                              starts[e + 1] + gm.elements[e + 1].sides["left"]))
            if r + 1 < gm.rows and not void[e + C] and ((r, c), (r + 1, c)) not in relaxed:
                links.append((starts[e] + gm.elements[e].sides["bottom"],
                              starts[e + C] + gm.elements[e + C].sides["top"]))
    n_inc = len(inc_node)
    i = np.concatenate([li for li, _ in links]) if links else np.zeros(0, np.int64)
    j = np.concatenate([lj for _, lj in links]) if links else np.zeros(0, np.int64)
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n_inc, n_inc))
    _, label = connected_components(graph, directed=False)
    # one copy per (node, group of incidences); the group holding the node's first incidence
    # keeps the node's id, so a scene without relaxed sides keeps its numbering
    _, group_first, inverse = np.unique(inc_node * n_inc + label, return_index=True,
                                        return_inverse=True)
    group_node = inc_node[group_first]
    node_first = np.full(gm.n_nodes, n_inc, dtype=np.int64)
    np.minimum.at(node_first, inc_node, np.arange(n_inc))
    extra = np.flatnonzero(group_first != node_first[group_node])
    extra = extra[np.lexsort((group_first[extra], node_first[group_node[extra]]))]
    group_id = group_node.copy()
    group_id[extra] = gm.n_nodes + np.arange(len(extra))
    new_id = group_id[inverse.ravel()]
    l2g = [new_id[starts[e]:starts[e + 1]] for e in range(len(l2g))]
    copy_of = np.concatenate([np.arange(gm.n_nodes), group_node[extra]]).astype(np.int64)
    if gm.copy_of is not None:  # a mesh whose crack faces are split already: their originals
        copy_of = gm.copy_of[copy_of]
    points = np.ascontiguousarray(gm.points[copy_of])
    # every copy of an edge node lies on that edge, listed in the edge's order
    edge_nodes = {k: _copies_of(copy_of, v, gm.n_nodes) for k, v in gm.edge_nodes.items()}
    hard_nodes = dict(gm.hard_nodes)
    out = replace(gm, local_to_global=l2g, points=points, edge_nodes=edge_nodes,
                  hard_nodes=hard_nodes, copy_of=copy_of)
    return out, _pairs(out, relaxed, scene)


def faces_across(faces, twins: Pairs):
    """The crack face pairs of ``faces`` (:class:`~.cracks.CrackFaces`), with those of a
    crack crossing a relaxed side given to both of its elements: where both copies of a
    crack pair have twin partners across the same side, the partners face each other
    across the crack too (same normal); the pairs of a node share its length."""
    if not len(faces) or not len(twins):
        return faces
    side = np.unique(np.asarray(twins.sides, dtype=np.int64).reshape(-1, 4), axis=0,
                     return_inverse=True)[1].ravel()
    # each copy's partner across its sides, both ways, sorted by copy
    copy = np.concatenate([twins.a, twins.b])
    partner = np.concatenate([twins.b, twins.a])
    side = np.concatenate([side, side])
    order = np.argsort(copy, kind="stable")
    copy, partner, side = copy[order], partner[order], side[order]
    lo_a, hi_a = np.searchsorted(copy, faces.a), np.searchsorted(copy, faces.a, side="right")
    lo_b, hi_b = np.searchsorted(copy, faces.b), np.searchsorted(copy, faces.b, side="right")
    found = []
    for r in np.flatnonzero((hi_a > lo_a) & (hi_b > lo_b)):  # the few on a relaxed side
        across = dict(zip(side[lo_a[r]:hi_a[r]].tolist(), partner[lo_a[r]:hi_a[r]].tolist()))
        for s_b, p_b in zip(side[lo_b[r]:hi_b[r]].tolist(), partner[lo_b[r]:hi_b[r]].tolist()):
            if s_b in across:
                found.append((r, across[s_b], p_b))
    if not found:
        return faces
    r, a2, b2 = (np.array(x, dtype=np.int64) for x in zip(*found))
    length = faces.length / (np.bincount(r, minlength=len(faces.length)) + 1.0)
    return type(faces)(np.concatenate([faces.a, a2]), np.concatenate([faces.b, b2]),
                       np.concatenate([faces.normal, faces.normal[r]]),
                       np.concatenate([length, length[r]]),
                       np.concatenate([faces.points, faces.points[r]]))


def _copies_of(copy_of: np.ndarray, nodes: np.ndarray, n_nodes: int) -> np.ndarray:
    """All copies of ``nodes``, grouped by node in the order of ``nodes``."""
    rank = np.full(n_nodes, -1, dtype=np.int64)
    rank[nodes] = np.arange(len(nodes))
    found = np.flatnonzero(rank[copy_of] >= 0)
    return found[np.lexsort((found, rank[copy_of[found]]))]


def _pairs(gm: GridMesh, relaxed: dict, scene: Scene) -> Pairs:
    C = gm.cols
    cols = {k: [] for k in ("a", "b", "axis", "sign", "length", "spec", "side")}
    for ((ra, ca), (rb, cb)), spec in relaxed.items():
        ea, eb = ra * C + ca, rb * C + cb
        vertical = ra == rb
        sa, sb = ("right", "left") if vertical else ("bottom", "top")
        la, lb = gm.elements[ea].sides[sa], gm.elements[eb].sides[sb]
        na, nb = gm.local_to_global[ea][la], gm.local_to_global[eb][lb]
        s = gm.elements[ea].points[la, 1 if vertical else 0]
        L = np.zeros(len(s))
        d = np.diff(s)
        L[:-1] += 0.5 * d
        L[1:] += 0.5 * d
        if (d == 0).any():  # the copies of a crack crossing the side: they share the length
            _, at, count = np.unique(s, return_inverse=True, return_counts=True)
            L = (np.bincount(at.ravel(), weights=L) / count)[at.ravel()]
        keep = na != nb  # a corner joined around by bonded sides is not split
        cols["a"].append(na[keep])
        cols["b"].append(nb[keep])
        cols["axis"].append(np.full(keep.sum(), 0 if vertical else 1))
        cols["sign"].append(np.full(keep.sum(), 1.0 if vertical else -1.0))
        cols["length"].append(L[keep])
        cols["spec"] += [spec] * int(keep.sum())
        cols["side"] += [((ra, ca), (rb, cb))] * int(keep.sum())

    def cat(v, dt):
        return np.concatenate(v).astype(dt) if v else np.zeros(0, dt)

    a, b = cat(cols["a"], np.int64), cat(cols["b"], np.int64)
    # a node on two collinear relaxed sides (between the same two copies) is one pair
    key = a * gm.n_nodes + b
    _, first_of_key, inverse = np.unique(key, return_index=True, return_inverse=True)
    first = np.sort(first_of_key)  # the pairs in the order of the sides
    remap = np.empty(len(key), dtype=np.int64)
    remap[first] = np.arange(len(first))
    # inverse numbers the keys in sorted order, as first_of_key does (not as first)
    length = np.bincount(remap[first_of_key[inverse]] if len(key) else remap,
                         weights=cat(cols["length"], float), minlength=len(first))
    a, b = a[first], b[first]
    cols = {"axis": cat(cols["axis"], np.int64)[first], "sign": cat(cols["sign"], float)[first],
            "spec": [cols["spec"][i] for i in first], "side": [cols["side"][i] for i in first]}
    cols["length"] = length
    specs: list[Interface] = cols["spec"]

    def strength(name):
        return np.array([np.nan if sp.kind != "cohesive" else (
            np.inf if getattr(sp, name) is None else getattr(sp, name)) for sp in specs])

    mohr_coulomb = np.array([sp.cohesion is not None for sp in specs], dtype=bool)
    shear = np.where(mohr_coulomb, [np.nan if sp.cohesion is None else sp.cohesion
                                    for sp in specs], strength("shear_strength"))

    return Pairs(a=a, b=b, axis=cols["axis"], sign=cols["sign"], length=cols["length"],
                 friction=np.array([sp.friction for sp in specs], dtype=float),
                 tensile=strength("tensile_strength"), shear=shear.astype(float),
                 mohr_coulomb=mohr_coulomb,
                 cohesive=np.array([sp.kind == "cohesive" for sp in specs], dtype=bool),
                 points=gm.points[a] if len(a) else np.zeros((0, 2)), sides=cols["side"])
