#!/usr/bin/env bash
# The GPU measurements of bench/results/, in priority order, each under its own time cap so that one
# device call brings back whatever finished; bench writes what it measured when its cap's SIGTERM
# arrives (marked "complete": false). Usage: bench/run_gpu.sh OUT_DIR
# accel3 / accel5 use the shipped riding factor (params.py); accel3@1 is the thesis' rule (k = 1).
# It writes 8 files (the device returns at most 8): all progress, stderr and exit codes go to run.log.
set -uo pipefail
out=${1:?usage: bench/run_gpu.sh OUT_DIR}
mkdir -p "$out"
log="$out/run.log"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$log" 2>&1
cap() { local s=$1; shift; timeout -s TERM "$s" "$@"; echo "rc=$? $*" >> "$log"; }
# 1. Table 6.1 with the skips (each skip timed on and off in the same run)
cap 100 python3 -m app bench --frames 10 --out "$out/table.json" > "$out/table.md" 2>> "$log"
# 2. the sweep: time against error, two scenes, shadows on; values nearest the defaults first
cap 120 python3 -m app bench --sweep --scenes front,cave --frames 5 --sweep-alpha 0.001,0.003,0.0003 \
  --sweep-steps 50,30,100 --sweep-iterations 10,6,14 --methods "classic,accel3,accel5" \
  --out "$out/sweep.json" --plot "$out/sweep.png" > "$out/sweep.md" 2>> "$log"
# 3. the stress run (cases, accel vs classic over 48 views with the reverse check, 7680x4320)
cap 40 python3 -m app stress --methods "accel3,accel5,accel3@1" --out "$out/stress.json" \
  > "$out/stress.md" 2>> "$log"
