"""Results of a solve: fields on the merged mesh, the run's records, and the files a run writes.

A :class:`Result` shows one load step of a run (by default the last); :meth:`Result.at_step`
gives another. Its fields come from that step's record: the displacements, the loads and the
model's material state then, and in a cracking run that step's mesh and cracks. Stresses,
principal stresses and nodal averages are computed on first access only.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import kernels as K
from ..model import Model
from ..scene import Scene, scene_to_dict
from . import tables
from .vtk import write_series, write_vtu

if TYPE_CHECKING:  # the analysis builds results: import its records for the types only
    from ..analysis.records import Run

log = logging.getLogger(__name__)


@dataclass(eq=False)
class RunResult:
    """What every result holds: the scene, the model it was solved on and the run's record
    (its method, history and timings)."""

    scene: Scene
    model: Model
    run: object

    @property
    def method(self) -> str:
        return self.run.method

    @property
    def history(self):
        return self.run.history

    @property
    def timings(self) -> dict:
        return self.run.timings

    # the merged mesh and the displacements (``u``: the subclass's field, DOFs interleaved)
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
    def dofs(self) -> int:
        return self.model.n_dofs


@dataclass(eq=False)
class Result(RunResult):
    """The solution of a scene on its merged mesh (twin nodes merged), at one load step.

    Attributes
    ----------
    points
        (N, 2) coordinates of the merged mesh.
    triangles
        (M, 3) node indices of the merged mesh's triangles.
    displacement
        (N, 2) nodal displacements.
    stress
        (M, 3) constant stress per triangle, (sxx, syy, sxy) in Pa.
    material
        (M,) index of each triangle's material into ``material_names``.
    material_names
        The scene's material names, in the order of its material table.
    element
        (M,) flat discrete-element index ``row * cols + col``.
    run
        The run's record: method, history, every load step, timings, factorizations.
    """

    run: Run
    step_index: int = -1

    # ------------------------------------------------------------------ the run's records
    @property
    def load_step(self):
        """The record of the load step this result shows."""
        return self.run.steps[self.step_index]

    @property
    def steps(self) -> list:
        return self.run.steps

    def at_step(self, step: int) -> Result:
        """This run at another load step (index into :attr:`steps`), on that step's model
        when the run remeshed (cracks)."""
        model = self.run.steps[step].model or self.model
        return Result(scene=self.scene, model=model, run=self.run, step_index=step)

    @property
    def factorizations(self) -> int:
        return self.run.factorizations

    @property
    def ranks(self) -> int:
        return self.run.ranks

    @property
    def reference_error(self) -> float | None:
        return self.run.reference_error

    @property
    def contact(self):
        """The contact interface's record (pairs and costs), or None for a bonded scene."""
        return self.run.contact

    @cached_property
    def cracks(self) -> list:
        """The cracks at this load step, one :class:`~.tables.CrackRecord` each (origin,
        birth step, seed, tips and their paths); empty for a run without cracks."""
        return tables.crack_records(self)

    def crack_paths(self) -> list:
        """One (K, 2) polyline per crack branch that has grown by this load step, from the
        seed end it grew from to its tip, cracks in order of birth. A branch that has not
        grown has no polyline, nor has a crack that has not grown (its seed is in
        :attr:`cracks`)."""
        return [p for rec in self.cracks for p in rec.paths]

    @property
    def crack_face(self) -> np.ndarray:
        """(N,) bool: the node is one of the copies a crack face split it into. (Cracks and
        relaxed twin nodes do not go together, so every copy of a node is a crack-face one.)"""
        copy_of = self.model.mesh.copy_of
        if copy_of is None:
            return np.zeros(len(self.points), dtype=bool)
        return np.bincount(copy_of, minlength=len(self.points))[copy_of] > 1

    @property
    def iterations(self) -> int:
        """Iterations summed over the load steps: outer cycles (decm), CG iterations
        (decm-fast), 0 (monolithic, decm-direct); with relaxed twin nodes, the contact
        iterations."""
        return self.run.iterations

    @property
    def converged(self) -> bool:
        """Whether the run's final gap is within its tolerance (a run that does not converge
        raises ConvergenceError instead of returning)."""
        return self.run.history.converged

    @property
    def max_gap(self) -> float:
        """Largest gap left at the end, in the method's measure (``history.measure``)."""
        return self.run.history.final_gap

    # ------------------------------------------------------------------ fields
    @property
    def u(self) -> np.ndarray:
        """(2N,) displacements, DOFs interleaved."""
        return self.load_step.u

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
    def umax(self) -> float:
        """Largest nodal displacement magnitude (m)."""
        return float(np.sqrt((self.displacement**2).sum(1)).max())

    @cached_property
    def reactions(self) -> np.ndarray:
        """Support reactions (2N,): ``K u - f`` on the fixed DOFs, zero elsewhere."""
        st = self.load_step
        r = self.model.reactions(st.u, st.loads, tables=st.tables)
        r[~self.model.fixed] = 0.0
        return r

    @cached_property
    def stress(self) -> np.ndarray:
        st = self.load_step
        return self.model.stresses(st.u, st.loads.delta_T, st.tables)

    @cached_property
    def secant(self) -> np.ndarray | None:
        """(M, 2) each triangle's equivalent strain (its compressive principal strain) and
        ``E_s / E`` of its effective law at this load step; None where no material has one."""
        model = self.model
        if not model.nonlinear:
            return None
        st = self.load_step
        ratio = model.secant_state(st.tables)
        strain = model.secant_moduli(st.u, st.loads.delta_T)[:, 0]
        return np.column_stack([strain, ratio])

    @cached_property
    def principal(self) -> np.ndarray:
        """(M, 3): s1 >= s2 and the angle of s1 from the x axis (rad)."""
        return K.principal_stresses(self.stress)

    def nodal_stress(self) -> np.ndarray:
        """Area-weighted nodal averages (N, 3) of the triangle stresses, for smooth plots."""
        area, _ = self.model.mesh.triangle_operators
        return K.nodal_average(len(self.points), self.triangles, self.stress, area)

    # ------------------------------------------------------------------ tables
    def reaction_resultants(self) -> dict:
        """Sum of the reactions of each support and each displacement-driven edge (N), keyed
        by edge or ``pointK``; a DOF held twice counts for the first holder only."""
        return tables.reaction_resultants(self.scene, self.model.mesh, self.reactions)

    def step_table(self) -> list:
        """Per load step: factor, iterations, pairs in each state, the cracks' increments,
        tips, smallest d and elements updated, reaction resultants
        (:func:`~.tables.step_table`)."""
        return tables.step_table(self)

    def load_curve(self, onsets: bool = False) -> tables.LoadCurve:
        """The load-displacement curve at the scene's control over the load steps, with the
        energy the cohesive faces dissipated and, when ``onsets``, the crack onsets between
        the steps (:class:`~.tables.LoadCurve`)."""
        return tables.load_curve(self, onsets=onsets)

    def pair_table(self, step: int = -1) -> dict:
        """Per twin pair at a step (default the last): position, state, normal gap, slip,
        normal force (negative in compression) and tangential force."""
        return tables.pair_table(self, step)

    def contact_quality(self, step: int = -1) -> dict:
        """How well the contact laws hold at a step on the twin pairs: compenetration,
        complementarity, Coulomb (``{}`` for a run without twin pairs)."""
        return tables.contact_quality(self, step)

    def equilibrium(self) -> dict:
        """The equilibrium check of the run's fields (every load step's): the largest
        residual, relative to the force scale of its step, and the bound it was held to."""
        checks = [st.equilibrium for st in self.steps if st.equilibrium is not None]
        if not checks:
            return {"residual": None, "bound": None}
        worst = max(checks, key=lambda e: e.residual)
        return {"residual": worst.residual, "bound": worst.bound,
                "force_scale": worst.scale}

    def summary(self) -> dict:
        """The run in numbers, as written to ``summary.json``."""
        gm = self.model.mesh
        run = self.run
        out = {
            "scene": self.scene.name,
            "method": self.method,
            "converged": self.converged,
            "iterations": self.iterations,
            "max_gap": self.max_gap,
            "tol": run.history.tol,
            "dofs": self.dofs,
            "nodes": int(len(self.points)),
            "triangles": gm.n_triangles,
            "elements": gm.n_elements,
            "distinct_meshes": gm.n_distinct,
            "factorizations": run.factorizations,
            "global_factorizations": run.global_factorizations,
            "factorization_backend": run.backend,
            "ranks": run.ranks,
            "umax": self.umax,
            "material_names": list(self.material_names),
            "reaction_resultants": self.reaction_resultants(),
            "timings": {k: float(v) for k, v in self.timings.items()},
            "history": run.history.as_dict(),
            "equilibrium": self.equilibrium(),
        }
        if self.method != "monolithic":
            out["reference"] = {"method": "monolithic", "relative_error": self.reference_error}
        if self._series:
            out["steps"] = rows = self.step_table()
            if run.cracks is not None:
                out["cracks"] = tables.crack_summary(self, rows)
        if self.contact is not None:
            c = self.contact
            out["contact"] = {**self.contact_quality(), "pair_dofs": c.pair_dofs,
                              "condensing_solves": c.condensing_solves,
                              "reduced_factorizations": c.reduced_factorizations,
                              "bordered_iterations": c.bordered_iterations}
        if self.scene.mesh.dual == "voronoi":
            out["obtuse_triangles"] = gm.obtuse
        out["scene_definition"] = scene_to_dict(self.scene)
        return out

    @property
    def _series(self) -> bool:
        """Whether the run has a story over load steps: several steps, contact or cracks."""
        return len(self.steps) > 1 or self.contact is not None or self.run.cracks is not None

    # ------------------------------------------------------------------ files
    def write(self, directory: str | Path, figures: bool | None = None,
              vtu: bool | None = None) -> list[Path]:
        """Write ``result.vtu``, ``summary.json`` and the PNG figures into ``directory``;
        with several load steps, contact or cracks, also ``steps.csv``, one vtu per step
        (each on its step's mesh) and ``steps.pvd``, and ``load_displacement.png``; with
        contact, ``pairs.csv``; with cracks, ``cracks.csv`` and ``cracks.png``.

        Every file is first written to a temporary folder; only when all of them exist are
        they moved into place, so a failure leaves ``directory`` as it was.
        """
        out = self.scene.output
        figures = out.figures if figures is None else figures
        vtu = out.vtu if vtu is None else vtu
        series = self._series

        def fill(tmp: Path) -> None:
            (tmp / "summary.json").write_text(json.dumps(strict(self.summary()), indent=2,
                                                         allow_nan=False) + "\n")
            if vtu:
                self.write_vtu(tmp / "result.vtu")
                if series:
                    write_series(self, tmp)
            if series:
                tables.write_step_csv(self.step_table(), tmp / "steps.csv")
            if self.contact is not None:
                tables.write_pair_csv(self.pair_table(), tmp / "pairs.csv")
            if self.run.cracks is not None:
                tables.write_crack_csv(self.cracks, tmp / "cracks.csv")
            if figures:
                from . import plots

                plots.write_figures(self, tmp)

        return write_whole(directory, fill)

    def write_vtu(self, path: str | Path) -> None:
        """This result's load step as a ParaView file (see :func:`~.vtk.write_vtu`)."""
        write_vtu(self, path)


def write_whole(directory: str | Path, fill) -> list[Path]:
    """Write a result's files into ``directory`` whole or not at all: ``fill(tmp)`` writes
    them into a temporary folder beside it, and only when it has returned are they moved
    into place, so a failure leaves ``directory`` as it was."""
    directory = Path(directory)
    parent = directory.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=parent))
    try:
        fill(tmp)
        directory.mkdir(parents=True, exist_ok=True)
        written = []
        for f in sorted(tmp.iterdir()):
            os.replace(f, directory / f.name)
            written.append(directory / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    log.info("wrote %d files to %s", len(written), directory)
    return written


def strict(obj):
    """``obj`` (the summary) as strict JSON values: NumPy scalars and arrays as plain ones,
    and a number that is not finite (a condition estimate of no iteration, a residual of no
    load) as null, so that every JSON reader takes the file."""
    if isinstance(obj, dict):
        return {str(k): strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return strict(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    raise TypeError(f"cannot serialise {type(obj).__name__}")
