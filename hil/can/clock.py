"""Time sources for the mocks: the monotonic clock by default, a manual clock for deterministic tests.

Every mock and driver of :mod:`hil.can` takes ``clock``, a callable returning seconds. The mocks compute
their motion from it in closed form, so with a :class:`ManualClock` a test decides exactly how much time
passes between two commands, whatever the threads and the machine's load do::

    clock = ManualClock()
    with MockSdh(hand_bus, clock=clock), SdhClient(host_bus) as sdh:
        duration = sdh.move_to(q)
        clock.advance(duration)
        sdh.positions()          # exactly q (to the wire's resolution)
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from electrograsp.errors import InvalidInputError

__all__ = ["Clock", "ManualClock", "monotonic"]

#: A time source: seconds since an arbitrary origin, non-decreasing.
Clock = Callable[[], float]

#: The default time source of the mocks and drivers.
monotonic: Clock = time.monotonic


class ManualClock:
    """A clock that moves only when told to (thread-safe): ``clock()`` [s], ``advance(dt)``, ``set(t)``."""

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)
        self._lock = threading.Lock()

    def __call__(self) -> float:
        with self._lock:
            return self._t

    def advance(self, dt: float) -> float:
        """Move forward by ``dt >= 0`` seconds; returns the new time."""
        if not dt >= 0.0:
            raise InvalidInputError(f"ManualClock.advance: dt must be >= 0 s, got {dt!r}")
        with self._lock:
            self._t += float(dt)
            return self._t

    def set(self, t: float) -> None:
        """Jump to time ``t``, not before the current time (a clock never runs backwards)."""
        with self._lock:
            if not t >= self._t:
                raise InvalidInputError(f"ManualClock.set: {t!r} is before the current time {self._t!r}")
            self._t = float(t)
