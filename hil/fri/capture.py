"""FRI packet captures as pcap files (Wireshark and tcpdump open them), written atomically, read back for replay.

::

    from hil.fri.capture import CaptureWriter, capture_records, iter_fri, read_capture

    with CaptureWriter("run.pcap") as cap:             # appears at close (temp file + rename)
        cap.write(datagram, src=("192.168.0.10", 49001), dst=("192.168.0.2", 49938), t=time.perf_counter())
    packets = read_capture("run.pcap")                 # [CapturedPacket(t, src, dst, payload)]
    for t, direction, rec in iter_fri("run.pcap"):     # decoded: "msr" (KRC -> PC) or "cmd" records
        ...
    rows = capture_records("run.pcap")                 # per-cycle records (RECORD_DTYPE), for replay

Format: classic pcap (not pcapng), nanosecond variant (magic ``0xa1b23c4d``), version 2.4, link type
101 ``LINKTYPE_RAW`` (each packet starts with its IPv4 header). Every datagram is stored as an IPv4
header (20 bytes, no options, TTL 64, protocol 17, header checksum computed), a UDP header (8 bytes,
checksum 0: "none", valid for UDP over IPv4) and the FRI payload, with the source and destination
address the socket saw. Timestamps: the writer maps the ``time.perf_counter()`` values it is given
onto the wall clock (``time.time_ns()`` at the writer's creation), so packet times stay as precise as
the monotonic clock and the file shows real dates. In Wireshark, "Decode As... UDP port 49938" shows
the payload as data (there is no FRI dissector).

The reader takes our files and any pcap of IPv4/UDP with link type RAW (101), Ethernet (1), BSD
loopback NULL (0) or LOOP (108), or Linux cooked SLL (113), microsecond or nanosecond timestamps,
either byte order; non-UDP packets are skipped. A truncated file raises :class:`CaptureError` naming
the byte offset.
"""

from __future__ import annotations

import io
import logging
import os
import socket
import struct
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import numpy as np

from electrograsp.errors import InvalidInputError

from .packets import CMD_PACKET_SIZE, MSR_PACKET_SIZE, FriPacketError, decode_command, decode_measurement

__all__ = [
    "LINKTYPE_RAW",
    "PCAP_MAGIC_NS",
    "CaptureError",
    "CaptureWriter",
    "CapturedPacket",
    "capture_records",
    "iter_fri",
    "read_capture",
]

log = logging.getLogger(__name__)

#: pcap magic of the nanosecond-timestamp variant (as written in the file's byte order).
PCAP_MAGIC_NS = 0xA1B23C4D
#: pcap magic of the classic microsecond variant.
PCAP_MAGIC_US = 0xA1B2C3D4
#: Link type of raw IPv4/IPv6 packets.
LINKTYPE_RAW = 101
_LINKTYPE_NULL, _LINKTYPE_ETHERNET, _LINKTYPE_LOOP, _LINKTYPE_SLL = 0, 1, 108, 113
#: Largest packet stored (the snap length in the file header).
SNAPLEN = 65535
_IP_TTL = 64
_IP_PROTO_UDP = 17
_GLOBAL = struct.Struct("<IHHiIII")
_RECORD = struct.Struct("<IIII")
_IPV4 = struct.Struct("!BBHHHBBH4s4s")
_UDP = struct.Struct("!HHHH")


class CaptureError(InvalidInputError):
    """A capture file that cannot be read: not pcap, unsupported link type, truncated."""


class CapturedPacket(NamedTuple):
    """One UDP datagram of a capture."""

    t: float  # [s] since the epoch (wall clock; float64: about 0.2 us resolution)
    t_ns: int  # [ns] since the epoch, exact as stored
    src: tuple[str, int]  # (IPv4 address, UDP port)
    dst: tuple[str, int]
    payload: bytes


def _checksum(header: bytes) -> int:
    words = np.frombuffer(header, dtype=">u2")
    s = int(words.sum(dtype=np.uint64))
    while s >> 16:
        s = (s & 0xFFFF) + (s >> 16)
    return ~s & 0xFFFF


def _addr(host: str) -> bytes:
    try:
        return socket.inet_aton(host or "0.0.0.0")
    except OSError as exc:
        raise InvalidInputError(f"capture addresses must be IPv4, got {host!r}") from exc


class CaptureWriter:
    """Writes UDP datagrams to a pcap file (see the module docstring); the file appears at :meth:`close`.

    Thread-safe enough for one writer thread; buffered (``buffer_bytes``), so a capture costs a few
    microseconds per packet.
    """

    def __init__(self, path, *, buffer_bytes: int = 1 << 20) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
        self._tmp = Path(tmp)
        self._fh = io.BufferedWriter(os.fdopen(fd, "wb", buffering=0), buffer_size=buffer_bytes)
        self._wall0 = time.time_ns()
        self._perf0 = time.perf_counter()
        self._ident = 0
        self.count = 0
        self._fh.write(_GLOBAL.pack(PCAP_MAGIC_NS, 2, 4, 0, 0, SNAPLEN, LINKTYPE_RAW))

    @property
    def closed(self) -> bool:
        return self._fh is None

    def write(self, payload: bytes, src: tuple[str, int], dst: tuple[str, int], t: float | None = None) -> None:
        """Store ``payload`` sent from ``src`` to ``dst`` at ``t`` (a ``time.perf_counter()`` value; default now)."""
        if self._fh is None:
            raise InvalidInputError(f"capture {self.path} is closed")
        t = time.perf_counter() if t is None else t
        ns = self._wall0 + round((t - self._perf0) * 1e9)
        n = len(payload)
        self._ident = (self._ident + 1) & 0xFFFF
        ip = bytearray(_IPV4.pack(0x45, 0, 20 + 8 + n, self._ident, 0x4000, _IP_TTL, _IP_PROTO_UDP, 0,
                                  _addr(src[0]), _addr(dst[0])))
        ip[10:12] = _checksum(bytes(ip)).to_bytes(2, "big")
        udp = _UDP.pack(int(src[1]), int(dst[1]), 8 + n, 0)
        size = 28 + n
        self._fh.write(_RECORD.pack(ns // 1_000_000_000, ns % 1_000_000_000, size, size))
        self._fh.write(ip)
        self._fh.write(udp)
        self._fh.write(payload)
        self.count += 1

    def close(self) -> None:
        """Flush and move the file into place (atomic rename). Idempotent."""
        if self._fh is None:
            return
        fh, self._fh = self._fh, None
        try:
            fh.flush()
            os.fsync(fh.fileno())
            fh.close()
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self._tmp, 0o666 & ~umask)
            os.replace(self._tmp, self.path)
            log.info("capture %s: %d packets", self.path, self.count)
        except BaseException:
            self._tmp.unlink(missing_ok=True)
            raise

    def abort(self) -> None:
        """Drop the capture (no file appears)."""
        if self._fh is not None:
            fh, self._fh = self._fh, None
            fh.close()
            self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> CaptureWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _ip_payload(frame: bytes, linktype: int, swapped: bool) -> bytes | None:
    if linktype == LINKTYPE_RAW:
        return frame
    if linktype == _LINKTYPE_ETHERNET:
        if len(frame) < 14 or frame[12:14] != b"\x08\x00":
            return None
        return frame[14:]
    if linktype in (_LINKTYPE_NULL, _LINKTYPE_LOOP):
        if len(frame) < 4:
            return None
        order = "big" if linktype == _LINKTYPE_LOOP else ("big" if swapped else "little")
        return frame[4:] if int.from_bytes(frame[:4], order) == socket.AF_INET else None
    if linktype == _LINKTYPE_SLL:
        if len(frame) < 16 or frame[14:16] != b"\x08\x00":
            return None
        return frame[16:]
    raise CaptureError(f"unsupported pcap link type {linktype}; valid: 0, 1, 101, 108, 113")


def _udp(ip: bytes) -> tuple[tuple[str, int], tuple[str, int], bytes] | None:
    if len(ip) < 20 or ip[0] >> 4 != 4:
        return None
    ihl = (ip[0] & 0x0F) * 4
    if ip[9] != _IP_PROTO_UDP or len(ip) < ihl + 8:
        return None
    total = int.from_bytes(ip[2:4], "big")
    sport, dport, length, _ = _UDP.unpack_from(ip, ihl)
    end = min(ihl + length, total if total else len(ip), len(ip))
    src = (socket.inet_ntoa(ip[12:16]), sport)
    dst = (socket.inet_ntoa(ip[16:20]), dport)
    return src, dst, bytes(ip[ihl + 8:end])


def read_capture(path) -> list[CapturedPacket]:
    """Every UDP/IPv4 datagram of a pcap file, in file order (see the module docstring)."""
    data = Path(path).read_bytes()
    if len(data) < 24:
        raise CaptureError(f"{path}: {len(data)} bytes, too short for a pcap header (24)")
    magic_le = int.from_bytes(data[:4], "little")
    magics = {PCAP_MAGIC_NS: ("<", 1), PCAP_MAGIC_US: ("<", 1000)}
    swapped = False
    if magic_le in magics:
        endian, scale = magics[magic_le]
    else:
        magic_be = int.from_bytes(data[:4], "big")
        if magic_be not in magics:
            raise CaptureError(f"{path} is not a pcap file (magic 0x{magic_le:08x}); pcapng is not supported")
        endian, scale = ">", magics[magic_be][1]
        swapped = True
    linktype = struct.unpack_from(endian + "I", data, 20)[0] & 0xFFFF
    rec = struct.Struct(endian + "IIII")
    out = []
    off = 24
    while off < len(data):
        if off + 16 > len(data):
            raise CaptureError(f"{path}: truncated packet record header at byte {off}")
        sec, frac, incl, _orig = rec.unpack_from(data, off)
        off += 16
        if off + incl > len(data):
            raise CaptureError(f"{path}: packet at byte {off - 16} claims {incl} bytes, {len(data) - off} remain")
        frame = data[off:off + incl]
        off += incl
        ip = _ip_payload(frame, linktype, swapped)
        parsed = _udp(ip) if ip is not None else None
        if parsed is not None:
            ns = sec * 1_000_000_000 + frac * scale
            out.append(CapturedPacket(ns * 1e-9, ns, *parsed))
    return out


def iter_fri(path) -> Iterator[tuple[float, str, np.ndarray]]:
    """The FRI packets of a capture, decoded: ``(t [s], "msr" | "cmd", record)``; others are skipped
    (logged at debug level), so is a malformed FRI packet (logged as a warning)."""
    for p in read_capture(path):
        n = len(p.payload)
        try:
            if n == MSR_PACKET_SIZE:
                yield p.t, "msr", decode_measurement(p.payload)
            elif n == CMD_PACKET_SIZE:
                yield p.t, "cmd", decode_command(p.payload)
            else:
                log.debug("skipping a %d-byte datagram at t=%.6f (not FRI)", n, p.t)
        except FriPacketError as exc:
            log.warning("malformed FRI packet at t=%.6f from %s: %s", p.t, p.src, exc)


def capture_records(path) -> np.ndarray:
    """Per-cycle records (:data:`~hil.fri.records.RECORD_DTYPE`) rebuilt from a capture: each command
    paired with the measurement it answers (its ``reflSeqCount``, the latest such measurement before it).

    ``t_recv`` / ``t_send`` are the capture times [s since the epoch] of the measurement and the answer;
    ``krc_time`` the unwrapped measurement counter times ``desiredMsrSampleTime``; ``gap`` the
    measurements since the previous answered one minus one; ``request`` read with the Stanford handshake
    (``$FRI_FRM_INT[16]``), ``phase`` 0 and ``plan_index`` -1 (not on the wire); ``holding`` False.
    Unanswered measurements have no row.
    """
    from .handshake import STANFORD_INT_INDEX
    from .packets import SEQ_MODULUS, setpoint
    from .records import RECORD_DTYPE

    pending: dict[int, tuple[float, np.ndarray]] = {}
    rows = []
    last_seq = None
    cycles = 0
    for t, kind, rec in iter_fri(path):
        if kind == "msr":
            pending[int(rec["head"]["sendSeqCount"])] = (t, rec)
            if len(pending) > 1024:  # measurements nobody answered: forget the oldest
                pending.pop(next(iter(pending)))
            continue
        refl = int(rec["head"]["reflSeqCount"])
        if refl not in pending:
            continue
        t_msr, msr = pending.pop(refl)
        gap = 0 if last_seq is None else (refl - last_seq) % SEQ_MODULUS - 1
        cycles += gap + 1
        last_seq = refl
        intf, robot, st = msr["intf"], msr["robot"], msr["intf"]["stat"]
        cycle = round(float(intf["desiredMsrSampleTime"]), 6) or 0.001
        request = int(rec["krl"]["intData"][STANFORD_INT_INDEX])
        rows.append((t_msr, t, refl, cycles * cycle, gap, int(rec["head"]["sendSeqCount"]), int(intf["state"]),
                     int(intf["quality"]), int(robot["error"]), int(robot["warning"]), int(st["missCounter"]),
                     float(st["answerRate"]), float(st["latency"]), float(st["jitter"]),
                     request if request in (0, 10, 20) else 0, 0, -1, False, setpoint(msr),
                     msr["data"]["msrJntPos"].astype(np.float64), rec["cmd"]["jntPos"].astype(np.float64)))
    return np.array(rows, dtype=RECORD_DTYPE)
