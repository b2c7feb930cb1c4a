"""The KRC's link quality: answer rate, latency, jitter and misses over the last 100 packets, and the rating.

::

    from hil.fri.quality import QualityMonitor

    qm = QualityMonitor(cycle_s=0.001)
    qm.record(latency_s=0.0002)        # packet k answered in time, 0.2 ms after it was sent
    qm.record(None)                    # packet k+1 missed (no answer, or a late or stale one)
    qm.stats()                         # LinkStats(answer_rate, latency_s, jitter_s, miss_rate, miss_counter)
    qm.quality()                       # FriQuality.PERFECT / OK / BAD / UNACCEPTABLE

What is rated (the fields of the measurement's ``intf.stat``): over the last :data:`WINDOW` packets the
KRC sent, ``answerRate`` is the fraction answered before the next packet was due, ``missRate`` the rest,
``latency`` the mean and ``jitter`` the standard deviation of the answer latency [s] (send of the
measurement to receipt of its answer) of the answered ones; ``missCounter`` counts every miss since
friOpen. The real KRC's thresholds are not published; the ones here are ours (named constants, in
fractions of the cycle so that they hold at 1 and 2 ms alike):

=============  ===========  ======================  ======================
quality        misses <=    mean latency <=         jitter (std) <=
=============  ===========  ======================  ======================
PERFECT        1 %          :data:`PERFECT_LATENCY`  :data:`PERFECT_JITTER`
OK             3 %          :data:`OK_LATENCY`       :data:`OK_JITTER`
BAD            10 %         the cycle               the cycle
UNACCEPTABLE   otherwise, or fewer than :data:`MIN_PACKETS` packets rated
=============  ===========  ======================  ======================

So 5 % random loss in one direction gives BAD (and now and then UNACCEPTABLE), a remote that answers
late every few packets flaps between PERFECT and OK (the "quality flapping under load" of field reports).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

from electrograsp.errors import ConfigError

from .packets import FriQuality

__all__ = [
    "BAD_MISS_RATE",
    "MIN_PACKETS",
    "OK_JITTER",
    "OK_LATENCY",
    "OK_MISS_RATE",
    "PERFECT_JITTER",
    "PERFECT_LATENCY",
    "PERFECT_MISS_RATE",
    "WINDOW",
    "LinkStats",
    "QualityMonitor",
    "QualityThresholds",
]

#: Packets the rating looks back over (FRI: "the last 100 packets").
WINDOW = 100
#: Fewest packets sent before the link can rate better than UNACCEPTABLE (just after friOpen).
MIN_PACKETS = 10
#: Largest miss rate for PERFECT (1 miss in 100).
PERFECT_MISS_RATE = 0.01
#: Largest miss rate for OK.
OK_MISS_RATE = 0.03
#: Largest miss rate for BAD; above it the link is UNACCEPTABLE.
BAD_MISS_RATE = 0.10
#: Largest mean answer latency for PERFECT, in cycles.
PERFECT_LATENCY = 0.3
#: Largest mean answer latency for OK, in cycles.
OK_LATENCY = 0.6
#: Largest latency standard deviation for PERFECT, in cycles.
PERFECT_JITTER = 0.15
#: Largest latency standard deviation for OK, in cycles.
OK_JITTER = 0.3


@dataclass(frozen=True)
class QualityThresholds:
    """Rating thresholds: miss rates as fractions, latency and jitter in cycles (see the module table)."""

    perfect_miss_rate: float = PERFECT_MISS_RATE  # largest miss rate for PERFECT
    ok_miss_rate: float = OK_MISS_RATE  # largest miss rate for OK
    bad_miss_rate: float = BAD_MISS_RATE  # largest miss rate for BAD
    perfect_latency: float = PERFECT_LATENCY  # [cycles] largest mean latency for PERFECT
    ok_latency: float = OK_LATENCY  # [cycles] largest mean latency for OK
    perfect_jitter: float = PERFECT_JITTER  # [cycles] largest latency std for PERFECT
    ok_jitter: float = OK_JITTER  # [cycles] largest latency std for OK
    window: int = WINDOW  # packets rated
    min_packets: int = MIN_PACKETS  # packets before anything better than UNACCEPTABLE

    def __post_init__(self) -> None:
        if not (0 <= self.perfect_miss_rate <= self.ok_miss_rate <= self.bad_miss_rate <= 1):
            raise ConfigError("miss-rate thresholds must satisfy 0 <= perfect <= ok <= bad <= 1, got "
                              f"{self.perfect_miss_rate}, {self.ok_miss_rate}, {self.bad_miss_rate}")
        if not (0 < self.perfect_latency <= self.ok_latency and 0 < self.perfect_jitter <= self.ok_jitter):
            raise ConfigError("latency and jitter thresholds must be > 0 with perfect <= ok")
        if not (isinstance(self.window, int) and isinstance(self.min_packets, int)
                and 1 <= self.min_packets <= self.window):
            raise ConfigError(f"need integers 1 <= min_packets <= window, got {self.min_packets}, {self.window}")


class LinkStats(NamedTuple):
    """The ``intf.stat`` fields: over the last window, and the miss counter since friOpen."""

    answer_rate: float  # fraction of packets answered in time
    latency_s: float  # [s] mean answer latency (0 when none answered)
    jitter_s: float  # [s] standard deviation of the answer latency
    miss_rate: float  # 1 - answer_rate
    miss_counter: int  # misses since friOpen


class QualityMonitor:
    """Sliding-window link statistics of the KRC side, one :meth:`record` per packet sent."""

    def __init__(self, cycle_s: float, thresholds: QualityThresholds | None = None) -> None:
        if not (math.isfinite(cycle_s) and cycle_s > 0):
            raise ConfigError(f"cycle_s must be finite and > 0 [s], got {cycle_s!r}")
        self.cycle_s = float(cycle_s)
        self.thresholds = thresholds or QualityThresholds()
        self._window: deque[float | None] = deque(maxlen=self.thresholds.window)
        self._sum = 0.0
        self._sum2 = 0.0
        self._answered = 0
        self.miss_counter = 0

    def reset(self) -> None:
        """Forget the window (friOpen); the miss counter is kept."""
        self._window.clear()
        self._sum = self._sum2 = 0.0
        self._answered = 0

    def record(self, latency_s: float | None) -> None:
        """One packet's outcome: its answer latency [s], or None when it was missed."""
        if len(self._window) == self._window.maxlen:
            old = self._window[0]
            if old is not None:
                self._sum -= old
                self._sum2 -= old * old
                self._answered -= 1
        self._window.append(latency_s)
        if latency_s is None:
            self.miss_counter += 1
        else:
            self._sum += latency_s
            self._sum2 += latency_s * latency_s
            self._answered += 1

    @property
    def last_latency(self) -> float | None:
        """Latency [s] of the last packet recorded (None: missed, or nothing recorded)."""
        return self._window[-1] if self._window else None

    def stats(self) -> LinkStats:
        n = len(self._window)
        if n == 0:
            return LinkStats(0.0, 0.0, 0.0, 1.0, self.miss_counter)
        rate = self._answered / n
        if self._answered:
            mean = self._sum / self._answered
            var = max(self._sum2 / self._answered - mean * mean, 0.0)
        else:
            mean = var = 0.0
        return LinkStats(rate, mean, math.sqrt(var), (n - self._answered) / n, self.miss_counter)

    def quality(self, stats: LinkStats | None = None) -> FriQuality:
        """The rating of the current window (or of ``stats``)."""
        th = self.thresholds
        if len(self._window) < th.min_packets:
            return FriQuality.UNACCEPTABLE
        s = stats if stats is not None else self.stats()
        lat = s.latency_s / self.cycle_s
        jit = s.jitter_s / self.cycle_s
        if s.miss_rate <= th.perfect_miss_rate and lat <= th.perfect_latency and jit <= th.perfect_jitter:
            return FriQuality.PERFECT
        if s.miss_rate <= th.ok_miss_rate and lat <= th.ok_latency and jit <= th.ok_jitter:
            return FriQuality.OK
        if s.miss_rate <= th.bad_miss_rate:
            return FriQuality.BAD
        return FriQuality.UNACCEPTABLE
