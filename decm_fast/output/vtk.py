"""ParaView files: one ``.vtu`` per result, and a ``.pvd`` series over the load steps."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_vtu(result, path: str | Path) -> None:
    """Point data ``displacement`` (3 components, z = 0, for Warp By Vector), cell data
    ``stress``, ``principal``, ``material`` and ``element``. With relaxed twin nodes, also
    point data ``pair_state`` (-1 off the pairs; 0 bonded, 1 stick, 2 slip, 3 open),
    ``pair_gap`` and ``pair_normal_force`` of the result's load step. In a cracking run,
    also point data ``crack_face``: 1 on the copies a crack face split a node into, 0
    elsewhere (the mesh is the load step's own). With effective laws, also cell data
    ``equivalent_strain`` and ``secant_modulus`` (``E_s / E``) of the load step."""
    import meshio

    pts = np.column_stack([result.points, np.zeros(len(result.points))])
    disp = np.column_stack([result.displacement, np.zeros(len(result.points))])
    point_data = {"displacement": disp}
    if result.contact is not None:
        rec = result.load_step.contact
        pairs = result.contact.pairs
        for name, values, fill in (("pair_state", rec.state, -1), ("pair_gap", rec.gap, 0.0),
                                   ("pair_normal_force", rec.normal_force, 0.0)):
            v = np.full(len(result.points), fill, dtype=float)
            v[pairs.a] = values
            v[pairs.b] = values
            point_data[name] = v
    if result.run.cracks is not None:
        point_data["crack_face"] = result.crack_face.astype(np.int32)
    cell_data = {"stress": [result.stress], "principal": [result.principal],
                 "material": [result.material.astype(np.int32)],
                 "element": [result.element.astype(np.int32)]}
    if result.secant is not None:
        cell_data["equivalent_strain"] = [result.secant[:, 0]]
        cell_data["secant_modulus"] = [result.secant[:, 1]]
    mesh = meshio.Mesh(pts, [("triangle", result.triangles)], point_data=point_data,
                       cell_data=cell_data)
    mesh.write(str(path), file_format="vtu")


def write_series(result, directory: Path) -> list[Path]:
    """One vtu per load step, each on that step's mesh (a cracking run remeshes), and a
    ParaView collection ``steps.pvd`` (time = load factor)."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1">', "  <Collection>"]
    written = []
    for k, st in enumerate(result.steps):
        name = f"step_{st.step:04d}.vtu"
        write_vtu(result.at_step(k), directory / name)
        written.append(directory / name)
        lines.append(f'    <DataSet timestep="{st.factor:.17g}" file="{name}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    (directory / "steps.pvd").write_text("\n".join(lines))
    return written + [directory / "steps.pvd"]
