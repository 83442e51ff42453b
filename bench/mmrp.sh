#!/usr/bin/env bash
# MMRP against the other inpainting backends (#6's benchmark, bench/inpaint.sh) and its speed.
#   bench/mmrp.sh [OUT_DIR]
# 1. The benchmark (cmp-facade images the shipped model was not trained on, and the largest
#    rectified planes of castle-P19 and herz-jesu-P8): structure, telea, mmrp and mmrp-plain
#    (RePaint without MMNI) at a fast schedule (STEPS/JUMP/RESAMPLINGS, default 50/5/3).
# 2. Seconds per 512x512 hole (in a 1024x1024 facade) at the default schedule (250/10/10) and at
#    faster ones, and the quality of each on a subset (IMAGES_SUBSET images, four holes each).
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
STEPS=${STEPS:-50} JUMP=${JUMP:-5} RESAMPLINGS=${RESAMPLINGS:-3} IMAGES_SUBSET=${IMAGES_SUBSET:-1}
dirs=()
for scene in castle-P19 herz-jesu-P8; do
  [[ -d "$OUT/$scene/debug" ]] || "$T" -q texture "../shared/datasets/$scene" --debug --out "$OUT/$scene"
  dirs+=("$OUT/$scene/debug")
done
echo "## benchmark, mmrp at $STEPS/$JUMP/$RESAMPLINGS"
"$BUILD/bin/bench_inpaint" --images 8 --backends structure,telea,mmrp,mmrp-plain \
  --mmrp-steps "$STEPS" --mmrp-jump "$JUMP" --mmrp-resamplings "$RESAMPLINGS" "${dirs[@]}"

# A 1024x1024 facade with a 512x512 hole.
/usr/bin/python3 - "$OUT" <<'PY'
import sys, cv2, numpy as np
im = cv2.imread("../shared/datasets/cmp-facade/base/cmp_b0001.jpg")
im = cv2.resize(im, (1024, 1024), interpolation=cv2.INTER_CUBIC)
mask = np.full((1024, 1024), 255, np.uint8)
mask[256:768, 256:768] = 0
cv2.imwrite(sys.argv[1] + "/big.png", im)
cv2.imwrite(sys.argv[1] + "/big_mask.png", mask)
PY
echo "## speed: 512x512 hole in 1024x1024 (steps/jump/resamplings: seconds)"
for s in "250 10 10" "100 10 10" "50 5 3" "25 5 2"; do
  read -r st j r <<<"$s"
  line=$("$T" inpaint --image "$OUT/big.png" --mask "$OUT/big_mask.png" --out "$OUT/big_$st.png" \
    --backend mmrp --steps "$st" --jump-length "$j" --resamplings "$r" 2>&1 | tail -1)
  echo "$st/$j/$r: $line"
done
echo "## quality per schedule on $IMAGES_SUBSET image(s), four holes each"
for s in "250 10 10" "100 10 10" "50 5 3" "25 5 2"; do
  read -r st j r <<<"$s"
  echo "# $st/$j/$r"
  "$BUILD/bin/bench_inpaint" --images "$IMAGES_SUBSET" --backends mmrp --mmrp-steps "$st" \
    --mmrp-jump "$j" --mmrp-resamplings "$r" 2>/dev/null | tail -1
done
