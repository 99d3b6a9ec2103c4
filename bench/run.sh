#!/usr/bin/env bash
# The benchmark suite in one command: bench/results/{table.md, error_vs_time.png,
# results.json, benchmark.json}. DECM_BENCH_MAX=16 limits the grid sizes for a quick run.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
mkdir -p bench/results
.venv/bin/python -m pytest bench -q -p no:randomly --benchmark-json=bench/results/benchmark.json \
    --benchmark-columns=min,max --benchmark-sort=name "$@"
