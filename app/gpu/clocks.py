"""The GPU's SM clock as nvidia-smi reports it, read after every timed configuration: an idle H100
drops to 375-450 MHz from 1980 MHz and takes a few tenths of a second of work to come back
(bench/results/2026-12-15-h100-3/alternate.md), so a time is read together with the clock it ran at,
and app/gpu/frame_timing.py times a configuration again when the clock was low."""

from __future__ import annotations

import shutil
import subprocess


def sm_clocks() -> tuple[float, float] | None:
    """(current, maximum) SM clock of the first GPU in MHz; None without nvidia-smi (llvmpipe, other
    vendors) or when it reports no number."""
    exe = shutil.which("nvidia-smi")
    if exe is None:
        return None
    try:
        out = subprocess.run([exe, "--query-gpu=clocks.sm,clocks.max.sm", "--format=csv,noheader,nounits"],
                             capture_output=True, text=True, timeout=5).stdout
        current, maximum = (float(x) for x in out.splitlines()[0].split(","))
        return current, maximum
    except (OSError, subprocess.SubprocessError, ValueError, IndexError):
        return None
