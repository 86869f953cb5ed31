# Sourced by the bench/run_gpu*.sh scripts after setting `out` (work folder) and `pack` (archive, or
# empty): creates the folder, starts run.log with the GPU's name, and defines `cap SECONDS CMD...`,
# which runs CMD under a time limit (SIGTERM: bench and the scripts write what they measured), logs
# its exit status and time, and packs the folder into the archive (the device returns at most 8
# files) so that a later step's cap or the call's own limit loses nothing finished before it.
# Also the sizes of the steps (m: the 960 x 960 table's side; w4 x h4: 4K; f: frames; tiny with
# SMALL=1, a check of a script on llvmpipe), `b`, the table bench command, and the scene lists.
mkdir -p "$out"
log="$out/run.log"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$log" 2>&1
cap() { local s=$1; shift; local t0=$SECONDS; timeout -s TERM "$s" "$@"; local rc=$?
        echo "rc=$rc after $((SECONDS - t0)) s (cap $s s): $*" >> "$log"
        pack_results; return $rc; }
pack_results() { [ -z "$pack" ] || tar czf "$pack" -C "$(dirname "$out")" "$(basename "$out")"; }
if [ "${SMALL:-0}" = 1 ]; then m=24; w4=32; h4=18; f=2; else m=960; w4=3840; h4=2160; f=10; fi
b="python3 -m app bench --frames $f --no-skips"
scenes=front,broccolis,cave,back
zooms=zoom-6,zoom-9,zoom-12
