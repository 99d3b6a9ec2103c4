"""The model a run solves: mesh, each discrete element's materials and stiffness, loads and
supports, and the changes a run makes to it element by element.

An element's stiffness is computed once per distinct (mesh, material table): elements equal
up to translation share it. When a run changes an element (:meth:`Model.set_material`),
only that element gets a new key, a new stiffness and new load vectors; the solvers then
refactorize it alone through :meth:`~decm_fast.solvers.Solver.update`.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp

from .. import kernels
from ..mesh import GridMesh, segment_any
from ..scene import Material, Scene, SceneError
from ..threads import map_threads
from .assembly import stiffness, stiffness_arrays
from .laws import LawTable
from .loads import Loads, LoadSet, Platen, element_load, global_load, place_nodes, platens
from .materials import SecantTable, constitutive, imposed_strain, table_key, table_keys

log = logging.getLogger(__name__)

# Triangles whose nodal forces one call of the matrix-free product computes (in parallel
# threads) before they are summed on the nodes: bounds its buffer to 6 MB per column.
FORCE_CHUNK = 1 << 17
# Products through stored element stiffnesses while there are at most one distinct
# stiffness per this many elements; matrix-free beyond (measured at 2.6M DOFs, two columns:
# 0.1-0.2 s through the 9 stiffnesses of a periodic grid, 0.4 s matrix-free).
SHARED_PRODUCTS = 4


class Model:
    """Everything the solvers need, in a state a run may change element by element.

    ``fixed`` marks the supported and driven global DOFs. The loads are those of the scene:
    :meth:`loads` and :meth:`prescribed` give them at a load factor, the ``constant`` ones in
    full at every factor.
    """

    def __init__(self, scene: Scene, mesh: GridMesh, before: Model | None = None):
        """``before``: a model of the scene on an earlier mesh, whose element loads last."""
        self.scene = scene
        self.mesh = mesh
        self.thickness = scene.analysis.thickness
        self.plane_strain = scene.analysis.plane_strain
        base = scene.material_table
        self._tables = [base] * mesh.n_elements  # per element: its material table
        # and its key: made at every lookup, its repr was an eighth of the time the set-up
        # threads of a grid of distinct elements held the GIL (py-spy)
        self._table_keys = [table_key(base)] * mesh.n_elements
        self._keys = [f"{m.key}/{self._table_keys[0]}" for m in mesh.elements]
        self._D: dict = {}  # material table key -> constitutive matrices
        self.laws = LawTable.of(base)  # the effective laws, for the secant moduli
        self._incidence = None  # the merged nodes' triangles, for stiffness_product
        self._stiffness: dict = {}  # element key -> CSR stiffness, shared by equal elements
        # each edge component a platen moves as one: held in every solve, at the value the
        # platen's equation gives (analysis.static, the pair problem)
        self.platens: tuple[Platen, ...] = platens(scene.loads, mesh)
        self.fixed = self._fixed_dofs()
        self._ramped = LoadSet(scene.loads, mesh)
        constant = tuple(ld for ld in scene.loads if ld.constant)
        self._constant = LoadSet(constant, mesh) if constant else None
        kept = self._kept_loads(before)
        for k, s in enumerate(self._load_sets()):
            s.element_f = [before._load_sets()[k].element_f[e] if e in kept else
                           self._element_load(e, s) for e in range(mesh.n_elements)]

    def _kept_loads(self, before: Model | None) -> set:
        """The elements whose loads are ``before``'s: the same element mesh, where no load
        depends on the material state and no element is void (a crack increment: the loads
        of all were a tenth of its mesh and model)."""
        if before is None or before.scene is not self.scene or self.mesh.void is not None \
                or before.mesh.void is not None or any(s.delta_T for s in self._load_sets()):
            return set()
        return {e for e, (m, b) in enumerate(zip(self.mesh.elements, before.mesh.elements))
                if m is b}

    def __getstate__(self):
        # a checkpoint keeps the model without its element stiffnesses: they are computed
        # again on first use (they were most of a cracking run's checkpoint)
        state = self.__dict__.copy()
        state["_stiffness"] = {}
        state["_incidence"] = None
        return state

    # ------------------------------------------------------------------ sizes and keys
    @property
    def n_dofs(self) -> int:
        return 2 * self.mesh.n_nodes

    @property
    def n_elements(self) -> int:
        return self.mesh.n_elements

    def table(self, e: int) -> tuple:
        """The material table of element ``e`` (its triangles' material indices point here)."""
        return self._tables[e]

    def tables(self) -> tuple:
        """The material tables of all elements now: a snapshot, for results of this state."""
        return tuple(self._tables)

    def constitutive(self, e: int, tables: tuple | None = None) -> np.ndarray:
        """Constitutive matrices of element ``e``'s material table (in the snapshot
        ``tables``, by default now), indexed by :meth:`material_index`: (n_materials, 3, 3),
        or in a secant state one per triangle (not cached: each state is used a few
        times)."""
        table = (self._tables if tables is None else tables)[e]
        if isinstance(table, SecantTable):
            base, key = tuple(table), table.base_key
        else:
            base = table
            key = self._table_keys[e] if tables is None else table_key(table)
        if key not in self._D:
            self._D[key] = constitutive(base, self.plane_strain)
        if isinstance(table, SecantTable):
            return table.constitutive(self._D[key], self.mesh.elements[e].material)
        return self._D[key]

    def material_index(self, e: int, table: tuple | None = None) -> np.ndarray:
        """Where each triangle of element ``e`` finds its constitutive matrix in
        :meth:`constitutive`: its material index, or in a secant state its own number."""
        table = self._tables[e] if table is None else table
        m = self.mesh.elements[e]
        if isinstance(table, SecantTable):
            return np.arange(len(m.triangles), dtype=np.int64)
        return m.material

    @property
    def nonlinear(self) -> bool:
        """Whether some material follows an effective law (the secant iterations solve it)."""
        return self.laws.any

    def element_key(self, e: int) -> str:
        """What element ``e``'s stiffness depends on: equal keys, equal stiffness."""
        return self._keys[e]

    def distinct_elements(self) -> int:
        """How many distinct element stiffnesses the model has."""
        return len(set(self._keys))

    # ------------------------------------------------------------------ changes during a run
    def set_material(self, elements, name: str, material: Material) -> list[int]:
        """Give the elements listed the ``material`` where they had the scene material
        ``name`` (a secant or damaged stiffness, say). Returns the elements whose stiffness
        changed, to pass to the solver's ``update``."""
        names = self.scene.material_names
        if name not in names:
            raise SceneError("material", name, "unknown material; defined: "
                             + ", ".join(repr(m) for m in names))
        if not isinstance(material, Material):
            raise SceneError("material", material, "must be a Material")
        k = names.index(name)
        changed = []
        for e in map(int, elements):
            if not 0 <= e < self.n_elements:
                raise SceneError("elements", e, f"is outside 0..{self.n_elements - 1}")
            old = self._tables[e]
            if self._set_table(e, old[:k] + (material,) + old[k + 1:]):
                changed.append(e)
        if changed:
            log.debug("%d elements take a new %r", len(changed), name)
        return changed

    def _set_table(self, e: int, table: tuple, key: str | None = None,
                   loads: bool = True) -> bool:
        """Give element ``e`` the material table ``table`` (its ``key`` when known), with a
        new stiffness key and (``loads``) new load vectors; False where it had it already."""
        key = table_key(table) if key is None else key
        if key == self._table_keys[e]:
            return False
        self._tables[e], self._table_keys[e] = table, key
        self._keys[e] = f"{self.mesh.elements[e].key}/{key}"
        if loads:
            for s in self._load_sets():
                s.element_f[e] = self._element_load(e, s)
        return True

    def restore_tables(self, tables: tuple) -> list[int]:
        """Go back to the material state ``tables`` (a snapshot of :meth:`tables`, say a
        resumed run's last step); returns the elements that changed."""
        if len(tables) != self.n_elements:
            raise ValueError(f"{len(tables)} tables for {self.n_elements} elements")
        return [e for e, (table, key) in enumerate(zip(tables, table_keys(tables)))
                if self._set_table(e, table, key)]

    def secant_ratio(self, e: int) -> np.ndarray:
        """``E_s / E`` of each triangle of element ``e`` now (ones where linear)."""
        table = self._tables[e]
        if isinstance(table, SecantTable):
            return table.ratio
        return np.ones(len(self.mesh.elements[e].triangles))

    def secant_state(self, tables: tuple | None = None) -> np.ndarray:
        """(M,) ``E_s / E`` of every merged triangle in the material state ``tables`` (the
        snapshot of a load step; by default now)."""
        tables = self.tables() if tables is None else tables
        return np.concatenate([t.ratio if isinstance(t, SecantTable) else
                               np.ones(len(m.triangles))
                               for t, m in zip(tables, self.mesh.elements)])

    def secant_moduli(self, u: np.ndarray, delta_T: float = 0.0) -> np.ndarray:
        """(M, 2) each merged triangle's equivalent strain and the ``E_s / E`` its material's
        effective law gives there, for the field ``u`` (:mod:`.laws`)."""
        gm = self.mesh
        _, B = gm.triangle_operators
        eps0 = np.ascontiguousarray(self.imposed_strain(delta_T))
        law = np.ascontiguousarray(self.laws.index[gm.tri_material])
        return kernels.secant_ratios(gm.triangles, B, np.ascontiguousarray(u, dtype=float), eps0,
                                     law, self.laws.start, self.laws.strain, self.laws.stress)

    def set_secant(self, ratio: np.ndarray, threshold: float = 0.0) -> list[int]:
        """Give every element the secant state ``ratio`` (M,) (``E_s / E`` per merged
        triangle) where it differs from its state now by more than ``threshold`` in some
        triangle; an element back at ratio 1 everywhere gets its plain table again (and
        shares its stiffness again). Returns the elements that changed, for the solver's
        ``update``. Stiffnesses no element uses any more are dropped."""
        start = self.mesh.tri_start
        changed = []
        rebuilt = bool(self.scene.loads and any(s.delta_T for s in self._load_sets()))
        for e in range(self.n_elements):
            new = ratio[start[e]:start[e + 1]]
            if np.abs(new - self.secant_ratio(e)).max(initial=0.0) <= threshold:
                continue
            base = tuple(self._tables[e])
            # the thermal loads follow the stiffness; the others do not depend on it
            if self._set_table(e, base if (new == 1.0).all() else SecantTable(base, new),
                               loads=rebuilt):
                changed.append(e)
        if changed:
            used = set(self._keys)
            for key in [k for k in self._stiffness if k not in used]:
                del self._stiffness[key]
        return changed

    # ------------------------------------------------------------------ loads
    def loads(self, factor: float = 1.0) -> Loads:
        """The loads at a load factor: ramped ones times ``factor``, constant ones in full."""
        full = self._ramped.loads()
        if factor == 1.0:
            return full
        return full.scaled(None if self._constant is None else self._constant.loads(), factor)

    @property
    def has_constant_loads(self) -> bool:
        """Whether some loads act in full at every step (``constant = true``)."""
        return self._constant is not None

    def prescribed(self, factor: float = 1.0) -> np.ndarray:
        """Prescribed displacements (n_dofs,) at a load factor (zero on the supports and
        off the fixed DOFs; read-only at the full load, where it is the model's own)."""
        full = self._ramped.values
        if factor == 1.0:
            return full
        const = 0.0 if self._constant is None else self._constant.values
        return const + factor * (full - const)

    def load_case(self, scene_loads: tuple) -> tuple[np.ndarray, np.ndarray]:
        """The global force vector and the prescribed displacements (n_dofs,) of some of the
        scene's loads in full, in the material state now: a dynamic run scales each group
        of loads by its own time function."""
        s = LoadSet(tuple(scene_loads), self.mesh)
        s.element_f = [self._element_load(e, s) for e in range(self.n_elements)]
        return self.global_load(s.loads()), np.array(s.values)

    def _load_sets(self):
        return [self._ramped] + ([self._constant] if self._constant is not None else [])

    def _element_load(self, e: int, load_set: LoadSet) -> np.ndarray:
        return element_load(self.scene, load_set.scene_loads, self.mesh, e, self._tables[e],
                            self.constitutive(e), self.material_index(e))

    def global_load(self, loads: Loads) -> np.ndarray:
        """Element vectors summed on the global DOFs, plus the point loads."""
        return global_load(self.mesh, loads)

    def lifted_loads(self, loads: Loads, prescribed: np.ndarray) -> list:
        """Element loads with the prescribed displacements moved to the right-hand side:
        ``f_e - K_e u_e`` where ``u_e`` holds only the prescribed values (so a solver that
        treats every fixed DOF as zero gets the right free unknowns)."""
        if not prescribed.any():
            return list(loads.element_f)
        out = list(loads.element_f)
        gm = self.mesh
        # only the elements that hold a prescribed value change
        held = segment_any((prescribed != 0)[gm.all_element_dofs], gm.dof_start)
        touched = np.flatnonzero(held).tolist()
        for e, K in zip(touched, self.element_stiffnesses(touched)):
            out[e] = out[e] - K @ prescribed[gm.element_dofs(e)]
        return out

    # ------------------------------------------------------------------ stiffness
    def element_stiffnesses(self, elements=None, tables: tuple | None = None,
                            keep: bool = True) -> list:
        """CSR stiffness of each element listed (default all), in the snapshot ``tables``
        (default now), computed once per distinct key and on first use (the monolithic solve
        never needs them). ``keep = False`` returns those not kept yet without keeping them
        (a solver that condenses each distinct element once)."""
        elements = range(self.n_elements) if elements is None else elements
        if tables is None:
            keys = [self._keys[e] for e in elements]
        else:
            by_table = table_keys(tables)
            keys = [f"{self.mesh.elements[e].key}/{by_table[e]}" for e in elements]
        missing = {}
        for e, k in zip(elements, keys):
            if k not in self._stiffness:
                missing.setdefault(k, e)
        if missing:
            mats = map_threads(lambda e: self._stiffness_of(e, tables), list(missing.values()),
                               min_items=8)
            if not keep:
                found = dict(zip(missing, mats))
                return [self._stiffness[k] if k in self._stiffness else found[k] for k in keys]
            self._stiffness.update(zip(missing, mats))
        return [self._stiffness[k] for k in keys]

    def element_stiffness_arrays(self, e: int, keep: bool = True) -> tuple:
        """Element ``e``'s stiffness now as the arrays ``(indptr, indices, data)`` of a CSR with
        sorted columns and int64 indices: what :meth:`element_stiffnesses` holds, without
        the scipy matrix around it (whose checks cost a tenth of a distinct element's
        set-up). ``keep`` as there."""
        key = self._keys[e]
        K = self._stiffness.get(key)
        if K is None:
            arrays = self._stiffness_arrays_of(e, None)
            if not keep:
                return arrays
            n = len(arrays[0]) - 1
            K = self._stiffness[key] = sp.csr_matrix(arrays[::-1], shape=(n, n))
        return (K.indptr.astype(np.int64, copy=False), K.indices.astype(np.int64, copy=False),
                K.data)

    def reuse_stiffnesses(self, other: Model) -> None:
        """Take the element stiffnesses that ``other``, a model of the same scene (the one
        before a remesh), has computed for element keys this model has too: a remeshed
        model then computes only those of its new elements."""
        if other.scene is not self.scene:
            return
        keys = set(self._keys)
        for key, K in other._stiffness.items():
            if key in keys:
                self._stiffness.setdefault(key, K)

    def _stiffness_of(self, e: int, tables: tuple | None) -> sp.csr_matrix:
        indptr, indices, data = self._stiffness_arrays_of(e, tables)
        return sp.csr_matrix((data, indices, indptr), shape=(len(indptr) - 1,) * 2)

    def _stiffness_arrays_of(self, e: int, tables: tuple | None) -> tuple:
        m = self.mesh.elements[e]
        table = None if tables is None else tables[e]
        return stiffness_arrays(m.n_nodes, m.triangles, m.operators,
                                self.material_index(e, table), self.constitutive(e, tables),
                                self.thickness)

    def triangle_constitutive(self, tables: tuple | None = None) -> tuple:
        """(M,) index of each merged triangle into a table of constitutive matrices, and
        that table: the scene's materials first, then those of elements that changed."""
        gm = self.mesh
        per_element, D = self._constitutive_slots(tables)
        local = gm.tri_material
        tables = self.tables() if tables is None else tables
        secant = [e for e, t in enumerate(tables) if isinstance(t, SecantTable)]
        if secant:  # those elements' triangles each have their own matrix
            local = local.copy()
            start = gm.tri_start
            for e in secant:
                local[start[e]:start[e + 1]] = np.arange(start[e + 1] - start[e])
        index = local + np.repeat(per_element, np.diff(gm.tri_start))
        return np.ascontiguousarray(index), D

    def _constitutive_slots(self, tables: tuple | None) -> tuple:
        """Per element, where its material table begins in a table of constitutive
        matrices, and that table (the distinct material tables one after the other)."""
        tables = self.tables() if tables is None else tables
        keys = table_keys(tables)
        first = {}
        for e, k in enumerate(keys):
            first.setdefault(k, e)
        Ds = [self.constitutive(e, tables) for e in first.values()]
        offset = np.cumsum([0] + [len(D) for D in Ds])[:-1]
        slot = dict(zip(first, offset))
        per_element = np.array([slot[k] for k in keys], dtype=np.int64)
        return per_element, np.ascontiguousarray(np.concatenate(Ds))

    def stiffness_product(self, u: np.ndarray, constitutive: tuple | None = None) -> np.ndarray:
        """``K u`` (n_dofs,) over the merged triangles, matrix-free, in the material state now;
        ``constitutive`` is :meth:`triangle_constitutive` of that state when the caller keeps
        it (a secant iteration's products: one state, several products)."""
        gm = self.mesh
        index, D = self.triangle_constitutive() if constitutive is None else constitutive
        U = np.ascontiguousarray(u, dtype=float).reshape(len(u), 1)
        F = kernels.triangle_forces(gm.points, gm.triangles, index, D, float(self.thickness), U,
                                    0, gm.n_triangles)
        if self._incidence is None:  # summed node by node: a serial scatter was half of it
            self._incidence = kernels.node_triangles(gm.n_nodes, gm.triangles)
        out = np.zeros((len(u), 1))
        kernels.gather_forces(*self._incidence, F, out)
        return out[:, 0]

    def global_stiffness(self) -> sp.csr_matrix:
        """The assembled stiffness of the merged mesh (twin nodes merged)."""
        gm = self.mesh
        index, D = self.triangle_constitutive()
        return stiffness(gm.n_nodes, gm.triangles, gm.triangle_operators, index, D,
                         self.thickness)

    def stresses(self, u: np.ndarray, delta_T: float = 0.0,
                 tables: tuple | None = None) -> np.ndarray:
        """(M, 3) the constant stress (sxx, syy, sxy; Pa) of every merged triangle under the
        displacements ``u`` and the temperature change ``delta_T``, in the material state
        of the snapshot ``tables`` (by default now)."""
        gm = self.mesh
        index, D = self.triangle_constitutive(tables)
        eps0 = self.imposed_strain(delta_T, tables)
        # each B made on the way: as fast as reading stored ones, and a crack increment's
        # new mesh then never makes them all (a sixth of its time at 16 x 16)
        return kernels.triangle_stresses_at(gm.points, gm.triangles, index, D,
                                            np.ascontiguousarray(u, dtype=float), eps0)

    def imposed_strain(self, delta_T: float, tables: tuple | None = None) -> np.ndarray:
        """(M, 3) imposed (thermal) strain of every merged triangle, for the stresses."""
        if not delta_T:
            return np.zeros((self.mesh.n_triangles, 3))
        tables = self.tables() if tables is None else tables
        return np.concatenate([imposed_strain(tables[e], self.plane_strain, m.material, delta_T)
                               for e, m in enumerate(self.mesh.elements)])

    def reactions(self, u: np.ndarray, loads: Loads | None = None, dofs=None,
                  tables: tuple | None = None) -> np.ndarray:
        """``K u - f`` on the global DOFs, element by element (material state of the snapshot
        ``tables``, default now); ``u`` may hold one field or a block of columns. With
        ``dofs``, only those entries (and only the elements touching them are evaluated).

        Where the elements share few stiffnesses (a periodic grid: 9 for any size), the
        elements of one stiffness go through one product with it. Where most are distinct,
        the product is matrix-free, triangle by triangle: their stiffnesses would have to be
        kept for the life of the model (400 MB on a 64 x 64 grid of distinct elements), and
        the solvers do not keep them."""
        gm = self.mesh
        cols = 1 if u.ndim == 1 else u.shape[1]
        U = np.ascontiguousarray(u.reshape(len(u), cols), dtype=float)
        wanted = np.arange(self.n_elements)
        if dofs is not None:
            want = np.zeros(self.n_dofs, dtype=bool)
            want[dofs] = True
            wanted = np.flatnonzero(segment_any(want[gm.all_element_dofs], gm.dof_start))
        if tables is None:
            keys = [self._keys[e] for e in wanted.tolist()]
        else:
            by_table = table_keys(tables)
            keys = [f"{gm.elements[e].key}/{by_table[e]}" for e in wanted.tolist()]
        groups: dict = {}
        for e, k in zip(wanted.tolist(), keys):
            groups.setdefault(k, []).append(e)
        r = np.zeros((len(u), cols))
        if len(groups) * SHARED_PRODUCTS <= max(len(wanted), SHARED_PRODUCTS):
            Ks = dict(zip(groups, self.element_stiffnesses([g[0] for g in groups.values()],
                                                           tables)))
            start, all_dofs = gm.dof_start, gm.all_element_dofs
            for k, members in groups.items():
                es = np.asarray(members)
                n = int(start[es[0] + 1] - start[es[0]])
                D = np.ascontiguousarray(all_dofs[start[es][:, None] + np.arange(n)[None, :]])
                Kk = Ks[k]
                kernels.element_products(Kk.indptr.astype(np.int32, copy=False),
                                         Kk.indices.astype(np.int32, copy=False), Kk.data, D,
                                         U, r)
        else:
            self._triangle_products(U, wanted, tables, r)
        if loads is not None and dofs is None:
            r -= self.global_load(loads)[:, None]
        elif loads is not None:  # only the loads of the elements evaluated (a contact step's)
            start, all_dofs = gm.dof_start, gm.all_element_dofs
            at = np.concatenate([all_dofs[start[e]:start[e + 1]] for e in wanted.tolist()]) \
                if len(wanted) else np.zeros(0, np.int64)
            f = np.concatenate([loads.element_f[e] for e in wanted.tolist()]) \
                if len(wanted) else np.zeros(0)
            r -= np.bincount(at, weights=f, minlength=len(u))[:, None]
            r -= loads.point_f[:, None]
        r = r[:, 0] if u.ndim == 1 else r
        return r if dofs is None else r[dofs]

    def _triangle_products(self, U: np.ndarray, elements: np.ndarray, tables, out) -> None:
        """``out += K U`` over the triangles of ``elements``, matrix-free.

        The global triangles are made a chunk of elements at a time: the merged arrays of
        the whole mesh (its triangles and their material indices) were the largest arrays of
        the check, 90 MB at 64 x 64 while the solver's factors are still held. The forces are
        summed in triangle order all the same."""
        gm = self.mesh
        tables = self.tables() if tables is None else tables
        slot, D = self._constitutive_slots(tables)
        l2g, meshes = gm.local_to_global, gm.elements
        chunk: list = []
        count = 0

        def flush():
            tri = np.ascontiguousarray(np.concatenate([l2g[e][meshes[e].triangles]
                                                       for e in chunk]))
            index = np.concatenate([self.material_index(e, tables[e]) + slot[e]
                                    for e in chunk])
            F = kernels.triangle_forces(gm.points, tri, index, D, float(self.thickness), U,
                                        0, len(tri))
            kernels.scatter_forces(tri, 0, F, out)

        for e in elements.tolist():
            chunk.append(e)
            count += len(meshes[e].triangles)
            if count >= FORCE_CHUNK:
                flush()
                chunk, count = [], 0
        if chunk:
            flush()

    # ------------------------------------------------------------------ supports
    def hold(self, nodes: np.ndarray) -> None:
        """Hold both DOFs of ``nodes`` where they started (prescribed zero): a piece the
        cracks cut out that has come off, so that it carries nothing. A solver built on
        this model follows through :meth:`~decm_fast.solvers.Solver.remesh`."""
        nodes = np.asarray(nodes, dtype=np.int64)
        self.fixed[2 * nodes] = True
        self.fixed[2 * nodes + 1] = True

    def _fixed_dofs(self) -> np.ndarray:
        gm, scene = self.mesh, self.scene
        fixed = np.zeros(self.n_dofs, dtype=bool)
        for sup in scene.supports:
            nodes = place_nodes(gm, sup)
            for c in sup.components:
                fixed[2 * nodes + c] = True
        for ld in scene.loads:
            if ld.kind == "displacement":
                nodes = place_nodes(gm, ld)
                for c in ld.components:
                    fixed[2 * nodes + c] = True
        for p in self.platens:
            fixed[p.dofs] = True
        return fixed

    def platen_field(self, w) -> np.ndarray:
        """The displacements (n_dofs, columns) that move each platen's DOFs by its entry of
        ``w`` (n_platens, columns), zero elsewhere."""
        w = np.asarray(w, dtype=float)
        out = np.zeros((self.n_dofs,) + w.shape[1:])
        for p, wp in zip(self.platens, w):
            out[p.dofs] = wp
        return out

    def platen_forces(self, r: np.ndarray) -> np.ndarray:
        """Per platen, the sum over its DOFs of ``r`` (n_dofs, columns): the resultant of
        reactions, or the work conjugate of a platen's motion."""
        return np.array([r[p.dofs].sum(axis=0) for p in self.platens])
