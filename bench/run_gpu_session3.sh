#!/usr/bin/env bash
# One call's GPU measurements for the README's bench table, in priority order, each under its own
# time cap (about 495 s in all; packed after every step, so a call cut short keeps what finished):
#   1. 960 x 960: classic and accel3 x fragment and compute passes x trig-free and trig DE, shadows
#      on and off, with the ceiling probe (the table of issue 10's targets);
#   2. 3840 x 2160 with shadows: classic and accel3 x plain, bundled and over-relaxed shadow rays;
#   3. 3840 x 2160 deep zooms in double with shadows, plain and bundled shadow rays;
#   4. double against float at the front view, 960 x 960 with shadows;
#   5. DE evaluations in lockstep (warps of 32) per pass, GPU ms per pass and each pass's floor
#      (its longest march at one DE evaluation's latency), 960 x 960 (bench/lockstep_counts.py);
#   6. double shadow rays with and without their float tail, against float (bench/double_gpu.py tail);
#   7. 960 x 960, compute, shadows on: plain, riding, bundled and over-relaxed shadow rays, classic and accel3;
#   8. where riding, bundled and over-relaxed shadow rays change the image (darker / lighter pixels), 960 x 960;
#   9. the deep zooms at 3840 x 2160 without shadows, and at 960 x 960 with.
# Usage: bench/run_gpu_session3.sh WORK_DIR PACK.tgz. SMALL=1 runs the same steps at tiny sizes
# (a check of the script itself on llvmpipe).
set -uo pipefail
out=${1:?usage: bench/run_gpu_session3.sh WORK_DIR PACK.tgz}
pack=${2:-}
source "$(dirname "$0")/gpu_steps.sh"
cap 150 $b --width $m --height $m --scenes $scenes --methods classic,accel3 --passes fragment,compute --de auto,trig \
  --out "$out/table-960.json" > "$out/table-960.md" 2>> "$log"
cap 45 $b --width $w4 --height $h4 --scenes $scenes --methods classic,accel3 --passes compute --shadows on \
  --shadow-rays plain,bundles,relaxed --no-flip --no-ceiling --out "$out/table-4k.json" > "$out/table-4k.md" 2>> "$log"
cap 45 $b --width $w4 --height $h4 --scenes $zooms --methods accel3 --passes compute --shadows on \
  --shadow-rays plain,bundles --no-flip --no-ceiling --out "$out/zoom-4k-shadows.json" > "$out/zoom-4k-shadows.md" 2>> "$log"
for p in float double; do
  cap 15 $b --width $m --height $m --scenes front --methods classic,accel3 --passes compute --shadows on --precision $p \
    --no-flip --no-ceiling --out "$out/front-$p-960.json" > "$out/front-$p-960.md" 2>> "$log"
done
cap 45 python3 bench/lockstep_counts.py "$out/lockstep-960.json" $m > "$out/lockstep-960.md" 2>> "$log"
cap 50 python3 bench/double_gpu.py "$out/double" --size $m --big ${w4}x${h4} --frames $f --steps tail > /dev/null 2>> "$log"
cap 45 $b --width $m --height $m --scenes $scenes --methods classic,accel3 --passes compute --shadows on \
  --shadow-rays plain,riding,bundles,relaxed --no-flip --no-ceiling --out "$out/shadow-rays-960.json" > "$out/shadow-rays-960.md" 2>> "$log"
cap 30 python3 bench/bundles_diff.py $m > "$out/shadow-rays-diff.md" 2>> "$log"
cap 30 $b --width $w4 --height $h4 --scenes $zooms --methods accel3 --passes compute --shadows off \
  --no-flip --no-ceiling --out "$out/zoom-4k-noshadows.json" > "$out/zoom-4k-noshadows.md" 2>> "$log"
cap 20 $b --width $m --height $m --scenes zoom-9,zoom-12 --methods accel3 --passes compute --shadows on \
  --shadow-rays plain,bundles --no-flip --no-ceiling --out "$out/zoom-960-shadows.json" > "$out/zoom-960-shadows.md" 2>> "$log"
echo done >> "$log"; pack_results
