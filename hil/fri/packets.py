"""The FRI wire format of the KUKA LWR4 (KRC2 Fast Research Interface): measurement and command packets.

::

    from hil.fri.packets import decode_measurement, encode_command, new_command

    msr = decode_measurement(datagram)                 # 0-d structured array, read-only view of the bytes
    msr["head"]["sendSeqCount"], msr["intf"]["state"], msr["data"]["msrJntPos"]
    cmd = new_command()                                # zeroed, head filled in
    cmd["cmd"]["jntPos"] = setpoint(msr)
    datagram = encode_command(cmd)                     # 376 bytes, validated

Layout (``friComm.h``; Stanford FRI Library 1.2 ``FRICommunication.h``; ``/work/shared/reference/hil.md``):
little-endian, 4-byte aligned, IEEE float32. Both packets start with an 8-byte header (uint16
``sendSeqCount``, ``reflSeqCount``, ``packetSize``, ``datagramId``) and a 132-byte KRL block (16 float32
``realData``, 16 int32 ``intData``, uint16 ``boolData`` bit field, uint16 ``fill``). The KRL block of a
measurement carries the KRL variables ``$FRI_TO_REA[1..16]``, ``$FRI_TO_INT[1..16]``,
``$FRI_TO_BOOL[1..16]`` (bit i-1 of ``boolData``), that of a command ``$FRI_FRM_REA/INT/BOOL``.

- Measurement (KRC -> PC), 916 bytes, ``datagramId`` 0x2006: ``intf`` (timestamp [s], state, quality,
  desired sample times [s], safety limits, ``stat``: answer rate, latency [s], jitter [s], miss rate over
  the last 100 packets and the miss counter), ``robot`` (drive power bit field, control strategy, error,
  warning, temperatures), ``data`` (measured and commanded joint positions [rad] and Cartesian frames
  (3x4 row-major, [m]), the FRI offsets, joint torques [N m], the external wrench, the Jacobian 6x7 (rows
  X Y Z RZ RY RX), the mass matrix 7x7 and gravity torques).
- Command (PC -> KRC), 376 bytes, ``datagramId`` 0x1005: ``cmd`` (``cmdFlags`` bit field of
  :class:`CmdFlags`, joint positions [rad], Cartesian frame, additional torques and wrench, stiffness
  and damping).

The dtypes nest like the C structs (``tFriMsrData`` = head, krl, intf {.., stat}, robot, data), every
offset explicit and the item size checked at import. Decoding validates the size, the ``datagramId``
and the ``packetSize`` field, and that the joint positions are finite; encoding validates the same, so a
malformed packet never reaches the wire or the controller. Failures raise :class:`FriPacketError`.
"""

from __future__ import annotations

from enum import IntEnum, IntFlag

import numpy as np

from electrograsp.errors import InvalidInputError

__all__ = [
    "CMD_DATAGRAM_ID",
    "CMD_DTYPE",
    "CMD_PACKET_SIZE",
    "HEAD_DTYPE",
    "KRL_DTYPE",
    "KRL_SLOTS",
    "MSR_DATAGRAM_ID",
    "MSR_DTYPE",
    "MSR_PACKET_SIZE",
    "N_JOINTS",
    "POWER_ALL",
    "SEQ_MODULUS",
    "CmdFlags",
    "ControlMode",
    "FriPacketError",
    "FriQuality",
    "FriState",
    "RobotError",
    "RobotWarning",
    "decode_command",
    "decode_measurement",
    "encode_command",
    "encode_measurement",
    "field_offsets",
    "new_command",
    "new_measurement",
    "seq_newer",
    "setpoint",
]

#: Joints of the LWR4.
N_JOINTS = 7
#: Values per type in the KRL block: ``$FRI_*_REA[1..16]``, ``$FRI_*_INT[1..16]``, ``$FRI_*_BOOL[1..16]``.
KRL_SLOTS = 16
#: ``datagramId`` of a measurement packet (KRC -> PC).
MSR_DATAGRAM_ID = 0x2006
#: ``datagramId`` of a command packet (PC -> KRC).
CMD_DATAGRAM_ID = 0x1005
#: Size [bytes] of a measurement packet.
MSR_PACKET_SIZE = 916
#: Size [bytes] of a command packet.
CMD_PACKET_SIZE = 376
#: Sequence counters are uint16 and wrap after 65535.
SEQ_MODULUS = 1 << 16


class FriPacketError(InvalidInputError):
    """A datagram that is not a valid FRI packet: wrong size, datagram id, size field or non-finite positions."""


class FriState(IntEnum):
    """``intf.state``: the FRI state of the KRC."""

    OFF = 0  # friClose: no packets
    MON = 1  # monitor mode: packets both ways, the KRL program moves the robot
    CMD = 2  # command mode: the remote's jntPos (etc.) drive the robot


class FriQuality(IntEnum):
    """``intf.quality``: the KRC's rating of the link over the last 100 packets."""

    UNACCEPTABLE = 0  # no commanding
    BAD = 1
    OK = 2
    PERFECT = 3


class ControlMode(IntEnum):
    """``robot.control``: the control strategy, changed only in monitor mode."""

    POSITION = 1
    CART_IMP = 2
    JNT_IMP = 3


class CmdFlags(IntFlag):
    """``cmd.cmdFlags``: which command fields the KRC uses (change only in monitor mode)."""

    JNTPOS = 0x0001
    JNTTRQ = 0x0004
    JNTSTIFF = 0x0010
    JNTDAMP = 0x0020
    CARTPOS = 0x0100
    TCPFT = 0x0400
    CARTSTIFF = 0x1000
    CARTDAMP = 0x2000


class RobotError(IntFlag):
    """``robot.error`` bits as our mock KRC sets them (the real KRC's codes are not in our sources)."""

    INTERPOLATION = 0x0001  # FRI interpolation error: setpoint mismatch at the switch or a step beyond the limits
    JOINT_LIMIT = 0x0002  # a commanded position beyond a joint limit


class RobotWarning(IntFlag):
    """``robot.warning`` bits as our mock KRC sets them."""

    QUALITY_DROP = 0x0001  # left command mode because the link quality fell below the allowed level
    START_REFUSED = 0x0002  # friStart refused: link quality below the allowed level, or an error pending


#: ``robot.power`` with every drive of the LWR4 powered (bit i: joint i).
POWER_ALL = (1 << 7) - 1


def _struct(fields: list[tuple[str, object, int]], itemsize: int) -> np.dtype:
    """A little-endian packed struct dtype with explicit ``(name, format, offset)`` and a checked size."""
    dt = np.dtype({"names": [f[0] for f in fields], "formats": [f[1] for f in fields],
                   "offsets": [f[2] for f in fields], "itemsize": itemsize})
    end = max(f[2] + np.dtype(f[1]).itemsize for f in fields)
    if end != itemsize:  # pragma: no cover - a layout typo, caught at import
        raise AssertionError(f"struct fields end at {end}, itemsize is {itemsize}")
    return dt


_F32, _U16, _I32, _U32 = "<f4", "<u2", "<i4", "<u4"

#: Header (8 bytes), both directions.
HEAD_DTYPE = _struct([("sendSeqCount", _U16, 0), ("reflSeqCount", _U16, 2), ("packetSize", _U16, 4),
                      ("datagramId", _U16, 6)], 8)
#: KRL block (132 bytes), both directions.
KRL_DTYPE = _struct([("realData", (_F32, KRL_SLOTS), 0), ("intData", (_I32, KRL_SLOTS), 64),
                     ("boolData", _U16, 128), ("fill", _U16, 130)], 132)
_STAT_DTYPE = _struct([("answerRate", _F32, 0), ("latency", _F32, 4), ("jitter", _F32, 8), ("missRate", _F32, 12),
                       ("missCounter", _U32, 16)], 20)
_INTF_DTYPE = _struct([("timestamp", _F32, 0), ("state", _U16, 4), ("quality", _U16, 6),
                       ("desiredMsrSampleTime", _F32, 8), ("desiredCmdSampleTime", _F32, 12),
                       ("safetyLimits", _F32, 16), ("stat", _STAT_DTYPE, 20)], 40)
_ROBOT_DTYPE = _struct([("power", _U16, 0), ("control", _U16, 2), ("error", _U16, 4), ("warning", _U16, 6),
                        ("temperature", (_F32, N_JOINTS), 8)], 36)
_MSR_DATA_DTYPE = _struct([
    ("msrJntPos", (_F32, N_JOINTS), 0),
    ("msrCartPos", (_F32, 12), 28),
    ("cmdJntPos", (_F32, N_JOINTS), 76),
    ("cmdJntPosFriOffset", (_F32, N_JOINTS), 104),
    ("cmdCartPos", (_F32, 12), 132),
    ("cmdCartPosFriOffset", (_F32, 12), 180),
    ("msrJntTrq", (_F32, N_JOINTS), 228),
    ("estExtJntTrq", (_F32, N_JOINTS), 256),
    ("estExtTcpFT", (_F32, 6), 284),
    ("jacobian", (_F32, 6 * N_JOINTS), 308),
    ("massMatrix", (_F32, N_JOINTS * N_JOINTS), 476),
    ("gravity", (_F32, N_JOINTS), 672),
], 700)
#: Measurement packet (KRC -> PC), 916 bytes: ``tFriMsrData``.
MSR_DTYPE = _struct([("head", HEAD_DTYPE, 0), ("krl", KRL_DTYPE, 8), ("intf", _INTF_DTYPE, 140),
                     ("robot", _ROBOT_DTYPE, 180), ("data", _MSR_DATA_DTYPE, 216)], MSR_PACKET_SIZE)
_CMD_DATA_DTYPE = _struct([
    ("cmdFlags", _U32, 0),
    ("jntPos", (_F32, N_JOINTS), 4),
    ("cartPos", (_F32, 12), 32),
    ("addJntTrq", (_F32, N_JOINTS), 80),
    ("addTcpFT", (_F32, 6), 108),
    ("jntStiffness", (_F32, N_JOINTS), 132),
    ("jntDamping", (_F32, N_JOINTS), 160),
    ("cartStiffness", (_F32, 6), 188),
    ("cartDamping", (_F32, 6), 212),
], 236)
#: Command packet (PC -> KRC), 376 bytes: ``tFriCmdData``.
CMD_DTYPE = _struct([("head", HEAD_DTYPE, 0), ("krl", KRL_DTYPE, 8), ("cmd", _CMD_DATA_DTYPE, 140)],
                    CMD_PACKET_SIZE)


def field_offsets(dtype: np.dtype, prefix: str = "", base: int = 0) -> dict[str, tuple[int, np.dtype, tuple]]:
    """Every leaf field of a (nested) struct dtype: ``{"intf.stat.latency": (byte offset, base dtype, shape)}``."""
    out: dict[str, tuple[int, np.dtype, tuple]] = {}
    for name in dtype.names:
        sub, off = dtype.fields[name][:2]
        path = f"{prefix}{name}"
        if sub.names is not None:
            out.update(field_offsets(sub, path + ".", base + off))
        else:
            out[path] = (base + off, sub.base, sub.shape)
    return out


def _new(dtype: np.dtype, datagram_id: int) -> np.ndarray:
    rec = np.zeros((), dtype=dtype)
    rec["head"]["packetSize"] = dtype.itemsize
    rec["head"]["datagramId"] = datagram_id
    return rec


def new_measurement() -> np.ndarray:
    """A zeroed, writable measurement record (0-d array of :data:`MSR_DTYPE`) with its header's size and id."""
    return _new(MSR_DTYPE, MSR_DATAGRAM_ID)


def new_command() -> np.ndarray:
    """A zeroed, writable command record (0-d array of :data:`CMD_DTYPE`) with its header's size and id."""
    return _new(CMD_DTYPE, CMD_DATAGRAM_ID)


def _check(rec: np.ndarray, kind: str, datagram_id: int, size: int, positions: tuple[str, ...]) -> None:
    head = rec["head"]
    if int(head["datagramId"]) != datagram_id:
        raise FriPacketError(f"{kind} packet has datagramId 0x{int(head['datagramId']):04x}, expected "
                             f"0x{datagram_id:04x}")
    if int(head["packetSize"]) != size:
        raise FriPacketError(f"{kind} packet's packetSize field is {int(head['packetSize'])}, expected {size}")
    for path in positions:
        group, name = path.split(".")
        values = rec[group][name]
        if not np.isfinite(values).all():
            raise FriPacketError(f"{kind} packet's {path} is not finite: {np.asarray(values).tolist()}")


def _decode(data, dtype: np.dtype, kind: str, datagram_id: int, positions: tuple[str, ...]) -> np.ndarray:
    try:
        n = len(data)
    except TypeError as exc:
        raise FriPacketError(f"{kind} packet must be bytes, got {type(data).__name__}") from exc
    if n != dtype.itemsize:
        raise FriPacketError(f"{kind} packet has {n} bytes, expected {dtype.itemsize}")
    rec = np.frombuffer(data, dtype=dtype, count=1).reshape(())
    _check(rec, kind, datagram_id, dtype.itemsize, positions)
    return rec


_MSR_POSITIONS = ("data.msrJntPos", "data.cmdJntPos", "data.cmdJntPosFriOffset")
_CMD_POSITIONS = ("cmd.jntPos",)


def decode_measurement(data) -> np.ndarray:
    """A measurement datagram (916 bytes) as a 0-d :data:`MSR_DTYPE` array (read-only view; ``.copy()`` to edit).

    Raises :class:`FriPacketError` for a wrong size, datagram id or ``packetSize`` field, or non-finite
    measured or commanded joint positions.
    """
    return _decode(data, MSR_DTYPE, "measurement", MSR_DATAGRAM_ID, _MSR_POSITIONS)


def decode_command(data) -> np.ndarray:
    """A command datagram (376 bytes) as a 0-d :data:`CMD_DTYPE` array (read-only view).

    Raises :class:`FriPacketError` for a wrong size, datagram id or ``packetSize`` field, or non-finite
    commanded joint positions ``cmd.jntPos``.
    """
    return _decode(data, CMD_DTYPE, "command", CMD_DATAGRAM_ID, _CMD_POSITIONS)


def _encode(rec, dtype: np.dtype, kind: str, datagram_id: int, positions: tuple[str, ...]) -> bytes:
    if not isinstance(rec, np.ndarray | np.void) or rec.dtype != dtype:
        raise FriPacketError(f"{kind} record must be a {kind} structured array (dtype {kind.upper()[:3]}_DTYPE), "
                             f"got {type(rec).__name__} of dtype {getattr(rec, 'dtype', None)}")
    _check(np.asarray(rec).reshape(()), kind, datagram_id, dtype.itemsize, positions)
    return rec.tobytes()


def encode_measurement(rec) -> bytes:
    """The 916-byte datagram of a measurement record, after the checks of :func:`decode_measurement`."""
    return _encode(rec, MSR_DTYPE, "measurement", MSR_DATAGRAM_ID, _MSR_POSITIONS)


def encode_command(rec) -> bytes:
    """The 376-byte datagram of a command record, after the checks of :func:`decode_command`."""
    return _encode(rec, CMD_DTYPE, "command", CMD_DATAGRAM_ID, _CMD_POSITIONS)


def setpoint(msr) -> np.ndarray:
    """The KRC's total joint setpoint ``cmdJntPos + cmdJntPosFriOffset`` (7,) [rad], in float64.

    What the remote must command while not in command mode, so that the switch causes no jump.
    """
    data = msr["data"]
    return data["cmdJntPos"].astype(np.float64) + data["cmdJntPosFriOffset"].astype(np.float64)


def seq_newer(seq: int, last: int) -> bool:
    """Whether uint16 counter ``seq`` is newer than ``last`` (serial number arithmetic, RFC 1982).

    Newer means ahead by 1 .. 32767 modulo 65536: a counter that wrapped from 65535 to 0 is newer; a
    duplicate or a packet from the past is not.
    """
    d = (int(seq) - int(last)) % SEQ_MODULUS
    return 0 < d < SEQ_MODULUS // 2
