"""The hands' CAN buses through python-can: the Schunk SDH's ASCII protocol and CiA 402 drives.

Modules (imported on first use):

- :mod:`hil.can.bus`: :class:`BusConfig` (``interface="virtual"`` by default) and :func:`open_bus`.
- :mod:`hil.can.sdh`: the SDH over CAN ids 42/43: :class:`SdhClient` (host driver) and :class:`MockSdh`.
- :mod:`hil.can.canopen_drives`: CiA 402 joint drives through ``canopen``: :class:`MockDrives` and
  :class:`Cia402Master` (a stand-in for the Shadow hand's EtherCAT link and the Metamorphic hand).
- :mod:`hil.can.faults`: :class:`FaultyBus`: lost frames, silent nodes, bus-off.
- :mod:`hil.can.log`: record traffic to ``.blf`` (:func:`record`, :func:`tap`) and :func:`read_log`.
- :mod:`hil.can.clock`: :class:`ManualClock` for deterministic tests; :mod:`hil.can.errors`.

Everything takes a python-can bus and leaves it open; :func:`open_bus` shuts it down on every path::

    from hil.can import BusConfig, MockSdh, SdhClient, open_bus

    cfg = BusConfig(channel="sdh")
    with open_bus(cfg) as hand_bus, open_bus(cfg) as host_bus:
        with MockSdh(hand_bus), SdhClient(host_bus) as sdh:
            sdh.move_to(sdh.positions())
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from .bus import BusConfig, open_bus
    from .canopen_drives import (
        Cia402Master,
        Cia402State,
        DriveConfig,
        DriveSample,
        MasterConfig,
        MockDrives,
        OperationMode,
        node_cob_ids,
    )
    from .clock import ManualClock
    from .errors import (
        BusOffError,
        DriveFaultError,
        HandHeldError,
        HilCanError,
        JointLimitError,
        NodeLostError,
        ProtocolError,
        ReplyTimeoutError,
        SdhFirmwareError,
        SdhParseError,
    )
    from .events import CanEvent
    from .faults import FaultConfig, FaultyBus
    from .log import RecordingBus, read_log, record, tap
    from .sdh import AxisState, Controller, MockSdh, MockSdhConfig, SdhClient, SdhClientConfig

#: Submodules loaded on first attribute access.
_SUBMODULES = ("bus", "canopen_drives", "clock", "errors", "events", "faults", "log", "sdh")
#: Re-exported names: name -> submodule that defines it.
_REEXPORTS = {
    "BusConfig": "bus", "open_bus": "bus",
    "Cia402Master": "canopen_drives", "Cia402State": "canopen_drives", "DriveConfig": "canopen_drives",
    "DriveSample": "canopen_drives", "MasterConfig": "canopen_drives", "MockDrives": "canopen_drives",
    "OperationMode": "canopen_drives", "node_cob_ids": "canopen_drives",
    "ManualClock": "clock",
    "BusOffError": "errors", "DriveFaultError": "errors", "HandHeldError": "errors", "HilCanError": "errors",
    "JointLimitError": "errors", "NodeLostError": "errors", "ProtocolError": "errors",
    "ReplyTimeoutError": "errors", "SdhFirmwareError": "errors", "SdhParseError": "errors",
    "CanEvent": "events",
    "FaultConfig": "faults", "FaultyBus": "faults",
    "RecordingBus": "log", "read_log": "log", "record": "log", "tap": "log",
    "AxisState": "sdh", "Controller": "sdh", "MockSdh": "sdh", "MockSdhConfig": "sdh", "SdhClient": "sdh",
    "SdhClientConfig": "sdh",
}

__all__ = ["AxisState", "BusConfig", "BusOffError", "CanEvent", "Cia402Master", "Cia402State", "Controller",
           "DriveConfig", "DriveFaultError", "DriveSample", "FaultConfig", "FaultyBus", "HandHeldError",
           "HilCanError", "JointLimitError", "ManualClock", "MasterConfig", "MockDrives", "MockSdh", "MockSdhConfig",
           "NodeLostError", "OperationMode", "ProtocolError", "RecordingBus", "ReplyTimeoutError", "SdhClient",
           "SdhClientConfig", "SdhFirmwareError", "SdhParseError", "bus", "canopen_drives", "clock", "errors",
           "events", "faults", "log", "node_cob_ids", "open_bus", "read_log", "record", "sdh", "tap"]


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name in _REEXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_REEXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}; public names: {', '.join(__all__)}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
