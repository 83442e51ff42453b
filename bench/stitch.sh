#!/usr/bin/env bash
# Line-guided stitching (#5) against the overlay of #4 (stitch.enabled: false), same build:
# texture time and held-out eval on the real scenes, plus per-plane gt figures on the
# synthetic building with calibration noise.   bench/stitch.sh [OUT_DIR]
# edgeShift: true edges to the same output edges, gt texels; shiftOut: the same in the output's
# texels; facadeOut: shiftOut over the walls only (no roofs, no ground); perEdge: shiftOut over
# the edge texels found, all planes pooled (a plane weighs what it has); lines / straightRMS /
# within: lines >= 200 px in the textures, their mean RMS from straight (px), % within 0.5 px;
# truthLines / truthWithin (scenes with gt/): the truth's straight long lines the output shows
# (found/of) and % of those within 0.5 px RMS (eval's truth-referenced measure, no floor);
# worstPlane: the largest loss of gt PSNR on one plane against the overlay (dB).
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
# overlay: issue #4's result (no stitching, no occluder check); no-occl: stitched without the
# occluder check (views/occluders, not in the paper), for what each part brings.
printf 'stitch:\n  enabled: false\nviews:\n  occluders: false\n' > "$OUT/overlay.yaml"
printf 'views:\n  occluders: false\n' > "$OUT/no-occl.yaml"
[[ -d "$OUT/building" ]] || "$T" -q synth --preset building --seed 1 --pose-noise 0.3,0.05 --out "$OUT/building"
printf "%-14s %-9s %8s %9s %8s %9s %9s %10s %9s %9s %8s %6s %9s %7s %10s %11s %10s\n" scene mode seconds heldPSNR heldSSIM gtPSNR gtSSIM edgeShift shiftOut facadeOut perEdge lines straightRMS within truthLines truthWithin worstPlane
for scene in building ../shared/datasets/castle-P19 ../shared/datasets/herz-jesu-P8; do
  name=$(basename "$scene")
  dir=$scene; [[ $name == building ]] && dir="$OUT/building"
  gt=(); [[ -d "$dir/gt" ]] && gt=(--gt "$dir/gt")
  for mode in overlay no-occl stitched; do
    cfg=(); [[ $mode != stitched ]] && cfg=(--config "$OUT/$mode.yaml")
    rm -rf "$OUT/$name-$mode"
    start=$(date +%s.%N)
    "$T" -q texture "$dir" --exclude-views "$dir/holdout.txt" "${cfg[@]}" --out "$OUT/$name-$mode"
    end=$(date +%s.%N)
    "$T" -q eval "$dir" --model "$OUT/$name-$mode/model.glb" --holdout "$dir/holdout.txt" "${gt[@]}" \
      --out "$OUT/$name-$mode.json" > /dev/null
    /usr/bin/env python3 - "$OUT/$name-$mode.json" "$name" "$mode" "$(echo "$end - $start" | bc)" \
      "$OUT/$name-overlay.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); p = j.get("planes_mean", {}); fm = j.get("facades_mean", {})
base = {q["plane"]: q["psnr"] for q in json.load(open(sys.argv[5])).get("planes", [])}
losses = [base[q["plane"]] - q["psnr"] for q in j.get("planes", [])
          if q["psnr"] is not None and base.get(q["plane"]) is not None]
worst = max(losses) if losses and sys.argv[3] != "overlay" else None
t = j.get("truth_lines")
f = lambda v, d=2: "n/a" if v is None else f"{v:.{d}f}"
print(f"{sys.argv[2]:<14} {sys.argv[3]:<9} {float(sys.argv[4]):8.1f} {f(j['mean']['psnr']):>9} {f(j['mean']['ssim'],4):>8} "
      f"{f(p.get('psnr')):>9} {f(p.get('ssim'),4):>9} {f(p.get('edge_shift_texels')):>10} "
      f"{f(p.get('edge_shift_output_texels')):>9} {f(fm.get('edge_shift_output_texels')):>9} "
      f"{f(p.get('edge_shift_output_texels_per_edge')):>8} {j['texture_lines']['lines']:>6} "
      f"{f(j['texture_lines']['rms_mean_px'],3):>9} {f(100 * (j['texture_lines']['straight_fraction'] or 0), 1):>7} "
      f"{(str(t['lines']) + '/' + str(t['truth_lines'])) if t else 'n/a':>10} "
      f"{f(100 * t['straight_fraction'], 1) if t and t['straight_fraction'] is not None else 'n/a':>11} "
      f"{f(worst):>10}")
PY
  done
done
