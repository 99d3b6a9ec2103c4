"""Table of the shipped linear scenes: DOFs, cycles (with the paper's counts), error, timings.

    .venv/bin/python bench/scenes_table.py > bench/results/scenes.md

The paper judged its cycle counts by eye (8 row iterations for the 1 x 3 row, 15 cycles for
the 3 x 3 array, 12 with inclusions) and gives no tolerance; the columns "to 1e-2" and
"to 1e-3" show how many cycles this implementation needs for such visual agreement.
"""

import time
from pathlib import Path

import numpy as np

import decm_fast as d

SCENES = Path(__file__).parent.parent / "scenes"
PAPER = {"paper_1x3": "8 (Fig. 17)", "paper_3x3": "15 (Fig. 19)",
         "paper_3x3_inclusions": "12 (Fig. 21)"}


def first_below(gaps, level):
    hit = np.flatnonzero(np.asarray(gaps) < level)
    return int(hit[0]) + 1 if len(hit) else None


def main():
    print("| scene | DOFs | decm cycles to 1e-2 / 1e-3 / 1e-8 | paper | element solves | "
          "decm vs monolithic | decm time (s) | decm-fast iterations, error | decm-fast time (s) "
          "| monolithic time (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path in sorted(SCENES.glob("*.toml")):
        scene = d.load_scene(path)
        if scene.interfaces or scene.fracture is not None or scene.cracks:
            continue  # contact scenes: bench/contact_table.py; cracks: docs/validation/cracks.md
        t0 = time.perf_counter()
        ref = d.solve(scene, method="monolithic")
        t_mono = time.perf_counter() - t0
        t0 = time.perf_counter()
        fast = d.solve(scene, method="decm-fast", tol=1e-8, check=False)
        t_fast = time.perf_counter() - t0
        e_fast = np.abs(fast.u - ref.u).max() / np.abs(ref.u).max()
        fast_cols = f"{fast.iterations}, {e_fast:.1e} | {t_fast:.2f}"
        t0 = time.perf_counter()
        try:
            res = d.solve(scene, method="decm", tol=1e-8, check=False)
        except d.ConvergenceError as e:
            print(f"| {scene.name} | {ref.dofs:,} | {e.reason} in the first row stabilisation "
                  f"| | | | | {fast_cols} | {t_mono:.2f} |")
            continue
        t_decm = time.perf_counter() - t0
        h = res.history
        # one row: the element-level gaps are the stabilisation; otherwise the row level
        gaps = h.rows[0].gaps if res.iterations == 1 else h.gaps
        unit = "inner" if res.iterations == 1 else "outer"
        c = [first_below(gaps, x) for x in (1e-2, 1e-3, 1e-8)]
        err = np.abs(res.displacement - ref.displacement).max() / np.abs(ref.displacement).max()
        print(f"| {scene.name} | {res.dofs:,} | {c[0]} / {c[1]} / {c[2]} {unit} | "
              f"{PAPER.get(scene.name, '')} | {h.element_solves:,} | {err:.1e} | {t_decm:.2f} | "
              f"{fast_cols} | {t_mono:.2f} |")


if __name__ == "__main__":
    main()
