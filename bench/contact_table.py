"""Contact scenes: the contact laws' residuals and the cost against a bonded solve.

    .venv/bin/python bench/contact_table.py > bench/results/contact.md

For every shipped contact scene and method, the same scene with its interfaces removed is the
bonded solve. Times are the best of three runs in this process, after a warm-up. The last
rows put the dry-joint wall on a 6 x 6 grid (one run each; about a minute in all).
"""

import time
from pathlib import Path

import numpy as np

import decm_fast as d

SCENES = Path(__file__).parent.parent / "scenes"
CONTACT = ["contact_friction_blocks", "contact_eccentric_block", "contact_masonry_wall",
           "cohesive_tiles_thermal"]
METHODS = ["monolithic", "decm-fast", "decm"]


def best(fn, n):
    times, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def worst(res, key):
    return max(res.contact_quality(k)[key] for k in range(len(res.step_table())))


def row(scene, method, n=3):
    # the same scene bonded, solved once (a linear scene needs no load steps)
    bonded = d.Scene(**{**scene.__dict__, "interfaces": (), "steps": d.Steps(1)})
    try:
        t_c, res = best(lambda: d.solve(scene, method=method, check=False), n)
    except d.ConvergenceError as e:
        return f"| {scene.name} | {method} | {e.reason} | | | | | | | | |"
    t_b, ref = best(lambda: d.solve(bonded, method=method, check=False), 3)
    steps = res.step_table()
    it = sum(s["iterations"] for s in steps)
    c = res.contact
    states = ", ".join(f"{v} {k}" for k, v in steps[-1]["counts"].items() if v)
    laws = (f"{worst(res, 'max_compenetration'):.1e} / "
            f"{worst(res, 'max_gap_times_force_relative'):.1e} / "
            f"{worst(res, 'max_tension_in_contact'):.1e} / "
            f"{worst(res, 'max_coulomb_excess_relative'):.1e}")
    return (f"| {scene.name} | {method} | {res.dofs:,} | {len(c.pairs)} ({c.pair_dofs}) "
            f"| {states} | {it} ({len(steps)} steps) | {c.condensing_solves} / "
            f"{c.reduced_factorizations} | {laws} | {t_c:.3f} | {t_b:.4f} | {t_c / t_b:.0f} |")


def plateau():
    res = d.solve(d.load_scene(SCENES / "contact_friction_blocks.toml"), check=False)
    limit = 0.3 * 1.0e4 * 0.05
    R = np.array([-s["reactions"]["bottom"][0] for s in res.step_table()])
    sliding = np.array([s["counts"]["stick"] == 0 and s["counts"]["slip"] > 0
                        for s in res.step_table()])
    return (f"Friction plateau (contact_friction_blocks, decm-fast): the tangential reaction is "
            f"{R[0]:.2f}, {R[1]:.2f}, {R[2]:.2f} N over the first steps, then over the "
            f"{int(sliding.sum())} sliding steps within {np.abs(R[sliding] / limit - 1).max():.1e}"
            f" of mu p W = {limit:g} N.")


def main():
    for name in CONTACT:  # compile and warm the caches
        d.solve(d.load_scene(SCENES / f"{name}.toml"), method="monolithic", check=False)
    print("| scene | method | DOFs | pairs (pair DOFs) | last step | contact iterations | "
          "condensing solves / reduced factorizations | compenetration (m) / max gap x force "
          "(rel.) / tension in contact (N) / Coulomb excess (rel.) | contact (s) | bonded (s) "
          "| ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in CONTACT:
        scene = d.load_scene(SCENES / f"{name}.toml")
        for method in METHODS:
            print(row(scene, method), flush=True)
    wall = d.load_scene(SCENES / "contact_masonry_wall.toml")
    big = d.Scene(**{**wall.__dict__, "name": "masonry wall 6 x 6",
                     "grid": d.Grid(rows=6, cols=6, size=(0.05, 0.05))})
    for method in ["monolithic", "decm-fast"]:
        print(row(big, method, n=1), flush=True)
    print()
    print(plateau())


if __name__ == "__main__":
    main()
