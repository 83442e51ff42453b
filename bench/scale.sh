#!/usr/bin/env bash
# Memory and time at scale (docs/scale.md): the synthetic block (`synth --preset block --seed 1`,
# 153 planes, 150 photos of 3000x2000) and a block four times as large (`--buildings 32`), each
# textured one mode after the other in the same run:
#   default   the default budget (a quarter of the machine's memory, 1 to 2 GB)
#   memory1   --memory 1
#   unlimited --memory 64 (nothing binds: the reference for time and held-out figures)
#   mpi2      mpirun -np 2, --memory 1 per rank (when the build has MPI)
# Columns: wall seconds, peak RSS (MB, /usr/bin/time; for mpi2 the larger rank's), photo
# decodes (all ranks), planes whose texel the budget coarsened, planes the budget left
# unstitched (stitch_skipped: their overlay fits, stitching's buffers do not), held-out PSNR/SSIM
# (twintex eval, full resolution) and their differences to the unlimited run.
# Usage: bash bench/scale.sh [OUT]   (SCALE_SCENES="block block4", SCALE_MODES to choose;
# SCALE_REPS=N runs the modes N times, alternating, so that a slow spell of a shared machine
# shows as one outlying row instead of one mode's figure: compare medians).
set -euo pipefail
source "$(dirname "$0")/common.sh"
read -r -a SCENES <<< "${SCALE_SCENES:-block block4}"
read -r -a MODES <<< "${SCALE_MODES:-unlimited default memory1 mpi2}"
REPS=${SCALE_REPS:-1}
MPIRUN=$(command -v mpirun || true)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

printf "%-7s %-9s %8s %8s %8s %9s %10s %9s %9s %9s %9s\n" scene mode seconds peakMB decodes \
  coarsened unstitched evalPSNR evalSSIM dPSNR dSSIM
for name in "${SCENES[@]}"; do
  dir="$OUT/scenes/$name"
  extra=(); [[ $name == block4 ]] && extra=(--buildings 32)
  [[ -d "$dir" ]] || "$T" -q synth --preset block --seed 1 "${extra[@]}" --out "$dir" >&2
  for rep in $(seq "$REPS"); do
  for mode in "${MODES[@]}"; do
    run=(); memory=()
    case $mode in
      default) ;;
      memory1) memory=(--memory 1) ;;
      unlimited) memory=(--memory 64) ;;
      mpi2)
        [[ -n "$MPIRUN" ]] || continue
        run=("$MPIRUN" -np 2 --oversubscribe); memory=(--memory 1) ;;
      *) echo "unknown mode $mode" >&2; exit 2 ;;
    esac
    out="$OUT/$name/$mode"
    rm -rf "$out"; mkdir -p "$OUT/$name"
    start=$(date +%s.%N)
    /usr/bin/time -o "$OUT/$name/$mode.time" -f "%M" "${run[@]}" "$T" -q texture "$dir" \
      --exclude-views "$dir/holdout.txt" "${memory[@]}" --out "$out"
    secs=$(echo "$(date +%s.%N) - $start" | bc)
    "$T" -q eval "$dir" --model "$out/model.glb" --holdout "$dir/holdout.txt" \
      --out "$OUT/$name/eval-$mode.json" > /dev/null
    python3 - "$OUT/$name" "$name" "$mode" "$secs" <<'PY'
import json, os, sys
out, name, mode, secs = sys.argv[1:5]
r = json.load(open(f"{out}/{mode}/report.json"))
e = json.load(open(f"{out}/eval-{mode}.json"))["mean"]
# /usr/bin/time's KB; under mpirun it measures mpirun, so the ranks' own peaks count too.
peak = max(int(open(f"{out}/{mode}.time").read().split()[-1]) / 1024, r["peak_memory_mb"])
decodes = int(sum(r["mpi"]["photo_decodes_per_rank"]) if "mpi" in r else r["photo_decodes"])
coarsened = sum(p.get("texel_limited_by") == "memory" for p in r["planes"])
unstitched = sum(p.get("stitch_skipped") == "memory" for p in r["planes"])
d = ("n/a", "n/a")
ref = f"{out}/eval-unlimited.json"
if mode != "unlimited" and os.path.exists(ref):
    u = json.load(open(ref))["mean"]
    d = (f"{e['psnr'] - u['psnr']:+.3f}", f"{e['ssim'] - u['ssim']:+.4f}")
print(f"{name:<7} {mode:<9} {float(secs):8.1f} {peak:8.0f} {decodes:8d} {coarsened:9d} "
      f"{unstitched:10d} {e['psnr']:9.3f} {e['ssim']:9.4f} {d[0]:>9} {d[1]:>9}")
PY
  done
  done
done
