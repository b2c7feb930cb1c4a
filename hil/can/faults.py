"""Fault injection on CAN: a python-can bus wrapper that loses frames, silences senders, and goes bus-off.

:class:`FaultyBus` wraps any python-can bus and is itself one, so drivers and mocks run on it unchanged::

    with open_bus(cfg) as raw:
        bus = FaultyBus(raw, FaultConfig(loss=0.05, seed=1))      # 5 % of frames lost, each direction
        bus.silence(node_cob_ids(3))                             # node 3 goes silent (its frames vanish)
        bus.bus_off()                                            # every send raises can.CanOperationError

- **Lost frames**: each frame sent or received is dropped with probability ``loss`` (optionally only
  frames whose id is in ``ids``), from a seeded generator, so a run is reproducible for a given order of
  frames. The protocol layers above see what a noisy bus produces: missing chunks of SDH lines (garbled
  or missing replies, retried by :class:`~hil.can.sdh.SdhClient`), missing PDOs (stale samples, after
  ``max_missed_cycles`` a lost node and a hold), missing heartbeats.
- **A silent node**: frames *sent* through this bus with a silenced id never reach the wire: wrap the
  bus of the device that goes silent (e.g. the mock drives' bus, with :func:`node_cob_ids`). The master
  detects it by the heartbeat timeout and holds the others.
- **Bus off**: ``send`` raises ``can.CanOperationError`` at once (as SocketCAN does with the interface
  down), ``recv`` returns nothing; ``state`` is ``BusState.ERROR``. Drivers raise
  :class:`~hil.can.errors.BusOffError` without hanging; :meth:`FaultyBus.recover` restores the bus.
"""

from __future__ import annotations

import logging
import threading
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import can
import numpy as np

from electrograsp.errors import ConfigError

__all__ = ["FaultConfig", "FaultyBus"]

log = logging.getLogger(__name__)

#: Longest sleep [s] of ``recv`` while the bus is off (so a blocking caller keeps checking its deadline).
BUS_OFF_POLL_S = 0.01


@dataclass(frozen=True)
class FaultConfig:
    """What :class:`FaultyBus` does to the traffic."""

    loss: float = 0.0  # probability in [0, 1) that a frame is dropped, each direction independently
    ids: frozenset[int] | None = None  # only frames with these arbitration ids can be lost; None: all
    directions: str = "both"  # where frames are lost: "send", "recv" or "both"
    seed: int = 0  # seed of the loss draws

    def __post_init__(self) -> None:
        if not 0.0 <= self.loss < 1.0:
            raise ConfigError(f"FaultConfig.loss must be in [0, 1), got {self.loss!r}")
        if self.directions not in ("send", "recv", "both"):
            raise ConfigError(f"FaultConfig.directions must be 'send', 'recv' or 'both', got {self.directions!r}")
        if self.ids is not None and not isinstance(self.ids, frozenset):
            object.__setattr__(self, "ids", frozenset(self.ids))


class FaultyBus(can.BusABC):
    """A python-can bus around ``bus`` that injects faults (see the module docstring).

    ``dropped`` counts lost frames by (direction, id) and ``silenced`` frames held back by id. The inner
    bus is shut down with this one only if ``own_bus``.
    """

    def __init__(self, bus: can.BusABC, config: FaultConfig | None = None, *, own_bus: bool = False,
                 **kwargs: Any) -> None:
        self._bus = bus
        self.config = FaultConfig() if config is None else config
        self._own = own_bus
        self._rng = np.random.default_rng(self.config.seed)
        self._rng_lock = threading.Lock()
        self._silent: frozenset[int] = frozenset()
        self._off = False
        self.dropped: Counter[tuple[str, int]] = Counter()
        self.silenced: Counter[int] = Counter()
        self.channel_info = f"faulty({bus.channel_info})"
        super().__init__(channel=getattr(bus, "channel", None), **kwargs)

    # ------------------------------------------------------------------ the faults
    def silence(self, ids: Iterable[int]) -> None:
        """Frames sent with these ids are held back from now on (added to those already silenced)."""
        self._silent = self._silent | frozenset(ids)
        log.info("FaultyBus: silencing ids %s", sorted(hex(i) for i in self._silent))

    def unsilence(self, ids: Iterable[int] | None = None) -> None:
        """Let these ids (default all) through again."""
        self._silent = frozenset() if ids is None else self._silent - frozenset(ids)

    def bus_off(self) -> None:
        """Go bus-off: sends raise, nothing is received."""
        self._off = True
        log.warning("FaultyBus: bus off (%s)", self._bus.channel_info)

    def recover(self) -> None:
        """Back to error-active."""
        self._off = False
        log.info("FaultyBus: bus recovered (%s)", self._bus.channel_info)

    @property
    def is_off(self) -> bool:
        return self._off

    @property
    def state(self) -> can.BusState:
        return can.BusState.ERROR if self._off else can.BusState.ACTIVE

    @state.setter
    def state(self, new_state: can.BusState) -> None:
        raise NotImplementedError("FaultyBus: use bus_off() / recover()")

    def _lose(self, direction: str, msg: can.Message) -> bool:
        cfg = self.config
        if cfg.loss <= 0.0 or cfg.directions not in (direction, "both"):
            return False
        if cfg.ids is not None and msg.arbitration_id not in cfg.ids:
            return False
        with self._rng_lock:
            lost = self._rng.random() < cfg.loss
        if lost:
            self.dropped[(direction, msg.arbitration_id)] += 1
        return lost

    # ------------------------------------------------------------------ BusABC
    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self._off:
            raise can.CanOperationError(f"bus off: frame 0x{msg.arbitration_id:X} not sent")
        if msg.arbitration_id in self._silent:
            self.silenced[msg.arbitration_id] += 1
            return
        if self._lose("send", msg):
            return
        self._bus.send(msg, timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if self._off:
            wait = BUS_OFF_POLL_S if timeout is None else min(max(timeout, 0.0), BUS_OFF_POLL_S)
            threading.Event().wait(wait)
            return None, False
        msg = self._bus.recv(timeout)
        if msg is None or self._lose("recv", msg):
            return None, False
        return msg, False

    def shutdown(self) -> None:
        super().shutdown()
        if self._own:
            self._bus.shutdown()
