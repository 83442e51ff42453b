#!/usr/bin/env bash
# MMRP against the other inpainting backends (#6's benchmark, bench/inpaint.sh) and its speed.
#   bench/mmrp.sh [OUT_DIR]      (IMAGES=4 STEPS=50 JUMP=5 RESAMPLINGS=3 PLANES=0)
# 1. Seconds per 512x512 hole (in a 1024x1024 facade, cmp_b0001 enlarged) at the default
#    schedule (250/10/10) and faster ones, with PSNR and SSIM in the hole against the truth.
# 2. The benchmark on IMAGES cmp-facade images the shipped model was not trained on, four holes
#    each: structure, telea, mmrp and mmrp-plain (RePaint without MMNI) at STEPS/JUMP/RESAMPLINGS.
#    PLANES=1 adds the largest rectified planes of castle-P19 and herz-jesu-P8 (about 3000x1000
#    texels: many windows per hole, tens of minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
IMAGES=${IMAGES:-4} STEPS=${STEPS:-50} JUMP=${JUMP:-5} RESAMPLINGS=${RESAMPLINGS:-3}
/usr/bin/python3 - "$OUT" <<'PY'
import sys, cv2, numpy as np
im = cv2.imread("../shared/datasets/cmp-facade/base/cmp_b0001.jpg")
im = cv2.resize(im, (1024, 1024), interpolation=cv2.INTER_CUBIC)
mask = np.full((1024, 1024), 255, np.uint8)
mask[256:768, 256:768] = 0
cv2.imwrite(sys.argv[1] + "/big.png", im)
cv2.imwrite(sys.argv[1] + "/big_mask.png", mask)
PY
echo "## 512x512 hole in 1024x1024: schedule, seconds, PSNR / SSIM in the hole"
for s in "250 10 10" "100 10 10" "50 5 3" "25 5 2" structure; do
  read -r st j r <<<"$s"
  if [[ $st == structure ]]; then
    line=$("$T" inpaint --image "$OUT/big.png" --mask "$OUT/big_mask.png" \
      --out "$OUT/big_$st.png" 2>&1 | tail -1)
  else
    line=$("$T" inpaint --image "$OUT/big.png" --mask "$OUT/big_mask.png" \
      --out "$OUT/big_$st.png" --backend mmrp --steps "$st" --jump-length "$j" \
      --resamplings "$r" 2>&1 | tail -1)
  fi
  score=$(/usr/bin/python3 - "$OUT/big.png" "$OUT/big_$st.png" <<'PY'
import sys, cv2, numpy as np
from skimage.metrics import structural_similarity
a, b = (cv2.imread(f)[256:768, 256:768].astype(np.float64) for f in sys.argv[1:3])
psnr = 10 * np.log10(255 ** 2 / np.mean((a - b) ** 2))
ssim = structural_similarity(a, b, channel_axis=2, data_range=255)
print(f"{psnr:.2f} / {ssim:.4f}")
PY
)
  echo "$s: $score; $line"
done
dirs=()
if [[ ${PLANES:-0} == 1 ]]; then
  for scene in castle-P19 herz-jesu-P8; do
    [[ -d "$OUT/$scene/debug" ]] ||
      "$T" -q texture "../shared/datasets/$scene" --debug --out "$OUT/$scene"
    dirs+=("$OUT/$scene/debug")
  done
fi
echo "## benchmark: $IMAGES images, mmrp at $STEPS/$JUMP/$RESAMPLINGS"
"$BUILD/bin/bench_inpaint" --images "$IMAGES" --backends structure,telea,mmrp,mmrp-plain \
  --mmrp-steps "$STEPS" --mmrp-jump "$JUMP" --mmrp-resamplings "$RESAMPLINGS" "${dirs[@]}"
