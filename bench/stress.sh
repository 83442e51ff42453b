#!/usr/bin/env bash
# The paper's stress test (#6): the synthetic building textured from a random 25 % of its
# views (seed 1) against all of them; every texel must be filled. Held-out views as usual.
#   bench/stress.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
S="$OUT/building"
[[ -d "$S" ]] || "$T" -q synth --preset building --seed 1 --out "$S"
# 25 % of the views that are not held out, drawn with seed 1; the rest are excluded too.
ls "$S/images" | grep -vxF -f <(awk '{print $1}' "$S/holdout.txt") | sort > "$OUT/candidates.txt"
awk 'BEGIN { srand(1) } { print rand() "\t" $0 }' "$OUT/candidates.txt" | sort -k1,1 | cut -f2 > "$OUT/shuffled.txt"
n=$(wc -l < "$OUT/shuffled.txt"); keep=$(( (n + 3) / 4 ))
{ cat "$S/holdout.txt"; tail -n +$((keep + 1)) "$OUT/shuffled.txt"; } > "$OUT/excluded-25.txt"
echo "views: $n not held out, $keep used in the 25 % run"
printf "%-8s %8s %9s %8s %9s %8s %9s %12s %10s\n" run seconds heldPSNR heldSSIM gtPSNR gtSSIM textured unseenPlanes unfilled
for run in full 25; do
  ex="$S/holdout.txt"; [[ $run == 25 ]] && ex="$OUT/excluded-25.txt"
  rm -rf "$OUT/$run"
  start=$(date +%s.%N)
  "$T" -q texture "$S" --exclude-views "$ex" --out "$OUT/$run"
  end=$(date +%s.%N)
  "$T" -q eval "$S" --model "$OUT/$run/model.glb" --holdout "$S/holdout.txt" --gt "$S/gt" --out "$OUT/$run.json" > /dev/null
  /usr/bin/env python3 - "$OUT/$run.json" "$OUT/$run/report.json" "$run" "$(echo "$end - $start" | bc)" <<'PY'
import json, sys
e = json.load(open(sys.argv[1])); r = json.load(open(sys.argv[2]))
unseen = sum(1 for p in r["planes"] if "selected" not in p or not p["selected"])
unfilled = sum(p.get("inpaint", {}).get("unobserved_texels", 0) - p.get("inpaint", {}).get("filled_texels", 0) for p in r["planes"])
pm = e["planes_mean"]
print(f"{sys.argv[3]:<8} {float(sys.argv[4]):8.1f} {e['mean']['psnr']:9.2f} {e['mean']['ssim']:8.4f} {pm['psnr']:9.2f} "
      f"{pm['ssim']:8.4f} {100*pm['textured_fraction']:8.1f}% {unseen:12d} {unfilled:10d}")
PY
done
