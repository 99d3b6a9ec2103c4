"""Explicit dynamics (pytest-benchmark; not part of ``tests/``).

- **Explicit steps at about 10^6 DOFs**: the time of one central-difference step (the
  element-by-element forces, the velocity update and the energy balance) against one scipy
  CSR product with the assembled stiffness of the same mesh, measured in one run, on the
  periodic workload (one element stiffness for all) and the random one (every element its
  own), with one and two threads: MDOF-steps per second.
- **The paper's claim**: on the 16 x 16 periodic grid, the time dynamic relaxation needs to
  reach 1e-6 of the static answer, against decm-fast's.

``bench/results/dynamics.md`` gets the tables.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest
from conftest import RESULTS

import decm_fast as d
from decm_fast import threads
from decm_fast.scene import workloads

N_STEP = int(os.environ.get("DECM_DYNAMICS_N", "40"))  # 40 x 40: about 1.1M DOFs
STEPS = 100
JSON = RESULTS / "dynamics.json"
# the rows of every run so far (a run of some of the tests replaces those rows only)
ROWS: dict = json.loads(JSON.read_text()) if JSON.exists() else {}


def dynamic(scene: d.Scene, steps: int) -> d.Scene:
    """The workload with densities and a short explicit run of ``steps`` steps (a step far
    below the stable one: its cost does not depend on it)."""
    mats = {k: d.Material(**{**m.__dict__, "rho": 2400.0 if k == "matrix" else 2700.0})
            for k, m in scene.materials.items()}
    dt = 1e-9
    return d.Scene(**{**scene.__dict__, "materials": mats, "output": d.Output(
        figures=False, vtu=False), "dynamics": d.Dynamics(duration=steps * dt, dt=dt,
                                                           output_every=10 * steps)})


def csr_product_seconds(model, rounds: int = 20) -> float:
    K = model.global_stiffness().tocsr()
    u = np.random.default_rng(0).standard_normal(K.shape[0])
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        K @ u
        best = min(best, time.perf_counter() - t0)
    return best


@pytest.mark.parametrize("workload", ["periodic", "random"])
def test_explicit_step_against_a_csr_product(benchmark, workload):
    scene = dynamic(workloads.WORKLOADS[workload](N_STEP), STEPS)
    per_step, last = {}, {}
    before = threads.shared()
    try:
        for n in (1, 2):
            threads.share(n)
            t0 = time.perf_counter()
            # the two-thread run is the one pytest-benchmark times
            result = d.simulate(scene) if n == 1 else \
                benchmark.pedantic(d.simulate, args=(scene,), rounds=1, iterations=1)
            per_step[n] = result.timings["steps"] / result.history.steps
            last[n] = result.u
            print(f"{workload} {N_STEP}x{N_STEP}, {n} thread(s): {per_step[n] * 1e3:.2f} ms a "
                  f"step ({time.perf_counter() - t0:.1f} s with the set-up)")
    finally:
        threads.share(before)  # as it was: None leaves the threads unpinned again
    # one and two threads give the same bits, every step of the run
    assert result.history.steps == STEPS
    np.testing.assert_array_equal(last[1], last[2])
    csr = csr_product_seconds(result.model)
    dofs = result.dofs
    ROWS[workload] = {"dofs": dofs, "types": result.stable.types, "csr": csr,
                      "step1": per_step[1], "step2": per_step[2], "n": N_STEP}
    benchmark.extra_info.update(ROWS[workload])
    _write()


def test_dynamic_relaxation_against_decm_fast(benchmark):
    """16 x 16 periodic grid: the time to reach 1e-6 of the static answer (the largest
    displacement difference from a monolithic solve at tol 1e-12, over its largest)."""
    scene = workloads.periodic(16)
    ref = d.solve(scene, method="monolithic", check=False)
    scale = np.abs(ref.u).max()

    def compare() -> dict:
        out = {}
        for method, tols in (("decm-fast", (1e-6, 1e-7, 1e-8)),
                             ("dynamic-relaxation", (1e-7, 1e-8, 1e-9, 1e-10))):
            for tol in tols:
                t0 = time.perf_counter()
                r = d.solve(scene, method=method, tol=tol, max_cycles=2_000_000, check=False)
                seconds = time.perf_counter() - t0
                err = float(np.abs(r.u - ref.u).max() / scale)
                print(f"{method} tol {tol:g}: {r.history.iterations} iterations, "
                      f"{seconds:.2f} s, error {err:.2e}")
                out[method] = {"tol": tol, "seconds": seconds, "error": err,
                               "iterations": r.history.iterations, "dofs": r.dofs}
                if err <= 1e-6:
                    break
        return out

    # pytest-benchmark times the whole comparison; the table gives each method's own time
    out = benchmark.pedantic(compare, rounds=1, iterations=1)
    ROWS["relaxation"] = out
    benchmark.extra_info.update({k: v["seconds"] for k, v in out.items()})
    _write()
    # the comparison is made where both reached 1e-6 of the static answer
    assert all(v["error"] <= 1e-6 for v in out.values()), out


def _write() -> None:
    JSON.write_text(json.dumps(ROWS, indent=1) + "\n")
    lines = ["# Explicit dynamics (`bench/test_dynamics_bench.py`)", ""]
    steps = [w for w in ("periodic", "random") if w in ROWS]
    if steps:
        lines += [f"One explicit step against one scipy CSR product with the assembled K "
                  f"(best of 20), {N_STEP} x {N_STEP} grids, one run; a step: the "
                  f"element-by-element forces, the velocity update and the energy balance "
                  f"(mean of {STEPS} steps).", "",
                  "| workload | DOFs | distinct elements | CSR K u (ms) | step, 1 thread (ms) | "
                  "step, 2 threads (ms) | step / CSR (2 threads) | MDOF-steps/s, 1 thread | "
                  "MDOF-steps/s, 2 threads |", "|---|---|---|---|---|---|---|---|---|"]
        for w in steps:
            r = ROWS[w]
            lines.append(f"| {w} | {r['dofs']:,} | {r['types']} | {r['csr'] * 1e3:.2f} | "
                         f"{r['step1'] * 1e3:.2f} | {r['step2'] * 1e3:.2f} | "
                         f"{r['step2'] / r['csr']:.2f} | {r['dofs'] / r['step1'] / 1e6:.1f} | "
                         f"{r['dofs'] / r['step2'] / 1e6:.1f} |")
        lines.append("")
    if "relaxation" in ROWS:
        rel = ROWS["relaxation"]
        fast, dr = rel["decm-fast"], rel["dynamic-relaxation"]
        lines += ["The paper's claim, measured: the 16 x 16 periodic grid "
                  f"({fast['dofs']:,} DOFs), each method at the loosest tolerance whose "
                  "answer is within 1e-6 of the monolithic one (largest displacement "
                  "difference over the largest displacement).", "",
                  "| method | tol | iterations | seconds | error |", "|---|---|---|---|---|"]
        for name, r in rel.items():
            lines.append(f"| {name} | {r['tol']:g} | {r['iterations']:,} | {r['seconds']:.2f} | "
                         f"{r['error']:.2e} |")
        lines += ["", f"Dynamic relaxation over decm-fast: **{dr['seconds'] / fast['seconds']:.0f}"
                  "x** the time.", ""]
    (RESULTS / "dynamics.md").write_text("\n".join(lines))
