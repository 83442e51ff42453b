#!/usr/bin/env bash
# Two twintex builds on the real scenes, timed alternately (old, new, old, new, ...) so that both
# see the same machine state: texture wall time and peak RSS (/usr/bin/time), default settings,
# held-out views excluded; the median of REPS runs each.
#   OLD=path/to/old/twintex bench/builds.sh [OUT_DIR] [SCENE...]
# (NEW defaults to this build's twintex; REPS to 3; scenes to castle-P19 herz-jesu-P8.)
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
shift || true
: "${OLD:?set OLD to the twintex of the build to compare with}"
NEW=${NEW:-$T}
REPS=${REPS:-3}
SCENES=("${@:-castle-P19 herz-jesu-P8}")
# shellcheck disable=SC2206
SCENES=(${SCENES[*]})
median() { sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
printf "%-14s %-5s %8s %9s\n" scene build seconds peakMB
for name in "${SCENES[@]}"; do
  dir=../shared/datasets/$name
  for rep in $(seq "$REPS"); do
    for build in old new; do
      bin=$OLD; [[ $build == new ]] && bin=$NEW
      rm -rf "$OUT/$name-$build"
      /usr/bin/time -f "%e %M" -o "$OUT/time" "$bin" -q texture "$dir" \
        --exclude-views "$dir/holdout.txt" --out "$OUT/$name-$build"
      echo "$(cat "$OUT/time")" >> "$OUT/$name-$build.times"
    done
  done
  for build in old new; do
    s=$(cut -d' ' -f1 "$OUT/$name-$build.times" | median)
    kb=$(cut -d' ' -f2 "$OUT/$name-$build.times" | median)
    printf "%-14s %-5s %8.2f %9.0f\n" "$name" "$build" "$s" "$(echo "$kb / 1024" | bc -l)"
  done
  rm -f "$OUT"/"$name"-*.times
done
