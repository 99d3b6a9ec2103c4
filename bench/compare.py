"""Two benchmark sessions side by side: iteration counts, times and errors, as a table.

    python bench/compare.py BASE_NAME BASE_RESULTS.json RESULTS.json > compare.md
"""

from __future__ import annotations

import json
import math
import sys


def _key(r):
    return r["workload"], r["n"], r["method"], r["tol"]


def _time(r):
    return r["timings"]["total"] if r.get("timings") else r["wall"]


def compare(base_name: str, before: list, after: list) -> str:
    old = {_key(r): r for r in before if "kind" not in r}
    lines = [f"# Benchmarks: {base_name} (before) and the working tree (after), one run",
             "",
             "| workload | n | method | tol | iterations before / after | time before / after (s)"
             " | after / before | error before / after |",
             "|---|---|---|---|---|---|---|---|"]
    ratios, same, compared = [], 0, 0
    for r in after:
        if "kind" in r or _key(r) not in old:
            continue
        b = old[_key(r)]
        compared += 1
        same += b["iterations"] == r["iterations"]
        ratio = _time(r) / _time(b) if _time(b) > 0 else float("nan")
        if math.isfinite(ratio):
            ratios.append(ratio)
        err = (f"{b['error']:.1e} / {r['error']:.1e}" if "error" in b and "error" in r
               else (b.get("failed") or "-") + " / " + (r.get("failed") or "-"))
        lines.append(f"| {r['workload']} | {r['n']} | {r['method']} | "
                     f"{'' if r['tol'] is None else format(r['tol'], 'g')} | {b['iterations']} / "
                     f"{r['iterations']} | {_time(b):.3f} / {_time(r):.3f} | {ratio:.2f} | {err} |")
    lines.insert(1, "")
    geo = math.exp(sum(map(math.log, ratios)) / len(ratios)) if ratios else float("nan")
    ratios.sort()
    median = ratios[len(ratios) // 2] if ratios else float("nan")
    lines.insert(2, f"Same iteration counts in {same} of {compared} configurations. Time after / "
                    f"before: geometric mean {geo:.3f}, median {median:.3f}, range "
                    f"{ratios[0]:.2f} to {ratios[-1]:.2f}." if ratios else "Nothing to compare.")
    kinds = {(r.get("kind"), r.get("workload"), r.get("n")): r for r in before if "kind" in r}
    extra = []
    for r in after:
        b = kinds.get((r.get("kind"), r.get("workload"), r.get("n")))
        if b is None:
            continue
        if r["kind"] == "memory":
            extra.append(f"| peak memory decm-fast / monolithic, {r['workload']} {r['n']} x "
                         f"{r['n']} | {b['ratio']:.3f} | {r['ratio']:.3f} |")
        elif r["kind"] == "assembly":
            extra.append(f"| assembly scikit-fem / ours | {b['ratio']:.1f} | {r['ratio']:.1f} |")
        elif r["kind"] == "jit":
            extra.append(f"| first call, cold / warm cache (s) | {b['cold_s']:.1f} / "
                         f"{b['warm_s']:.1f} | {r['cold_s']:.1f} / {r['warm_s']:.1f} |")
    if extra:
        lines += ["", "| measure | before | after |", "|---|---|---|", *extra]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    name, a, b = sys.argv[1:4]
    with open(a) as fa, open(b) as fb:
        sys.stdout.write(compare(name, json.load(fa), json.load(fb)))
