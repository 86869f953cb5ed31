"""The peak resident memory of a process and all its descendants (Linux /proc), sampled while it runs:
what a command that starts worker processes (`mandelbulb mesh`'s marching cubes) holds in all. os.wait4's
ru_maxrss gives only the largest single process of the tree. The sum counts a page shared by several
processes once per process, so it is an upper bound on the memory the tree holds."""

from __future__ import annotations

import os
import threading
from pathlib import Path

PROC = Path("/proc")
#: seconds between samples
INTERVAL_S = 0.05


def _parents() -> dict[int, int]:
    """pid -> parent pid of every process /proc lists now."""
    parents = {}
    for entry in PROC.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue                      # gone meanwhile
        # "pid (comm) state ppid ...": comm may hold spaces and parentheses, so split after the last ")"
        parents[int(entry.name)] = int(stat[stat.rindex(")") + 2:].split()[1])
    return parents


def tree_rss_bytes(pid: int) -> int:
    """Resident bytes of `pid` and its descendants now (0 once it has gone)."""
    parents = _parents()
    children: dict[int, list[int]] = {}
    for child, parent in parents.items():
        children.setdefault(parent, []).append(child)
    page = os.sysconf("SC_PAGE_SIZE")
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        todo.extend(children.get(p, ()))
        try:
            total += int((PROC / str(p) / "statm").read_text().split()[1]) * page
        except (OSError, IndexError, ValueError):
            pass
    return total


def available() -> bool:
    return (PROC / str(os.getpid()) / "statm").exists()


class PeakTreeMemory:
    """`with PeakTreeMemory(pid) as m:` samples tree_rss_bytes(pid) every INTERVAL_S on a thread until
    the block ends; m.peak_bytes is the largest sample (None where /proc is not there)."""

    def __init__(self, pid: int, interval_s: float = INTERVAL_S):
        self.pid, self.interval_s = pid, interval_s
        self.peak_bytes: int | None = 0 if available() else None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.peak_bytes = max(self.peak_bytes, tree_rss_bytes(self.pid))
            self._stop.wait(self.interval_s)

    def __enter__(self) -> "PeakTreeMemory":
        if self.peak_bytes is not None:
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
