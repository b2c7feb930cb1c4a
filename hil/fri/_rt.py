"""Real-time scheduling of the calling thread (Linux SCHED_FIFO), for the FRI loops: opt-in, restored on exit.

A 1 kHz loop on a shared machine is late by milliseconds whenever another process holds the core; a
SCHED_FIFO thread preempts ordinary ones, and it sleeps most of each cycle, so it costs the others
little (the kernel also caps real-time threads at ``sched_rt_runtime_us``, 95 % by default). Needs
root or CAP_SYS_NICE (``ulimit -r``); without it a warning is logged and the thread runs as before.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import os
import sys

log = logging.getLogger(__name__)

__all__ = ["SWITCH_INTERVAL_S", "responsive_interpreter", "restore_scheduling", "set_realtime"]

#: Interpreter switch interval during a run [s]: another thread must not keep an FRI loop from the GIL
#: for Python's default 5 ms (a 1 ms cycle would miss answers).
SWITCH_INTERVAL_S = 1e-4


@contextlib.contextmanager
def responsive_interpreter(switch_interval_s: float = SWITCH_INTERVAL_S):
    """A short GIL switch interval and a collected, frozen heap for the block: a full collection of a large
    heap (a test session's, a planner's) stalls every thread for tens of milliseconds, which the KRC sees
    as a run of missed answers."""
    previous = sys.getswitchinterval()
    gc.collect()
    gc.freeze()
    sys.setswitchinterval(switch_interval_s)
    try:
        yield
    finally:
        sys.setswitchinterval(previous)
        gc.unfreeze()


def set_realtime(priority: int | None, what: str) -> tuple[int, int] | None:
    """Put the calling thread in SCHED_FIFO at ``priority`` (1..99); returns the previous (policy,
    priority) to :func:`restore_scheduling`, or None when nothing changed (``priority`` None, not
    permitted, not Linux)."""
    if priority is None:
        return None
    if not hasattr(os, "sched_setscheduler"):
        log.warning("%s: real-time scheduling is not available on this platform", what)
        return None
    try:
        previous = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (OSError, ValueError) as exc:
        log.warning("%s: could not switch to SCHED_FIFO priority %s (%s); running with normal priority", what,
                    priority, exc)
        return None
    log.info("%s: SCHED_FIFO priority %d", what, priority)
    return previous


def restore_scheduling(previous: tuple[int, int] | None) -> None:
    """Undo :func:`set_realtime` in the same thread."""
    if previous is None:
        return
    try:
        os.sched_setscheduler(0, previous[0], os.sched_param(previous[1]))
    except OSError as exc:  # pragma: no cover - lowering priority is always allowed
        log.warning("could not restore the scheduling policy: %s", exc)
