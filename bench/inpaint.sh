#!/usr/bin/env bash
# Inpainting benchmark (#6): cmp-facade images and the two largest well-observed rectified planes
# of castle-P19 and herz-jesu-P8, four kinds of holes each, every backend.
#   bench/inpaint.sh [OUT_DIR] [IMAGES]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
IMAGES=${2:-8}
dirs=()
for scene in castle-P19 herz-jesu-P8; do
  [[ -d "$OUT/$scene/debug" ]] || "$T" -q texture "../shared/datasets/$scene" --debug --out "$OUT/$scene"
  dirs+=("$OUT/$scene/debug")
done
"$BUILD/bin/bench_inpaint" --images "$IMAGES" --speed "${dirs[@]}"
