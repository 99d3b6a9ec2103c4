"""Mesh objectivity of a crack path and of the peak load (shared/notes/cracks.md, section 3).

    .venv/bin/python bench/crack_objectivity.py

At a fixed tip radius r (a material length), refining the mesh 2x and 4x should change the
path by under 2% of the depth and the peak load by under 3%. A second series ties r to the
mesh (r = 3 h): the toughness the strength check implies, K = f_t sqrt(2 pi r) / g, then
follows h, and so do the peak and the path. That series is reported, not judged.

The specimen: an edge-notched panel, depth W = 0.1 m (along x, the ligament the crack
crosses) and length 0.2 m (3 x 2 elements), its bottom edge clamped and its top edge
driven by the displacement (u, u): tension and shear, mixed mode. The notch runs 20 mm from
the left side at mid-height, inclined at 30 deg, so the crack kinks at once and then bends
on its way across (from the notch tip at y = 110 mm it ends at 93 mm on the right side).
Displacement control: the crack grows, in one load step, until it reaches the right side.

The load P is the driven edge's reaction along the imposed displacement, (R_x + R_y) /
sqrt(2), the largest over the load steps and the onsets (the onset, interpolated between
two steps, is the peak here). The path deviation is the largest distance of a vertex of
either path to the other polyline (the finest run of the same series), in % of W. Times are
one run each on this machine, after a warm-up run that compiles the kernels.
"""

import math
import os
import platform
import time
from pathlib import Path

import numpy as np

import decm_fast as d

OUT = Path(__file__).parent / "results" / "crack_objectivity.md"
CONCRETE = d.Material(E=3e10, nu=0.2, f_t=3e6, f_c=30e6)
W, L = 0.1, 0.2  # depth (x) and length (y), m
NOTCH = ((0.0, 0.1), (0.02 * math.cos(math.pi / 6), 0.1 + 0.02 * math.sin(math.pi / 6)))
PULL = 3e-5  # m, each component of the top edge's displacement at the last step
STEPS = 10
H0 = 0.01  # the coarsest mesh size, m
LEVELS = (1, 2, 4)  # h = H0 / level
R_FIXED = 0.0075  # m: r = 3 h at the finest level, so both series share their finest run
TIED = 3.0  # r = TIED h in the second series
ANGLES = (26.0, 28.0, 30.0, 32.0)  # min_angle of the other meshes of one size (30: default)
PATH_TARGET, PEAK_TARGET = 2.0, 3.0  # %, at fixed r


def panel(h: float, r: float, rule: str, min_angle: float = 30.0) -> d.Scene:
    """The panel; ``rule`` is a direction rule, ``"pole-nodal"`` / ``"pole-split"`` the pole
    rule with ``vertex_stress = "nodal"`` / ``"split"``; the others read ``"triangle"``."""
    direction, _, vertex = rule.partition("-")
    return d.Scene(
        grid=d.Grid(rows=3, cols=2, size=(W / 2, L / 3)),
        mesh=d.MeshOptions(size=h, min_angle=min_angle),
        materials={"concrete": CONCRETE}, elements=d.Elements(material="concrete"),
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value=(PULL, PULL)),),
        steps=d.Steps(count=STEPS),
        fracture=d.Fracture(direction=direction, tip_radius=r, nucleation=False,
                            max_increments=200, vertex_stress=vertex or "triangle"),
        cracks=(d.Crack(start=NOTCH[0], end=NOTCH[1]),),
        solver=d.SolverOptions(method="decm-fast", check=False))


def conjugate(r: np.ndarray, nodes: np.ndarray) -> float:
    """The reaction of ``nodes`` along the imposed displacement (1, 1) / sqrt(2)."""
    return float((r[2 * nodes].sum() + r[2 * nodes + 1].sum()) / math.sqrt(2.0))


def peak_load(res) -> float:
    cr = res.run.cracks
    loads = [conjugate(o.model.reactions(o.u, o.model.loads(o.factor)),
                       o.model.mesh.edge_nodes["top"]) for o in cr.onsets]
    for k in range(len(res.run.steps)):
        rx, ry = res.at_step(k).reaction_resultants()["top"]
        loads.append((rx + ry) / math.sqrt(2.0))
    return max(loads)


def distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, e = line[:-1], np.diff(line, axis=0)
    w = points[:, None, :] - a[None]
    t = np.clip((w * e[None]).sum(axis=2) / (e * e).sum(axis=1)[None], 0.0, 1.0)
    return np.linalg.norm(w - t[..., None] * e[None], axis=2).min(axis=1)


def deviation(path: np.ndarray, ref: np.ndarray) -> float:
    """The largest vertex distance between two paths, either way (m)."""
    return float(max(distance_to_polyline(path, ref).max(),
                     distance_to_polyline(ref, path).max()))


def run(h: float, r: float, rule: str, min_angle: float = 30.0) -> dict:
    t0 = time.perf_counter()
    res = d.solve(panel(h, r, rule, min_angle))
    seconds = time.perf_counter() - t0
    cr = res.run.cracks
    (crack,) = cr.cracks
    (branch,) = crack.branches
    return dict(h=h, r=r, rule=rule, path=branch.path(), stopped=branch.stopped,
                peak=peak_load(res), increments=len(cr.history.increments),
                kink=math.degrees(cr.history.increments[0].kink), seconds=seconds,
                dofs=res.dofs)


def series(name: str, rule: str, radius, cache: dict) -> list:
    rows = []
    for level in LEVELS:
        h = H0 / level
        key = (h, radius(h), rule)
        if key not in cache:
            cache[key] = run(*key)
        rows.append(dict(cache[key], series=name, level=level))
    ref = rows[-1]
    for row in rows:
        row["dpeak"] = 100.0 * (row["peak"] / ref["peak"] - 1.0)
        row["dpath"] = 100.0 * deviation(row["path"], ref["path"]) / W
    return rows


def table(rows: list) -> str:
    lines = ["| series | rule | h (mm) | r (mm) | DOFs | peak P (kN) | P vs finest (%) | "
             "path deviation (% of W) | first kink (deg) | end y (mm) | increments | time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for x in rows:
        end = f"{1e3 * x['path'][-1, 1]:.1f}" + ("" if x["stopped"] == "boundary" else
                                                 f" ({x['stopped'] or 'growing'})")
        lines.append(f"| {x['series']} | {x['rule']} | {1e3 * x['h']:.2f} | {1e3 * x['r']:.2f} "
                     f"| {x['dofs']:,} | {1e-3 * x['peak']:.2f} | {x['dpeak']:+.2f} | "
                     f"{x['dpath']:.2f} | {x['kink']:.2f} | {end} | {x['increments']} | "
                     f"{x['seconds']:.2f} |")
    return "\n".join(lines)


def scatter(cache: dict, rule: str = "hoop") -> list:
    """The peak and the path at fixed r on other meshes of the same size: Triangle's
    quality bound ``min_angle`` varied, nothing else."""
    rows, worst = [], 0.0
    ref = cache[(H0 / LEVELS[-1], R_FIXED, rule)]
    for level in LEVELS:
        h = H0 / level
        runs = [cache[(h, R_FIXED, rule)] if a == 30.0 else run(h, R_FIXED, rule, a)
                for a in ANGLES]
        peaks = np.array([x["peak"] for x in runs])
        paths = [100.0 * deviation(x["path"], ref["path"]) / W for x in runs]
        worst = max(worst, 100.0 * float(np.abs(peaks / ref["peak"] - 1.0).max()))
        rows.append(f"| {1e3 * h:.2f} | {' / '.join(f'{1e-3 * p:.2f}' for p in peaks)} | "
                    f"{1e-3 * peaks.mean():.2f} | {100 * (peaks.mean() / ref['peak'] - 1):+.2f} "
                    f"| {100 * peaks.std() / peaks.mean():.2f} | "
                    f"{100 * np.ptp(peaks) / peaks.mean():.2f} | {max(paths):.2f} |")
    return ["| h (mm) | peak P (kN), min_angle " + " / ".join(f"{a:g}" for a in ANGLES) +
            " | mean (kN) | mean vs finest (%) | std (%) | range (%) | path deviation, "
            "largest (% of W) |", "|---|---|---|---|---|---|---|", *rows, "",
            f"The largest peak change of any of these meshes from the finest run: {worst:.2f}% "
            f"(target {PEAK_TARGET:g}%)."]


def verdict(rows: list) -> list:
    out = []
    for rule in sorted({x["rule"] for x in rows}):
        fixed = [x for x in rows if x["series"] == "fixed r" and x["rule"] == rule]
        path = max(x["dpath"] for x in fixed)
        peak = max(abs(x["dpeak"]) for x in fixed)
        ok = path < PATH_TARGET and peak < PEAK_TARGET
        out.append(f"- {rule}, fixed r = {1e3 * R_FIXED:.1f} mm: path within {path:.2f}% of W "
                   f"(target {PATH_TARGET:g}%), peak within {peak:.2f}% (target "
                   f"{PEAK_TARGET:g}%): {'holds' if ok else 'does not hold'}.")
        tied = [x for x in rows if x["series"] == f"r = {TIED:g} h" and x["rule"] == rule]
        ratio = tied[0]["peak"] / tied[-1]["peak"]
        root = math.sqrt(tied[0]["r"] / tied[-1]["r"])
        out.append(f"- {rule}, r = {TIED:g} h: the peak moves by {tied[0]['dpeak']:+.1f}% and "
                   f"the path by up to {max(x['dpath'] for x in tied):.1f}% of W from h = "
                   f"{1e3 * tied[-1]['h']:.1f} to {1e3 * tied[0]['h']:.1f} mm (P ratio "
                   f"{ratio:.2f}; K-dominance would give sqrt(r ratio) = {root:.2f}).")
    return out


def main() -> None:
    t0 = time.perf_counter()
    run(H0, TIED * H0, "hoop")  # warm-up: compile and cache the kernels; not timed
    warm = time.perf_counter() - t0
    cache: dict = {}
    rows = []
    for rule in ("hoop", "pole", "pole-nodal", "pole-split"):
        rows += series("fixed r", rule, lambda h: R_FIXED, cache)
        rows += series(f"r = {TIED:g} h", rule, lambda h: TIED * h, cache)
    spread = scatter(cache)
    spread_nodal = scatter(cache, "pole-nodal")
    spread_split = scatter(cache, "pole-split")
    total = time.perf_counter() - t0
    text = "\n".join([
        "# Crack path and peak load under mesh refinement",
        "",
        f"Edge-notched panel W = {W} m x {L} m, notch 20 mm at 30 deg from the left side at "
        f"mid-height, bottom clamped, top driven by (u, u) up to u = {PULL:g} m in {STEPS} "
        f"steps; E = 30 GPa, nu = 0.2, f_t = 3 MPa, f_c = 30 MPa; decm-fast; increment r/2, "
        f"tip mesh r/10 (both follow r, not h). h = mesh.size; deviations from the finest run "
        f"of the same series (h = {1e3 * H0 / LEVELS[-1]:.2f} mm).",
        "",
        table(rows),
        "",
        *verdict(rows),
        "",
        f"The same fixed-r runs (hoop, r = {1e3 * R_FIXED:.1f} mm) on other meshes of each "
        "size: only Triangle's min_angle changes. The spread is the mesh's scatter at one h, "
        "against which the changes under refinement above are to be read (deviations from "
        "the finest run above, min_angle 30).",
        "",
        *spread,
        "",
        "The same with the pole rule and `vertex_stress = \"nodal\"` (the onset, and so the "
        "peak, reads the nodal stresses at the polygon's vertices):",
        "",
        *spread_nodal,
        "",
        "The same with the pole rule and `vertex_stress = \"split\"`, the default (the onset "
        "reads the triangles' stresses, the direction the nodal ones):",
        "",
        *spread_split,
        "",
        f"Whole script {total:.0f} s (warm-up {warm:.1f} s) on {platform.machine()} with "
        f"{os.cpu_count()} cores; the fixed-r and tied series share the run "
        f"h = {1e3 * H0 / LEVELS[-1]:.2f} mm, r = {1e3 * R_FIXED:.1f} mm.",
        "",
    ])
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
