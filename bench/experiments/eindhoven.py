"""The TU Eindhoven shear walls J4D, J6D and J7D (``bench/scenes/eindhoven_*.toml``): each
run to 4 mm under the opening control by decm-fast and by the monolithic method in one
session, and once under the top's displacement control (160 steps of 0.025 mm), to show
where that stops.

    .venv/bin/python bench/experiments/eindhoven.py            # all three walls
    .venv/bin/python bench/experiments/eindhoven.py J4D
    .venv/bin/python bench/experiments/eindhoven.py --fast-only  # decm-fast, opening only

Writes ``bench/results/eindhoven_walls.md`` (peak, the load at 4 mm against mu N, where
the mechanism lies, iterations, seconds), ``eindhoven_<wall>_<method>.csv`` (the load
curves, m and N) and ``eindhoven_walls.png`` (the curves, and the J4D wall at 4 mm).
No published curve of these tests was found as numbers (``bench/experiments/README.md``):
the table compares the runs with each other and with friction alone, not with the tests.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import decm_fast as d
from compare import attempt
from compare import run as controlled_run
from decm_fast.output.plots import deformed

HERE = Path(__file__).resolve().parent
SCENES = HERE.parent / "scenes"
RESULTS = HERE.parent / "results"
LOG = logging.getLogger("bench.eindhoven")
WALLS = ("J4D", "J6D", "J7D")
FRICTION = 0.75  # the joints' tan(phi), as the scenes give it
BRICK, COURSE, BEAM = 0.11, 0.062, 0.1  # half-brick width, course height, beam (m)


@dataclass(frozen=True)
class WallRun:
    """One run of a wall: its curve (m, N), seconds, Newton iterations per step, the pairs
    that softened by kind, and why it stopped (empty when it reached 4 mm)."""

    wall: str
    method: str
    control: str
    displacement: np.ndarray
    force: np.ndarray
    seconds: float
    iterations: tuple[int, ...]
    softened: dict
    stopped: str


def softened_pairs(res) -> dict:
    """The pairs that softened (opened or slipped past the law's surface at some step) as
    bed joints and head joints, and the brick cracks that yielded (no longer tied at the
    last step), from the wall's geometry: a vertical side right of column c in course k is
    a head joint where c + k is odd, a brick's inside where it is even."""
    t = res.pair_table()
    x, y = np.asarray(t["x"]), np.asarray(t["y"])
    moved = np.asarray(t["state"]) != "bonded"
    soft = np.zeros(len(x), dtype=bool)
    for k in range(len(res.steps)):
        state = res.pair_table(k)["state"]
        soft |= np.array([("open" in s) or ("slip" in s) for s in state])
    vertical = np.abs(x / BRICK - np.round(x / BRICK)) < 1e-6
    vertical &= np.abs((y - BEAM) / COURSE - np.round((y - BEAM) / COURSE)) > 1e-6
    c = np.round(x / BRICK).astype(int) - 1
    k = np.floor((y - BEAM) / COURSE).astype(int)
    head = vertical & ((c + k) % 2 == 1)
    inside = vertical & ((c + k) % 2 == 0)
    return {"bed": int((soft & ~vertical).sum()), "head": int((soft & head).sum()),
            "brick": int((moved & inside).sum()), "brick_total": int(inside.sum())}


def opening_run(scene, wall: str, method: str, keep: dict) -> WallRun:
    """The wall under its opening control; where it stops, its curve to there from the
    steps before it run again on their own (the same increments: the same path)."""
    t = time.perf_counter()
    res, stopped, upto, scene = attempt(scene, method)
    if res is None:
        LOG.warning("%s %s stopped: %s", wall, method, stopped)
        if upto < 1:
            return WallRun(wall, method, "opening", np.zeros(0), np.zeros(0),
                           time.perf_counter() - t, (), {}, stopped)
        steps = dataclasses.replace(scene.steps, count=upto)
        res = d.solve(dataclasses.replace(scene, steps=steps))
    seconds = time.perf_counter() - t
    c = res.load_curve()
    keep[(wall, method)] = res
    return WallRun(wall, method, "opening", np.asarray(c.displacement), np.asarray(c.load),
                   seconds, tuple(int(s["iterations"]) for s in res.step_table()),
                   softened_pairs(res), stopped)


def by_displacement(scene, wall: str) -> WallRun:
    """The same wall under the top's displacement control, 160 steps of 0.025 mm."""
    steps = d.Steps(count=160)
    o = controlled_run(dataclasses.replace(scene, steps=steps), "decm-fast")
    return WallRun(wall, "decm-fast", "displacement", o.displacement, o.force, o.seconds,
                   o.iterations, {}, o.stopped)


def row(r: WallRun, N: float) -> str:
    if not len(r.force):
        return f"| {r.wall} | {r.method} | {r.control} | 0 | - | - | - | - | {r.seconds:.1f} " \
               f"| {r.stopped} |"
    i = int(np.argmax(r.force))
    its = np.asarray(r.iterations)
    s = r.softened
    where = (f"{s['bed']} bed, {s['head']} head; {s['brick']} of {s['brick_total']} brick "
             f"cracks yielded" if s else "-")
    return (f"| {r.wall} | {r.method} | {r.control} | {len(r.force)} | "
            f"{r.force[i] / 1e3:.2f} at {r.displacement[i] * 1e3:.2f} | "
            f"{r.force[-1] / 1e3:.2f} at {r.displacement[-1] * 1e3:.2f} "
            f"({r.force[-1] / (FRICTION * N):.3f}) | {where} | {its.sum()} ({its.max()}, "
            f"{int(np.median(its))}) | {r.seconds:.1f} | {r.stopped or '-'} |")


def pre_compression(scene) -> float:
    return -sum(ld.value[1] for ld in scene.loads if ld.kind == "platen")


def figure(runs: list[WallRun], keep: dict, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.6))
    colors = dict(zip(WALLS, ("tab:blue", "tab:orange", "tab:green")))
    for r in runs:
        if r.method != "decm-fast" or not len(r.force):
            continue
        style = "-" if r.control == "opening" else ":"
        label = f"{r.wall}, " + ("opening control" if r.control == "opening" else
                                 "displacement control (stops)")
        ax.plot(r.displacement * 1e3, r.force / 1e3, style, color=colors[r.wall], lw=1.4,
                label=label)
    ax.set_xlabel("horizontal displacement of the top (mm)")
    ax.set_ylabel("horizontal force H (kN)")
    ax.set_xlim(0, 4.2)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Eindhoven walls, decm-fast: no published curve found to compare", fontsize=9)
    wall = next((k for k in (("J4D", "decm-fast"),) if k in keep), None)
    if wall is None:
        fig.savefig(out, dpi=130)
        return
    path = out.with_name("eindhoven_J4D_deformed.png")
    deformed(keep[wall], path)
    img = plt.imread(path)
    bx.imshow(img)
    bx.axis("off")
    bx.set_title("J4D at 4 mm (decm-fast)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=130)


def walls_wanted(argv, doc: str, fast: bool = False):
    """The walls named on the command line (all where none), the logging set up; with
    ``fast``, also whether ``--fast-only`` was given."""
    p = argparse.ArgumentParser(description=doc.split("\n")[0])
    p.add_argument("walls", nargs="*", help="of " + ", ".join(WALLS) + " (default: all)")
    if fast:
        p.add_argument("--fast-only", action="store_true",
                       help="decm-fast under the opening control only: no monolithic and "
                            "no displacement-control runs")
    a = p.parse_args(argv)
    for wall in a.walls:
        if wall not in WALLS:
            p.error(f"no wall {wall!r}; the walls: {', '.join(WALLS)}")
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    walls = a.walls or list(WALLS)
    return (walls, a.fast_only) if fast else walls


def main(argv=None) -> None:
    runs, keep, Ns = [], {}, {}
    walls, fast_only = walls_wanted(argv, __doc__, fast=True)
    for wall in walls:
        scene = d.load_scene(SCENES / f"eindhoven_{wall}.toml")
        Ns[wall] = pre_compression(scene)
        for method in ("decm-fast",) if fast_only else ("decm-fast", "monolithic"):
            r = opening_run(scene, wall, method, keep)
            runs.append(r)
            LOG.warning("%s %s: %.1f s, peak %.2f kN", wall, method, r.seconds,
                        r.force.max() / 1e3)
            with (RESULTS / f"eindhoven_{wall}_{method}.csv").open("w") as f:
                f.write(f"# eindhoven_{wall}, {method}, opening control: H at the top\n"
                        "u_m,F_N\n")
                for u, F in zip(r.displacement, r.force):
                    f.write(f"{u:.9e},{F:.9e}\n")
        if not fast_only:
            runs.append(by_displacement(scene, wall))
    lines = ["# The TU Eindhoven shear walls (`bench/experiments/eindhoven.py`)\n",
             "`bench/scenes/eindhoven_*.toml` as they are: Lourenco & Rots' parameters as "
             "issue 28 gives them (unchecked against their tables), compliant softening "
             "joints, a potential crack in the middle of every brick (`[masonry] "
             "brick_crack`), no compressive cap. One session on this machine. H: the "
             "horizontal force on the top; at 4 mm also against mu N (friction alone, "
             "mu = 0.75). Softened: the joint pairs that opened or slipped past their law's surface at some step, and the brick cracks that yielded. Iterations:"
             " Newton iterations in all (largest per step, median). Seconds: a run that "
             "stops includes the rerun of the steps before it. **No published curve "
             "of these tests was found as numbers**: nothing here is compared with them."
             + (" Run with `--fast-only`: decm-fast under the opening control only." if
                fast_only else "") + "\n",
             "| wall | method | control | steps | peak H (kN) at (mm) | H at the end (kN) "
             "at (mm) (/ mu N) | softened pairs | iterations | seconds | stopped |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    lines += [row(r, Ns[r.wall]) for r in runs]
    (RESULTS / "eindhoven_walls.md").write_text("\n".join(lines) + "\n")
    figure(runs, keep, RESULTS / "eindhoven_walls.png")
    print((RESULTS / "eindhoven_walls.md").read_text())


if __name__ == "__main__":
    main()
