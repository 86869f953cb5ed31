"""app/measure/process_memory.py: the peak resident memory of a process tree, against processes that
hold known amounts."""

import subprocess
import sys

import pytest

from app.measure import process_memory
from app.measure.bench.child_commands import run_child

pytestmark = pytest.mark.skipif(not process_memory.available(), reason="needs Linux /proc")

#: each of the three processes (a parent and the two children it starts) holds this much touched memory
HOLD_MIB = 120
HOLD = f"""
import subprocess, sys, time
block = bytearray({HOLD_MIB} * 2 ** 20)
for i in range(0, len(block), 4096):
    block[i] = 1
kids = [] if sys.argv[1:] else [subprocess.Popen([sys.executable, __file__, "child"]) for _ in range(2)]
time.sleep(1.5)
for kid in kids:
    kid.wait()
"""


#: what an interpreter holds beside its block, at most
INTERPRETER_MIB = 60


def test_the_tree_peak_counts_the_command_and_its_processes_and_nothing_else(tmp_path):
    """Three processes of 120 MiB each at once: the tree's peak is at least 3 x 120 MiB and at most that
    and three interpreters, whatever this process (pytest, which spawns it) holds."""
    script = tmp_path / "hold.py"
    script.write_text(HOLD)
    row = run_child([sys.executable, str(script)])
    assert row["rc"] == 0
    assert 3 * HOLD_MIB <= row["tree_rss_mib"] <= 3 * (HOLD_MIB + INTERPRETER_MIB)


def test_a_process_that_has_gone_holds_nothing():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    assert process_memory.tree_rss_bytes(proc.pid) == 0
