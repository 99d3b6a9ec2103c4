"""Constitutive matrices and imposed (thermal) strains of a table of materials.

A *material table* is the tuple of :class:`~decm_fast.scene.Material` that the material
indices of an element's triangles point into. Every element starts with the scene's table;
a run may give one element another (a secant stiffness, a damaged material) without
touching the others.
"""

from __future__ import annotations

import hashlib

import numpy as np

from .. import kernels as K


class SecantTable(tuple):
    """An element's material table in a secant state of its effective laws: the same
    materials, and ``ratio[t] = E_s / E`` of each of its triangles (1 where linear), which
    scales the triangle's constitutive matrix. Its triangles then each have a constitutive
    matrix of their own: :meth:`Model.material_index` numbers them 0 .. n - 1."""

    ratio: np.ndarray
    base_key: str  # the key of the table without its secant state
    key: str  # table_key of this one, made once (a run keys every table many times)

    def __new__(cls, table: tuple, ratio: np.ndarray | None = None):
        out = super().__new__(cls, table)
        if ratio is not None:  # (unpickling sets the attributes itself)
            out.ratio = np.array(ratio, dtype=float)
            out.ratio.flags.writeable = False
            out.base_key = table_key(tuple(table))
            out.key = out.base_key + "|secant:" + hashlib.blake2b(
                out.ratio.tobytes(), digest_size=16).hexdigest()
        return out

    def constitutive(self, base: np.ndarray, material: np.ndarray) -> np.ndarray:
        """(n, 3, 3) the triangles' secant matrices, from the base table's ``base`` and the
        triangles' ``material`` indices."""
        return np.ascontiguousarray(base[material] * self.ratio[:, None, None])


def constitutive(table: tuple, plane_strain: bool) -> np.ndarray:
    """D matrices (n_materials, 3, 3) of a material table."""
    E = np.array([m.E for m in table], dtype=float)
    nu = np.array([m.nu for m in table], dtype=float)
    return K.constitutive_matrices(E, nu, int(plane_strain))


def imposed_strain(table: tuple, plane_strain: bool, material: np.ndarray,
                   delta: float) -> np.ndarray:
    """Thermal strain (M, 3) of the triangles with these material indices, for a uniform
    temperature change ``delta``."""
    eps0 = np.zeros((len(material), 3))
    if delta:
        alpha = np.array([m.alpha for m in table])
        # in plane strain the blocked out-of-plane expansion adds nu * alpha * dT in plane
        factor = np.array([1.0 + m.nu for m in table]) if plane_strain else 1.0
        e = (alpha * factor * delta)[material]
        eps0[:, 0] = e
        eps0[:, 1] = e
    return eps0


def table_key(table: tuple) -> str:
    """What the stiffness and the loads of an element depend on in its material table (and
    in its secant state, by a digest of its ratios)."""
    if isinstance(table, SecantTable):
        return table.key
    return repr([(m.E, m.nu, m.alpha) for m in table])


def table_keys(tables: tuple) -> list:
    """The key of each element's material table; most elements share the very same table
    object, so each distinct object is keyed once."""
    by_id: dict = {}
    return [by_id[id(t)] if id(t) in by_id else by_id.setdefault(id(t), table_key(t))
            for t in tables]
