"""Element and global operators: stiffness (CSR, Numba), load vectors, supports.

The element stiffness is computed once per distinct element mesh; elements that are equal up
to translation share it. Load vectors are per element, because loads depend on where an
element sits (edge tractions, body forces given as functions of position).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from . import kernels as K
from .mesh import ElementMesh, GridMesh
from .scene import Scene

log = logging.getLogger(__name__)


def constitutive(scene: Scene) -> np.ndarray:
    """D matrices (n_materials, 3, 3) in the order of ``scene.material_names``."""
    mats = [scene.materials[n] for n in scene.material_names]
    E = np.array([m.E for m in mats])
    nu = np.array([m.nu for m in mats])
    return K.constitutive_matrices(E, nu, int(scene.analysis.plane_strain))


def imposed_strain(scene: Scene, material: np.ndarray, delta: float | None = None) -> np.ndarray:
    """Thermal strain per triangle (M, 3) for a uniform temperature change ``delta`` (by
    default the scene's)."""
    eps0 = np.zeros((len(material), 3))
    if delta is None:
        delta = sum(ld.delta for ld in scene.loads if ld.kind == "temperature")
    if delta:
        mats = [scene.materials[n] for n in scene.material_names]
        alpha = np.array([m.alpha for m in mats])
        # in plane strain the blocked out-of-plane expansion adds nu * alpha * dT in plane
        factor = np.array([1.0 + m.nu for m in mats]) if scene.analysis.plane_strain else 1.0
        e = (alpha * factor * delta)[material]
        eps0[:, 0] = e
        eps0[:, 1] = e
    return eps0


def stiffness(points, triangles, material, D, thickness, parallel=True) -> sp.csr_matrix:
    """Assemble the P1 (= Cell Method) stiffness straight into CSR with the Numba kernel.

    ``parallel=False`` runs it in the calling thread only (for element matrices built by a
    thread pool: the kernel releases the GIL).
    """
    n = len(points)
    area, B = K.triangle_operators(points, triangles)
    kernel = K.assemble_csr if parallel else K.assemble_csr_serial
    indptr, indices, data = kernel(n, triangles, area, B, material, D, float(thickness))
    return sp.csr_matrix((data, indices, indptr), shape=(2 * n, 2 * n))


@dataclass
class Model:
    """Everything the solvers need: mesh, materials, element operators, loads, supports."""

    scene: Scene
    mesh: GridMesh
    D: np.ndarray
    element_f: list  # distributed loads per element, local DOFs
    point_f: np.ndarray  # (2N,) point loads on global DOFs
    fixed: np.ndarray  # (2N,) bool: supported or driven global DOFs
    fixed_values: np.ndarray = None  # (2N,) prescribed displacements (zero on supports)
    delta_T: float = 0.0  # the temperature change these loads include
    constant: tuple = None  # (element_f, point_f, fixed_values, delta_T) of constant loads
    _shared: dict = field(default_factory=dict)  # lazily built operators, shared by copies

    def __post_init__(self):
        if self.fixed_values is None:
            self.fixed_values = np.zeros(len(self.fixed))

    @cached_property
    def eps0(self) -> np.ndarray:
        """(M, 3) imposed (thermal) strain of every merged triangle, for the stresses."""
        return imposed_strain(self.scene, self.mesh.tri_material, self.delta_T)

    def at(self, factor: float) -> "Model":
        """The model with its ramped loads scaled by ``factor`` (constant loads in full)."""
        cf, cp, cv, cT = self.constant if self.constant is not None else (
            [0.0] * len(self.element_f), 0.0, 0.0, 0.0)
        return replace(
            self,
            element_f=[c + factor * (f - c) for f, c in zip(self.element_f, cf)],
            point_f=cp + factor * (self.point_f - cp),
            fixed_values=cv + factor * (self.fixed_values - cv),
            delta_T=cT + factor * (self.delta_T - cT), constant=None)

    def lifted_loads(self, element_f=None, fixed_values=None) -> list:
        """Element loads with the prescribed displacements moved to the right-hand side:
        ``f_e - K_e u_e`` where ``u_e`` holds only the prescribed values (so a solver that
        treats every fixed DOF as zero gets the right free unknowns)."""
        element_f = self.element_f if element_f is None else element_f
        fixed_values = self.fixed_values if fixed_values is None else fixed_values
        if not fixed_values.any():
            return element_f
        out = []
        for e, (f, ids) in enumerate(zip(element_f, self.mesh.local_to_global)):
            ub = fixed_values[_dofs(ids)]
            out.append(f - self.element_K[e] @ ub if ub.any() else f)
        return out

    @property
    def n_dofs(self) -> int:
        return 2 * self.mesh.n_nodes

    @property
    def element_K(self) -> list:
        """CSR stiffness per element, computed once per distinct mesh (and on first use:
        the monolithic solve never needs it)."""
        if "element_K" not in self._shared:
            by_key: dict = {}
            for m in self.mesh.elements:
                by_key.setdefault(m.key, m)
            mats = dict(zip(by_key, _map_threads(self.element_stiffness,
                                                 list(by_key.values()))))
            self._shared["element_K"] = [mats[m.key] for m in self.mesh.elements]
        return self._shared["element_K"]

    def element_stiffness(self, m: ElementMesh) -> sp.csr_matrix:
        return stiffness(m.points, m.triangles, m.material, self.D,
                         self.scene.analysis.thickness, parallel=False)

    def global_load(self) -> np.ndarray:
        """Sum of the element load vectors on the global DOFs, plus the point loads."""
        gm = self.mesh
        dofs = np.concatenate([_dofs(ids) for ids in gm.local_to_global])
        vals = np.concatenate(self.element_f)
        return np.bincount(dofs, weights=vals, minlength=self.n_dofs) + self.point_f

    def global_stiffness(self) -> sp.csr_matrix:
        gm = self.mesh
        return stiffness(gm.points, gm.triangles, gm.tri_material, self.D,
                         self.scene.analysis.thickness)


def _map_threads(func, items):
    """``[func(x) for x in items]`` on a thread pool (the kernels release the GIL)."""
    if len(items) < 8:
        return [func(x) for x in items]
    from concurrent.futures import ThreadPoolExecutor

    from .substructure import _cpu_count

    with ThreadPoolExecutor(_cpu_count()) as pool:
        return list(pool.map(func, items, chunksize=max(1, len(items) // (8 * _cpu_count()))))


def _dofs(nodes: np.ndarray) -> np.ndarray:
    """Interleaved DOFs (2n, 2n + 1) of the given nodes."""
    return (2 * np.asarray(nodes)[:, None] + np.arange(2)).ravel()


def _element_loads(scene: Scene, loads, gm: GridMesh, e: int, m: ElementMesh, eps0_e,
                   D) -> np.ndarray:
    t = scene.analysis.thickness
    n = m.n_nodes
    f = np.zeros(2 * n)
    weights = None
    row, col = divmod(e, gm.cols)
    for ld in loads:
        if ld.kind == "body":
            if weights is None:
                area, _ = K.triangle_operators(m.points, m.triangles)
                w = K.tributary_weights(m.points, m.triangles, area,
                                        int(scene.mesh.dual == "voronoi"))
                weights = K.nodal_tributary_areas(n, m.triangles, w)
            if callable(ld.value):
                x = m.points + gm.origins[e]
                fx, fy = ld.value(x[:, 0], x[:, 1])
                val = np.column_stack([np.broadcast_to(fx, n), np.broadcast_to(fy, n)])
            else:
                val = np.broadcast_to(np.asarray(ld.value), (n, 2))
            f += (weights[:, None] * val * t).ravel()
        elif ld.kind == "traction":
            on_edge = {"bottom": row == gm.rows - 1, "top": row == 0, "left": col == 0,
                       "right": col == gm.cols - 1}[ld.edge]
            if not on_edge:
                continue
            nodes = m.sides[ld.edge]
            p = m.points[nodes]
            L = np.linalg.norm(np.diff(p, axis=0), axis=1)
            # uniform traction on a P1 edge: half of each segment's force to each end node
            share = np.zeros(len(nodes))
            share[:-1] += 0.5 * L
            share[1:] += 0.5 * L
            f[_dofs(nodes)] += (share[:, None] * np.asarray(ld.value)[None, :] * t).ravel()
    if eps0_e.any():
        area, B = K.triangle_operators(m.points, m.triangles)
        f += K.thermal_load(n, m.triangles, area, B, m.material, D, np.ascontiguousarray(eps0_e),
                            float(t))
    return f


def _loads(scene: Scene, gm: GridMesh, D, loads):
    """Element loads, point loads, prescribed values and temperature change of ``loads``."""
    delta = sum(ld.delta for ld in loads if ld.kind == "temperature")
    strains: dict = {}  # imposed strain per distinct mesh
    element_f = []
    for e, m in enumerate(gm.elements):
        if m.key not in strains:
            strains[m.key] = imposed_strain(scene, m.material, delta)
        element_f.append(_element_loads(scene, loads, gm, e, m, strains[m.key], D))
    n = gm.n_nodes
    point_f = np.zeros(2 * n)
    values = np.zeros(2 * n)
    for ld in loads:
        if ld.kind == "point":
            node = gm.hard_nodes[tuple(ld.at)]
            point_f[2 * node:2 * node + 2] += ld.force
        elif ld.kind == "displacement":
            for c in ld.components:
                values[2 * gm.edge_nodes[ld.edge] + c] = ld.value[c]
    return element_f, point_f, values, delta


def build_model(scene: Scene, gm: GridMesh) -> Model:
    """Load vectors, supports and prescribed displacements (element stiffness on demand)."""
    D = constitutive(scene)
    element_f, point_f, values, delta = _loads(scene, gm, D, scene.loads)
    n = gm.n_nodes
    fixed = np.zeros(2 * n, dtype=bool)
    for sup in scene.supports:
        nodes = gm.edge_nodes[sup.edge] if sup.edge else np.array([gm.hard_nodes[tuple(sup.point)]])
        for c in sup.components:
            fixed[2 * nodes + c] = True
    for ld in scene.loads:
        if ld.kind == "displacement":
            for c in ld.components:
                fixed[2 * gm.edge_nodes[ld.edge] + c] = True
    constant = None
    if any(ld.constant for ld in scene.loads):
        constant = _loads(scene, gm, D, [ld for ld in scene.loads if ld.constant])
    return Model(scene=scene, mesh=gm, D=D, element_f=element_f, point_f=point_f, fixed=fixed,
                 fixed_values=values, delta_T=delta, constant=constant)


__all__ = ["Model", "build_model", "constitutive", "imposed_strain", "stiffness"]
