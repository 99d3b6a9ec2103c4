"""What a crack increment costs, by method (pytest-benchmark; not part of ``tests/``).

The workload: the periodic grid with a matrix that cracks and an edge crack across half of
it (:func:`decm_fast.scene.workloads.cracked_periodic`), grown for a fixed number of
increments in one load step (the run then stops at ``max_increments``, which is what ends
it here). Both methods grow the same crack; the ratios are measured in one run:

- the methods run in turns, three rounds (``DECM_CRACK_ROUNDS``), each keeping its best
  round by the solver's part;
- per increment, the solver's part (``Solver.remesh``: the refactorization of the elements
  meshed again, or of the monolithic matrix; and the solve after it), and the whole
  increment (meshing and the new model, update, solve, and the criterion on the new field);
- the whole cracking run, set-up included.

``bench/results/crack_increments_{n}.md`` gets the table.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from conftest import RESULTS, max_size

import decm_fast as d
from decm_fast.scene.workloads import cracked_periodic

METHODS = ("monolithic", "decm-fast")
ROUNDS = int(os.environ.get("DECM_CRACK_ROUNDS", "3"))


def grow(n: int, method: str, increments: int) -> dict:
    """Run the cracking workload to ``increments`` increments: the increments' records and
    the run's seconds."""
    scene = cracked_periodic(n, increments).with_solver(method=method, check=False, tol=1e-8)
    t0 = time.perf_counter()
    with pytest.raises(d.ConvergenceError) as info:
        d.solve(scene)
    seconds = time.perf_counter() - t0
    assert info.value.reason == "max_increments"
    return {"increments": info.value.history.increments, "seconds": seconds}


# where a decm-fast increment spends its time: (file, function) -> what it is
PARTS = (
    (("mesh/grid.py", "build_mesh"), "mesh + model: the elements meshed again, numbered"),
    (("mesh/element.py", "mesh_element"), "- of which Triangle and the sizing"),
    (("mesh/cracks.py", "split_crack_nodes"), "mesh + model: the crack faces split"),
    (("model/model.py", "__init__"), "mesh + model: the new Model"),
    (("solvers/substructure.py", "__init__"), "update: the substructure built again"),
    (("solvers/substructure.py", "_build_types"),
     "- of which the remeshed elements' operators (factorization, S, BDDC's)"),
    (("solvers/bddc.py", "__init__"), "update: BDDC, its coarse problem assembled and "
     "factorized"),
    (("solvers/bddc.py", "coarse_matrix"), "- of which the coarse matrix assembled"),
    (("solvers/fast.py", "solve"), "solve: condense, CG, recover"),
    (("model/model.py", "stresses"), "criterion: the stresses of every triangle"),
    (("fracture/criterion.py", "check"), "criterion: the tips"),
    (("fracture/nucleation.py", "find"), "criterion: the nucleation scan"),
)


def breakdown(n: int) -> str:
    """A decm-fast run under cProfile from its first increment on (the set-up, the first
    solve and the onset left out): each part's seconds per increment (cProfile's overhead
    included)."""
    import cProfile
    import pstats

    from decm_fast.analysis.cracking import CrackingAnalysis

    prof = cProfile.Profile()
    change = CrackingAnalysis.change

    def profiled(self, *args):
        prof.enable()  # again at every increment: a no-op once on
        return change(self, *args)

    CrackingAnalysis.change = profiled
    try:
        run = grow(n, "decm-fast", 12)
    finally:
        CrackingAnalysis.change = change
        prof.disable()
    stats = pstats.Stats(prof).stats
    incs = len(run["increments"])
    rows = []
    for (path, func), what in PARTS:
        hit = [(v[1], v[3]) for (f, _, name), v in stats.items()
               if f.replace("\\", "/").endswith(path) and name == func]
        calls, cum = (sum(c for c, _ in hit), sum(t for _, t in hit)) if hit else (0, 0.0)
        rows.append(f"| {what} | {calls} | {1e3 * cum / incs:.1f} |")
    return (f"Where a decm-fast increment's time goes (one run of {incs} increments, "
            f"{run['seconds']:.2f} s, profiled by cProfile from its first increment on: each "
            "part's time per increment, cProfile's overhead included):\n\n"
            "| part | calls | ms per increment |\n"
            "|---|---|---|\n" + "\n".join(rows) + "\n")


def phase(incs, name) -> float:
    return float(np.mean([getattr(i, name) for i in incs]))


def solver_part(run: dict) -> float:
    """Seconds per increment of the solver's part, over increments 2-12 of a run."""
    incs = run["increments"][1:]  # the first carries the compilation of the update path
    return phase(incs, "update_seconds") + phase(incs, "solve_seconds")


@pytest.mark.parametrize("n", [16, 32])
def test_crack_increment_cost(benchmark, n):
    if n > max_size():
        pytest.skip(f"DECM_BENCH_MAX = {max_size()}")
    grow(4, "decm-fast", 2)  # compile and warm everything once
    # the methods in turns, ROUNDS times, each keeping its best round: a busy machine's
    # drift over the minute this takes then biases neither
    tries: dict = {m: [] for m in METHODS}
    for k in range(ROUNDS):
        tries["monolithic"].append(grow(n, "monolithic", 12))
        tries["decm-fast"].append(grow(n, "decm-fast", 12) if k else benchmark.pedantic(
            grow, args=(n, "decm-fast", 12), rounds=1, iterations=1))
    runs = {m: min(t, key=solver_part) for m, t in tries.items()}
    rows, out = [], {}
    for m, run in runs.items():
        incs = run["increments"][1:]  # the first carries the compilation of the update path
        solver = solver_part(run)
        out[m] = {"solver": solver, "increment": phase(incs, "seconds"), "run": run["seconds"],
                  "elements": [len(i.elements) for i in run["increments"]],
                  "factorizations": [i.factorizations for i in run["increments"]]}
        rows.append(f"| {m} | {phase(incs, 'mesh_seconds'):.3f} | "
                    f"{phase(incs, 'update_seconds'):.3f} | {phase(incs, 'solve_seconds'):.3f} "
                    f"| {phase(incs, 'check_seconds'):.3f} | {out[m]['increment']:.3f} | "
                    f"{run['seconds']:.2f} | {max(out[m]['elements'])} | "
                    f"{max(out[m]['factorizations'])} |")
    ref, fast = out["monolithic"], out["decm-fast"]
    ratios = {"solver_per_increment": fast["solver"] / ref["solver"],
              "increment": fast["increment"] / ref["increment"],
              "whole_run": fast["run"] / ref["run"]}
    benchmark.extra_info.update({k: round(v, 4) for k, v in ratios.items()})
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"crack_increments_{n}.md").write_text(
        f"Crack increments on the {n} x {n} periodic grid, 12 increments; each method run "
        f"{ROUNDS} times in turns in one session, its best run shown (seconds per increment, "
        "means over increments 2-12):\n\n"
        "| method | mesh + model | update | solve | criterion | increment | whole run | "
        "elements per increment (max) | factorizations per increment (max) |\n"
        "|---|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n\n"
        f"decm-fast / monolithic: solver part per increment {ratios['solver_per_increment']:.3f}, "
        f"whole increment {ratios['increment']:.3f}, whole run {ratios['whole_run']:.3f}.\n\n"
        + breakdown(n))
    # decm-fast refactorizes only the elements meshed again: one, two where a side is reached
    assert max(fast["elements"]) <= 2 and max(fast["factorizations"]) <= 2
