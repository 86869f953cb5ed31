#!/usr/bin/env bash
# One call's GPU measurements that complete the README's bench table (about 360 s; packed after
# every step, so a call cut short keeps what finished):
#   1. the deep zooms at 3840 x 2160 in double with shadows (double builds march shadow bundles),
#      with the double build's ceiling;
#   2. double against float at the front view, 960 x 960 with shadows;
#   3. 960 x 960: classic and accel3 x fragment and compute passes x trig-free and trig DE, shadows
#      on and off, with the ceiling probe;
#   4. 3840 x 2160 with shadows: classic and accel3 x plain, bundled and over-relaxed shadow rays;
#   5. the skips (each timed with and without it) at 3840 x 2160, broccolis and cave, accel3, shadows on;
#   6. the deep zooms at 3840 x 2160 without shadows (passes 1 and 2 alone), and at 960 x 960 with shadows.
# Usage: bench/run_gpu_tables2.sh WORK_DIR PACK.tgz. SMALL=1 runs the same steps at tiny sizes
# (a check of the script itself on llvmpipe).
set -uo pipefail
out=${1:?usage: bench/run_gpu_tables2.sh WORK_DIR PACK.tgz}
pack=${2:-}
source "$(dirname "$0")/gpu_steps.sh"
cap 45 $b --width $w4 --height $h4 --scenes $zooms --methods accel3 --passes compute --shadows on \
  --no-flip --out "$out/zoom-4k-shadows.json" > "$out/zoom-4k-shadows.md" 2>> "$log"
for p in float double; do
  cap 15 $b --width $m --height $m --scenes front --methods classic,accel3 --passes compute --shadows on --precision $p \
    --no-flip --no-ceiling --out "$out/front-$p-960.json" > "$out/front-$p-960.md" 2>> "$log"
done
cap 140 $b --width $m --height $m --scenes $scenes --methods classic,accel3 --passes fragment,compute --de auto,trig \
  --out "$out/table-960.json" > "$out/table-960.md" 2>> "$log"
cap 100 $b --width $w4 --height $h4 --scenes $scenes --methods classic,accel3 --passes compute --shadows on \
  --shadow-rays plain,bundles,relaxed --no-flip --no-ceiling --out "$out/table-4k.json" > "$out/table-4k.md" 2>> "$log"
cap 40 python3 -m app bench --frames $f --width $w4 --height $h4 --scenes broccolis,cave --methods accel3 \
  --passes compute --shadows on --no-flip --no-ceiling --out "$out/skips-4k.json" > "$out/skips-4k.md" 2>> "$log"
cap 30 $b --width $w4 --height $h4 --scenes $zooms --methods accel3 --passes compute --shadows off \
  --no-flip --no-ceiling --out "$out/zoom-4k-noshadows.json" > "$out/zoom-4k-noshadows.md" 2>> "$log"
cap 25 $b --width $m --height $m --scenes $zooms --methods classic,accel3 --passes compute --shadows on \
  --no-flip --no-ceiling --out "$out/zoom-960-shadows.json" > "$out/zoom-960-shadows.md" 2>> "$log"
echo done >> "$log"; pack_results
