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

from dataclasses import dataclass, replace

import numpy as np

from .mesh import GridMesh
from .scene import Interface, Scene, interface_sides

STATES = ("bonded", "stick", "slip", "open")  # a cohesive pair that broke is "debonded" + one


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
    shear: np.ndarray
    cohesive: np.ndarray  # bool
    points: np.ndarray  # (n, 2) position
    sides: list  # ((ra, ca), (rb, cb)) per pair

    def __len__(self):
        return len(self.a)

    def dofs(self):
        """Normal and tangential DOFs of copies a and b: four (n,) arrays."""
        t_axis = 1 - self.axis
        return (2 * self.a + self.axis, 2 * self.a + t_axis, 2 * self.b + self.axis,
                2 * self.b + t_axis)


def split_twins(gm: GridMesh, scene: Scene) -> tuple[GridMesh, Pairs]:
    """Give the twin nodes of every contact or cohesive side one copy per element group."""
    relaxed = interface_sides(scene)
    C = gm.cols
    l2g = [ids.copy() for ids in gm.local_to_global]
    # union-find over (element, local node) incidences of each global node
    inc_node = np.concatenate(l2g)
    inc_elem = np.repeat(np.arange(len(l2g)), [len(x) for x in l2g])
    starts = np.concatenate([[0], np.cumsum([len(x) for x in l2g])])
    parent = np.arange(len(inc_node))

    def find(i):
        root = i
        while parent[root] != root:
            root = parent[root]
        while parent[i] != root:
            parent[i], i = root, parent[i]
        return root

    def join(ea, side_a, eb, side_b):
        la = gm.elements[ea].sides[side_a]
        lb = gm.elements[eb].sides[side_b]
        for i, j in zip(starts[ea] + la, starts[eb] + lb):
            ri, rj = find(i), find(j)
            if ri != rj:
                parent[max(ri, rj)] = min(ri, rj)

    for r in range(gm.rows):
        for c in range(C):
            e = r * C + c
            if c + 1 < C and ((r, c), (r, c + 1)) not in relaxed:
                join(e, "right", e + 1, "left")
            if r + 1 < gm.rows and ((r, c), (r + 1, c)) not in relaxed:
                join(e, "bottom", e + C, "top")
    roots = np.array([find(i) for i in range(len(inc_node))])
    # one copy per (node, group): the group holding the node's first incidence keeps its id
    points = [gm.points]
    copy_of = list(range(gm.n_nodes))
    new_id = np.empty(len(inc_node), dtype=np.int64)
    nxt = gm.n_nodes
    groups_of: dict = {}
    for k in range(len(inc_node)):
        groups_of.setdefault(int(inc_node[k]), {}).setdefault(int(roots[k]), []).append(k)
    extra = []
    for n, groups in groups_of.items():
        for g_i, (_, ks) in enumerate(sorted(groups.items(), key=lambda kv: min(kv[1]))):
            gid = n if g_i == 0 else nxt + len(extra)
            if g_i:
                extra.append(n)
            new_id[ks] = gid
    if extra:
        points.append(gm.points[extra])
        copy_of += extra
    for e in range(len(l2g)):
        l2g[e] = new_id[starts[e]:starts[e + 1]]
    copy_of = np.asarray(copy_of, dtype=np.int64)
    points = np.ascontiguousarray(np.concatenate(points))
    # every copy of an edge node lies on that edge
    copies: dict = {}
    for i, n in enumerate(copy_of):
        copies.setdefault(int(n), []).append(i)
    edge_nodes = {k: np.array([c for n in v for c in copies[int(n)]], dtype=np.int64)
                  for k, v in gm.edge_nodes.items()}
    hard_nodes = dict(gm.hard_nodes)
    out = replace(gm, local_to_global=l2g, points=points, edge_nodes=edge_nodes,
                  hard_nodes=hard_nodes, copy_of=copy_of)
    for name in ("triangles", "tri_element", "tri_material", "tri_start"):
        out.__dict__.pop(name, None)  # cached on the merged mesh
    return out, _pairs(out, relaxed, scene)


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
        keep = na != nb  # a corner joined around by bonded sides is not split
        cols["a"].append(na[keep])
        cols["b"].append(nb[keep])
        cols["axis"].append(np.full(keep.sum(), 0 if vertical else 1))
        cols["sign"].append(np.full(keep.sum(), 1.0 if vertical else -1.0))
        cols["length"].append(L[keep])
        cols["spec"] += [spec] * int(keep.sum())
        cols["side"] += [((ra, ca), (rb, cb))] * int(keep.sum())
    cat = (lambda v, dt: np.concatenate(v).astype(dt) if v else np.zeros(0, dt))
    a, b = cat(cols["a"], np.int64), cat(cols["b"], np.int64)
    # a node on two collinear relaxed sides (between the same two copies) is one pair
    key = a * gm.n_nodes + b
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    first = np.sort(first)
    remap = np.empty(len(key), dtype=np.int64)
    remap[first] = np.arange(len(first))
    length = np.bincount(remap[first[inverse]] if len(key) else remap,
                         weights=cat(cols["length"], float), minlength=len(first))
    a, b = a[first], b[first]
    cols = {"axis": cat(cols["axis"], np.int64)[first], "sign": cat(cols["sign"], float)[first],
            "spec": [cols["spec"][i] for i in first], "side": [cols["side"][i] for i in first]}
    cols["length"] = length
    specs: list[Interface] = cols["spec"]

    def strength(name):
        return np.array([np.nan if sp.kind != "cohesive" else (
            np.inf if getattr(sp, name) is None else getattr(sp, name)) for sp in specs])

    return Pairs(a=a, b=b, axis=cols["axis"], sign=cols["sign"], length=cols["length"],
                 friction=np.array([sp.friction for sp in specs], dtype=float),
                 tensile=strength("tensile_strength"), shear=strength("shear_strength"),
                 cohesive=np.array([sp.kind == "cohesive" for sp in specs], dtype=bool),
                 points=gm.points[a] if len(a) else np.zeros((0, 2)), sides=cols["side"])
