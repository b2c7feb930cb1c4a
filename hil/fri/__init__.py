"""KUKA LWR4 Fast Research Interface (FRI) over UDP: the packet codec, our remote (the controller side), a
mock KRC (the robot side), link quality, fault injection, packet captures and per-cycle records.

::

    from hil.fri import FriRemote, KrcConfig, MockKrc, RemoteConfig

    with FriRemote(RemoteConfig(host="127.0.0.1", port=0)) as remote, \\
         MockKrc(KrcConfig(remote=remote.address, cycle_s=0.002)) as krc:
        first = remote.connect()
        result = remote.stream(plan_from(first.setpoint))     # (N, 7) [rad] at remote.cycle_s
        result.raise_for_status()

Modules: :mod:`~hil.fri.packets` (wire format), :mod:`~hil.fri.handshake` (the two KRL handshakes),
:mod:`~hil.fri.remote`, :mod:`~hil.fri.mock_krc`, :mod:`~hil.fri.quality`, :mod:`~hil.fri.faults`,
:mod:`~hil.fri.plant` (servo model of the arm), :mod:`~hil.fri.capture` (pcap files),
:mod:`~hil.fri.records` (per-cycle records).
"""

from .capture import CapturedPacket, CaptureError, CaptureWriter, capture_records, iter_fri, read_capture
from .faults import FaultInjector, LinkFaults
from .handshake import Handshake, Request
from .mock_krc import DEFAULT_PORT, KrcConfig, MockKrc
from .packets import (
    CMD_DATAGRAM_ID,
    CMD_DTYPE,
    CMD_PACKET_SIZE,
    MSR_DATAGRAM_ID,
    MSR_DTYPE,
    MSR_PACKET_SIZE,
    CmdFlags,
    ControlMode,
    FriPacketError,
    FriQuality,
    FriState,
    RobotError,
    RobotWarning,
    decode_command,
    decode_measurement,
    encode_command,
    encode_measurement,
    new_command,
    new_measurement,
    setpoint,
)
from .plant import PlantConfig, ServoPlant
from .quality import LinkStats, QualityMonitor, QualityThresholds
from .records import KRC_RECORD_DTYPE, RECORD_DTYPE, load_records, save_records
from .remote import (
    PLAN_START_TOLERANCE,
    CycleRecord,
    Decision,
    FriError,
    FriRemote,
    FriStreamError,
    FriTimeoutError,
    Phase,
    RemoteConfig,
    StreamResult,
    StreamRun,
    StreamStatus,
)

__all__ = [
    "CMD_DATAGRAM_ID",
    "CMD_DTYPE",
    "CMD_PACKET_SIZE",
    "DEFAULT_PORT",
    "KRC_RECORD_DTYPE",
    "MSR_DATAGRAM_ID",
    "MSR_DTYPE",
    "MSR_PACKET_SIZE",
    "PLAN_START_TOLERANCE",
    "RECORD_DTYPE",
    "CaptureError",
    "CaptureWriter",
    "CapturedPacket",
    "CmdFlags",
    "ControlMode",
    "CycleRecord",
    "Decision",
    "FaultInjector",
    "FriError",
    "FriPacketError",
    "FriQuality",
    "FriRemote",
    "FriState",
    "FriStreamError",
    "FriTimeoutError",
    "Handshake",
    "KrcConfig",
    "LinkFaults",
    "LinkStats",
    "MockKrc",
    "Phase",
    "PlantConfig",
    "QualityMonitor",
    "QualityThresholds",
    "RemoteConfig",
    "Request",
    "RobotError",
    "RobotWarning",
    "ServoPlant",
    "StreamResult",
    "StreamRun",
    "StreamStatus",
    "capture_records",
    "decode_command",
    "decode_measurement",
    "encode_command",
    "encode_measurement",
    "iter_fri",
    "load_records",
    "new_command",
    "new_measurement",
    "read_capture",
    "save_records",
    "setpoint",
]
