#!/usr/bin/env bash
# Runs the benchmarks and prints a table; record results in bench/RESULTS.md.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
echo "commit $(git rev-parse --short HEAD 2>/dev/null || echo none), $(date -u +%F), $(nproc) cores"
"$BUILD/bin/bench_mesh_io" --benchmark_repetitions=1
