"""One solve in a fresh process, for an honest peak memory: prints a JSON line.

    python bench/child.py WORKLOAD N METHOD [TOL [COARSE]]
"""

import json
import sys
import time
from pathlib import Path

import decm_fast as d
from decm_fast.scene.workloads import WORKLOADS


def peak_mb() -> float:
    # VmHWM belongs to this process's address space; ru_maxrss would carry over the peak of
    # the parent that forked it
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmHWM in /proc/self/status")


def main():
    wl, n, method = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    tol = float(sys.argv[4]) if len(sys.argv) > 4 else 1e-8
    coarse = sys.argv[5] if len(sys.argv) > 5 else None
    d.solve(WORKLOADS["periodic"](2), method=method, check=False)  # kernels loaded
    base = peak_mb()
    t = time.perf_counter()
    r = d.solve(WORKLOADS[wl](n).with_solver(coarse=coarse), method=method, tol=tol,
                check=False)
    wall = time.perf_counter() - t
    peak = peak_mb()
    print(json.dumps({"workload": wl, "n": n, "method": method, "dofs": r.dofs, "wall": wall,
                      "total": r.timings["total"], "peak_mb": peak, "base_mb": base,
                      "iterations": r.iterations, "timings": r.timings}))


if __name__ == "__main__":
    main()
