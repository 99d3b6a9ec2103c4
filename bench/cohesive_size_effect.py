"""Size effect of notched plates with cohesive crack faces (issue 28, section 6; Bazant
1984). Writes bench/results/cohesive_size_effect.md.

Geometrically similar plates of width D (height 2D, 1 m thick), an edge notch 0.2 D deep
at mid-height (free faces), the bottom edge held vertically, the top edge pulled up;
concrete E = 30 GPa, nu = 0.2, f_t = 3 MPa, G_F = 100 N/m (l_ch = E G_F / f_t^2 =
0.333 m), linear softening; the mesh and the tip radius scale with D (h = r = D / 10), so
every plate has the same mesh. The nominal strength is sigma_N = P_max / (D t). A plate
whose curve snaps back under the edge's displacement stops at the step past its peak
(the run names it); it is run again to the step before, which holds the peak the steps
saw. (A run stops there either because the converged state's tangent is no longer
positive definite or because Newton finds no equilibrium near the last one; both are
named.)

Bazant's law sigma_N = B f_t / sqrt(1 + D / D_0) is fitted to the sizes (B, D_0 by least
squares on 1 / sigma_N^2, which is linear in D); the fit is reported with the strength
(small D) and LEFM (large D, slope -1/2) asymptotes it joins.

With ``--beam`` the specimens are notched beams in three-point bending instead,
geometrically similar to Petersson's (``bench/scenes/petersson_beam.toml``, scaled: depth D,
span 10 D, a notch D / 2 deep at mid-span, 50 mm thick; its concrete, E = 30 GPa,
f_t = 3.33 MPa, G_F = 124 N/m, l_ch = 0.335 m, bilinear softening; h = r = D / 20, so every
beam has the same mesh; the mid-span deflection to 5 D / 1000 in 50 steps; the crack's
direction found by the tip rule), D = 0.1, 0.2, 0.4 and 0.8 m, and the nominal strength is
sigma_N = 3 P S / (2 t D^2); writes bench/results/cohesive_size_effect_beam.md.

Run: .venv/bin/python bench/cohesive_size_effect.py [--beam]
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

import decm_fast as d
from decm_fast.errors import ConvergenceError

E, F_T, G_F = 3e10, 3e6, 100.0
SIZES = (0.05, 0.1, 0.2, 0.4)
COUNT = 40
BEAM = Path(__file__).resolve().parent / "scenes" / "petersson_beam.toml"
BEAM_SIZES = (0.1, 0.2, 0.4, 0.8)


def plate(D: float, factors=None, scale: float = 1.0) -> d.Scene:
    umax = scale * (2 * D * F_T / E * 1.5 + 6.7e-5)  # past the peak, to about w_c
    return d.Scene(
        grid=d.Grid(rows=3, cols=2, size=(D / 2, 2 * D / 3)), mesh=d.MeshOptions(size=D / 10),
        materials={"matrix": d.Material(E=E, nu=0.2, f_t=F_T, f_c=10 * F_T, G_F=G_F)},
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",)),
                  d.Support(point=(0.0, 2 * D), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": umax}),),
        cracks=(d.Crack(start=(0.0, D), end=(0.2 * D, D)),),
        fracture=d.Fracture(tip_radius=D / 10, nucleation=False, faces="cohesive",
                            max_increments=400),
        steps=d.Steps(count=COUNT) if factors is None else d.Steps(factors=factors),
        solver=d.SolverOptions(method="monolithic", check=False))


def peak(D: float) -> tuple[float, str]:
    """The largest force on the top edge over the steps (N), and how the run ended."""
    try:
        res, ended = d.solve(plate(D)), "to the end"
    except ConvergenceError as err:
        m = re.match(r"step (\d+)", str(err))
        if m is None or not ("snap back" in str(err) or "snap-back" in str(err)):
            raise
        k = int(m.group(1))
        f = tuple((i + 1) / COUNT for i in range(k - 1))
        res = d.solve(plate(D, tuple(x / f[-1] for x in f), scale=f[-1]))
        how = "limit point" if "snap back" in str(err) else "no convergence"
        ended = f"stopped at step {k} of {COUNT} ({how}, softening)"
    forces = []
    for s in res.steps:
        top = np.flatnonzero(np.isclose(s.model.mesh.points[:, 1], 2 * D))
        forces.append(s.model.reactions(s.u, s.loads)[2 * top + 1].sum())
    return float(max(forces)), ended


def beam(D: float) -> d.Scene:
    """Petersson's beam scaled to the depth ``D`` (its scene is 0.2 m deep)."""
    sc = d.load_scene(BEAM)
    k = D / 0.2
    g = sc.grid
    return dataclasses.replace(
        sc, grid=dataclasses.replace(g, widths=tuple(w * k for w in g.widths),
                                     heights=tuple(h * k for h in g.heights), size=None),
        mesh=dataclasses.replace(sc.mesh, size=D / 20, inclusion_size=None),
        supports=tuple(dataclasses.replace(s, point=tuple(x * k for x in s.point))
                       for s in sc.supports),
        loads=tuple(dataclasses.replace(ld, segment=tuple(tuple(x * k for x in p)
                                                          for p in ld.segment),
                                        value={"y": -5e-3 * D}) for ld in sc.loads),
        cracks=tuple(dataclasses.replace(c, start=tuple(x * k for x in c.start),
                                         end=tuple(x * k for x in c.end)) for c in sc.cracks),
        fracture=dataclasses.replace(sc.fracture, tip_radius=D / 20))


def beam_peak(D: float) -> tuple[float, str]:
    """The largest force at the beam's load point over the steps (N), and how it ended."""
    try:
        res, ended = d.solve(beam(D)), "to the end"
    except ConvergenceError as err:
        return math.nan, f"stopped: {err}"
    return float(np.abs(res.load_curve().load).max()), ended


def main(beams: bool = False) -> str:
    rows = []
    for D in BEAM_SIZES if beams else SIZES:
        t0 = time.perf_counter()
        P, ended = beam_peak(D) if beams else peak(D)
        # sigma_N: 3 P S / (2 t D^2) for the beams (S = 10 D, t = 0.05 m); P / (D t) else
        s_n = 1.5 * P * 10 * D / (0.05 * D**2) if beams else P / D
        rows.append((D, P, s_n / (3.33e6 if beams else F_T), ended, time.perf_counter() - t0))
    D = np.array([r[0] for r in rows])
    s = np.array([r[2] for r in rows])  # sigma_N / f_t
    # 1 / s^2 = (1 + D / D0) / B^2: a line in D
    ok = np.isfinite(s)  # a beam that stopped before its peak is reported, not fitted
    D, s = D[ok], s[ok]
    slope, icept = np.polyfit(D, 1.0 / s**2, 1)
    B, D0 = 1.0 / np.sqrt(icept), icept / slope
    what = "notched beams in three-point bending" if beams else "notched plates"
    lines = [f"# Size effect of {what} with cohesive faces", "",
             "Produced by `bench/cohesive_size_effect.py" + (" --beam" if beams else "")
             + "` (the specimens in its docstring), "
             "one run each on this machine (2 cores shared).", "",
             "| D (m) | D / l_ch | P_max (kN) | sigma_N / f_t | Bazant fit | run | seconds |",
             "|---|---|---|---|---|---|---|"]
    l_ch = 3e10 * 124.0 / 3.33e6**2 if beams else E * G_F / F_T**2
    for (Dk, P, sk, ended, sec) in rows:
        fit = B / np.sqrt(1 + Dk / D0)
        lines.append(f"| {Dk:g} | {Dk / l_ch:.3f} | {P / 1e3:.2f} | {sk:.4f} | {fit:.4f} | "
                     f"{ended} | {sec:.0f} |")
    falls = bool((np.diff(s) < 0).all())
    lines += ["", f"Bazant's law fitted: B = {B:.4f}, D_0 = {D0:.4g} m "
              f"(D_0 / l_ch = {D0 / l_ch:.3f}). sigma_N falls with size at every step of "
              f"size: {falls}. Log-log slope between the two largest: "
              f"{np.log(s[-1] / s[-2]) / np.log(D[-1] / D[-2]):.3f} (strength criterion: 0; "
              "LEFM: -0.5)."]
    text = "\n".join(lines) + "\n"
    name = "cohesive_size_effect_beam.md" if beams else "cohesive_size_effect.md"
    (Path(__file__).resolve().parent / "results" / name).write_text(text, encoding="utf-8")
    return text


if __name__ == "__main__":
    print(main("--beam" in sys.argv))  # noqa: T201 - a bench script reports on stdout
