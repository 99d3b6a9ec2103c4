"""Markdown table and error-against-time plot of one benchmark session."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

TARGETS = (1e-4, 1e-6, 1e-8)


def _fmt(x, spec):
    return "" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, spec)


def _time(r):
    return r["timings"]["total"] if r.get("timings") else r["wall"]


def _find(recs, **kw):
    out = [r for r in recs if all(r.get(k) == v for k, v in kw.items())]
    return out


def targets(recs):
    """The issue's targets, each as a measured ratio (or value) from this session."""
    lines = []

    def ratio(workload, n):
        mono = _find(recs, workload=workload, n=n, method="monolithic")
        fast = _find(recs, workload=workload, n=n, method="decm-fast", tol=1e-8)
        if not (mono and fast and fast[0].get("timings")):
            return None
        m, f = mono[0], fast[0]
        return _time(f) / _time(m), m, f

    r = ratio("periodic", 32)
    if r:
        t, m, f = r
        lines.append(f"| periodic 32 x 32 ({m['dofs']:,} DOFs): decm-fast to 1e-8 / monolithic, "
                     f"time | <= 0.10 | {t:.3f} ({_time(f):.2f} s / {_time(m):.2f} s) | "
                     f"{'met' if t <= 0.1 else 'missed'} |")
    for mm in _find(recs, kind="memory"):
        f, m = mm["decm-fast"], mm["monolithic"]
        above = (f["peak_mb"] - f["base_mb"]) / (m["peak_mb"] - m["base_mb"])
        need = "<= 0.25" if (mm["workload"], mm["n"]) == ("periodic", 32) else "(reported)"
        ok = "met" if mm["ratio"] <= 0.25 else ("missed" if need != "(reported)" else "")
        lines.append(f"| {mm['workload']} {mm['n']} x {mm['n']}: peak memory decm-fast / "
                     f"monolithic, each in a fresh process | {need} | {mm['ratio']:.3f} "
                     f"({f['peak_mb']:.0f} / {m['peak_mb']:.0f} MB; above the "
                     f"{f['base_mb']:.0f} MB import baseline: {above:.3f}) | {ok} |")
    r = ratio("random", 32)
    if r:
        t, m, f = r
        lines.append(f"| random 32 x 32 ({m['dofs']:,} DOFs): decm-fast to 1e-8 / monolithic, "
                     f"time | <= 0.30 | {t:.3f} ({_time(f):.2f} s / {_time(m):.2f} s) | "
                     f"{'met' if t <= 0.3 else 'missed'} |")
    a = _find(recs, kind="assembly")
    if a:
        a = a[0]
        lines.append(f"| Numba assembly / scikit-fem asm, same mesh ({a['dofs']:,} DOFs) | >= 20x "
                     f"| {a['ratio']:.1f}x ({a['ours_s']:.3f} s / {a['skfem_s']:.2f} s) | "
                     f"{'met' if a['ratio'] >= 20 else 'missed'} |")
    f64 = _find(recs, workload="periodic", n=64, method="decm-fast", tol=1e-8)
    m64 = [mm for mm in _find(recs, kind="memory") if mm["n"] == 64]
    if f64 and f64[0].get("timings"):
        f = f64[0]
        peak = m64[0]["decm-fast"]["peak_mb"] if m64 else f["peak_mb"]
        ok = _time(f) <= 60 and peak <= 4096
        lines.append(f"| periodic 64 x 64 ({f['dofs']:,} DOFs), decm-fast to 1e-8 | <= 60 s, "
                     f"<= 4 GB | {_time(f):.2f} s, {peak:.0f} MB (error "
                     f"{f['error']:.1e}) | {'met' if ok else 'missed'} |")
    j = _find(recs, kind="jit")
    if j:
        j = j[0]
        lines.append(f"| first call (import + tiny solve), warm cache | < 2 s | "
                     f"{j['warm_s']:.2f} s (cold: {j['cold_s']:.1f} s) | "
                     f"{'met' if j['warm_s'] < 2 else 'missed'} |")
    its = {r["n"]: r["iterations"] for r in _find(recs, workload="periodic", method="decm-fast",
                                                   tol=1e-8) if r.get("timings")}
    if len(its) > 1:
        lo, hi = min(its.values()), max(its.values())
        sizes = ", ".join(f"{n}x{n}: {k}" for n, k in sorted(its.items()))
        lines.append(f"| decm-fast iterations to 1e-8, periodic | flat within 1.5x | "
                     f"{hi / lo:.2f}x ({sizes}) | {'met' if hi <= 1.5 * lo else 'missed'} |")
    head = "| target | required | measured | |\n|---|---|---|---|\n"
    return head + "\n".join(lines) + "\n"


def full_table(recs):
    rows = ["| workload | elements | DOFs | method | tol | error vs monolithic | total (s) | "
            "mesh | assemble | factor | iterate | iterations | peak MB |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in recs:
        if "workload" not in r:
            continue
        t = r.get("timings") or {}
        it = t.get("solve", float("nan"))
        status = (f"{r['error']:.1e}" if r.get("error") is not None
                  else f"**{r['failed']}**")
        rows.append(
            f"| {r['workload']} | {r['n']}x{r['n']} | {_fmt(r.get('dofs'), ',')} | {r['method']} | "
            f"{_fmt(r['tol'], 'g')} | {status} | {_fmt(_time(r), '.2f')} | "
            f"{_fmt(t.get('mesh'), '.2f')} | {_fmt(t.get('assemble'), '.2f')} | "
            f"{_fmt(t.get('factor'), '.2f')} | {_fmt(it, '.2f')} | "
            f"{_fmt(r.get('iterations'), 'd')} | {r['peak_mb']:.0f} |")
    return "\n".join(rows) + "\n"


def time_to_error(recs):
    """Wall time of the cheapest run of each method that reached each error level."""
    best = defaultdict(dict)
    for r in recs:
        if r.get("error") is None or "workload" not in r:
            continue
        key = (r["workload"], r["n"], r["method"])
        for target in TARGETS:
            if r["error"] <= target:
                best[key][target] = min(best[key].get(target, np.inf), _time(r))
    rows = ["| workload | elements | method | to 1e-4 (s) | to 1e-6 (s) | to 1e-8 (s) |",
            "|---|---|---|---|---|---|"]
    for (wl, n, m), v in sorted(best.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2])):
        rows.append(f"| {wl} | {n}x{n} | {m} | "
                    + " | ".join(_fmt(v.get(t), ".2f") or "-" for t in TARGETS) + " |")
    return "\n".join(rows) + "\n"


def plot(recs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    workloads = [w for w in ("periodic", "random", "touching")
                 if any(r.get("workload") == w for r in recs)]
    fig, axes = plt.subplots(1, len(workloads), figsize=(5.2 * len(workloads), 4.4),
                             squeeze=False)
    style = {"monolithic": ("k", "s"), "scikit-fem": ("tab:gray", "D"),
             "decm": ("tab:red", "o"), "decm-fast": ("tab:blue", "o"),
             "decm-direct": ("tab:green", "^")}
    for ax, wl in zip(axes[0], workloads):
        sizes = sorted({r["n"] for r in recs if r.get("workload") == wl})
        labelled = set()
        for n, alpha in zip(sizes[::-1], np.linspace(1.0, 0.35, len(sizes))):
            for m, (color, marker) in style.items():
                pts = [(_time(r), max(r["error"], 1e-16)) for r in recs
                       if r.get("workload") == wl and r["n"] == n and r["method"] == m
                       and r.get("error") is not None]
                if not pts:
                    continue
                pts.sort()
                x, y = zip(*pts)
                label = None if m in labelled else f"{m} (up to {n}x{n})"
                labelled.add(m)
                ax.loglog(x, y, marker=marker, color=color, alpha=alpha, ls="-" if len(x) > 1
                          else "", label=label)
        ax.set_title(f"{wl}: {', '.join(f'{n}x{n}' for n in sizes)} (darker: larger)",
                     fontsize=9)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("relative error vs monolithic (reference at 1e-16)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_report(recs, out: Path):
    solves = [r for r in recs if "kind" not in r]  # the other records are single measures
    text = ["# Benchmark: speed against error\n",
            "Measured in one session by `bash bench/run.sh` (2 cores; CHOLMOD on OpenBLAS). "
            "Time = the solver's own total (mesh + assembly + factorization + solve). Peak "
            "memory in the last column = the process's peak resident set during the run (reset "
            "before each run; it includes the Python, NumPy, SciPy and Numba baseline and what "
            "earlier runs left allocated); the memory targets use fresh processes.\n",
            "## Targets\n", targets(recs), "\n## Time to error\n", time_to_error(solves),
            "\n## Every run\n", full_table(solves)]
    (out / "table.md").write_text("\n".join(text))
    if solves:
        plot(solves, out / "error_vs_time.png")
