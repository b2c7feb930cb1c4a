"""Fault injection on a UDP link: loss, delay and jitter, stalls (delay spikes), duplicates, reordering, blackouts.

::

    from hil.fri.faults import FaultInjector, LinkFaults

    link = FaultInjector(LinkFaults(loss=0.05, spike_probability=0.01, spike_s=0.002), seed=1)
    link.process(datagram, now)          # schedule one datagram sent at ``now`` [s]
    for d in link.due(now):              # what arrives by ``now``, in arrival order
        deliver(d)
    link.next_due()                      # when the next held datagram arrives [s], or None

An injector is pure bookkeeping: it never touches a socket or a clock and runs no thread, so the owner
(the mock KRC, which applies faults to both directions of its link: see :class:`hil.fri.mock_krc.MockKrc`)
calls :meth:`FaultInjector.due` from its own loop, and the remote under test runs unchanged, as it
would against a real robot on a bad network. Every draw comes from one seeded ``numpy`` generator per
injector, so a run is reproducible given the same packet sequence.

The model, per datagram in the order they are sent:

- **blackout**: inside a blackout window (configured, or started with :meth:`FaultInjector.blackout`)
  every datagram is dropped: a cable pulled for a while, a peer that stops responding;
- **loss** with probability ``loss``: dropped;
- **delay** ``delay_s`` plus **jitter** uniform in ``[0, jitter_s]``; independent per datagram, so a
  large jitter reorders packets too;
- **stall** (a delay spike) with probability ``spike_probability``: the link stops for ``spike_s``;
  everything sent meanwhile arrives at the end, in order (a queue that drains at once), so one spike
  makes several consecutive packets late;
- **duplicate** with probability ``duplicate``: delivered twice;
- **reorder** with probability ``reorder``: held back and delivered right after the next datagram (or
  after ``reorder_hold_s`` when none follows).

All but the blackouts start ``after_s`` after the first datagram (0: at once).

What each fault leads to (the documented safe behaviour, each tested in ``tests/test_hil_fri.py``):

=========================  ==================================================================================
fault                      behaviour
=========================  ==================================================================================
loss (a few %)             the KRC rates BAD/OK; lost cycles are skipped in the plan (it keeps the KRC's
                           time), the KRC holds through a missed answer: no jump, the plan completes
loss / blackout of the     the KRC's quality collapses to UNACCEPTABLE and it leaves CMD, holding its setpoint
answers (sustained)        (warning QUALITY_DROP, no error); the remote's watchdog holds; KRC_LEFT_CMD
measurements lost in a     the remote's watchdog (missed exchanges in a row) decelerates to a hold within the
row                        limits and asks for MON: SAFETY_HOLD
peer silent (both ways)    the remote stops at ``peer_timeout_s`` (PEER_TIMEOUT); the KRC leaves CMD (quality)
delay < cycle / jitter     higher latency and jitter in the KRC's statistics; the plan completes
delay > cycle              every answer is late, so missed: the KRC never enters CMD (START_REFUSED)
stalls (delay spikes)      bursts of late packets: the remote answers only the newest, the KRC counts the others
                           as missed; quality drops with the rate of stalls
duplicates                 ignored by sequence counter on both sides (remote ``counts["duplicate"]``, KRC
                           ``counts["duplicate_answers"]``)
reordering                 late packets ignored by sequence counter (remote ``counts["stale"]``); the plan
                           index never goes back
=========================  ==================================================================================
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field, fields

import numpy as np

from electrograsp.errors import ConfigError, InvalidInputError

__all__ = ["DelayLine", "FaultInjector", "LinkFaults"]


@dataclass(frozen=True)
class LinkFaults:
    """Faults of one direction of a link; the default is a perfect link."""

    loss: float = 0.0  # probability that a datagram is dropped
    duplicate: float = 0.0  # probability that a datagram arrives twice
    reorder: float = 0.0  # probability that a datagram is held back and arrives after the next one
    delay_s: float = 0.0  # [s] constant extra delay of every datagram
    jitter_s: float = 0.0  # [s] extra delay uniform in [0, jitter_s], drawn per datagram
    spike_probability: float = 0.0  # probability per datagram that the link stalls for spike_s
    spike_s: float = 0.0  # [s] stall length: datagrams sent during a stall arrive at its end, in order
    reorder_hold_s: float = 0.01  # [s] longest hold of a reordered datagram when no next one comes
    blackouts: tuple[tuple[float, float], ...] = field(default=())  # [s] (start, end) windows after the first
    # datagram in which everything is dropped
    after_s: float = 0.0  # [s] the other faults begin this long after the first datagram (a link that degrades)

    def __post_init__(self) -> None:
        for name in ("loss", "duplicate", "reorder", "spike_probability"):
            p = getattr(self, name)
            if not (isinstance(p, int | float) and 0.0 <= p <= 1.0):
                raise ConfigError(f"LinkFaults.{name} is a probability in [0, 1], got {p!r}")
        for name in ("delay_s", "jitter_s", "spike_s", "reorder_hold_s", "after_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"LinkFaults.{name} must be a finite duration >= 0 [s], got {v!r}")
        windows = tuple((float(a), float(b)) for a, b in self.blackouts)
        for a, b in windows:
            if not (0.0 <= a <= b and math.isfinite(b)):
                raise ConfigError(f"LinkFaults.blackouts needs windows 0 <= start <= end [s], got ({a}, {b})")
        object.__setattr__(self, "blackouts", windows)

    @property
    def perfect(self) -> bool:
        """No fault configured."""
        return all(getattr(self, f.name) == f.default for f in fields(self)
                   if f.name not in ("reorder_hold_s", "after_s"))

    @classmethod
    def from_dict(cls, d: dict) -> LinkFaults:
        """From a YAML/JSON mapping with the field names; unknown keys are refused."""
        names = {f.name for f in fields(cls)}
        bad = sorted(set(d) - names)
        if bad:
            raise ConfigError(f"unknown LinkFaults keys {bad}; valid: {sorted(names)}")
        return cls(**{k: (tuple(tuple(w) for w in v) if k == "blackouts" else v) for k, v in d.items()})


class DelayLine:
    """Datagrams waiting for their arrival time: a heap ordered by (time, order of scheduling)."""

    def __init__(self) -> None:
        self._heap: list[tuple[float, int, bytes]] = []
        self._n = 0

    def __len__(self) -> int:
        return len(self._heap)

    def push(self, due: float, data: bytes) -> None:
        heapq.heappush(self._heap, (due, self._n, data))
        self._n += 1

    def next_due(self) -> float | None:
        return self._heap[0][0] if self._heap else None

    def pop_due(self, now: float) -> list[bytes]:
        out = []
        while self._heap and self._heap[0][0] <= now:
            out.append(heapq.heappop(self._heap)[2])
        return out


class FaultInjector:
    """One direction of a faulty link (see the module docstring); ``counts`` tallies what was done."""

    def __init__(self, faults: LinkFaults | None = None, seed: int | None = 0, name: str = "link") -> None:
        self.faults = faults or LinkFaults()
        self._perfect = self.faults.perfect
        self.name = name
        self._rng = np.random.default_rng(seed)
        self._line = DelayLine()
        self._held: tuple[bytes, float] | None = None
        self._stall_until = -math.inf
        self._last_due = -math.inf
        self._t0: float | None = None
        self._blackout_until = -math.inf
        self._drop_next = 0  # datagrams still to drop (drop_next)
        self.counts = {"sent": 0, "delivered": 0, "lost": 0, "blackout": 0, "duplicated": 0, "reordered": 0,
                       "delayed": 0, "stalls": 0}

    def blackout(self, duration_s: float, now: float) -> None:
        """Drop everything sent from ``now`` for ``duration_s`` seconds."""
        self._blackout_until = max(self._blackout_until, now + float(duration_s))

    def drop_next(self, count: int) -> None:
        """Drop the next ``count`` datagrams sent, whenever they are sent (a blackout counted in packets: the
        same gap whatever the sender's timing)."""
        if int(count) < 0:
            raise InvalidInputError(f"drop_next needs a count of datagrams >= 0, got {count!r}")
        self._drop_next += int(count)

    def _in_blackout(self, now: float) -> bool:
        if now < self._blackout_until:
            return True
        rel = now - self._t0
        return any(a <= rel < b for a, b in self.faults.blackouts)

    def process(self, data: bytes, now: float) -> None:
        """Schedule ``data``, sent at ``now`` [s]: dropped, delayed, duplicated or held back."""
        f = self.faults
        if self._t0 is None:
            self._t0 = now
        self.counts["sent"] += 1
        if self._drop_next > 0 or self._in_blackout(now):
            self._drop_next = max(0, self._drop_next - 1)
            self.counts["blackout"] += 1
            return
        if self._perfect or now - self._t0 < f.after_s:
            self._line.push(max(now, self._last_due), data)
            return
        rng = self._rng
        if f.loss and rng.random() < f.loss:
            self.counts["lost"] += 1
            return
        due = now + f.delay_s + (rng.uniform(0.0, f.jitter_s) if f.jitter_s else 0.0)
        if f.spike_probability and rng.random() < f.spike_probability:
            self._stall_until = max(self._stall_until, now + f.spike_s)
            self.counts["stalls"] += 1
        if due < self._stall_until:  # a stalled queue drains in order at the stall's end
            due = max(self._stall_until, self._last_due)
        if due > now:
            self.counts["delayed"] += 1
        self._last_due = max(self._last_due, due)
        copies = 2 if (f.duplicate and rng.random() < f.duplicate) else 1
        if copies == 2:
            self.counts["duplicated"] += 1
        if f.reorder and self._held is None and rng.random() < f.reorder:
            self._held = (data, due)  # released right after the next datagram
            self.counts["reordered"] += 1
            if copies == 2:
                self._line.push(due, data)
            return
        for _ in range(copies):
            self._line.push(due, data)
        if self._held is not None:
            held, held_due = self._held
            self._held = None
            self._line.push(max(due, held_due), held)

    def _release_held(self, now: float) -> None:
        if self._held is not None and now - self._held[1] >= self.faults.reorder_hold_s:
            held, held_due = self._held
            self._held = None
            self._line.push(held_due + self.faults.reorder_hold_s, held)

    def due(self, now: float) -> list[bytes]:
        """Datagrams that have arrived by ``now`` [s], in arrival order."""
        self._release_held(now)
        out = self._line.pop_due(now)
        self.counts["delivered"] += len(out)
        return out

    def next_due(self) -> float | None:
        """Arrival time [s] of the next scheduled datagram (a held one counts at its release), or None."""
        t = self._line.next_due()
        if self._held is not None:
            release = self._held[1] + self.faults.reorder_hold_s
            t = release if t is None else min(t, release)
        return t

    def pending(self) -> int:
        """Datagrams scheduled but not yet delivered."""
        return len(self._line) + (self._held is not None)
