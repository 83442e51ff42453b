#!/usr/bin/env bash
# Inpainting benchmark (#6): cmp-facade images and the two largest well-observed rectified planes
# of castle-P19 and herz-jesu-P8, four kinds of holes each, every backend.
#   bench/inpaint.sh [OUT_DIR] [IMAGES]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
OUT=${1:-$(mktemp -d)}
IMAGES=${2:-8}
mkdir -p "$OUT"
echo "commit $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores"
dirs=()
for scene in castle-P19 herz-jesu-P8; do
  [[ -d "$OUT/$scene/debug" ]] || "$BUILD/bin/twintex" -q texture "../shared/datasets/$scene" --debug --out "$OUT/$scene"
  dirs+=("$OUT/$scene/debug")
done
"$BUILD/bin/bench_inpaint" --images "$IMAGES" --speed "${dirs[@]}"
