"""The BDDC coarse space and non-periodic grids at scale (pytest-benchmark; not ``tests/``).

Every figure comes from one session, each solve in a fresh process (``bench/child.py``:
the peak resident set is the solve's own), the configurations in turns for
``DECM_COARSE_ROUNDS`` rounds (default 2), each keeping its fastest round:

- decm-fast iterations to 1e-8 and time, with the side averages in the coarse space
  (``coarse = "edges"``, the default) and without (``"vertices"``), periodic 4 to 64
  (``DECM_BENCH_MAX``), touching and random 4 to 32;
- random 64 x 64 (every element distinct): decm-fast against monolithic, time and peak
  memory (both runs above their import baseline, and whole).

``bench/results/coarse.md`` and ``bench/results/random64.md`` get the tables.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import HERE, RESULTS, max_size

ROUNDS = int(os.environ.get("DECM_COARSE_ROUNDS", "2"))
SIZES = {"periodic": (4, 8, 16, 32, 64), "touching": (4, 8, 16, 32), "random": (4, 8, 16, 32)}


def child(workload: str, n: int, method: str, coarse: str | None = None) -> dict:
    args = [sys.executable, str(HERE / "child.py"), workload, str(n), method, "1e-8"]
    out = subprocess.run(args + ([coarse] if coarse else []), capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def best(runs: list) -> dict:
    return min(runs, key=lambda r: r["total"])


def test_coarse_spaces(benchmark):
    configs = [(wl, n, c) for wl, sizes in SIZES.items() for n in sizes if n <= max_size()
               for c in ("edges", "vertices")]
    runs: dict = {k: [] for k in configs}

    def measure():
        for _ in range(ROUNDS):
            for wl, n, c in configs:
                runs[wl, n, c].append(child(wl, n, "decm-fast", c))

    benchmark.pedantic(measure, rounds=1, iterations=1)
    rows = ["| workload | grid | DOFs | iterations, edges | vertices | time (s), edges | "
            "vertices | edges / vertices |", "|---|---|---|---|---|---|---|---|"]
    for wl, sizes in SIZES.items():
        for n in (s for s in sizes if s <= max_size()):
            e, v = best(runs[wl, n, "edges"]), best(runs[wl, n, "vertices"])
            rows.append(f"| {wl} | {n} x {n} | {e['dofs']:,} | {e['iterations']} | "
                        f"{v['iterations']} | {e['total']:.3f} | {v['total']:.3f} | "
                        f"{e['total'] / v['total']:.3f} |")
    periodic = [best(runs["periodic", n, "edges"])["iterations"] for n in SIZES["periodic"]
                if n <= max_size()]
    assert max(periodic) <= 12  # a benchmark that lost its coarse space says so
    text = ("## decm-fast iterations to 1e-8 and time, by coarse space\n\n"
            f"Best of {ROUNDS} rounds, each solve in a fresh process.\n\n" + "\n".join(rows))
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "coarse.md").write_text(text + "\n")


def test_random_64_against_monolithic(benchmark):
    if max_size() < 64:
        pytest.skip(f"DECM_BENCH_MAX = {max_size()}")
    runs: dict = {"decm-fast": [], "monolithic": []}

    def measure():
        for _ in range(ROUNDS):
            for m in runs:
                runs[m].append(child("random", 64, m))

    benchmark.pedantic(measure, rounds=1, iterations=1)
    f, m = best(runs["decm-fast"]), best(runs["monolithic"])
    above = (f["peak_mb"] - f["base_mb"]) / (m["peak_mb"] - m["base_mb"])
    lines = [
        "## Random 64 x 64 (every element distinct): decm-fast / monolithic\n",
        f"Best of {ROUNDS} rounds, each in a fresh process; {f['dofs']:,} DOFs.\n",
        "| | decm-fast | monolithic | ratio | target |", "|---|---|---|---|---|",
        f"| time (s) | {f['total']:.2f} | {m['total']:.2f} | {f['total'] / m['total']:.3f} "
        "| <= 0.3 |",
        f"| peak memory (MB) | {f['peak_mb']:.0f} | {m['peak_mb']:.0f} | "
        f"{f['peak_mb'] / m['peak_mb']:.3f} (above the import baseline: {above:.3f}) "
        "| <= 0.5 |",
        "",
        "Time split (s): " + ", ".join(f"decm-fast {k} {v:.2f}" for k, v in f["timings"].items()
                                       if k in ("mesh", "factor", "solve"))
        + "; " + ", ".join(f"monolithic {k} {v:.2f}" for k, v in m["timings"].items()
                            if k in ("mesh", "factor", "solve")),
    ]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "random64.md").write_text("\n".join(lines) + "\n")
