"""The result of an explicit dynamic run: the last field, the frames, the probes, the
energy balance, and the files it writes (``probes.csv``, ``energy.csv``, ``energy.png``,
``probes.png``, a VTU per frame with ``steps.pvd`` holding their times)."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..scene import scene_to_dict
from .result import RunResult, strict, write_whole

log = logging.getLogger(__name__)


@dataclass(eq=False)
class DynamicResult(RunResult):
    """An explicit run of a scene with ``[dynamics]``, on its merged mesh.

    ``run`` (:class:`~decm_fast.analysis.DynamicRun`) holds the stable step, the
    energy history, the probe record and the frames; the fields here are those of the last
    instant."""

    # ------------------------------------------------------------------ the records
    @property
    def stable(self):
        return self.run.stable

    @property
    def dt(self) -> float:
        return self.run.stable.dt

    @property
    def dt_crit(self) -> float:
        return self.run.stable.dt_crit

    @property
    def probes(self):
        return self.run.probes

    @property
    def frames(self) -> list:
        return self.run.frames

    @property
    def time(self) -> float:
        """The last instant (s)."""
        return self.frames[-1].time

    # ------------------------------------------------------------------ fields
    @property
    def u(self) -> np.ndarray:
        return self.frames[-1].u

    @property
    def velocity(self) -> np.ndarray:
        return self.frames[-1].v.reshape(-1, 2)

    def stress_of(self, u: np.ndarray) -> np.ndarray:
        """(M, 3) the constant stress of every triangle under the displacements ``u``."""
        return self.model.stresses(u)

    @cached_property
    def stress(self) -> np.ndarray:
        return self.stress_of(self.u)

    @property
    def momentum(self) -> np.ndarray:
        """(2,) the total momentum at the last instant (N s)."""
        from ..model.inertia import nodal_masses

        m = nodal_masses(self.model)
        v = self.frames[-1].v
        return np.array([m[0::2] @ v[0::2], m[1::2] @ v[1::2]])

    # ------------------------------------------------------------------ tables
    def probe_table(self) -> tuple[list, np.ndarray]:
        """``probes.csv``'s columns and rows: time, then per probe ux, uy, vx, vy, sxx,
        syy, sxy."""
        rec = self.probes
        head = ["time"]
        for p in rec.probes:
            head += [f"{p.name}_{c}" for c in ("ux", "uy", "vx", "vy", "sxx", "syy", "sxy")]
        cols = [rec.time[:, None]]
        for i in range(len(rec.probes)):
            cols += [rec.displacement[:, i], rec.velocity[:, i], rec.stress[:, i]]
        return head, np.column_stack(cols)

    def energy_table(self) -> tuple[list, np.ndarray]:
        """``energy.csv``'s columns and rows, one per step."""
        d = self.history.done()
        head = ["time", "kinetic", "strain", "external", "supports", "damping", "contact",
                "balance"]
        return head, np.column_stack([d[h] for h in head])

    def summary(self) -> dict:
        st = self.stable
        h = self.history
        out = {"method": self.method, "dofs": self.dofs, "duration": self.scene.dynamics.duration,
               "steps": h.steps, "dt": st.dt, "dt_crit": st.dt_crit, "dt_ratio": st.ratio,
               "omega_max": st.omega_max, "distinct_elements": st.types, "forced": st.forced,
               "output_every": self.run.output_every, "frames": len(self.frames),
               "history": h.as_dict(), "timings": self.timings,
               "max_displacement": float(np.abs(self.u).max(initial=0.0)),
               "momentum": self.momentum.tolist()}
        pairs = self.run.pairs
        if pairs is not None:
            out["pairs"] = {"count": len(pairs.pairs), "tied": int(pairs.tied.sum()),
                            "debonded": int(np.isfinite(pairs.debonded_at).sum()),
                            "worst_overlap": pairs.worst_overlap,
                            "max_passes": pairs.max_passes}
        out["scene_definition"] = scene_to_dict(self.scene)
        return out

    # ------------------------------------------------------------------ files
    def write(self, directory: str | Path, figures: bool | None = None,
              vtu: bool | None = None) -> list[Path]:
        """Write ``summary.json``, ``energy.csv``, ``probes.csv`` (with probes), the last
        field as ``result.vtu`` and every frame as ``frame_NNNNNN.vtu`` with ``steps.pvd``
        (the frames' times), and ``energy.png`` and ``probes.png``. Every file is first
        written to a temporary folder and moved into place only when all exist."""
        out = self.scene.output
        figures = out.figures if figures is None else figures
        vtu = out.vtu if vtu is None else vtu

        def fill(tmp: Path) -> None:
            (tmp / "summary.json").write_text(json.dumps(strict(self.summary()), indent=2,
                                                         allow_nan=False) + "\n")
            _write_csv(tmp / "energy.csv", *self.energy_table())
            if len(self.probes.probes):
                _write_csv(tmp / "probes.csv", *self.probe_table())
            if vtu:
                self.write_vtu(tmp / "result.vtu")
                self.write_series(tmp)
            if figures:
                from . import plots

                plots.energy_balance(self, tmp / "energy.png")
                if len(self.probes.probes):
                    plots.probe_histories(self, tmp / "probes.png")

        return write_whole(directory, fill)

    def write_vtu(self, path: str | Path, frame=None) -> None:
        """One frame (default the last) as a ParaView file: point data ``displacement`` and
        ``velocity`` (3 components, z = 0), cell data ``stress``, ``material`` and
        ``element``."""
        import meshio

        frame = self.frames[-1] if frame is None else frame
        z = np.zeros((len(self.points), 1))
        pts = np.column_stack([self.points, z])
        point_data = {"displacement": np.column_stack([frame.u.reshape(-1, 2), z]),
                      "velocity": np.column_stack([frame.v.reshape(-1, 2), z])}
        gm = self.model.mesh
        cell_data = {"stress": [self.stress_of(frame.u)],
                     "material": [gm.tri_material.astype(np.int32)],
                     "element": [gm.tri_element.astype(np.int32)]}
        meshio.Mesh(pts, [("triangle", self.triangles)], point_data=point_data,
                    cell_data=cell_data).write(str(path), file_format="vtu")

    def write_series(self, directory: Path) -> list[Path]:
        """A vtu per frame and the collection ``steps.pvd`` (timestep = the frame's time)."""
        lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">',
                 "  <Collection>"]
        written = []
        for fr in self.frames:
            name = f"frame_{fr.step:07d}.vtu"
            self.write_vtu(directory / name, fr)
            written.append(directory / name)
            lines.append(f'    <DataSet timestep="{fr.time:.17g}" file="{name}"/>')
        lines += ["  </Collection>", "</VTKFile>", ""]
        (directory / "steps.pvd").write_text("\n".join(lines))
        return written + [directory / "steps.pvd"]


def _write_csv(path: Path, head: list, rows: np.ndarray) -> None:
    with open(path, "w") as f:
        f.write(",".join(head) + "\n")
        np.savetxt(f, rows, delimiter=",", fmt="%.10g")
