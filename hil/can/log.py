"""Record CAN traffic to log files (``.blf`` by default) and read them back, through python-can.

Two ways to record, both ending in a complete file (written under a temporary name, renamed into place
when the recording stops, also after an error):

- :func:`record` wraps the bus a driver uses (:class:`RecordingBus`): every frame it sends and receives
  is logged, whatever the interface. The frames the driver's side sends are marked transmitted
  (``is_rx=False``), the others received.
- :func:`tap` opens a second bus object on the same channel and logs everything it sees (for interfaces
  where every bus object sees all traffic: ``virtual``, ``socketcan``); frames are marked received.

``can.Logger`` picks the format from the suffix (``.blf``, ``.asc``, ``.log``, ``.trc``, ``.csv``);
:func:`read_log` reads any of them back with ``can.LogReader``::

    with record(host_bus, "out/run/sdh.blf") as bus:
        with SdhClient(bus) as sdh:
            ...
    frames = read_log("out/run/sdh.blf")
"""

from __future__ import annotations

import copy
import logging
import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import can

from .bus import BusConfig, open_bus

__all__ = ["RecordingBus", "read_log", "record", "tap"]

log = logging.getLogger(__name__)

#: Receive timeout [s] of the tap's notifier thread: how long stopping it may take.
NOTIFIER_POLL_S = 0.05


def _temporary(path: Path) -> Path:
    """A temporary name beside ``path`` with the same suffix (``can.Logger`` picks the format from it)."""
    return path.with_name(f".{path.stem}.{os.getpid()}.{threading.get_ident()}.tmp{path.suffix}")


class RecordingBus(can.BusABC):
    """A python-can bus around ``bus`` that hands every frame sent and received to ``listener``."""

    def __init__(self, bus: can.BusABC, listener: can.Listener, **kwargs: Any) -> None:
        self._bus = bus
        self._listener = listener
        self._lock = threading.Lock()
        self.frames = 0
        self.channel_info = f"recording({bus.channel_info})"
        super().__init__(channel=getattr(bus, "channel", None), **kwargs)

    def _log(self, msg: can.Message) -> None:
        with self._lock:
            self._listener.on_message_received(msg)
            self.frames += 1

    @property
    def state(self) -> can.BusState:
        return getattr(self._bus, "state", can.BusState.ACTIVE)

    @state.setter
    def state(self, new_state: can.BusState) -> None:
        self._bus.state = new_state

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        sent = copy.copy(msg)
        sent.timestamp = time.time()  # stamped before it goes out: a reply to it is always later
        sent.is_rx = False
        self._bus.send(msg, timeout)  # a refused frame raises before it is logged
        self._log(sent)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        msg = self._bus.recv(timeout)
        if msg is not None:
            self._log(msg)
        return msg, False


#: Largest channel number a log format stores (BLF: an unsigned 16-bit field).
MAX_LOG_CHANNEL = 0xFFFF


class _PortableChannel(can.Listener):
    """Passes frames to a log writer with a channel number every format can store: python-can turns a
    channel name into the number at its end (``test-4f21987654`` -> 21987654), which overflows BLF's 16-bit
    channel field; such frames are logged on channel 0 (one bus per log: nothing is lost)."""

    def __init__(self, writer: can.Listener) -> None:
        self.writer = writer

    def on_message_received(self, msg: can.Message) -> None:
        from can.util import channel2int

        number = channel2int(msg.channel) if msg.channel is not None else None
        if msg.channel is not None and not (number is not None and 0 <= number <= MAX_LOG_CHANNEL):
            msg = copy.copy(msg)
            msg.channel = 0
        self.writer.on_message_received(msg)

    def stop(self) -> None:
        self.writer.stop()


def _finish(writer: can.Listener, tmp: Path, path: Path) -> None:
    writer.stop()
    os.replace(tmp, path)
    log.info("CAN log written: %s", path)


@contextmanager
def record(bus: can.BusABC, path: str | os.PathLike) -> Iterator[RecordingBus]:
    """Log every frame through ``bus`` to ``path`` while the context runs; yields the bus to use instead."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(path)
    writer = _PortableChannel(can.Logger(tmp))
    recording = RecordingBus(bus, writer)
    try:
        yield recording
    finally:
        recording.shutdown()  # the wrapper only: the inner bus belongs to the caller
        _finish(writer, tmp, path)


@contextmanager
def tap(config: BusConfig, path: str | os.PathLike) -> Iterator[can.BusABC]:
    """Log everything seen on ``config``'s channel to ``path`` through a second bus object (yields it).

    Only for interfaces that deliver every frame to every bus object (virtual, socketcan).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(path)
    with open_bus(config) as sniffer:
        writer = _PortableChannel(can.Logger(tmp))
        notifier = can.Notifier(sniffer, [], timeout=NOTIFIER_POLL_S)
        notifier.add_listener(writer)
        try:
            yield sniffer
        finally:
            notifier.remove_listener(writer)
            notifier.stop()
            _finish(writer, tmp, path)


def read_log(path: str | os.PathLike) -> list[can.Message]:
    """All frames of a log file, in file order."""
    reader = can.LogReader(Path(path))
    try:
        return list(reader)
    finally:
        stop = getattr(reader, "stop", None)
        if stop is not None:
            stop()
