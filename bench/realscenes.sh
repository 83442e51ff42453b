#!/usr/bin/env bash
# The acceptance bench of the whole pipeline: held-out photos of real scenes (and of synthetic
# scenes made to look like real ones: a proxy off by decimetres, or noisy poses) against the
# textured proxy, for the default configuration, the same build with stitching off, and the
# frontal-view baseline of ../shared/tools/texeval. Each scored by `twintex eval` (full
# resolution) and by texeval (the independent evaluator, half resolution).
#   bench/realscenes.sh [OUT_DIR] [SCENE_NAME...]   (default: every scene below)
# Columns: seconds = texture time; eval/texeval PSNR and SSIM over the proxy's mask (untextured
# = black); cov = texeval coverage; gtPSNR = twintex eval's per-plane gt PSNR where the scene has
# gt/ (with --proxy-error the gt planes are the truth seen onto planes that are off, a
# diagnostic: docs/synth.md); truthLines = the truth's long straight lines the texture shows
# (found/of) and the % of those within 0.5 px of straight (twintex eval, scenes with gt/);
# heldLines = the held-out photos' long single straight edges (>= 200 px) found in the renders
# (found/of) and the % of those within 0.5 px of straight (twintex eval, every scene: a seam
# between misaligned photos breaks them).
# The frontal baseline of a scene is kept in OUT and reused (it depends only on the scene).
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
shift || true
PY=/usr/bin/python3
TEXEVAL=../shared/tools/texeval
$PY -c 'import numpy, cv2, skimage, scipy' 2>/dev/null || {
  echo "realscenes.sh: texeval needs python3-numpy python3-opencv python3-skimage python3-scipy" \
    "(apt-get install them)" >&2; exit 2; }
ALL=(castle-P19 herz-jesu-P8 building-perr1 building-perr2 building-pose)
SCENES=("${@:-${ALL[@]}}")
printf 'stitch:\n  enabled: false\n' > "$OUT/stitch-off.yaml"

scene_dir() {
  case $1 in
    building-perr1) echo "$OUT/scenes/$1"; synth "$1" --proxy-error 0.15 --seed 1 ;;
    building-perr2) echo "$OUT/scenes/$1"; synth "$1" --proxy-error 0.15 --seed 2 ;;
    building-pose) echo "$OUT/scenes/$1"; synth "$1" --pose-noise 0.3,0.05 --seed 1 ;;
    *) echo "../shared/datasets/$1" ;;
  esac
}
synth() {
  local name=$1; shift
  [[ -d "$OUT/scenes/$name" ]] || "$T" -q synth --preset building "$@" --out "$OUT/scenes/$name" >&2
}

printf "%-15s %-10s %8s %9s %8s %9s %8s %9s %6s %9s %11s %11s\n" scene mode seconds evalPSNR \
  evalSSIM texPSNR texSSIM gtPSNR cov photoTex truthLines heldLines
for name in "${SCENES[@]}"; do
  dir=$(scene_dir "$name")
  views=$(grep -v '^\s*$' "$dir/holdout.txt" | paste -sd,)
  gt=(); [[ -d "$dir/gt" ]] && gt=(--gt "$dir/gt")
  mkdir -p "$OUT/$name"
  # The frontal-view baseline, from the training photos only.
  if [[ ! -f "$OUT/$name/frontal/baseline.obj" ]]; then
    $PY $TEXEVAL/frontal_baseline.py --sparse "$dir/sparse" --photos "$dir/images" \
      --mesh "$dir/proxy.ply" --images $(ls "$dir/images" | grep -vxFf "$dir/holdout.txt") \
      --out "$OUT/$name/frontal" > "$OUT/$name/frontal.log" 2>&1
  fi
  declare -A secs=()
  for mode in default stitch-off; do
    cfg=(); [[ $mode == stitch-off ]] && cfg=(--config "$OUT/stitch-off.yaml")
    rm -rf "$OUT/$name/$mode"
    start=$(date +%s.%N)
    "$T" -q texture "$dir" --exclude-views "$dir/holdout.txt" "${cfg[@]}" --out "$OUT/$name/$mode"
    secs[$mode]=$(echo "$(date +%s.%N) - $start" | bc)
  done
  models=()
  for mode in default stitch-off; do
    "$T" -q eval "$dir" --model "$OUT/$name/$mode/model.glb" --holdout "$dir/holdout.txt" \
      "${gt[@]}" --out "$OUT/$name/eval-$mode.json" > /dev/null
    models+=(--model "$mode=$OUT/$name/$mode/model.obj")
  done
  "$T" -q eval "$dir" --model "$OUT/$name/frontal/baseline.obj" --holdout "$dir/holdout.txt" \
    "${gt[@]}" --out "$OUT/$name/eval-frontal.json" > /dev/null
  rm -rf "$OUT/$name/texeval"
  $PY $TEXEVAL/texeval.py eval --sparse "$dir/sparse" --photos "$dir/images" --proxy "$dir/proxy.ply" \
    --views "$views" "${models[@]}" --model "frontal=$OUT/$name/frontal/baseline.obj" \
    --out "$OUT/$name/texeval" > "$OUT/$name/texeval.log" 2>&1
  for mode in default stitch-off frontal; do
    $PY - "$OUT/$name" "$name" "$mode" "${secs[$mode]:-}" <<'PY'
import json, os, sys
out, name, mode, secs = sys.argv[1:5]
e = json.load(open(f"{out}/eval-{mode}.json"))
t = json.load(open(f"{out}/texeval/results.json"))["mean"][mode]["full"]
photo = "n/a"
rep = f"{out}/{mode}/report.json"
if os.path.exists(rep):
    planes = json.load(open(rep))["planes"]
    area = sum(p.get("area", 0) for p in planes)
    if area > 0 and all("photo_textured_fraction" in p for p in planes):
        photo = "%.3f" % (sum(p["photo_textured_fraction"] * p.get("area", 0) for p in planes) / area)
f = lambda v, d=2: "n/a" if v is None else f"{v:.{d}f}"
gt = e.get("planes_mean", {}).get("psnr")
def lines_of(tl):
    return "n/a" if not tl else "%d/%d %s%%" % (tl["lines"], tl["truth_lines"],
        f(100 * tl["straight_fraction"], 0) if tl.get("straight_fraction") is not None else "n/a")
lines, held = lines_of(e.get("truth_lines")), lines_of(e.get("held_out_lines"))
print(f"{name:<15} {mode:<10} {f(float(secs), 1) if secs else 'n/a':>8} {f(e['mean']['psnr']):>9} "
      f"{f(e['mean']['ssim'], 4):>8} {f(t['psnr']):>9} {f(t['ssim'], 4):>8} {f(gt):>9} "
      f"{f(t['coverage'], 3):>6} {photo:>9} {lines:>11} {held:>11}")
PY
  done
  unset secs
done
