"""How a measurement stops early: Ctrl-C, a SIGTERM (e.g. from `timeout`), or its time cap.

All three raise KeyboardInterrupt in the main thread (the cap as its subclass TimeCap), so every loop
that keeps what it measured on Ctrl-C keeps it on a cap too. `stops` also records which one came,
since a command that catches the interrupt itself (`mandelbulb animate` inside a suite) only returns
130: a suite goes on after a cap and ends after an interrupt.
"""

from __future__ import annotations

import contextlib
import signal

INTERRUPTED = "interrupted"
TIME_CAP = "time cap"


class TimeCap(KeyboardInterrupt):
    """A measurement's time cap ran out."""


class Stops:
    """What stopped the block (`reason`: None, INTERRUPTED or TIME_CAP), set when it happens."""

    def __init__(self):
        self.reason: str | None = None

    def interrupt(self, signum, frame):
        self.reason = self.reason or INTERRUPTED
        raise KeyboardInterrupt

    def cap(self, signum, frame):
        self.reason = self.reason or TIME_CAP
        raise TimeCap


@contextlib.contextmanager
def stops(cap_s: float | None = None):
    """Within the block, SIGINT and SIGTERM raise KeyboardInterrupt and, after `cap_s` seconds,
    SIGALRM raises TimeCap; yields the Stops that records which came first. The alarm is off and the
    previous handlers are back when the block ends, however it ends. Without a cap the alarm is left
    alone, so a block inside a capped one stops at the outer cap (`reason_of` names it)."""
    state = Stops()
    previous = {s: signal.signal(s, state.interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    if cap_s is not None:
        previous[signal.SIGALRM] = signal.signal(signal.SIGALRM, state.cap)
        signal.setitimer(signal.ITIMER_REAL, max(cap_s, 1e-3))
    try:
        yield state
    finally:
        if cap_s is not None:
            signal.setitimer(signal.ITIMER_REAL, 0)
        for s, handler in previous.items():
            signal.signal(s, handler)


def reason_of(state: Stops, error: BaseException | None) -> str | None:
    """What stopped a block that raised `error` (None: it ended by itself): the recorded signal, else
    a KeyboardInterrupt of the terminal (SIGINT with Python's own handler) is an interrupt."""
    if state.reason is not None:
        return state.reason
    if isinstance(error, TimeCap):
        return TIME_CAP
    return INTERRUPTED if isinstance(error, KeyboardInterrupt) else None


def run_stoppable(body, cap_s: float | None = None) -> str | None:
    """body() under stops(cap_s); None when it ran to its end, else what stopped it (the body keeps
    what it measured where it can: it fills its results as it goes)."""
    state = None
    try:
        with stops(cap_s) as state:
            body()
    except KeyboardInterrupt as e:
        return reason_of(state, e) if state is not None else INTERRUPTED
    return None
