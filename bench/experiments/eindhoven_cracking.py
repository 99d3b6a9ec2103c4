"""The Eindhoven walls with bricks that crack anywhere (``bench/scenes/eindhoven_*_cracking
.toml``): the crack machinery's cohesive cracks in the bricks and the softening joints in one
run, against the same walls with Lourenco and Rots' potential mid-brick cracks
(``eindhoven_*.toml``), both under the opening control (the softening pairs' jumps advance,
the load factor found), in one session. J6D also at a brick f_c of 10 and 40 MPa (the 20 MPa of the scenes is not from a
source).

    .venv/bin/python bench/experiments/eindhoven_cracking.py            # J4D, J6D, J7D
    .venv/bin/python bench/experiments/eindhoven_cracking.py J6D

Writes ``bench/results/eindhoven_cracking.md`` (peak, where each run stops, the cracks, the
energy their faces dissipated, seconds), ``eindhoven_cracking_<wall>_<method>.csv`` and
``eindhoven_cracking.png`` (the curves, and the J6D wall where its run ends with its cracks).
No published curve of these tests was found as numbers (``bench/experiments/README.md``).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import decm_fast as d
from compare import attempt, before_stop
from eindhoven import WALLS, walls_wanted
from decm_fast.output.plots import crack_pattern

HERE = Path(__file__).resolve().parent
SCENES = HERE.parent / "scenes"
RESULTS = HERE.parent / "results"
LOG = logging.getLogger("bench.eindhoven_cracking")


@dataclass(frozen=True)
class Outcome:
    """One run: its label, curve (m, N), seconds, cracks grown, the energy their faces
    dissipated (J) and why it stopped (empty: it reached 4 mm)."""

    label: str
    displacement: np.ndarray
    force: np.ndarray
    seconds: float
    cracks: int
    dissipated: float
    stopped: str


def run(scene, label: str, method: str, keep: dict) -> Outcome:
    """``scene`` by ``method``; where it stops, the steps before it again on their own (under
    the opening control: as many steps, the same path)."""
    scene = dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, method=method))
    t = time.perf_counter()
    res, stopped, upto, scene = attempt(scene, method)
    if res is None and upto > 0 and scene.steps.control is not None:
        # the steps before the stop again, the same increments: the same path
        res = d.solve(dataclasses.replace(scene, steps=dataclasses.replace(scene.steps,
                                                                           count=upto)))
    elif res is None and upto > 0:
        res = before_stop(scene, upto, label)
    seconds = time.perf_counter() - t
    if res is None:
        return Outcome(label, np.zeros(0), np.zeros(0), seconds, 0, 0.0, stopped)
    keep[label] = res
    c = res.load_curve()
    cr = res.run.cracks
    dissipated = cr.cohesive[-1].dissipated if cr is not None and cr.cohesive else 0.0
    n = len(cr.cracks) if cr is not None else 0
    return Outcome(label, np.abs(np.asarray(c.displacement)), np.abs(np.asarray(c.load)),
                   seconds, n, dissipated, stopped)


def with_fc(scene, f_c: float):
    m = scene.materials["brick"]
    return dataclasses.replace(scene, materials={**scene.materials,
                                                 "brick": dataclasses.replace(m, f_c=f_c)})


def row(o: Outcome) -> str:
    if not len(o.force):
        return f"| {o.label} | 0 | - | - | - | - | {o.seconds:.1f} | {o.stopped} |"
    i = int(np.argmax(o.force))
    return (f"| {o.label} | {len(o.force)} | {o.force[i] / 1e3:.2f} at "
            f"{o.displacement[i] * 1e3:.3f} | {o.force[-1] / 1e3:.2f} at "
            f"{o.displacement[-1] * 1e3:.3f} | {o.cracks} | {o.dissipated:.4g} | "
            f"{o.seconds:.1f} | {o.stopped.split(':')[0] if o.stopped else '-'} |")


def figure(outcomes: list[Outcome], keep: dict, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.6))
    colors = dict(zip(WALLS, ("tab:blue", "tab:orange", "tab:green")))
    for o in outcomes:
        wall = o.label.split()[0]
        if not len(o.force) or "f_c" in o.label or "monolithic" in o.label:
            continue
        style = "-" if "cracking" in o.label else ":"
        ax.plot(o.displacement * 1e3, o.force / 1e3, style, color=colors[wall], lw=1.4,
                label=o.label.replace(", decm-fast", ""))
    ax.set_xlabel("horizontal displacement of the top (mm)")
    ax.set_ylabel("horizontal force H (kN)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Eindhoven walls: bricks cracking anywhere (solid) or at mid-brick "
                 "(dotted)", fontsize=9)
    key = "J6D cracking, decm-fast"
    if key in keep and keep[key].run.cracks is not None:
        path = out.with_name("eindhoven_cracking_J6D.png")
        crack_pattern(keep[key], path)
        bx.imshow(plt.imread(path))
        bx.set_title("J6D cracking where its run ends (decm-fast)", fontsize=9)
    bx.axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=130)


def main(argv=None) -> None:
    outcomes, keep = [], {}
    for wall in walls_wanted(argv, __doc__):
        cracking = d.load_scene(SCENES / f"eindhoven_{wall}_cracking.toml")
        potential = d.load_scene(SCENES / f"eindhoven_{wall}.toml")
        runs = [(cracking, f"{wall} cracking, decm-fast", "decm-fast"),
                (cracking, f"{wall} cracking, monolithic", "monolithic"),
                (potential, f"{wall} mid-brick cracks, decm-fast", "decm-fast")]
        if wall == "J6D":
            runs += [(with_fc(cracking, f_c), f"J6D cracking, brick f_c = {f_c / 1e6:g} MPa, "
                      "decm-fast", "decm-fast") for f_c in (1e7, 4e7)]
        for scene, label, method in runs:
            o = run(scene, label, method, keep)
            outcomes.append(o)
            LOG.warning("%s: %.1f s, %s", label, o.seconds, o.stopped or "to the end")
            name = label.replace(",", "").replace(" ", "_").replace("=", "")
            with (RESULTS / f"eindhoven_cracking_{name}.csv").open("w") as f:
                f.write(f"# {label}: H at the top, the opening control\nu_m,F_N\n")
                for u, F in zip(o.displacement, o.force):
                    f.write(f"{u:.9e},{F:.9e}\n")
    lines = ["# The Eindhoven walls with bricks cracking anywhere "
             "(`bench/experiments/eindhoven_cracking.py`)\n",
             "`bench/scenes/eindhoven_*_cracking.toml`: the bricks crack by the crack "
             "machinery (cohesive faces, f_t = 2 MPa, G_F = 80 N/m, cracks nucleated by "
             "Leon's criterion, brick f_c = 20 MPa not from a source) in the same run as the "
             "softening joints, one pair problem; beside them the walls of "
             "`eindhoven_*.toml` with the potential mid-brick cracks instead. Both under "
             "the opening control of the scenes (the softening pairs' jumps advance 2 um a "
             "step at first, up to 0.1 mm; the load factor found) to 4 mm at the top; under "
             "the top's displacement control (160 steps of 0.025 mm, the bench before) the "
             "cracking walls stopped near 1.5 mm, where the curve snaps back. One session on "
             "this machine; a run that stops includes the rerun of the steps before it. **No "
             "published curve of these tests was found as numbers.**\n",
             "| run | steps | peak H (kN) at (mm) | H at the end (kN) at (mm) | cracks | "
             "dissipated by the crack faces (J) | seconds | stopped |",
             "|---|---|---|---|---|---|---|---|"]
    lines += [row(o) for o in outcomes]
    (RESULTS / "eindhoven_cracking.md").write_text("\n".join(lines) + "\n")
    figure(outcomes, keep, RESULTS / "eindhoven_cracking.png")
    print((RESULTS / "eindhoven_cracking.md").read_text())


if __name__ == "__main__":
    main()
