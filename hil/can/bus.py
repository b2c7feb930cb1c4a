"""Which CAN bus to use, from an explicit configuration, and opening it so that it is always shut down.

The mock is the default: ``interface="virtual"`` is python-can's in-process bus, where every bus object
opened on the same ``channel`` name in one process sees the frames the others send (not its own). A real
hand changes the configuration, not the code::

    from hil.can.bus import BusConfig, open_bus

    with open_bus(BusConfig()) as bus:                                        # in-process mock bus
        ...
    with open_bus(BusConfig(interface="socketcan", channel="can0")) as bus:   # a real SDH on SocketCAN
        ...
    with open_bus(BusConfig.from_dict({"interface": "pcan", "channel": "PCAN_USBBUS1",
                                       "bitrate": 500000})) as bus:           # CANopen drives on PEAK
        ...

No ambient configuration is merged: python-can's ``can.ini`` files and ``CAN_*`` environment variables are
ignored (``ignore_config=True``), and the resolved configuration is logged at INFO when the bus opens, so
every run's log says which bus it used.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import can

from electrograsp.errors import ConfigError

__all__ = [
    "CANOPEN_BITRATE",
    "SDH_BITRATE",
    "BusConfig",
    "open_bus",
]

log = logging.getLogger(__name__)

#: Bit rate [bit/s] of the Schunk SDH's CAN link.
SDH_BITRATE = 1_000_000
#: Bit rate [bit/s] of CANopen joint drives (Schunk LWA4P / Powerball modules run DS402 at 500 kbit/s).
CANOPEN_BITRATE = 500_000
#: Highest bit rate of classic CAN [bit/s].
_MAX_BITRATE = 1_000_000


@dataclass(frozen=True)
class BusConfig:
    """One CAN bus. Validated on construction; :meth:`from_dict` builds it from YAML/JSON data."""

    interface: str = "virtual"  # python-can interface: virtual (in-process mock), socketcan, pcan, kvaser, ...
    channel: str = "electrograsp"  # virtual: any name (one name = one bus); socketcan "can0"; pcan "PCAN_USBBUS1"
    bitrate: int | None = SDH_BITRATE  # [bit/s]; None: leave the interface's setting (e.g. SocketCAN's ip link)
    receive_own_messages: bool = False  # deliver this bus object's own frames back to it (diagnostics only)
    options: tuple[tuple[str, Any], ...] = field(default=())  # extra interface keyword arguments, (name, value)

    def __post_init__(self) -> None:
        if self.interface not in can.VALID_INTERFACES:
            raise ConfigError(f"BusConfig.interface {self.interface!r} is not a python-can interface; valid: "
                              f"{', '.join(sorted(can.VALID_INTERFACES))}")
        if not isinstance(self.channel, str) or not self.channel:
            raise ConfigError(f"BusConfig.channel must be a non-empty string, got {self.channel!r}")
        if self.bitrate is not None and (isinstance(self.bitrate, bool) or not isinstance(self.bitrate, int)
                                         or not 0 < self.bitrate <= _MAX_BITRATE):
            raise ConfigError(f"BusConfig.bitrate must be an int in (0, {_MAX_BITRATE}] bit/s or None, "
                              f"got {self.bitrate!r}")
        if isinstance(self.options, Mapping):  # accept a mapping, store it hashable
            object.__setattr__(self, "options", tuple(sorted(self.options.items())))
        reserved = {f.name for f in fields(self)} | {"ignore_config"}
        clash = sorted(k for k, _ in self.options if k in reserved)
        if clash:
            raise ConfigError(f"BusConfig.options must not repeat {clash}: set those fields directly")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> BusConfig:
        """A config from a mapping with the field names as keys (unknown keys are refused)."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"unknown BusConfig key(s) {unknown}; valid: {', '.join(sorted(known))}")
        kwargs = dict(data)
        if "options" in kwargs and isinstance(kwargs["options"], Mapping):
            kwargs["options"] = tuple(sorted(kwargs["options"].items()))
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (for logs and run reports)."""
        out = asdict(self)
        out["options"] = dict(self.options)
        return out

    def bus_kwargs(self) -> dict[str, Any]:
        """The keyword arguments given to ``can.Bus`` (with ``ignore_config=True``)."""
        kwargs: dict[str, Any] = {"interface": self.interface, "channel": self.channel,
                                  "receive_own_messages": self.receive_own_messages, **dict(self.options)}
        if self.bitrate is not None:
            kwargs["bitrate"] = self.bitrate
        return kwargs


@contextmanager
def open_bus(config: BusConfig | None = None) -> Iterator[can.BusABC]:
    """Open the bus of ``config`` (default :class:`BusConfig`), log it, and shut it down on every path.

    Raises :class:`electrograsp.errors.ConfigError` when python-can cannot open it (missing driver or
    device), naming the interface and channel.
    """
    config = BusConfig() if config is None else config
    try:
        bus = can.Bus(ignore_config=True, **config.bus_kwargs())
    except (can.CanError, OSError, ImportError, ValueError) as exc:
        raise ConfigError(f"cannot open CAN interface {config.interface!r} channel {config.channel!r}: {exc}") \
            from exc
    log.info("CAN bus open: %s (%s)", config.to_dict(), bus.channel_info)
    try:
        yield bus
    finally:
        bus.shutdown()
        log.info("CAN bus shut down: interface %s channel %s", config.interface, config.channel)
