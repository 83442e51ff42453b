#!/usr/bin/env bash
# Runs the benchmarks and prints tables; record results in bench/RESULTS.md.
#   bench/run.sh            micro-benchmarks (mesh loading, renderer rays/s)
#   bench/run.sh synth      + wall time of `twintex synth` for the building and block presets
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
echo "commit $(git rev-parse --short HEAD 2>/dev/null || echo none), $(date -u +%F), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
"$BUILD/bin/bench_mesh_io"
"$BUILD/bin/bench_render"
echo
"$BUILD/bin/bench_lines"
if [[ "${1:-}" == synth ]]; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  printf '\n%-10s %10s\n' preset seconds
  for preset in facade building block; do
    start=$(date +%s.%N)
    "$BUILD/bin/twintex" -q synth --preset "$preset" --seed 1 --out "$tmp/$preset"
    end=$(date +%s.%N)
    printf '%-10s %10.1f\n' "$preset" "$(echo "$end - $start" | bc)"
    rm -rf "${tmp:?}/$preset"
  done
fi
