"""A whole cracking run whose crack runs through many discrete elements, by method
(pytest-benchmark; not part of ``tests/``).

The workload: the 12 x 12 periodic grid of :func:`decm_fast.scene.workloads.cracked_periodic`
with a short edge crack (0.7 of an element from the left side, at 0.7 of a row's height)
and a tip radius of 10 mm, each growth 10 mm: in its one load step the crack runs through
six elements of its row (its tip zone through the row below too, so three or four elements
are meshed again at each increment) until it arrests, some 25 increments later. The run
ends by itself (no ``max_increments`` stop). Both methods run the same scene; the ratios
are measured in one run:

- the methods run in turns, ``DECM_CRACK_ROUNDS`` rounds (default 3), each keeping its
  fastest whole run;
- the whole run, set-up included (the first mesh and factorizations, the first solve, the
  onset found between the step's two states), and per increment the means of its phases
  (meshing and the new model, the solver's update, the solve, the criterion).

``bench/results/crack_run_12.md`` gets the table.
"""

from __future__ import annotations

import os
import time
from dataclasses import replace

import numpy as np
from conftest import RESULTS, max_size

import decm_fast as d
from decm_fast.scene import Crack
from decm_fast.scene.workloads import L, cracked_periodic

METHODS = ("monolithic", "decm-fast")
ROUNDS = int(os.environ.get("DECM_CRACK_ROUNDS", "3"))
N = 12
RADIUS = 0.01  # m: the tip radius, and each growth


def long_crack(n: int = N, method: str = "decm-fast"):
    """The scene: a crack that runs through many elements in one load step."""
    base = cracked_periodic(n, 200)
    y0 = base.cracks[0].start[1]
    return replace(base, cracks=(Crack(start=(0.0, y0), end=(0.7 * L, y0)),),
                   fracture=replace(base.fracture, tip_radius=RADIUS, increment=RADIUS),
                   name=f"long_crack_{n}x{n}").with_solver(method=method, check=False,
                                                            tol=1e-8)


def run(method: str, n: int = N) -> dict:
    """The whole run: its increments' records, its seconds and where the tips ended."""
    scene = long_crack(n, method)
    t0 = time.perf_counter()
    result = d.solve(scene)
    seconds = time.perf_counter() - t0
    cracks = getattr(result, "run", result).cracks
    return {"increments": cracks.history.increments, "seconds": seconds,
            "tips": [b.tip.copy() for c in cracks.cracks for b in c.branches]}


def phase(incs, name) -> float:
    return float(np.mean([getattr(i, name) for i in incs]))


def test_long_crack_run(benchmark):
    if N > max_size():
        import pytest

        pytest.skip(f"DECM_BENCH_MAX = {max_size()}")
    for m in METHODS:  # compile and warm everything once (the crack grows there too)
        run(m, 4)
    tries: dict = {m: [] for m in METHODS}
    for k in range(ROUNDS):
        tries["monolithic"].append(run("monolithic"))
        tries["decm-fast"].append(run("decm-fast") if k else benchmark.pedantic(
            run, args=("decm-fast",), rounds=1, iterations=1))
    runs = {m: min(t, key=lambda r: r["seconds"]) for m, t in tries.items()}
    rows, out = [], {}
    for m, r in runs.items():
        incs = r["increments"][1:]  # the first carries the compilation of the update path
        tip = max(float(t[0]) for t in r["tips"])
        every = ", ".join(f"{t['seconds']:.2f}" for t in tries[m])
        out[m] = {"run": r["seconds"], "increment": phase(incs, "seconds"),
                  "count": len(r["increments"]), "tip": tip,
                  "crossed": int(tip // L) + 1,
                  "meshed": max(len(i.elements) for i in r["increments"])}
        rows.append(f"| {m} | {out[m]['count']} | {tip:.3f} m ({out[m]['crossed']}) | "
                    f"{out[m]['meshed']} | {phase(incs, 'mesh_seconds'):.3f} | "
                    f"{phase(incs, 'update_seconds'):.3f} | {phase(incs, 'solve_seconds'):.3f}"
                    f" | {phase(incs, 'check_seconds'):.3f} | {out[m]['increment']:.3f} | "
                    f"{r['seconds']:.2f} | {every} |")
    ref, fast = out["monolithic"], out["decm-fast"]
    ratios = {"increment": fast["increment"] / ref["increment"],
              "whole_run": fast["run"] / ref["run"]}
    benchmark.extra_info.update({k: round(v, 4) for k, v in ratios.items()})
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"crack_run_{N}.md").write_text(
        f"A whole cracking run on the {N} x {N} periodic grid: an edge crack 0.7 of an element "
        f"long, tip radius and growth {1e3 * RADIUS:g} mm, run in one load step until it "
        f"arrests; each method run {ROUNDS} times in turns in one session, its fastest run "
        "shown (the phases in seconds per increment, means over increments 2 on):\n\n"
        "| method | increments | tip reached (elements crossed) | elements meshed per "
        "increment (max) | mesh + model | update | solve | criterion | increment | whole run "
        "| whole runs, every round |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n\n"
        f"decm-fast / monolithic: whole increment {ratios['increment']:.3f}, whole run "
        f"{ratios['whole_run']:.3f}.\n")
    # the crack runs through many elements for both
    assert min(fast["crossed"], ref["crossed"]) >= 5
