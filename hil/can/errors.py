"""The exceptions of :mod:`hil.can`, all under :class:`electrograsp.errors.ElectrograspError`::

    ElectrograspError
    ├── InvalidInputError
    │   └── JointLimitError     a command beyond a joint limit (names the axis, the value and the range)
    └── HilCanError             a CAN link or a device on it failed
        ├── BusOffError         the bus refused a frame (bus off, interface down): nothing reaches the wire
        ├── ReplyTimeoutError   (also TimeoutError) no (complete) reply within the timeout
        ├── ProtocolError       a reply that does not parse
        │   └── SdhParseError   ... from the SDH's ASCII protocol
        ├── SdhFirmwareError    the SDH answered ``E<code>`` (its firmware refused the command)
        ├── NodeLostError       a CANopen node's heartbeat (or its PDOs) stopped arriving
        ├── DriveFaultError     a CiA 402 drive is in FAULT
        └── HandHeldError       commands refused: the hand holds after a fault until ``recover()``
"""

from __future__ import annotations

from electrograsp.errors import ElectrograspError, InvalidInputError

__all__ = [
    "BusOffError",
    "DriveFaultError",
    "HandHeldError",
    "HilCanError",
    "JointLimitError",
    "NodeLostError",
    "ProtocolError",
    "ReplyTimeoutError",
    "SdhFirmwareError",
    "SdhParseError",
]


class JointLimitError(InvalidInputError):
    """A joint command outside the joint's range; the message names the axis, the value and the range."""


class HilCanError(ElectrograspError):
    """A CAN link or a device on it failed."""


class BusOffError(HilCanError):
    """The CAN interface refused to send (bus off, interface down, driver error)."""


class ReplyTimeoutError(HilCanError, TimeoutError):
    """No complete reply arrived within the timeout."""


class ProtocolError(HilCanError):
    """A reply arrived but does not parse (wrong name, count or number format)."""


class SdhParseError(ProtocolError):
    """A reply line of the SDH's ASCII protocol that does not parse."""


class SdhFirmwareError(HilCanError):
    """The SDH firmware answered ``E<code>``: ``code`` (int) and ``name`` (e.g. ``"E_RANGE_ERROR"``)."""

    def __init__(self, message: str, code: int, name: str) -> None:
        super().__init__(message)
        self.code = code
        self.name = name


class NodeLostError(HilCanError):
    """A CANopen node stopped answering (heartbeat timeout or too many missed PDOs)."""


class DriveFaultError(HilCanError):
    """A CiA 402 drive reports FAULT."""


class HandHeldError(HilCanError):
    """The hand holds after a safety event; commands are refused until ``recover()``."""
