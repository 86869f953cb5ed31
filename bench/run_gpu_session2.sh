#!/usr/bin/env bash
# The second call of this session (about 180 s of caps): the 960 x 960 compute table again with the
# timer fix (every row on the GPU clock), where shadow bundles change the image (darker / lighter),
# and the 4K compute table with shadows. Usage: bench/run_gpu_session2.sh WORK_DIR PACK.tgz
set -uo pipefail
out=${1:?usage: bench/run_gpu_session2.sh WORK_DIR PACK.tgz}
pack=${2:?}
source "$(dirname "$0")/gpu_steps.sh"
cap 75 python3 -m app bench --frames 10 --scenes front,broccolis,cave,back --methods classic,accel3,accel5 --passes compute \
  --no-skips --out "$out/table.json" > "$out/table.md" 2>> "$log"
cap 30 python3 bench/bundles_diff.py 960 > "$out/bundles-diff.md" 2>> "$log"
cap 60 python3 -m app bench --frames 10 --width 3840 --height 2160 --scenes front,broccolis,cave,back --methods classic,accel3 \
  --passes compute --shadows on --no-flip --no-skips --no-ceiling --out "$out/table-4k.json" > "$out/table-4k.md" 2>> "$log"
echo done >> "$log"; pack_results
