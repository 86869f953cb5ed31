#!/usr/bin/env bash
# bench/run_gpu_session3.sh cut short for a call with little device time left, in priority
# order: the 960 x 960 table (classic and accel3 x fragment and compute passes, trig-free DE, shadows
# on and off, the ceiling), the 3840 x 2160 deep zooms with plain and bundled shadow rays, the
# 3840 x 2160 benchmark views with shadows, double against float at the front view, the lockstep
# counts and pass floors, and the shadow-ray accelerations at
# 960 x 960 (about 265 s in all: a shorter call keeps the steps before its limit). Same file
# names, so bench/targets.py reads either (the
# 960 table has the trig-free DE only here, so no rows against the thesis' trig path).
# Usage: bench/run_gpu_quick.sh WORK_DIR PACK.tgz
set -uo pipefail
out=${1:?usage: bench/run_gpu_quick.sh WORK_DIR PACK.tgz}
pack=${2:-}
source "$(dirname "$0")/gpu_steps.sh"
cap 80 $b --scenes $scenes --methods classic,accel3 --passes fragment,compute \
  --out "$out/table-960.json" > "$out/table-960.md" 2>> "$log"
cap 45 $b --width 3840 --height 2160 --scenes zoom-6,zoom-9,zoom-12 --methods accel3 --passes compute --shadows on \
  --shadow-rays plain,bundles --no-flip --no-ceiling --out "$out/zoom-4k-shadows.json" > "$out/zoom-4k-shadows.md" 2>> "$log"
cap 30 $b --width 3840 --height 2160 --scenes $scenes --methods classic,accel3 --passes compute --shadows on \
  --no-flip --no-ceiling --out "$out/table-4k.json" > "$out/table-4k.md" 2>> "$log"
for p in float double; do
  cap 12 $b --scenes front --methods classic,accel3 --passes compute --shadows on --precision $p \
    --no-flip --no-ceiling --out "$out/front-$p-960.json" > "$out/front-$p-960.md" 2>> "$log"
done
cap 45 python3 bench/lockstep_counts.py "$out/lockstep-960.json" 960 > "$out/lockstep-960.md" 2>> "$log"
cap 40 $b --scenes $scenes --methods classic,accel3 --passes compute --shadows on \
  --shadow-rays plain,riding,bundles,relaxed --no-flip --no-ceiling --out "$out/shadow-rays-960.json" > "$out/shadow-rays-960.md" 2>> "$log"
echo done >> "$log"; pack_results
