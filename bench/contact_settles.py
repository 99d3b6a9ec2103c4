"""The contact settles on dry-joint walls: iterations per step and time for ``align``, the
paper's one change at a time, ``active-set`` and ``newton``, under monolithic and
decm-fast.

    .venv/bin/python bench/contact_settles.py run 3 6 12    # rows into contact_settles.json
    .venv/bin/python bench/contact_settles.py run 24 --settles newton --methods decm-fast \
        --max-iterations 400                             # a run that stops is a row too
    .venv/bin/python bench/contact_settles.py report         # contact_settles.md

The wall is ``scenes/contact_masonry_wall.toml`` (50 mm blocks, every side a contact joint
with mu = 0.6, 20 kPa on top, then 2 kPa on the left in 5 steps) on an n x n grid. Each row
is one run in its own call (``max_cycles`` raised so that the one-at-a-time settle can
finish); ``run`` may be called in separate processes, and the report gathers the rows.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import decm_fast as d

HERE = Path(__file__).parent
RESULTS = HERE / "results"
ROWS = RESULTS / "contact_settles.json"
WALL = HERE.parent / "scenes" / "contact_masonry_wall.toml"


def wall(n: int, method: str, settle: str, max_cycles: int = 200_000) -> d.Scene:
    base = d.load_scene(WALL)
    return d.Scene(**{**base.__dict__, "name": f"dry-joint wall {n} x {n}",
                      "grid": d.Grid(rows=n, cols=n, size=(0.05, 0.05))}).with_solver(
        method=method, contact=settle, check=False, max_cycles=max_cycles)


def run(n: int, method: str, settle: str, max_cycles: int = 200_000) -> dict:
    scene = wall(n, method, settle, max_cycles)
    t0 = time.perf_counter()
    try:
        res = d.solve(scene)
    except d.ConvergenceError as e:  # the steps it finished, and how it stopped
        h = e.history
        return {"n": n, "method": method, "settle": settle, "pairs": None, "dofs": None,
                "per_step": list(h.per_step) if h is not None else [],
                "seconds": time.perf_counter() - t0, "stopped": str(e)[:200]}
    seconds = time.perf_counter() - t0
    steps = res.step_table()
    return {"n": n, "method": method, "settle": settle, "pairs": len(res.contact.pairs),
            "dofs": res.dofs, "per_step": [s["iterations"] for s in steps],
            "splitting": list(res.history.splitting_per_step),
            "seconds": seconds, "umax": float(np.abs(res.displacement).max()),
            "counts": steps[-1]["counts"],
            "reaction": [float(v) for v in steps[-1]["reactions"]["bottom"]]}


def report() -> str:
    rows = json.loads(ROWS.read_text())
    lines = ["| wall | pairs | method | settle | iterations per step | total | max per step | "
             "splitting per step | seconds | / align | umax (m) | umax vs align | last step |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    key = {(r["n"], r["method"], r["settle"]): r for r in rows}
    order = {"align": 0, "active-set": 1, "newton": 2}
    for (n, method, settle), r in sorted(key.items(), key=lambda kv: (
            kv[0][0], kv[0][1], order[kv[0][2]])):
        if r.get("stopped"):
            done = ", ".join(map(str, r["per_step"])) or "none"
            lines.append(f"| {n} x {n} | - | {method} | {settle} | steps done: {done} | - | - "
                         f"| - | {r['seconds']:.2f} | - | - | - | stopped: {r['stopped']} |")
            continue
        ref = key.get((n, method, "align"))
        if ref is not None and ref.get("stopped"):
            ref = None
        ratio = f"{r['seconds'] / ref['seconds']:.3f}" if ref else "-"
        du = f"{abs(r['umax'] / ref['umax'] - 1):.1%}" if ref else "-"
        c = r["counts"]
        # rows from before the splitting start have no count: "-"
        split = ", ".join(map(str, r["splitting"])) if r.get("splitting") else "-"
        if settle != "newton":
            split = ""
        lines.append(
            f"| {n} x {n} | {r['pairs']:,} | {method} | {settle} | "
            f"{', '.join(map(str, r['per_step']))} | {sum(r['per_step']):,} | "
            f"{max(r['per_step'])} | {split} | {r['seconds']:.2f} | {ratio} | "
            f"{r['umax']:.4e} | {du} | "
            f"{c['stick']} stick, {c['slip']} slip, {c['open']} open |")
    text = ("# The contact settles on dry-joint walls (`bench/contact_settles.py`)\n\n"
            "One run per row, monolithic or decm-fast, the 5 load steps of "
            "`contact_masonry_wall.toml` on an n x n grid of 50 mm blocks. `/ align`: the "
            "time over the one-at-a-time settle's on the same wall and method. `splitting per "
            "step`: the ADMM iterations that gave each of newton's steps its first sets (0: "
            "fewer than 500 pairs, none ran).\n\n"
            + "\n".join(lines) + "\n")
    (RESULTS / "contact_settles.md").write_text(text)
    return text


def main() -> None:
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run")
    r.add_argument("sizes", type=int, nargs="+")
    r.add_argument("--settles", nargs="+", default=["align", "active-set", "newton"])
    r.add_argument("--methods", nargs="+", default=["monolithic", "decm-fast"])
    r.add_argument("--max-iterations", type=int, default=200_000,
                   help="contact iterations per step (max_cycles) before a run stops")
    sub.add_parser("report")
    args = ap.parse_args()
    if args.what == "report":
        print(report())
        return
    RESULTS.mkdir(exist_ok=True)
    d.solve(wall(3, "monolithic", "newton"))  # compile and warm the caches
    for n in args.sizes:
        for method in args.methods:
            for settle in args.settles:
                row = run(n, method, settle, args.max_iterations)
                rows = json.loads(ROWS.read_text()) if ROWS.exists() else []
                rows = [x for x in rows if (x["n"], x["method"], x["settle"]) !=
                        (n, method, settle)] + [row]
                ROWS.write_text(json.dumps(rows))
                print(f"{n} x {n} {method} {settle}: {row['per_step']} "
                      f"{row['seconds']:.2f} s", flush=True)


if __name__ == "__main__":
    main()
