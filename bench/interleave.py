"""Key configurations timed on a base checkout and on this tree in turns, each solve in a
fresh process (``bench/child.py`` of each tree), the best of several rounds: a comparison
that a busy machine's drift over a long suite does not bias.

    python bench/interleave.py BASE_CHECKOUT [ROUNDS] >> compare.md
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
CONFIGS = [("periodic", 32, "decm-fast", "1e-8"), ("random", 32, "decm-fast", "1e-8"),
           ("touching", 32, "decm-fast", "1e-8"), ("periodic", 16, "decm", "1e-8"),
           ("periodic", 32, "monolithic", "1e-8"), ("touching", 16, "decm-direct", "1e-8")]


def run(root: Path, config) -> dict:
    env = dict(os.environ, PYTHONPATH=str(root))
    p = subprocess.run([sys.executable, "bench/child.py", *map(str, config)], cwd=root, env=env,
                       capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main():
    base = Path(sys.argv[1]).resolve()
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    best: dict = {}
    for _ in range(rounds):
        for config in CONFIGS:
            for name, root in (("before", base), ("after", HERE)):
                r = run(root, config)
                key = (config, name)
                if key not in best or r["total"] < best[key]["total"]:
                    best[key] = r
    print(f"\nInterleaved: each configuration solved before, after, before, after ... in fresh "
          f"processes, best of {rounds}:\n")
    print("| workload | n | method | tol | iterations before / after | time before / after (s) "
          "| after / before |")
    print("|---|---|---|---|---|---|---|")
    for config in CONFIGS:
        b, a = best[(config, "before")], best[(config, "after")]
        print(f"| {config[0]} | {config[1]} | {config[2]} | {config[3]} | {b['iterations']} / "
              f"{a['iterations']} | {b['total']:.3f} / {a['total']:.3f} | "
              f"{a['total'] / b['total']:.2f} |")


if __name__ == "__main__":
    main()
