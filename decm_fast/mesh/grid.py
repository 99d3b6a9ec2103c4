"""The grid of discrete elements: each element meshed, and the global numbering.

The points of every element side are generated once per *global* side (:mod:`.sides`),
from the sizes both neighbours want there, and handed to both elements: twin nodes therefore
have identical coordinates by construction, and their global numbering follows from the grid
structure rather than from a coordinate search. Each element is then meshed by itself
(:mod:`.element`); elements equal up to translation (same size, inclusions, side points,
materials) get the same :class:`~.element.ElementMesh` object, so later stages can share
their work. A void element (material ``"void"``) is absent: its mesh is empty, and the
nodes of its sides that no element holds are left out of the numbering.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .. import kernels as K
from ..errors import MeshError
from ..scene import VOID, Scene
from .cracks import CrackLayout, element_cracks
from .element import SIDES, ElementGeometry, ElementMesh, content_key, count_obtuse, mesh_element
from .partition import Share
from .pool import map_tasks
from .sides import crack_side_points, fixed_side_points, side_points

log = logging.getLogger(__name__)


def segment_any(flags: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Per segment ``start[i] .. start[i + 1]`` of ``flags``, whether any is set; an empty
    segment (a void element's) is False. (``np.logical_or.reduceat`` gives an empty
    segment the next entry, and fails on one at the end.)"""
    c = np.concatenate([[0], np.cumsum(flags, dtype=np.int64)])
    return c[start[1:]] > c[start[:-1]]


def node_dofs(nodes: np.ndarray) -> np.ndarray:
    """Interleaved DOFs (2n, 2n + 1) of the given nodes."""
    return (2 * np.asarray(nodes)[:, None] + np.arange(2)).ravel()


@dataclass
class GridMesh:
    """All discrete-element meshes, with twin nodes merged into a global numbering."""

    elements: list  # ElementMesh per flat element index row * cols + col (shared objects)
    origins: np.ndarray  # (n_elements, 2) bottom-left corners
    local_to_global: list  # per element: (n_local,) global node ids
    points: np.ndarray  # (N, 2) global coordinates, twin nodes merged
    edge_nodes: dict  # domain edge -> global node ids ordered along the edge
    hard_nodes: dict  # (x, y) of a scene point -> global node id
    rows: int
    cols: int
    n_distinct: int = 0
    obtuse: int = 0
    copy_of: np.ndarray = None  # node -> the merged node it copies (relaxed twin nodes)
    meshes: dict = None  # content key -> element mesh before any split, reused by a remesh
    sides: dict = None  # side key -> the points along a global side, reused by a remesh
    meshed_here: int = 0  # element meshes this process made (the others came from others)
    # per element, whether it is void (absent: an empty mesh); None where none is
    void: np.ndarray | None = None
    n_corners: int | None = None  # the grid corners numbered first, where voids drop some
    # (scene, its element geometries and each element's key into them), reused by a remesh
    geometries: tuple | None = None

    def __getstate__(self):
        # the derived arrays (cached properties) are computed again on first use, not kept
        # in a checkpoint: they were half of a cracked mesh's pickle
        derived = {k for k, v in type(self).__dict__.items() if isinstance(v, cached_property)}
        return {k: v for k, v in self.__dict__.items() if k not in derived | {"geometries"}}

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @property
    def n_elements(self) -> int:
        return len(self.elements)

    def element_dofs(self, e: int) -> np.ndarray:
        """Global DOFs of element ``e``, in its local order."""
        return node_dofs(self.local_to_global[e])

    @cached_property
    def all_element_dofs(self) -> np.ndarray:
        """The global DOFs of every element's local DOFs, elements one after the other."""
        return node_dofs(np.concatenate(self.local_to_global))

    @cached_property
    def dof_start(self) -> np.ndarray:
        """(n_elements + 1,) where each element's DOFs begin in :attr:`all_element_dofs`."""
        sizes = np.fromiter(map(len, self.local_to_global), dtype=np.int64,
                            count=len(self.local_to_global))
        return np.concatenate([[0], np.cumsum(2 * sizes)])

    # The merged triangle arrays are built on first use: the substructured solvers never
    # need them, and at 64 x 64 elements they are the largest arrays of a run.
    @cached_property
    def tri_start(self) -> np.ndarray:
        """(n_elements + 1,) range of each element's triangles in the merged arrays."""
        counts = np.array([len(m.triangles) for m in self.elements])
        return np.concatenate([[0], np.cumsum(counts)])

    @property
    def n_triangles(self) -> int:
        return int(self.tri_start[-1])

    @cached_property
    def triangles(self) -> np.ndarray:
        """(M, 3) global node ids, elements one after the other."""
        return np.ascontiguousarray(np.concatenate(
            [ids[m.triangles] for ids, m in zip(self.local_to_global, self.elements)]))

    @cached_property
    def triangle_operators(self) -> tuple:
        """The merged triangles' signed areas (M,) and strain-displacement operators ``B``
        (M, 3, 6), in global coordinates: computed once per mesh (a remesh makes a new
        one), for every field's stresses and strains on it."""
        return K.triangle_operators(self.points, self.triangles)

    @cached_property
    def tri_element(self) -> np.ndarray:
        """(M,) flat element index of each triangle."""
        return np.repeat(np.arange(len(self.elements)), np.diff(self.tri_start))

    @cached_property
    def tri_material(self) -> np.ndarray:
        """(M,) index of each triangle's material into ``Scene.material_names``."""
        return np.concatenate([m.material for m in self.elements])

    @property
    def n_grid_nodes(self) -> int:
        """Grid corner nodes come first in the numbering: ids 0 .. (rows+1)(cols+1) - 1 (less
        the corners only void elements hold)."""
        return (self.rows + 1) * (self.cols + 1) if self.n_corners is None else self.n_corners

    @property
    def is_grid_node(self) -> np.ndarray:
        """(N,) bool: the node is a grid corner (or a copy of one, where twins separate)."""
        merged = np.arange(self.n_nodes) if self.copy_of is None else self.copy_of
        return merged < self.n_grid_nodes

    def element_index(self, row: int, col: int) -> int:
        return row * self.cols + col

    @cached_property
    def element_boxes(self) -> np.ndarray:
        """(n_elements, 2, 2) each element's bounding box (lower-left, upper-right)."""
        # a void element's empty box (lower-left above upper-right) meets no box
        # once per distinct element mesh (a periodic grid shares a few among all elements)
        box = {k: (m.points.min(axis=0), m.points.max(axis=0)) if m.n_nodes else
               ([np.inf, np.inf], [-np.inf, -np.inf])
               for k, m in {id(m): m for m in self.elements}.items()}
        lo = np.array([box[id(m)][0] for m in self.elements]) + self.origins
        hi = np.array([box[id(m)][1] for m in self.elements]) + self.origins
        return np.stack([lo, hi], axis=1)

    @cached_property
    def free_sides(self) -> dict:
        """Per element that has some, the names of its sides on the outer boundary of the
        elements that exist: next to the outside of the grid or to a void element."""
        void = np.zeros(self.n_elements, dtype=bool) if self.void is None else self.void
        solid = np.pad(~void.reshape(self.rows, self.cols), 1)  # outside: no material
        inner = solid[1:-1, 1:-1]
        facing = {"bottom": solid[2:, 1:-1], "top": solid[:-2, 1:-1],
                  "left": solid[1:-1, :-2], "right": solid[1:-1, 2:]}
        out: dict = {}
        for name in SIDES:
            for e in np.flatnonzero((inner & ~facing[name]).ravel()).tolist():
                out.setdefault(e, []).append(name)
        return out

    def segment_nodes(self, a, b, tol: float) -> np.ndarray:
        """The boundary nodes (on :meth:`free_sides`) within ``tol`` of the segment from ``a``
        to ``b`` (global coordinates), ascending."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        ids = [self.local_to_global[e][self.elements[e].sides[name]]
               for e, names in self.free_sides.items() for name in names]
        nodes = np.unique(np.concatenate(ids)) if ids else np.zeros(0, dtype=np.int64)
        p = self.points[nodes]
        t = b - a
        s = np.clip(((p - a) @ t) / float(t @ t), 0.0, 1.0)
        d = np.linalg.norm(p - (a + s[:, None] * t), axis=1)
        return nodes[d <= tol]

    def triangles_near(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The merged triangles of the elements whose box meets the box [lo, hi]."""
        box = self.element_boxes
        hit = np.flatnonzero(((box[:, 1] >= lo) & (box[:, 0] <= hi)).all(axis=1))
        start = self.tri_start
        if not len(hit):
            return np.zeros(0, dtype=np.int64)
        return np.concatenate([np.arange(start[e], start[e + 1]) for e in hit])

    def side_values(self, u: np.ndarray, q: np.ndarray, elements) -> np.ndarray:
        """The field ``u`` (2 per node) of this mesh at the points ``q`` (k, 2) on the sides
        of ``elements``, interpolated in their triangles that touch a side; NaN where none
        holds the point. (A first guess for the twin nodes of a remeshed element.)"""
        out = np.full((len(q), 2), np.nan)
        tris = [ids[m.triangles[(m.triangles < m.n_boundary).any(axis=1)]]
                for ids, m in ((self.local_to_global[e], self.elements[e]) for e in elements)]
        if not len(q) or not tris:
            return out
        T = np.concatenate(tris)
        p = self.points[T]  # (c, 3, 2)
        v0, v1 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
        w = q[:, None, :] - p[None, :, 0, :]
        l1 = (w[..., 0] * v1[None, :, 1] - w[..., 1] * v1[None, :, 0]) / det[None, :]
        l2 = (v0[None, :, 0] * w[..., 1] - v0[None, :, 1] * w[..., 0]) / det[None, :]
        eps = 1e-9
        inside = (l1 >= -eps) & (l2 >= -eps) & (l1 + l2 <= 1 + eps)
        found = inside.any(axis=1)
        k = inside.argmax(axis=1)[found]
        rows = np.flatnonzero(found)
        lam = np.column_stack([1 - l1[rows, k] - l2[rows, k], l1[rows, k], l2[rows, k]])
        U = u.reshape(-1, 2)[T[k]]  # (f, 3, 2)
        out[rows] = (lam[:, :, None] * U).sum(axis=1)
        return out

    @property
    def crack_edges(self) -> np.ndarray:
        """(k, 2) global node pairs of the mesh edges along crack lines, each edge once (a
        crack along an element side is an edge of both elements' meshes: counted twice, it
        gave its face pairs twice their length, twice f_t and G_F in a cohesive crack)."""
        parts = [ids[m.crack_edges] for ids, m in zip(self.local_to_global, self.elements)
                 if len(m.crack_edges)]
        if not parts:
            return np.zeros((0, 2), dtype=np.int64)
        edges = np.concatenate(parts)
        _, first = np.unique(np.sort(edges, axis=1), axis=0, return_index=True)
        return edges[np.sort(first)]  # in their order, as the faces' pairs follow it


def _geometries(scene: Scene):
    """One :class:`ElementGeometry` per distinct (size, material, inclusions), and the key
    of each element's."""
    g = scene.grid
    R, C = g.rows, g.cols
    applies = {(r, c): [] for r in range(R) for c in range(C)}
    for i, inc in enumerate(scene.inclusions):
        for rc in (applies if inc.elements == "all" else inc.elements):
            if scene.element_material(*rc) != VOID:  # "all": every element that exists
                applies[rc].append(i)
    gkey = [[None] * C for _ in range(R)]
    keys: dict = {}
    for r in range(R):
        for c in range(C):
            key = (g.widths[c], g.heights[r], scene.element_material(r, c), tuple(applies[r, c]))
            keys.setdefault(key, None)
            gkey[r][c] = key
    keys = list(keys)
    # in processes where there are many (a grid of distinct elements: 0.2 ms each)
    solid = [k for k in keys if k[2] != VOID]
    geo = dict(zip(solid, map_tasks(lambda i: ElementGeometry(scene, *solid[i]), len(solid))))
    geo.update({k: None for k in keys if k[2] == VOID})  # absent: not meshed
    return geo, gkey


def void_mesh() -> ElementMesh:
    """The mesh of a void element: no nodes, no triangles (the element is absent)."""
    none = np.zeros(0, dtype=np.int64)
    return ElementMesh(points=np.zeros((0, 2)), triangles=np.zeros((0, 3), dtype=np.int64),
                       material=none, sides={name: none for name in SIDES}, n_boundary=0,
                       hard=none, key=VOID)


def _element_meshes(scene: Scene, geo, gkey, hpar, vpar, pinned, cracks: dict,
                    reuse: dict, share: Share | None = None):
    """Every element's mesh; elements equal up to translation share one mesh object, and
    one found in ``reuse`` (content key -> mesh, from an earlier mesh) is not meshed again.
    With ``share``, this process meshes only its own elements, and the processes exchange
    the meshes. Returns the meshes per element, the number of distinct ones, the meshes by
    content key and how many this process meshed."""
    g = scene.grid
    cache: dict = {}
    todo: dict = {}  # content -> the arguments of mesh_element, for the meshes not known
    contents = []
    for r in range(g.rows):
        for c in range(g.cols):
            if geo[gkey[r][c]] is None:
                contents.append(VOID)
                cache[VOID] = void_mesh()
                continue
            params = {"bottom": hpar[(r + 1, c)], "top": hpar[(r, c)],
                      "left": vpar[(r, c)], "right": vpar[(r, c + 1)]}
            pins = tuple(pinned.get((r, c), ()))
            crack = cracks.get(r * g.cols + c)
            # the side points themselves (not how they were made) decide the mesh
            ck = (gkey[r][c], *(params[s].tobytes() for s in SIDES), pins, scene.mesh,
                  None if crack is None else crack.key())
            contents.append(ck)
            if ck not in cache and ck not in todo:
                key = content_key(ck)
                if key in reuse:
                    cache[ck] = reuse[key]
                else:
                    todo[ck] = (geo[gkey[r][c]], params, pins, scene.mesh, key, crack)
    # the uncracked elements in processes; the cracked ones (a few, after an increment)
    # here, as their sizing runs threaded kernels, which a forked process must not start
    plain = [ck for ck, args in todo.items() if args[5] is None]
    if share is not None:
        own = {ck for ck, here in zip(contents, share.mine) if here}
        plain = [ck for ck in plain if ck in own]
    found = dict(zip(plain, map_tasks(lambda i: mesh_element(*todo[plain[i]]), len(plain))))
    meshed = len(found)
    if share is not None:
        for part in share.comm.allgather(found):
            found.update(part)
    cache.update(found)
    for ck, args in todo.items():
        if args[5] is not None:
            cache[ck] = mesh_element(*args)
            meshed += 1
    elements = [cache[ck] for ck in contents]
    n_distinct = len(cache) - (VOID in cache)
    return elements, n_distinct, {m.key: m for m in cache.values() if m.key != VOID}, meshed


def _numbering(scene: Scene, elements, hpar, vpar):
    """Global node ids: grid corners, then side interiors, then element interiors. Returns
    the ids of the horizontal and vertical sides, each element's local-to-global map, the
    points and the element origins."""
    g = scene.grid
    R, C = g.rows, g.cols
    xl, yl = g.x_lines(), g.y_lines()
    corner_id = np.arange((R + 1) * (C + 1)).reshape(R + 1, C + 1)
    pts = [np.column_stack([np.tile(xl, R + 1), np.repeat(yl, C + 1)])]
    nid = corner_id.size
    # every side's ids in one array: its two corners around its inner points, numbered
    # side after side (horizontal, then vertical); each side gets a view
    keys = list(hpar) + list(vpar)
    params = list(hpar.values()) + list(vpar.values())
    n_h = len(hpar)
    inner = np.array([len(p) - 2 for p in params], dtype=np.int64)
    start = np.concatenate([[0], np.cumsum(inner + 2)])
    ends = np.array([(corner_id[k, c], corner_id[k, c + 1]) for k, c in keys[:n_h]]
                    # vertical sides run by increasing y: from line r + 1 up to line r
                    + [(corner_id[r + 1, k], corner_id[r, k]) for r, k in keys[n_h:]],
                    dtype=np.int64).reshape(-1, 2)
    ids = np.empty(start[-1], dtype=np.int64)
    ids[start[:-1]] = ends[:, 0]
    ids[start[1:] - 1] = ends[:, 1]
    is_inner = np.ones(start[-1], dtype=bool)
    is_inner[start[:-1]] = is_inner[start[1:] - 1] = False
    ids[is_inner] = nid + np.arange(int(inner.sum()))
    nid += int(inner.sum())
    side_ids = [ids[a:b] for a, b in zip(start[:-1].tolist(), start[1:].tolist())]
    hid, vid = dict(zip(keys[:n_h], side_ids[:n_h])), dict(zip(keys[n_h:], side_ids[n_h:]))
    s = np.concatenate([p[1:-1] for p in params]) if params else np.zeros(0)
    line = np.repeat([yl[k] for k, _ in keys[:n_h]] + [xl[k] for _, k in keys[n_h:]], inner)
    offset = np.repeat([xl[c] for _, c in keys[:n_h]] + [yl[r + 1] for r, _ in keys[n_h:]],
                       inner)
    along = offset + s
    h = int(inner[:n_h].sum())
    pts.append(np.column_stack([along[:h], line[:h]]))
    pts.append(np.column_stack([line[h:], along[h:]]))
    origins = np.array([[xl[c], yl[r + 1]] for r in range(R) for c in range(C)])
    # the interior nodes element after element; the elements that share a mesh object are
    # numbered together, one array operation for all of them (a loop over the elements was
    # a tenth of a crack increment's meshing at 16 x 16)
    n_in = np.array([0 if m.key == VOID else m.n_nodes - m.n_boundary for m in elements])
    first = nid + np.concatenate([[0], np.cumsum(n_in)])
    inside = np.empty((int(n_in.sum()), 2))
    l2g: list = [np.empty(0, dtype=np.int64)] * (R * C)  # a void element holds no node
    groups: dict = {}
    for e, m in enumerate(elements):
        if m.key != VOID:
            groups.setdefault(id(m), (m, []))[1].append(e)
    for m, es in groups.values():
        ids = np.empty((len(es), m.n_nodes), dtype=np.int64)
        rc = [divmod(e, C) for e in es]
        ids[:, m.sides["bottom"]] = [hid[(r + 1, c)] for r, c in rc]
        ids[:, m.sides["top"]] = [hid[(r, c)] for r, c in rc]
        ids[:, m.sides["left"]] = [vid[(r, c)] for r, c in rc]
        ids[:, m.sides["right"]] = [vid[(r, c + 1)] for r, c in rc]
        own = first[es][:, None] + np.arange(m.n_nodes - m.n_boundary)
        ids[:, m.n_boundary:] = own
        inside[own - nid] = m.points[m.n_boundary:] + origins[es][:, None, :]
        for j, e in enumerate(es):
            l2g[e] = ids[j]
    pts.append(inside)
    return hid, vid, l2g, np.ascontiguousarray(np.concatenate(pts)), origins, corner_id


def _drop_unheld(hid, vid, l2g, points, n_corners: int):
    """Number again without the nodes no element holds (the sides of void elements that
    face no material): ids kept in order, so the grid corners still come first. Side ids
    of dropped nodes become -1."""
    held = np.zeros(len(points), dtype=bool)
    held[np.concatenate(l2g)] = True
    new = np.where(held, np.cumsum(held) - 1, -1)
    hid = {k: new[v] for k, v in hid.items()}
    vid = {k: new[v] for k, v in vid.items()}
    l2g = [new[ids] for ids in l2g]
    return hid, vid, l2g, np.ascontiguousarray(points[held]), int(held[:n_corners].sum()), new


def drop_void_elements(in_elements: dict, geo, gkey, C: int, tol: float) -> None:
    """A void element holds no crack: a tip's zone that reaches into one, or a line that
    ends on its side, refines only the elements that exist; a crack line running inside one
    is a defect of the growth (which stops tips on free surfaces), named rather than
    meshed."""
    for e in [e for e in in_elements if geo[gkey[e // C][e % C]] is None]:
        pieces = in_elements.pop(e).pieces
        if len(pieces) and (np.hypot(*(pieces[:, 1] - pieces[:, 0]).T) > tol).any():
            raise MeshError(f"a crack line runs inside the void element {divmod(e, C)}")


def build_mesh(scene: Scene, cracks: CrackLayout | None = None,
               reuse: GridMesh | None = None, share: Share | None = None) -> GridMesh:
    """Mesh every discrete element of ``scene`` and number the nodes globally.

    With ``cracks``, the crack lines are constrained segments of the elements they cross
    (their faces are split by :func:`~.cracks.split_crack_nodes`). The element meshes of
    ``reuse`` (an earlier mesh of the same scene) that did not change are kept, objects and
    keys: a remesh after a crack increment meshes only the cracked elements again.

    With ``share`` (several MPI ranks), each process meshes only its own elements and the
    sides they touch, and the processes exchange the results: every one returns the whole
    mesh, the same as one process alone would build. ``GridMesh.meshed_here`` counts the
    element meshes this process made.
    """
    g = scene.grid
    R, C = g.rows, g.cols
    # the geometries depend on the scene alone: a remesh of the same scene keeps them
    known = None if reuse is None else reuse.geometries
    geo, gkey = known[1:] if known is not None and known[0] is scene else _geometries(scene)
    hfix, vfix, pinned, located = fixed_side_points(scene, geo, gkey)
    xl, yl = g.x_lines(), g.y_lines()
    origins = np.array([[xl[c], yl[r + 1]] for r in range(R) for c in range(C)])
    sizes = np.array([[g.widths[c], g.heights[r]] for r in range(R) for c in range(C)])
    in_elements = {} if cracks is None else element_cracks(cracks, origins, sizes)
    drop_void_elements(in_elements, geo, gkey, C, 1e-9 * max(g.extent))
    crack_side_points(scene, geo, gkey, in_elements, hfix, vfix)
    hpar, vpar, sides = side_points(scene, geo, gkey, hfix, vfix, in_elements,
                                     reuse.sides if reuse is not None and reuse.sides else {},
                                     share)
    elements, n_distinct, meshes, meshed = _element_meshes(
        scene, geo, gkey, hpar, vpar, pinned, in_elements,
        reuse.meshes if reuse is not None and reuse.meshes else {}, share)
    hid, vid, l2g, points, origins, corner_id = _numbering(scene, elements, hpar, vpar)
    void = np.array([m.key == VOID for m in elements])
    n_corners = None
    if void.any():
        hid, vid, l2g, points, n_corners, new = _drop_unheld(hid, vid, l2g, points,
                                                              corner_id.size)
        corner_id = new[corner_id]

    def join(chains):
        whole = np.concatenate([chains[0]] + [ch[1:] for ch in chains[1:]])
        return whole[whole >= 0]  # the parts of the edge that exist

    edge_nodes = {
        "bottom": join([hid[(R, c)] for c in range(C)]),
        "top": join([hid[(0, c)] for c in range(C)]),
        "left": join([vid[(r, 0)] for r in range(R - 1, -1, -1)]),
        "right": join([vid[(r, C)] for r in range(R - 1, -1, -1)]),
    }
    hard_nodes = {}
    for p, at in located.items():
        if at.on == "corner":
            hard_nodes[p] = int(corner_id[at.line, at.col])
        elif at.on == "horizontal":
            side = (at.line, at.col)
            hard_nodes[p] = int(hid[side][np.argmin(np.abs(hpar[side] - at.s))])
        elif at.on == "vertical":
            side = (at.row, at.line)
            hard_nodes[p] = int(vid[side][np.argmin(np.abs(vpar[side] - at.s))])
        else:
            e = at.row * C + at.col
            hard_nodes[p] = int(l2g[e][elements[e].hard[at.index]])
    gm = GridMesh(elements=elements, origins=origins, local_to_global=l2g, points=points,
                  edge_nodes=edge_nodes, hard_nodes=hard_nodes, rows=R, cols=C,
                  n_distinct=n_distinct, meshes=meshes, sides=sides, meshed_here=meshed,
                  void=void if void.any() else None, n_corners=n_corners,
                  geometries=(scene, geo, gkey))
    if scene.mesh.dual == "voronoi":
        gm.obtuse = sum(count_obtuse(m.points, m.triangles) for m in elements)
        if gm.obtuse:
            log.warning("Voronoi dual: %d of %d triangles are obtuse; their circumcentres lie "
                        "outside them and give negative tributary areas, which weigh the body "
                        "forces (use dual = 'barycentric' with body forces)",
                        gm.obtuse, gm.n_triangles)
    log.info("mesh: %d elements (%d distinct meshes, %d meshed by this process), %d nodes, "
             "%d triangles", R * C, gm.n_distinct, meshed, gm.n_nodes, gm.n_triangles)
    return gm
