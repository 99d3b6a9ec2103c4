"""Results of a solve: fields on the merged mesh, run information, and the files a run writes.

Stresses, principal stresses and nodal averages are computed on first access only.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from . import kernels as K
from .assembly import Model
from .scene import Scene, scene_to_dict

log = logging.getLogger(__name__)


@dataclass(eq=False)
class Result:
    """The solution of a scene on its merged mesh (twin nodes merged).

    Attributes
    ----------
    points, triangles
        Merged mesh: (N, 2) coordinates and (M, 3) node indices.
    displacement
        (N, 2) nodal displacements.
    stress
        (M, 3) constant stress per triangle, (sxx, syy, sxy) in Pa.
    material, material_names
        (M,) index of each triangle's material into ``material_names``.
    element
        (M,) flat discrete-element index ``row * cols + col``.
    iterations
        Outer (top-to-bottom-to-top) cycles; 1 for a single row, 0 for ``monolithic``.
    history
        The stabilisation history (gaps after every cycle, inner cycle counts), or None.
    timings
        Seconds spent in mesh, assemble, factor, solve, and in total.
    """

    scene: Scene
    model: Model
    method: str
    u: np.ndarray
    _reactions: np.ndarray | None = None
    history: object = None
    twins: dict | None = None
    timings: dict = field(default_factory=dict)
    reference_error: float | None = None
    factorizations: int = 0
    sweep_edge: str | None = None
    backend: str = ""
    ranks: int = 1
    contact: dict | None = None  # pairs, per-step records and fields (relaxed twin nodes)

    # ------------------------------------------------------------------ fields
    @property
    def points(self) -> np.ndarray:
        return self.model.mesh.points

    @property
    def triangles(self) -> np.ndarray:
        return self.model.mesh.triangles

    @property
    def displacement(self) -> np.ndarray:
        return self.u.reshape(-1, 2)

    @property
    def material(self) -> np.ndarray:
        return self.model.mesh.tri_material

    @property
    def material_names(self) -> tuple[str, ...]:
        return self.scene.material_names

    @property
    def element(self) -> np.ndarray:
        return self.model.mesh.tri_element

    @property
    def reactions(self) -> np.ndarray:
        """Support reactions (2N,): ``K u - f`` on the fixed DOFs, zero elsewhere."""
        if self._reactions is None:
            self._reactions = _reactions(self.model, self.u)
        return self._reactions

    @cached_property
    def _operators(self):
        return K.triangle_operators(self.points, self.triangles)

    @cached_property
    def stress(self) -> np.ndarray:
        _, B = self._operators
        return K.triangle_stresses(self.triangles, B, self.material, self.model.D, self.u,
                                   self.model.eps0)

    @cached_property
    def principal(self) -> np.ndarray:
        """(M, 3): s1 >= s2 and the angle of s1 from the x axis (rad)."""
        return K.principal_stresses(self.stress)

    def nodal_stress(self) -> np.ndarray:
        """Area-weighted nodal averages (N, 3) of the triangle stresses, for smooth plots."""
        area, _ = self._operators
        return K.nodal_average(len(self.points), self.triangles, self.stress, area)

    # ------------------------------------------------------------------ run information
    @property
    def iterations(self) -> int:
        """Outer cycles (decm), CG iterations (decm-fast), 0 (monolithic, decm-direct); with
        relaxed twin nodes, the contact iterations summed over the load steps."""
        if self.history is None:
            return 0
        its = self.history.iterations
        return int(sum(its)) if isinstance(its, list) else its

    @property
    def converged(self) -> bool:
        # a solve that did not converge raises ConvergenceError instead of returning
        return True

    @property
    def max_gap(self) -> float:
        """Largest relative twin-node gap left at the end (0 for the monolithic solve)."""
        return self.history.final_gap if self.history is not None else 0.0

    @property
    def dofs(self) -> int:
        return self.model.n_dofs

    @property
    def umax(self) -> float:
        """Largest nodal displacement magnitude (m)."""
        return float(np.sqrt((self.displacement**2).sum(1)).max())

    def reaction_resultants(self) -> dict:
        """Sum of the reactions of each support and each displacement-driven edge (N), keyed
        by edge or ``pointK``. A DOF held twice counts for the first holder only, so the
        resultants add up to the total reaction."""
        return reaction_resultants(self.scene, self.model, self.reactions)

    def step_table(self) -> list:
        """Per load step: factor, iterations, pairs in each state, reaction resultants."""
        if self.contact is None:
            return []
        rows = []
        for rec, u in zip(self.contact["steps"], self.contact["fields"]):
            mk = self.model.at(rec["factor"])
            res = reaction_resultants(self.scene, mk, _reactions(mk, u))
            rows.append({**rec, "reactions": res, "driven": _driven(self.scene, rec["factor"]),
                         "umax": float(np.sqrt((u.reshape(-1, 2) ** 2).sum(1)).max())})
        return rows

    def contact_quality(self, step: int = -1) -> dict:
        """How well the contact laws hold at a step: compenetration, complementarity, Coulomb."""
        t = self.pair_table(step)
        pairs = self.contact["pairs"]
        gap, N, T = t["gap"], t["normal_force"], t["tangential_force"]
        closed = np.array([not s.endswith("open") for s in t["state"]])
        contact = np.array([not s.startswith("bonded") for s in t["state"]])
        scale_u = max(self.umax, 1e-300)
        # the scales the contact iterations judge by: the largest displacement, the largest
        # interface force
        scale_f = max(float(np.abs(N).max(initial=0.0)), float(np.abs(T).max(initial=0.0)),
                      1e-300)
        c = contact & closed
        return {
            "pairs": len(gap),
            "max_compenetration": float(max(0.0, -gap.min(initial=0.0))),
            "max_compenetration_relative": float(max(0.0, -gap.min(initial=0.0)) / scale_u),
            "max_tension_in_contact": float(max(0.0, N[contact].max(initial=0.0))),
            "max_gap_times_force_relative": float(np.abs(gap * N)[contact].max(initial=0.0)
                                                  / (scale_u * scale_f)),
            "max_coulomb_excess": float((np.abs(T) - pairs.friction * np.abs(N))[c]
                                        .max(initial=0.0)),
            "max_coulomb_excess_relative": float((np.abs(T) - pairs.friction * np.abs(N))[c]
                                                 .max(initial=0.0) / scale_f),
            "max_force_on_open_pairs": float(np.abs(N)[~closed].max(initial=0.0)),
        }

    def pair_table(self, step: int = -1) -> dict:
        """Per twin pair at a step (default the last): position, state, normal gap, slip,
        normal force (negative in compression) and tangential force."""
        if self.contact is None:
            return {}
        from .contact import STATE_NAMES

        rec = self.contact["records"][step]
        pairs = self.contact["pairs"]
        state = [("debonded " if d else "") + STATE_NAMES[s]
                 for s, d in zip(rec["state"], rec["debonded"])]
        return {"x": pairs.points[:, 0], "y": pairs.points[:, 1], "state": state,
                "gap": rec["gap"], "slip": rec["slip"], "normal_force": rec["normal_force"],
                "tangential_force": rec["tangential_force"], "length": pairs.length}

    def summary(self) -> dict:
        """The run in numbers, as written to ``summary.json``."""
        gm = self.model.mesh
        out = {
            "scene": self.scene.name,
            "method": self.method,
            "converged": self.converged,
            "iterations": self.iterations,
            "max_gap": self.max_gap,
            "tol": self.scene.solver.tol if self.history is not None else None,
            "dofs": self.dofs,
            "nodes": int(len(self.points)),
            "triangles": gm.n_triangles,
            "elements": gm.rows * gm.cols,
            "distinct_meshes": gm.n_distinct,
            "factorizations": self.factorizations,
            "factorization_backend": self.backend,
            "ranks": self.ranks,
            "umax": self.umax,
            "material_names": list(self.material_names),
            "reaction_resultants": self.reaction_resultants(),
            "timings": {k: float(v) for k, v in self.timings.items()},
        }
        if self.method != "monolithic":
            out["reference"] = {"method": "monolithic", "relative_error": self.reference_error}
        if self.history is not None:
            h = self.history.as_dict()
            h.pop("rows", None)  # the per-row gap lists are long; their counts stay
            out["history"] = h
        if self.method == "decm" and self.contact is None:
            out["sweep_support_edge"] = self.sweep_edge
            out["element_solves"] = self.history.element_solves
        if self.contact is not None:
            out["steps"] = self.step_table()
            out["contact"] = {**self.contact_quality(),
                              **{k: self.contact[k] for k in (
                                  "pair_dofs", "condensing_solves", "reduced_factorizations",
                                  "bordered_iterations")}}
        if self.scene.mesh.dual == "voronoi":
            out["obtuse_triangles"] = gm.obtuse
        out["scene_definition"] = scene_to_dict(self.scene)
        return out

    # ------------------------------------------------------------------ files
    def write(self, directory: str | Path, figures: bool | None = None,
              vtu: bool | None = None) -> list[Path]:
        """Write ``result.vtu``, ``summary.json`` and the PNG figures into ``directory``.

        Every file is first written to a temporary folder; only when all of them exist are
        they moved into place, so a failure leaves ``directory`` as it was.
        """
        out = self.scene.output
        figures = out.figures if figures is None else figures
        vtu = out.vtu if vtu is None else vtu
        directory = Path(directory)
        parent = directory.resolve().parent
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=parent))
        try:
            (tmp / "summary.json").write_text(json.dumps(self.summary(), indent=2,
                                                         default=_json_default) + "\n")
            if vtu:
                self.write_vtu(tmp / "result.vtu")
                if self.contact is not None:
                    self._write_series(tmp)
            if self.contact is not None:
                self._write_tables(tmp)
            if figures:
                from . import plots

                plots.write_figures(self, tmp)
            directory.mkdir(parents=True, exist_ok=True)
            written = []
            for f in sorted(tmp.iterdir()):
                os.replace(f, directory / f.name)
                written.append(directory / f.name)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        log.info("wrote %d files to %s", len(written), directory)
        return written

    def write_vtu(self, path: str | Path, step: int | None = None) -> None:
        """ParaView file: point data ``displacement`` (3 components, z = 0, for Warp By
        Vector), cell data ``stress``, ``principal``, ``material`` and ``element``. With
        relaxed twin nodes, also point data ``pair_state`` (-1 off the pairs; 0 bonded,
        1 stick, 2 slip, 3 open), ``pair_gap`` and ``pair_normal_force``. ``step`` picks a
        load step (default: the last)."""
        import meshio

        res = self if step is None else self._at_step(step)
        pts = np.column_stack([res.points, np.zeros(len(res.points))])
        disp = np.column_stack([res.displacement, np.zeros(len(res.points))])
        point_data = {"displacement": disp}
        if self.contact is not None:
            rec = self.contact["records"][-1 if step is None else step]
            pairs = self.contact["pairs"]
            for name, key, fill in (("pair_state", "state", -1), ("pair_gap", "gap", 0.0),
                                    ("pair_normal_force", "normal_force", 0.0)):
                v = np.full(len(res.points), fill, dtype=float)
                v[pairs.a] = rec[key]
                v[pairs.b] = rec[key]
                point_data[name] = v
        mesh = meshio.Mesh(
            pts, [("triangle", res.triangles)],
            point_data=point_data,
            cell_data={"stress": [res.stress], "principal": [res.principal],
                       "material": [res.material.astype(np.int32)],
                       "element": [res.element.astype(np.int32)]},
        )
        mesh.write(str(path), file_format="vtu")

    def _at_step(self, step: int) -> Result:
        """This result at an earlier load step (fields and loads of that step)."""
        rec = self.contact["steps"][step]
        return Result(scene=self.scene, model=self.model.at(rec["factor"]), method=self.method,
                      u=self.contact["fields"][step])

    def _write_series(self, directory: Path) -> None:
        """One vtu per load step and a ParaView collection (time = load factor)."""
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1">', "  <Collection>"]
        for k, rec in enumerate(self.contact["steps"]):
            name = f"step_{rec['step']:04d}.vtu"
            self.write_vtu(directory / name, step=k)
            lines.append(f'    <DataSet timestep="{rec["factor"]:.17g}" file="{name}"/>')
        lines += ["  </Collection>", "</VTKFile>", ""]
        (directory / "steps.pvd").write_text("\n".join(lines))

    def _write_tables(self, directory: Path) -> None:
        """``steps.csv`` (the load-displacement curve) and ``pairs.csv`` (the last step)."""
        rows = self.step_table()
        edges = list(rows[0]["reactions"]) if rows else []
        states = list(rows[0]["counts"]) if rows else []
        head = ["step", "factor", "imposed_displacement", "umax", "iterations"]
        head += [f"R{c}_{e}" for e in edges for c in "xy"] + [f"n_{s}" for s in states]
        out = [",".join(head)]
        for r in rows:
            vals = [r["step"], r["factor"], r["driven"], r["umax"], r["iterations"]]
            vals += [r["reactions"][e][c] for e in edges for c in (0, 1)]
            vals += [r["counts"][s] for s in states]
            out.append(",".join(f"{v:.10g}" if isinstance(v, float) else str(v) for v in vals))
        (directory / "steps.csv").write_text("\n".join(out) + "\n")
        t = self.pair_table()
        keys = ["x", "y", "state", "gap", "slip", "normal_force", "tangential_force", "length"]
        out = [",".join(keys)]
        for i in range(len(t["x"])):
            out.append(",".join(t[k][i] if k == "state" else f"{t[k][i]:.10g}" for k in keys))
        (directory / "pairs.csv").write_text("\n".join(out) + "\n")


def _reactions(model, u) -> np.ndarray:
    gm = model.mesh
    r = -model.global_load()
    for e, ids in enumerate(gm.local_to_global):
        dofs = (2 * ids[:, None] + np.arange(2)).ravel()
        r[dofs] += model.element_K[e] @ u[dofs]
    r[~model.fixed] = 0.0
    return r


def reaction_resultants(scene, model, reactions) -> dict:
    gm = model.mesh
    claimed = np.zeros(model.n_dofs, dtype=bool)
    out: dict = {}
    holders = [(f"point{i}" if s.point is not None else s.edge,
                np.array([gm.hard_nodes[tuple(s.point)]]) if s.point is not None
                else gm.edge_nodes[s.edge], s.components) for i, s in enumerate(scene.supports)]
    holders += [(ld.edge, gm.edge_nodes[ld.edge], ld.components) for ld in scene.loads
                if ld.kind == "displacement"]
    for name, nodes, comps in holders:
        total = out.setdefault(name, [0.0, 0.0])
        for c in comps:
            dofs = 2 * nodes + c
            dofs = dofs[~claimed[dofs]]
            claimed[dofs] = True
            total[c] += float(reactions[dofs].sum())
    return out


def _driven(scene, factor) -> float:
    """The largest imposed displacement at a load factor (m), for load-displacement curves."""
    vals = [abs(v) * (1.0 if ld.constant else factor) for ld in scene.loads
            if ld.kind == "displacement" for v in ld.value if v is not None]
    return float(max(vals, default=0.0))


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"cannot serialise {type(obj).__name__}")
