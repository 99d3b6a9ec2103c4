#!/usr/bin/env bash
# The benchmark suite on a base revision and then on this working tree, one after the other
# on this machine, then key configurations of both in turns (bench/interleave.py), and
# their comparison in bench/results/compare.md:
#   bash bench/compare.sh BASE_REVISION [pytest options]
# DECM_BENCH_MAX=16 limits the grid sizes for a quick run.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)
base=${1:?usage: bash bench/compare.sh BASE_REVISION [pytest options]}
shift
bash scripts/setup.sh
tmp=$(mktemp -d)
trap 'git -C "$root" worktree remove --force "$tmp/base" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
git worktree add --detach "$tmp/base" "$base" >/dev/null
# the base runs from its own checkout, with this environment's dependencies; a base older
# than the checkout import gets its kernels and scenes where an install would put them
for d in kernels scenes; do
  [ -e "$tmp/base/decm_fast/$d" ] || ln -s "../$d" "$tmp/base/decm_fast/$d"
done
echo "compare: benchmarks of $base"
(cd "$tmp/base" && mkdir -p bench/results && PYTHONPATH="$tmp/base" "$root/.venv/bin/python" \
    -m pytest bench -q -p no:randomly -p no:cacheprovider \
    --benchmark-json=bench/results/benchmark.json "$@")
echo "compare: benchmarks of the working tree"
bash bench/run.sh "$@"
.venv/bin/python bench/compare.py "$base" "$tmp/base/bench/results/results.json" \
    bench/results/results.json > bench/results/compare.md
echo "compare: key configurations, interleaved"
.venv/bin/python bench/interleave.py "$tmp/base" >> bench/results/compare.md
cat bench/results/compare.md
