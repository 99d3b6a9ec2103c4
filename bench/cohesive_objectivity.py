"""Cohesive crack faces: how much a notched specimen's load-displacement curve depends on
the tip radius and on the mesh (issue 28, section 1). Writes
bench/results/cohesive_objectivity.md.

The specimen: a plate 100 x 200 mm (1 m thick), an edge notch 20 mm deep at mid-height
(free faces), the bottom edge held vertically, the top edge pulled up 0.08 mm in 20 steps;
concrete E = 30 GPa, nu = 0.2, f_t = 3 MPa, G_F = 100 N/m, linear softening. The crack grows
from the notch by the tip rule with cohesive faces (the stress at r reaching f_t) and its
faces soften. A curve is compared with the reference (h = 5 mm, r = 5 mm) step by step:
the largest difference in force over the reference's peak force, and the peaks.

With ``--beam`` the specimen is Petersson's notched beam instead
(``bench/scenes/petersson_beam.toml``: three-point bending, the crack's direction found by
the tip rule), its mid-span load-deflection curve against the tip radius (5, 10, 20 mm at
h = 5 mm) and the mesh (10, 7.1, 5 and 3.5 mm at r = 10 mm, each against the finest);
writes bench/results/cohesive_objectivity_beam.md.

Run: .venv/bin/python bench/cohesive_objectivity.py [--quick | --beam]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import dataclasses

import numpy as np

import decm_fast as d

BEAM = Path(__file__).resolve().parent / "scenes" / "petersson_beam.toml"

W, H = 0.1, 0.2


def sent(h: float, r: float, count: int = 20, umax: float = 8e-5) -> d.Scene:
    return d.Scene(
        grid=d.Grid(rows=3, cols=2, size=(W / 2, H / 3)), mesh=d.MeshOptions(size=h),
        materials={"matrix": d.Material(E=3e10, nu=0.2, f_t=3e6, f_c=3e7, G_F=100.0)},
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",)),
                  d.Support(point=(0.0, H), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": umax}),),
        cracks=(d.Crack(start=(0.0, H / 2), end=(0.02, H / 2)),),
        fracture=d.Fracture(tip_radius=r, nucleation=False, faces="cohesive",
                            max_increments=400),
        steps=d.Steps(count=count), solver=d.SolverOptions(method="monolithic", check=False))


def curve(h: float, r: float) -> tuple[np.ndarray, np.ndarray, float, int]:
    """The top edge's displacement and force per step, the run's seconds, increments."""
    t0 = time.perf_counter()
    res = d.solve(sent(h, r))
    seconds = time.perf_counter() - t0
    u, f = [], []
    for s in res.steps:
        top = np.flatnonzero(np.isclose(s.model.mesh.points[:, 1], H))
        u.append(s.prescribed[2 * top[0] + 1])
        f.append(s.model.reactions(s.u, s.loads)[2 * top + 1].sum())
    return np.array(u), np.array(f), seconds, len(res.run.cracks.history.increments)


def beam_curve(h: float, r: float) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Petersson's beam with mesh size ``h`` and tip radius ``r``: the load point's
    deflection and force per step (their sizes), the run's seconds, increments."""
    scene = d.load_scene(BEAM)
    scene = dataclasses.replace(scene, mesh=dataclasses.replace(scene.mesh, size=h,
                                                                inclusion_size=None),
                                fracture=dataclasses.replace(scene.fracture, tip_radius=r))
    t0 = time.perf_counter()
    res = d.solve(scene)
    seconds = time.perf_counter() - t0
    c = res.load_curve()
    return (np.abs(c.displacement), np.abs(c.load), seconds,
            len(res.run.cracks.history.increments))


def main(quick: bool = False, beam: bool = False) -> str:
    ref = (0.005, 0.005)
    radii = [(0.005, 0.0025), (0.005, 0.01)] if quick else [(0.005, 0.0025), (0.005, 0.02)]
    meshes = [(0.01, 0.01), (0.0071, 0.01), (0.005, 0.01)]
    run, what, name = curve, "a notched plate", "cohesive_objectivity"
    if beam:
        radii = [(0.005, 0.01), (0.005, 0.02)]
        meshes = [(0.01, 0.01), (0.0071, 0.01), (0.005, 0.01), (0.0035, 0.01)]
        run, what, name = beam_curve, "Petersson's notched beam", "cohesive_objectivity_beam"
    runs = {}
    for key in [ref, *radii, *meshes]:
        if key not in runs:
            runs[key] = run(*key)
    lines = [f"# Cohesive faces: tip-radius and mesh objectivity of {what}", "",
             "Produced by `bench/cohesive_objectivity.py"
             + (" --beam" if beam else "") + "` on this machine (2 cores shared); "
             "the specimen is in its docstring.", "",
             "| h (mm) | r (mm) | peak (kN) | at (mm) | vs | largest difference / peak | "
             "seconds | increments |", "|---|---|---|---|---|---|---|---|"]

    def row(key, base):
        u, f, sec, inc = runs[key]
        ub, fb, _, _ = runs[base]
        k = int(np.argmax(f))
        diff = float(np.abs(f - fb).max() / fb.max())
        lines.append(f"| {key[0] * 1e3:g} | {key[1] * 1e3:g} | {f[k] / 1e3:.3f} | "
                     f"{u[k] * 1e3:.4f} | h {base[0] * 1e3:g}, r {base[1] * 1e3:g} | "
                     f"{diff:.2%} | {sec:.0f} | {inc} |")

    for key in [ref, *radii]:
        row(key, ref)
    for key in meshes:
        row(key, meshes[-1])
    lines += ["", "Curves (" + ("mid-span deflection" if beam else "top displacement")
              + " mm: force kN per step):", ""]
    for key, (u, f, _, _) in runs.items():
        lines.append(f"- h {key[0] * 1e3:g} mm, r {key[1] * 1e3:g} mm: " + ", ".join(
            f"{a * 1e3:.3f}: {b / 1e3:.{3 if beam else 1}f}" for a, b in zip(u, f)))
    text = "\n".join(lines) + "\n"
    out = Path(__file__).resolve().parent / "results" / f"{name}.md"
    out.write_text(text, encoding="utf-8")
    return text


if __name__ == "__main__":
    print(main("--quick" in sys.argv, "--beam" in sys.argv))  # noqa: T201 - a bench script reports on stdout
