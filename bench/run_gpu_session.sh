#!/usr/bin/env bash
# This session's GPU measurements in priority order, each under its own time cap (about 500 s in all):
# shadow bundles against plain shadow rays (bench/bundles_gpu.py), the 960 x 960 compute table with the
# clock re-timing and the iteration ceiling, every double program variant compiled on this driver,
# the refined hits' cost (--ao de --refine-hits against the default), and animate's fps with writer threads.
# Usage: bench/run_gpu_session.sh WORK_DIR PACK.tgz (WORK_DIR packed into PACK.tgz after every step).
set -uo pipefail
out=${1:?usage: bench/run_gpu_session.sh WORK_DIR PACK.tgz}
pack=${2:?}
source "$(dirname "$0")/gpu_steps.sh"
git log -1 --format='commit %H %cd' >> "$log" 2>&1 || true
cap 150 python3 bench/bundles_gpu.py "$out/bundles" > "$out/bundles.txt" 2>> "$log"
cap 110 python3 -m app bench --frames 10 --scenes front,broccolis,cave,back --methods classic,accel3,accel5 --passes compute \
  --no-skips --out "$out/table.json" > "$out/table.md" 2>> "$log"
cap 110 python3 bench/double_compile.py "$out/compile" > "$out/compile.txt" 2>> "$log"
for refine in no-refine-hits refine-hits; do
  ao=$([ $refine = refine-hits ] && echo de || echo steps)
  cap 40 python3 -m app bench --frames 10 --scenes front,broccolis,cave,back --methods classic,accel3 --passes compute \
    --shadows on --no-flip --no-skips --no-ceiling --ao $ao --$refine --out "$out/refine-$refine.json" \
    > "$out/refine-$refine.md" 2>> "$log"
done
cap 50 bash bench/run_animate_gpu.sh "$out/animate"
echo done >> "$log"; pack_results
