"""Time against error of the secant iterations' options (pytest-benchmark; not part of
``tests/``).

The workload: the periodic grid with a mortar matrix that follows an effective law around
linear aggregates, compressed into the law's nonlinear range in one load step
(:func:`decm_fast.scene.workloads.composite_law`; the matrix's secant moduli fall to a fifth
of E). Every option solves it at two tolerances, one after the other in one session; the
error is the largest displacement difference from a monolithic solve at tol = 1e-11,
relative to its largest displacement. The target pair (monolithic secant iterations that
refactorize, against decm-fast on the frozen elastic preconditioner, both at tol = 1e-8) then
runs ``DECM_SECANT_ROUNDS`` more times in turns, and each keeps its best time.

``bench/results/secant_{n}.md`` gets the table, ``secant_{n}.png`` the time against error.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from conftest import RESULTS, max_size

import decm_fast as d
from decm_fast.scene.workloads import composite_law

OPTIONS = (("monolithic", "refactorize"), ("monolithic", "initial"), ("monolithic", "frozen"),
           ("decm-direct", "frozen"), ("decm-fast", "refactorize"), ("decm-fast", "initial"),
           ("decm-fast", "frozen"))
TOLERANCES = (1e-5, 1e-8)
ROUNDS = int(os.environ.get("DECM_SECANT_ROUNDS", "2"))
BASELINE, TARGET = ("monolithic", "refactorize"), ("decm-fast", "frozen")


def run(n: int, method: str, secant: str, tol: float) -> dict:
    scene = composite_law(n, method=method, secant=secant, tol=tol).with_solver(
        check=False, max_secant=1000)
    t0 = time.perf_counter()
    r = d.solve(scene)
    seconds = time.perf_counter() - t0
    h = r.run.history
    return {"u": r.displacement, "seconds": seconds, "secant_seconds": h.seconds,
            "iterations": h.iterations, "linear": sum(h.linear),
            "factorized": sum(h.factorized), "refreshes": h.refreshes,
            "least": min(r.model.secant_ratio(e).min() for e in range(r.model.n_elements)),
            "dofs": r.model.n_dofs}


@pytest.mark.parametrize("n", [8, 16])
def test_secant_options_time_against_error(benchmark, n):
    if n > max_size():
        pytest.skip(f"DECM_BENCH_MAX = {max_size()}")
    run(4, "decm-fast", "frozen", 1e-8)  # compile and warm everything once
    ref = run(n, "monolithic", "refactorize", 1e-11)
    scale = np.abs(ref["u"]).max()
    out: dict = {}
    for tol in TOLERANCES:
        for method, secant in OPTIONS:
            if (method, secant) == TARGET and tol == 1e-8:
                res = benchmark.pedantic(run, args=(n, method, secant, tol), rounds=1,
                                         iterations=1)
            else:
                res = run(n, method, secant, tol)
            res["error"] = float(np.abs(res.pop("u") - ref["u"]).max() / scale)
            out[(method, secant, tol)] = res
    # the target pair again, in turns: each keeps its best time
    for _ in range(ROUNDS):
        for key in (BASELINE, TARGET):
            again = run(n, *key, 1e-8)
            best = out[(*key, 1e-8)]
            if again["seconds"] < best["seconds"]:
                best["seconds"], best["secant_seconds"] = again["seconds"], again["secant_seconds"]
    base = out[(*BASELINE, 1e-8)]["seconds"]
    rows = []
    for (method, secant, tol), res in out.items():
        rows.append(f"| {method} | {secant} | {tol:g} | {res['error']:.2e} | "
                    f"{res['seconds']:.2f} | {res['seconds'] / base:.3f} | "
                    f"{res['iterations']} | {res['linear']} | {res['factorized']} | "
                    f"{res['refreshes']} |")
    ratio = out[(*TARGET, 1e-8)]["seconds"] / base
    benchmark.extra_info.update({"frozen_over_monolithic_refactorize": round(ratio, 4)})
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"secant_{n}.md").write_text(
        f"Secant iterations on the {n} x {n} composite with an effective law "
        f"({ref['dofs']:,} DOFs; the smallest E_s / E {ref['least']:.3f}), one load step. "
        "Error: the largest displacement difference from monolithic at tol = 1e-11, relative "
        "to its largest displacement. Seconds: the whole solve (meshing from the cache, set-up, "
        f"iterations); the target pair at 1e-8 is the best of {ROUNDS + 1} runs in turns.\n\n"
        "| method | secant | tol | error | seconds | / monolithic refactorize (1e-8) | secant "
        "iterations | linear iterations | elements refactorized | refreshes |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n\n"
        f"decm-fast frozen / monolithic refactorize at tol = 1e-8: **{ratio:.3f}** "
        "(target 0.2).\n")
    plot(n, out)
    for key, res in out.items():  # every option reaches its tolerance's accuracy
        assert res["error"] < 10 * key[2], (key, res["error"])


def plot(n: int, out: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.4, 4.2), dpi=120)
    for method, secant in OPTIONS:
        pts = sorted((out[(method, secant, t)]["seconds"], out[(method, secant, t)]["error"])
                     for t in TOLERANCES)
        ax.loglog(*zip(*pts), "o-", label=f"{method}, {secant}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("relative displacement error")
    ax.set_title(f"Secant iterations, {n} x {n} composite with an effective law")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(RESULTS / f"secant_{n}.png")
    plt.close(fig)
