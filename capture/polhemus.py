"""Polhemus Liberty logs: read (binary ``LY`` records and ASCII output, with their faults) and write.

::

    from capture.polhemus import LibertyFormat, read_liberty, write_liberty

    log = read_liberty("grasp.liberty")          # format from a sidecar, else inferred from the bytes
    log.stations                                 # (1, 2, 3, ...) station numbers, ascending
    tr = log[2]                                  # or log.station(2)
    tr.t, tr.position, tr.quaternion, tr.valid   # (F,) [s], (F, 3) [m], (F, 4) wxyz unit, (F,) bool
    log.problems                                 # [Problem(kind, offset, line, station, frame, count, message)]

The formats (Polhemus Liberty manual URM03PH156, PDI SDK, vrpn ``vrpn_Tracker_Liberty.C``):

- **Binary** (``F1``): each record is an 8-byte header (preamble ``"LY"`` = int16 0x594C little-endian,
  station u8, initiating command u8, error u8, reserved u8, payload length int16) and a payload of
  little-endian float32 position x, y, z (inches, or cm after ``U1``), the orientation (quaternion
  W, X, Y, Z, or Euler azimuth, elevation, roll [deg]) and a uint32 clock (timestamp [ms] or frame
  count). Payload length 32 means a quaternion, 28 Euler angles.
- **ASCII** (``F0``): one record per line ending CR LF: station number (2 characters), initiating
  command character, error character (a space when there is none), then space-separated fixed-width
  fields: position ``3 x Sxxx.xxx``, orientation quaternion ``4 x Sx.xxxx`` or Euler ``3 x Sxxx.xxx``,
  the clock as an integer. The reader splits fields on white space, so wider fields parse too.

The output list is not in the log, so a :class:`LibertyFormat` (mode, units, orientation, clock, rate)
says how a file was recorded. :func:`read_liberty` takes it from, in order: the ``fmt`` argument, a
JSON sidecar ``<log>.format.json`` (which :func:`write_liberty` writes by default), or the bytes:
binary if plausible ``LY`` headers are found, else ASCII; the orientation from the payload length
(binary) or the number of fields (ASCII); the clock from the median step between frames (about 1 for
frame counts, about 1000 / rate for millisecond timestamps). Units cannot be told from the bytes:
inches (the Liberty's power-up default) unless ``units=`` or the sidecar says cm.

Choices (documented here because they shape every result):

- **Frames.** In continuous mode the Liberty sends one record per active station per frame (240 Hz),
  stations in ascending order, all with the same clock. A new frame starts where the clock changes or
  the station number does not increase. Every station shares one uniform frame axis: a station missing
  from a frame (a sensor that vanished: the hardware then sends nothing for it) is ``valid=False`` there
  (``present=False``), and frames missing altogether (a clock gap of n frames) are inserted as n invalid
  frames (``dropped_frames``). The frame step is the clock step rounded to whole frames, frame by frame,
  so a clock slightly off the nominal rate does not accumulate an error.
- **Time.** ``t[k] = t0 + k / rate_hz`` [s], ``t0`` the device clock of the first frame (timestamp / 1000,
  or frame count / rate_hz). The raw device clock of each frame (unwrapped; -1 where a frame was
  inserted) is in ``log.clock``.
- **Clock faults.** A uint32 wrap (a negative step that is a small forward step modulo 2^32) is unwrapped
  and reported (``timestamp_wrap``). A backward step, a forward step beyond ``max_dropped_s`` (a
  corrupt clock, not a data gap: inserting the frames could take any amount of memory) or a clock that
  does not advance are reported as ``timestamp_jump``; the frame axis then advances by one frame.
- **Invalid samples** have NaN position and quaternion; their cause is in ``log.problems``. A sample
  is invalid when its record is missing, truncated, non-finite (``nan``), beyond :data:`MAX_RANGE_M` from
  the source (``saturated``), has a non-unit quaternion or an Euler angle out of range
  (``bad_orientation``), or carries a non-zero error byte (``error_flag``; ``flagged_valid=True`` keeps
  such samples valid; the codes are in ``.error``).
- **Quaternions** are normalised and made continuous in time: the first valid one of each station has
  ``w >= 0``, every later valid one the sign that puts it in the hemisphere of the previous valid one
  (``q`` and ``-q`` are the same rotation; continuity makes interpolation and filtering safe).
- **Damage.** Records are found by scanning for ``"LY"`` and checking the header (station 1..16, the
  expected payload length); runs of records at the record stride are trusted. A header whose record is
  cut short by the next record or the end of the file is a ``truncated_record``; bytes between records
  that belong to no record are a ``resync``. A clean file (every stride a plausible header) is read with
  one ``np.frombuffer``; only a damaged one is scanned. A record cut short and followed by garbage
  that makes up its length cannot be told from a complete one (the format has no checksum): its
  values are then checked like any other's. ASCII lines that do not parse are ``truncated_record`` (a
  valid header with too few fields, or an unterminated last line) or ``resync``; a line longer than
  the common width that ends in a record (garbage or a cut record before it, or two records after a
  lost line end) gives that record, and the part before it is reported (or read, if it is one).
- **Gap filling** (``fill_gaps=seconds``): runs of invalid samples between two valid ones lasting at most
  that long (``run length / rate_hz``) are filled, positions linearly and quaternions by SLERP; they get
  ``valid=True`` and ``filled=True``. A longer interior run raises :class:`LibertyGapError` (nothing is
  filled). Runs at the start or end of a track cannot be interpolated and stay invalid.
- Every problem records the byte ``offset`` of the first record or byte concerned (ASCII also the
  1-based ``line``), the station and frame where they apply, and how many frames, records, lines or
  bytes it spans (``count``). ``strict=True`` raises :class:`LibertyFormatError` on any problem.
"""

from __future__ import annotations

import json
import logging
import math
import os
import warnings
from collections import Counter
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from enum import StrEnum
from pathlib import Path
from typing import Any, Literal

import numpy as np

from electrograsp._cache import atomic_write_bytes
from electrograsp.errors import ConfigError, InvalidInputError

from . import _quat

__all__ = [
    "ASCII_CLOCK_FORMAT",
    "ASCII_EULER_FORMAT",
    "ASCII_POSITION_FORMAT",
    "ASCII_QUATERNION_FORMAT",
    "CM_M",
    "DEFAULT_RATE_HZ",
    "EULER_RANGE_TOL_DEG",
    "HEADER_BYTES",
    "INCH_M",
    "MAX_DROPPED_S",
    "MAX_RANGE_M",
    "MAX_STATION",
    "PAYLOAD_BYTES",
    "PREAMBLE",
    "QUAT_NORM_TOL",
    "SIDECAR_SUFFIX",
    "LibertyFormat",
    "LibertyFormatError",
    "LibertyGapError",
    "LibertyLog",
    "Problem",
    "ProblemKind",
    "StationTrack",
    "encode_liberty",
    "parse_liberty",
    "read_liberty",
    "sidecar_path",
    "write_liberty",
]

log = logging.getLogger(__name__)

#: Metres per inch (the Liberty's default unit, ``U0``).
INCH_M = 0.0254
#: Metres per centimetre (``U1``).
CM_M = 0.01
#: Frame rate of the Liberty 240/8 and 240/16 [Hz].
DEFAULT_RATE_HZ = 240.0
#: Highest station number (Liberty 240/16: 16 sensors); stations are numbered from 1.
MAX_STATION = 16
#: The record preamble, int16 0x594C little-endian.
PREAMBLE = b"LY"
#: Bytes of a binary record header.
HEADER_BYTES = 8
#: Payload bytes of a binary record by orientation: position 12 + orientation 16 or 12 + clock 4.
PAYLOAD_BYTES = {"quaternion": 32, "euler": 28}
#: A position farther than this from the source [m] is a saturated or corrupt reading: a few times the
#: specified range of the Liberty's sources, so no genuine reading is refused.
MAX_RANGE_M = 3.0
#: A quaternion whose norm differs from 1 by more than this is corrupt (the Liberty outputs unit
#: quaternions; float32 and the 4 ASCII decimals keep the norm within about 2e-4 of 1).
QUAT_NORM_TOL = 1e-2
#: Slack on the Euler ranges (azimuth and roll +-180, elevation +-90) [deg]; rounding reaches 5e-4.
EULER_RANGE_TOL_DEG = 1e-2
#: A forward clock step of at most this many seconds is dropped frames (inserted as invalid frames);
#: a longer one is reported as a clock jump (``read_liberty(max_dropped_s=...)``).
MAX_DROPPED_S = 2.0
#: Name suffix of the JSON sidecar that records a log's :class:`LibertyFormat`.
SIDECAR_SUFFIX = ".format.json"
#: ASCII field formats (the Liberty's standard-precision items): position ``Sxxx.xxx`` (2), Euler
#: ``Sxxx.xxx`` (4), quaternion ``Sx.xxxx`` (7), timestamp / frame count (8 / 9) as an integer.
ASCII_POSITION_FORMAT = "%8.3f"
ASCII_EULER_FORMAT = "%8.3f"
ASCII_QUATERNION_FORMAT = "%7.4f"
ASCII_CLOCK_FORMAT = "%10d"

_UINT32 = 1 << 32
_ASCII_HEADER = 4  # station (2), command (1), error (1)
_ERROR_PRINTABLE = (33, 126)  # error codes an ASCII record can carry (0 is written as a space)
_SNIFF_LINES = 2000  # lines looked at to tell an ASCII log and its orientation
_ASCII_BLOCK_LINES = 4096  # lines parsed by one vectorised call (a malformed number sends its block line by line)
_NUMERIC_CHAR = np.zeros(256, bool)  # characters of the numbers of an ASCII record (nan and inf included)
_NUMERIC_CHAR[np.frombuffer(b"0123456789+-.eE \tnaNAifIF", np.uint8)] = True


# ---------------------------------------------------------------------------------------------- records
class ProblemKind(StrEnum):
    """What went wrong where in a log."""

    TRUNCATED_RECORD = "truncated_record"  # a record cut short (by the next record or the end of the file)
    RESYNC = "resync"  # bytes or lines between records that belong to no record, skipped
    NAN = "nan"  # a non-finite position or orientation
    SATURATED = "saturated"  # a position beyond MAX_RANGE_M
    BAD_ORIENTATION = "bad_orientation"  # a non-unit quaternion or an Euler angle out of range
    ERROR_FLAG = "error_flag"  # a record with a non-zero error byte / character
    DROPPED_FRAMES = "dropped_frames"  # a clock gap: whole frames missing, inserted as invalid
    SENSOR_DROPOUT = "sensor_dropout"  # a station absent from frames where others are present
    TIMESTAMP_WRAP = "timestamp_wrap"  # the uint32 clock wrapped (unwrapped)
    TIMESTAMP_JUMP = "timestamp_jump"  # the clock went backwards, jumped far ahead or did not advance


@dataclass(frozen=True)
class Problem:
    """One problem of a log, at its place in the file."""

    kind: ProblemKind  # what
    offset: int  # byte offset in the file of the first record (or byte) concerned
    line: int | None  # 1-based line number (ASCII logs), else None
    station: int | None  # station concerned, None for the whole frame / file
    frame: int | None  # first frame concerned (index on the log's frame axis)
    count: int  # frames (sample and clock problems), records, lines or bytes (resync) spanned
    message: str  # human-readable detail

    def __str__(self) -> str:
        where = f"line {self.line}" if self.line is not None else f"byte {self.offset}"
        st = f" station {self.station}" if self.station is not None else ""
        fr = f" frame {self.frame}" if self.frame is not None else ""
        return f"{self.kind.value} at {where}{st}{fr}: {self.message}"


class LibertyFormatError(InvalidInputError):
    """A file that holds no readable Liberty record, or contradicts the format it was said to have."""


class LibertyGapError(InvalidInputError):
    """An invalid run longer than the ``fill_gaps`` limit; ``.gaps`` lists (station, frame, t, seconds)."""

    def __init__(self, message: str, gaps: list[tuple[int, int, float, float]], limit_s: float) -> None:
        super().__init__(message)
        self.gaps = gaps
        self.limit_s = limit_s


@dataclass(frozen=True)
class LibertyFormat:
    """How a Liberty log was recorded (the output list is not in the file)."""

    mode: Literal["binary", "ascii"] = "binary"  # F1 binary LY records, or F0 ASCII lines
    units: Literal["in", "cm"] = "in"  # position units in the file: U0 inches (default) or U1 cm
    orientation: Literal["quaternion", "euler"] = "quaternion"  # W, X, Y, Z, or azimuth, elevation, roll [deg]
    clock: Literal["timestamp", "frame_count"] = "timestamp"  # uint32 timestamp [ms], or frame count
    rate_hz: float = DEFAULT_RATE_HZ  # frame rate [Hz]

    def __post_init__(self) -> None:
        choices = {"mode": ("binary", "ascii"), "units": ("in", "cm"), "orientation": ("quaternion", "euler"),
                   "clock": ("timestamp", "frame_count")}
        for name, valid in choices.items():
            if getattr(self, name) not in valid:
                raise ConfigError(f"LibertyFormat.{name} = {getattr(self, name)!r}; valid: {', '.join(valid)}")
        rate = self.rate_hz
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not math.isfinite(rate) or rate <= 0:
            raise ConfigError(f"LibertyFormat.rate_hz = {rate!r}; must be a positive finite number [Hz]")

    @property
    def unit_m(self) -> float:
        """Metres per file unit."""
        return INCH_M if self.units == "in" else CM_M

    @property
    def payload_bytes(self) -> int:
        """Payload length of a binary record."""
        return PAYLOAD_BYTES[self.orientation]

    @property
    def record_bytes(self) -> int:
        """Bytes of a binary record, header included."""
        return HEADER_BYTES + self.payload_bytes

    @property
    def clock_period(self) -> float:
        """Clock units per frame: ms per frame for timestamps, 1 for frame counts."""
        return 1000.0 / self.rate_hz if self.clock == "timestamp" else 1.0

    @property
    def n_fields(self) -> int:
        """Numbers per record after the header: position, orientation, clock."""
        return 3 + (4 if self.orientation == "quaternion" else 3) + 1

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> LibertyFormat:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ConfigError(f"LibertyFormat: unknown keys {unknown}; valid: {sorted(known)}")
        return cls(**dict(d))


@dataclass(frozen=True, eq=False)
class StationTrack:
    """One station on the log's frame axis; every array has the log's F frames."""

    station: int  # station number (1..16)
    t: np.ndarray  # (F,) [s] frame times (shared with the log)
    position: np.ndarray  # (F, 3) [m] sensor origin in the source frame; NaN where not valid
    quaternion: np.ndarray  # (F, 4) w, x, y, z unit, sensor to source, hemisphere-continuous; NaN where not valid
    valid: np.ndarray  # (F,) bool: a usable sample (measured, or filled when filled is True)
    filled: np.ndarray  # (F,) bool: interpolated by fill_gaps (valid is True there)
    present: np.ndarray  # (F,) bool: the file has a record of this station in this frame
    error: np.ndarray  # (F,) uint8 error byte of the record (0: none or no record)
    offset: np.ndarray  # (F,) int64 byte offset of the record in the file, -1 where there is none

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True, eq=False)
class LibertyLog:
    """A Liberty log on one uniform frame axis: per station data, the problems found, the format used."""

    stations: tuple[int, ...]  # station numbers, ascending
    t: np.ndarray  # (F,) [s] frame times, t0 + k / rate_hz
    clock: np.ndarray  # (F,) int64 device clock per frame (unwrapped, ms or frame count); -1 where inserted
    tracks: dict[int, StationTrack]  # per station
    problems: list[Problem]  # in file order
    format: LibertyFormat  # the format the file was read with (given, sidecar or inferred)
    source: str = "<bytes>"  # the path read, for messages
    n_records: int = 0  # records read
    format_inferred: tuple[str, ...] = field(default=())  # format fields that were inferred from the bytes

    def __getitem__(self, station: int) -> StationTrack:
        return self.station(station)

    def __contains__(self, station: object) -> bool:
        return station in self.tracks

    def station(self, n: int) -> StationTrack:
        """The track of station ``n``."""
        try:
            return self.tracks[int(n)]
        except (KeyError, TypeError, ValueError):
            raise InvalidInputError(f"{self.source} has no station {n!r}; stations: {list(self.stations)}") from None

    @property
    def n_frames(self) -> int:
        return len(self.t)

    @property
    def rate_hz(self) -> float:
        return self.format.rate_hz

    def problems_of(self, kind: ProblemKind | str) -> list[Problem]:
        """The problems of one kind."""
        kind = ProblemKind(kind)
        return [p for p in self.problems if p.kind is kind]

    def problem_counts(self) -> dict[str, int]:
        """How many problems of each kind were found."""
        return dict(Counter(p.kind.value for p in self.problems))


# ---------------------------------------------------------------------------------------------- reading
def sidecar_path(path: str | os.PathLike) -> Path:
    """The JSON sidecar of a log: ``<log>.format.json`` beside it."""
    path = Path(path)
    return path.with_name(path.name + SIDECAR_SUFFIX)


def read_liberty(path: str | os.PathLike, fmt: LibertyFormat | None = None, *, units: Literal["in", "cm"] | None = None,
                 fill_gaps: float | None = None, strict: bool = False, flagged_valid: bool = False,
                 max_dropped_s: float = MAX_DROPPED_S) -> LibertyLog:
    """Read a Liberty log (binary or ASCII) onto one uniform frame axis; see the module docstring.

    ``fmt`` the format (default: the sidecar ``<path>.format.json`` if there is one, else inferred);
    ``units`` overrides the position units of either; ``fill_gaps`` [s] fill invalid runs up to this
    long (``None``: no filling); ``strict`` raise :class:`LibertyFormatError` on any problem;
    ``flagged_valid`` keep samples with a non-zero error byte valid; ``max_dropped_s`` [s] longest clock
    gap taken as dropped frames. Raises :class:`LibertyFormatError` for a file with no readable record.
    """
    path = Path(path)
    data = path.read_bytes()
    sidecar = None
    if fmt is None:
        side = sidecar_path(path)
        if side.exists():
            try:
                sidecar = LibertyFormat.from_dict(json.loads(side.read_text()))
            except (ValueError, TypeError) as exc:  # JSONDecodeError and ConfigError are ValueErrors
                raise LibertyFormatError(f"sidecar {side} is not a valid Liberty format record: {exc}") from exc
            log.info("%s: format from sidecar %s", path, side.name)
    return _parse(data, fmt if fmt is not None else sidecar, units=units, fill_gaps=fill_gaps, strict=strict,
                  flagged_valid=flagged_valid, max_dropped_s=max_dropped_s, source=str(path))


def parse_liberty(data: bytes, fmt: LibertyFormat | None = None, *, units: Literal["in", "cm"] | None = None,
                  fill_gaps: float | None = None, strict: bool = False, flagged_valid: bool = False,
                  max_dropped_s: float = MAX_DROPPED_S, source: str = "<bytes>") -> LibertyLog:
    """:func:`read_liberty` on the bytes of a log (``fmt=None``: inferred from the bytes; no sidecar).

    ``source`` names the data in messages and problems."""
    return _parse(data, fmt, units=units, fill_gaps=fill_gaps, strict=strict, flagged_valid=flagged_valid,
                  max_dropped_s=max_dropped_s, source=source)


def _parse(data: bytes, fmt: LibertyFormat | None, *, units: str | None, fill_gaps: float | None, strict: bool,
           flagged_valid: bool, max_dropped_s: float, source: str) -> LibertyLog:
    if fill_gaps is not None and not (isinstance(fill_gaps, (int, float)) and math.isfinite(fill_gaps)
                                      and fill_gaps > 0):
        raise InvalidInputError(f"fill_gaps = {fill_gaps!r}; must be None or a positive number of seconds")
    if not (isinstance(max_dropped_s, (int, float)) and math.isfinite(max_dropped_s) and max_dropped_s > 0):
        raise InvalidInputError(f"max_dropped_s = {max_dropped_s!r}; must be a positive number of seconds")
    if units is not None and units not in ("in", "cm"):
        raise InvalidInputError(f"units = {units!r}; valid: 'in', 'cm', or None")
    data = bytes(data)
    if not data:
        raise LibertyFormatError(f"{source} is empty: no Liberty record")
    inferred: list[str] = []
    if fmt is None:
        mode = _sniff_mode(data, source)
        inferred.append("mode")
        orientation = clock = None
        rate = DEFAULT_RATE_HZ
        unit = units or "in"
        if units is None:
            log.info("%s: no format given; position units assumed inches (the Liberty default)", source)
    else:
        mode, orientation, clock, rate, unit = fmt.mode, fmt.orientation, fmt.clock, fmt.rate_hz, units or fmt.units
    if mode == "binary":
        rec, problems, orientation_found = _parse_binary(data, orientation, source)
    else:
        rec, problems, orientation_found = _parse_ascii(data, orientation, source)
    if orientation is None:
        inferred.append("orientation")
    orientation = orientation_found
    if rec.n == 0:
        raise LibertyFormatError(f"{source}: no complete {mode} Liberty record ({len(data)} bytes; "
                                 f"{_problem_summary(problems)})")
    if clock is None:
        clock = _infer_clock(rec, rate)
        inferred.append("clock")
    resolved = LibertyFormat(mode=mode, units=unit, orientation=orientation, clock=clock, rate_hz=rate)
    if inferred:
        log.info("%s: inferred %s -> %s", source, ", ".join(inferred), resolved)
    else:
        log.debug("%s: read as %s", source, resolved)
    result = _assemble(rec, resolved, problems, flagged_valid=flagged_valid, max_dropped_s=max_dropped_s,
                       source=source, inferred=tuple(inferred))
    if strict and result.problems:
        raise LibertyFormatError(f"{source}: {len(result.problems)} problems ({_problem_summary(result.problems)}); "
                                 f"first: {result.problems[0]}")
    if result.problems:
        log.warning("%s: %s", source, _problem_summary(result.problems))
    if fill_gaps is not None:
        result = _fill(result, float(fill_gaps))
    return result


def _problem_summary(problems: list[Problem]) -> str:
    if not problems:
        return "no problems"
    counts = Counter(p.kind.value for p in problems)
    return ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))


@dataclass
class _Records:
    """Records in file order, as parsed (file units)."""

    offset: np.ndarray  # (N,) int64 byte offset
    line: np.ndarray | None  # (N,) int64 1-based line (ASCII)
    station: np.ndarray  # (N,) int64
    error: np.ndarray  # (N,) uint8
    position: np.ndarray  # (N, 3) float64, file units
    orientation: np.ndarray  # (N, 4) quaternion or (N, 3) Euler [deg]
    clock: np.ndarray  # (N,) int64, uint32 values

    @property
    def n(self) -> int:
        return len(self.offset)


def _sniff_mode(data: bytes, source: str) -> Literal["binary", "ascii"]:
    """Binary when a plausible LY header is found, else ASCII when a line parses as a record."""
    if len(data) >= HEADER_BYTES and data[:2] == PREAMBLE and 1 <= data[2] <= MAX_STATION \
            and int.from_bytes(data[6:8], "little") in PAYLOAD_BYTES.values():
        return "binary"
    d = np.frombuffer(data, np.uint8)
    cand = _ly_candidates(d)
    if cand.size:
        st = d[cand + 2]
        ln = d[cand + 6].astype(np.int64) | (d[cand + 7].astype(np.int64) << 8)
        if np.any((st >= 1) & (st <= MAX_STATION) & np.isin(ln, list(PAYLOAD_BYTES.values()))):
            return "binary"
    for raw in data.split(b"\n", _SNIFF_LINES)[:_SNIFF_LINES - 1]:
        if isinstance(_parse_ascii_line(raw.rstrip(b"\r"), None), tuple):
            return "ascii"
    raise LibertyFormatError(f"{source}: neither binary Liberty records (no 'LY' header with a station "
                             f"1..{MAX_STATION} and payload length {sorted(PAYLOAD_BYTES.values())}) nor ASCII "
                             f"Liberty lines ({len(data)} bytes)")


def _ly_candidates(d: np.ndarray) -> np.ndarray:
    """Offsets of every "LY" whose 8-byte header lies inside the data."""
    if len(d) < HEADER_BYTES:
        return np.zeros(0, np.int64)
    cand = np.flatnonzero((d[:-1] == PREAMBLE[0]) & (d[1:] == PREAMBLE[1]))
    return cand[cand + HEADER_BYTES <= len(d)]


def _binary_dtype(orientation: str) -> np.dtype:
    n_ori = 4 if orientation == "quaternion" else 3
    return np.dtype([("preamble", "<u2"), ("station", "u1"), ("command", "u1"), ("error", "u1"), ("reserved", "u1"),
                     ("length", "<i2"), ("position", "<f4", (3,)), ("orientation", "<f4", (n_ori,)),
                     ("clock", "<u4")])


def _parse_binary(data: bytes, orientation: str | None, source: str) -> tuple[_Records, list[Problem], str]:
    d = np.frombuffer(data, np.uint8)
    n = len(d)
    lengths = {v: k for k, v in PAYLOAD_BYTES.items()}
    # Fast path: a clean file, every record stride a plausible header.
    first_len = int.from_bytes(data[6:8], "little") if n >= HEADER_BYTES else -1
    guess = orientation or lengths.get(first_len)
    if guess is not None and data[:2] == PREAMBLE:
        size = HEADER_BYTES + PAYLOAD_BYTES[guess]
        if n % size == 0:
            rows = d.reshape(-1, size)
            length = PAYLOAD_BYTES[guess]
            ok = ((rows[:, 0] == PREAMBLE[0]) & (rows[:, 1] == PREAMBLE[1]) & (rows[:, 2] >= 1)
                  & (rows[:, 2] <= MAX_STATION) & (rows[:, 6] == (length & 0xFF)) & (rows[:, 7] == (length >> 8)))
            if ok.all():
                recs = np.frombuffer(data, _binary_dtype(guess))
                return _records_from_binary(recs, np.arange(len(recs), dtype=np.int64) * size), [], guess
    # General path: scan for headers, trust runs at the record stride.
    cand = _ly_candidates(d)
    st = d[cand + 2]
    ln = d[cand + 6].astype(np.int64) | (d[cand + 7].astype(np.int64) << 8)
    plausible = (st >= 1) & (st <= MAX_STATION)
    if orientation is None:
        seen = Counter(int(x) for x in ln[plausible] if int(x) in lengths)
        if not seen:
            raise LibertyFormatError(
                f"{source}: no valid LY record ({len(data)} bytes, {cand.size} 'LY' preambles, none with a station "
                f"1..{MAX_STATION} and payload length {sorted(lengths)} (quaternion 32, Euler 28))")
        orientation = lengths[seen.most_common(1)[0][0]]
    length = PAYLOAD_BYTES[orientation]
    size = HEADER_BYTES + length
    v = cand[plausible & (ln == length)]
    if v.size == 0:
        others = sorted({int(x) for x in ln[plausible]} & set(lengths))
        hint = (f"; headers with payload length {others} were found: the file holds "
                f"{', '.join(lengths[o] for o in others)} records, not {orientation}") if others else ""
        raise LibertyFormatError(f"{source}: no valid LY record with payload length {length} ({orientation}) in "
                                 f"{len(data)} bytes{hint}")
    runs_start, runs_len = _stride_runs(v, size)
    # A candidate is "real" (a true record start) when it chains with another at the stride, ends the file
    # exactly or is cut by the end of the file, or is cut short by a real one (checked from the end).
    expanded = np.repeat(runs_start, runs_len) + size * _ranks(runs_len)
    real = np.zeros(v.size, bool)
    real[np.searchsorted(v, expanded)] = np.repeat(runs_len, runs_len) >= 2
    real |= v + size >= n
    for i in np.flatnonzero(~real)[::-1].tolist():
        if i + 1 < v.size and v[i + 1] < v[i] + size and real[i + 1]:
            real[i] = True
    problems: list[Problem] = []
    accepted: list[tuple[int, int]] = []
    cursor = 0
    for s, m in zip(runs_start.tolist(), runs_len.tolist(), strict=True):
        if s + (m - 1) * size < cursor:
            continue
        if s < cursor:
            k = -(-(cursor - s) // size)
            s, m = s + k * size, m - k
        e = s + (m - 1) * size
        j = int(np.searchsorted(v, e, side="right"))
        inner = j < v.size and v[j] < e + size and bool(real[j])
        eof = e + size > n
        cut = inner or eof
        if s > cursor:
            problems.append(_resync(cursor, s - cursor, "leading" if cursor == 0 else "skipped"))
        full = m - 1 if cut else m
        if full:
            accepted.append((s, full))
        if cut:
            end = int(v[j]) if inner else n
            why = "the end of the file" if not inner else f"the next record at byte {end}"
            problems.append(Problem(ProblemKind.TRUNCATED_RECORD, e, None, int(d[e + 2]), None, 1,
                                    f"record of {end - e} of {size} bytes, cut by {why}"))
            cursor = end
        else:
            cursor = e + size
    if cursor < n:
        tail = data[cursor:]
        if tail[:2] == PREAMBLE or tail == PREAMBLE[:1]:
            st_tail = int(tail[2]) if len(tail) > 2 else None
            problems.append(Problem(ProblemKind.TRUNCATED_RECORD, cursor, None, st_tail, None, 1,
                                    f"record of {n - cursor} of {size} bytes, cut by the end of the file"))
        else:
            problems.append(_resync(cursor, n - cursor, "trailing"))
    dtype = _binary_dtype(orientation)
    if accepted:
        offsets = np.concatenate([s + size * np.arange(m, dtype=np.int64) for s, m in accepted])
        recs = np.concatenate([np.frombuffer(data, dtype, count=m, offset=s) for s, m in accepted])
    else:
        offsets = np.zeros(0, np.int64)
        recs = np.zeros(0, dtype)
    return _records_from_binary(recs, offsets), problems, orientation


def _resync(offset: int, nbytes: int, where: str) -> Problem:
    return Problem(ProblemKind.RESYNC, int(offset), None, None, None, int(nbytes),
                   f"{where} {nbytes} bytes that belong to no record, skipped")


def _ranks(lengths: np.ndarray) -> np.ndarray:
    """0, 1, ..., m-1 for each run length m, concatenated."""
    total = int(lengths.sum())
    starts = np.repeat(np.cumsum(lengths) - lengths, lengths)
    return np.arange(total) - starts


def _stride_runs(v: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Maximal runs of candidates at ``v0, v0 + size, v0 + 2 size, ...``: starts (ascending) and lengths."""
    key = v % size
    order = np.lexsort((v, key))
    vs, ks = v[order], key[order]
    link = (ks[1:] == ks[:-1]) & (np.diff(vs) == size)
    head = np.flatnonzero(np.concatenate([[True], ~link]))
    lengths = np.diff(np.concatenate([head, [vs.size]]))
    starts = vs[head]
    o = np.argsort(starts, kind="stable")
    return starts[o], lengths[o]


def _records_from_binary(recs: np.ndarray, offsets: np.ndarray) -> _Records:
    with np.errstate(invalid="ignore"):  # signalling-NaN bit patterns in damaged payloads
        position = recs["position"].astype(np.float64)
        orientation = recs["orientation"].astype(np.float64)
    return _Records(offset=offsets, line=None, station=recs["station"].astype(np.int64), error=recs["error"].copy(),
                    position=position, orientation=orientation, clock=recs["clock"].astype(np.int64))


def _parse_ascii_line(raw: bytes, n_fields: int | None) -> tuple[int, int, np.ndarray] | str | None:
    """(station, error code, values) of one line without its line end; ``"short"`` when the header is a
    record's but fields are missing, ``"bad"`` when they are malformed; None when it is no record at all."""
    if len(raw) < _ASCII_HEADER - 1:
        return None
    head = raw[:2].strip()
    if not head.isdigit() or not raw[2:3].isalpha():
        return None
    station = int(head)
    if not 1 <= station <= MAX_STATION:
        return None
    err_ch = raw[3:4]
    error = 0 if err_ch in (b" ", b"") else err_ch[0]
    toks = raw[_ASCII_HEADER:].split()
    allowed = (n_fields,) if n_fields is not None else (7, 8)
    if len(toks) not in allowed:
        return "short" if len(toks) < max(allowed) else "bad"
    try:
        values = np.array([float(x) for x in toks])
    except ValueError:
        return "bad"
    return station, error, values


def _ascii_lines(d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start, end (exclusive, without CR LF) and whether terminated by LF, of every line."""
    nl = np.flatnonzero(d == 0x0A)
    starts = np.concatenate([[0], nl + 1]).astype(np.int64)
    ends = np.concatenate([nl, [len(d)]]).astype(np.int64)
    terminated = np.ones(len(starts), bool)
    terminated[-1] = False
    if starts[-1] == len(d):  # the file ends with a line end: no partial last line
        starts, ends, terminated = starts[:-1], ends[:-1], terminated[:-1]
    has_cr = (ends > starts) & (d[np.maximum(ends - 1, 0)] == 0x0D)
    return starts, ends - has_cr, terminated


def _parse_ascii_block(d: np.ndarray, starts: np.ndarray, width: int, n_fields: int
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised parse of lines of one width: (ok, station, error, values) per line; lines that are not
    ok (bad header, wrong field count) are left to the line-by-line parser."""
    rows = d[starts[:, None] + np.arange(width)]
    c0, c1, c2 = rows[:, 0], rows[:, 1], rows[:, 2]
    lower = c2 | 0x20
    head_ok = ((((c0 >= 0x30) & (c0 <= 0x39)) | (c0 == 0x20)) & (c1 >= 0x30) & (c1 <= 0x39)
               & (lower >= 0x61) & (lower <= 0x7A))
    station = np.where(c0 == 0x20, 0, c0.astype(np.int64) - 0x30) * 10 + (c1.astype(np.int64) - 0x30)
    head_ok &= (station >= 1) & (station <= MAX_STATION)
    body = rows[:, _ASCII_HEADER:]
    space = (body == 0x20) | (body == 0x09)
    starts_tok = ~space & np.concatenate([np.ones((len(body), 1), bool), space[:, :-1]], axis=1)
    ok = head_ok & (starts_tok.sum(axis=1) == n_fields) & _NUMERIC_CHAR[body].all(axis=1)
    values = np.full((len(rows), n_fields), np.nan)
    if ok.any():
        text = np.concatenate([body[ok], np.full((int(ok.sum()), 1), 0x20, np.uint8)], axis=1).tobytes()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # older numpy warns at a malformed number and stops early
                nums = np.fromstring(text, sep=" ")
        except ValueError:  # numpy >= 2.3 raises at a malformed number
            nums = np.zeros(0)
        if nums.size == int(ok.sum()) * n_fields:
            values[ok] = nums.reshape(-1, n_fields)
        else:  # a malformed number made of number characters ("1.2.3"): this block goes line by line
            ok[:] = False
    err = rows[:, 3]
    return ok, station, np.where(err == 0x20, 0, err).astype(np.uint8), values


def _parse_ascii(data: bytes, orientation: str | None, source: str) -> tuple[_Records, list[Problem], str]:
    d = np.frombuffer(data, np.uint8)
    starts, ends, terminated = _ascii_lines(d)
    lengths = ends - starts
    n_lines = len(starts)
    if orientation is None:
        counts: Counter = Counter()
        for i in range(min(n_lines, _SNIFF_LINES)):
            r = _parse_ascii_line(data[starts[i]:ends[i]], None)
            if isinstance(r, tuple):
                counts[len(r[2])] += 1
        if not counts:
            raise LibertyFormatError(f"{source}: no ASCII Liberty record in the first {min(n_lines, _SNIFF_LINES)} "
                                     f"lines")
        orientation = "quaternion" if counts.most_common(1)[0][0] == 8 else "euler"
    n_fields = 3 + (4 if orientation == "quaternion" else 3) + 1
    good = np.zeros(n_lines, bool)
    station = np.zeros(n_lines, np.int64)
    error = np.zeros(n_lines, np.uint8)
    values = np.full((n_lines, n_fields), np.nan)
    blank = (lengths == 0) & terminated
    # Fast path: the terminated lines of the most common width, parsed as one character matrix.
    todo = np.flatnonzero(~blank & terminated)
    width = 0
    if todo.size:
        width = int(np.bincount(lengths[todo]).argmax())
        same = todo[lengths[todo] == width]
        if width > _ASCII_HEADER:
            for block in np.array_split(same, max(1, same.size // _ASCII_BLOCK_LINES)):
                ok, st, er, val = _parse_ascii_block(d, starts[block], width, n_fields)
                idx = block[ok]
                good[idx], station[idx], error[idx], values[idx] = True, st[ok], er[ok], val[ok]
    # Slow path: the other lines one by one. A line longer than the common width whose last `width`
    # bytes are a record is that record after garbage or a cut record (a lost line end).
    reason = np.zeros(n_lines, np.int8)  # 1: a cut record (truncated), 2: no record (resync)
    rec_start = starts.copy()
    extra: list[tuple[int, int, int, int, np.ndarray]] = []  # (offset, line, station, error, values)
    problems: list[Problem] = []
    for i in np.flatnonzero(~blank & ~good).tolist():
        line = data[starts[i]:ends[i]]
        r = _parse_ascii_line(line, n_fields)
        if isinstance(r, tuple) and terminated[i]:
            good[i], station[i], error[i], values[i] = True, r[0], r[1], r[2]
            continue
        if terminated[i] and width > _ASCII_HEADER and len(line) > width:
            r2 = _parse_ascii_line(line[-width:], n_fields)
            if isinstance(r2, tuple):
                good[i], station[i], error[i], values[i] = True, r2[0], r2[1], r2[2]
                rec_start[i] = ends[i] - width
                head = _parse_ascii_line(line[:-width], n_fields)
                if isinstance(head, tuple):  # two whole records on one line
                    extra.append((int(starts[i]), i + 1, *head))
                    continue
                cut = isinstance(head, str)
                nbytes = len(line) - width
                problems.append(Problem(ProblemKind.TRUNCATED_RECORD if cut else ProblemKind.RESYNC, int(starts[i]),
                                        i + 1, int(line[:2]) if cut else None, None, 1,
                                        f"a record cut short ({nbytes} bytes) before the record on this line" if cut
                                        else f"{nbytes} bytes that are no Liberty record before the record on this "
                                             f"line, skipped"))
                continue
        reason[i] = 1 if (r == "short" or not terminated[i]) else 2
    bad = np.flatnonzero(reason > 0).tolist()
    i = 0
    while i < len(bad):
        k = bad[i]
        if reason[k] == 1:
            why = "unterminated last line" if not terminated[k] else "a record header with missing fields"
            raw = data[starts[k]:ends[k]]
            st_k = int(raw[:2]) if raw[:2].strip().isdigit() else None
            problems.append(Problem(ProblemKind.TRUNCATED_RECORD, int(starts[k]), k + 1, st_k, None, 1,
                                    f"{why} ({int(lengths[k])} bytes)"))
            i += 1
            continue
        j = i  # coalesce consecutive unreadable lines (blank lines between them included)
        while j + 1 < len(bad) and reason[bad[j + 1]] == 2 and not good[bad[j] + 1:bad[j + 1]].any():
            j += 1
        last = bad[j]
        problems.append(Problem(ProblemKind.RESYNC, int(starts[k]), k + 1, None, None, last - k + 1,
                                f"{last - k + 1} lines ({int(ends[last] - starts[k])} bytes) that are no Liberty "
                                f"record, skipped"))
        i = j + 1
    idx = np.flatnonzero(good)
    clock = values[idx, -1]
    clock_ok = np.isfinite(clock) & (clock >= 0) & (clock < _UINT32) & (clock == np.rint(clock))
    for k in idx[~clock_ok].tolist():
        problems.append(Problem(ProblemKind.TRUNCATED_RECORD, int(starts[k]), k + 1, int(station[k]), None, 1,
                                "clock field is not a uint32 integer: the record cannot be placed in time"))
    idx = idx[clock_ok]
    offset, line_no, station, error, values = rec_start[idx], idx.astype(np.int64) + 1, station[idx], error[idx], \
        values[idx]
    extra = [e for e in extra if np.isfinite(e[4][-1]) and 0 <= e[4][-1] < _UINT32 and e[4][-1] == np.rint(e[4][-1])]
    if extra:
        offset = np.concatenate([offset, [e[0] for e in extra]])
        order = np.argsort(offset, kind="stable")
        offset = offset[order]
        line_no = np.concatenate([line_no, [e[1] for e in extra]])[order]
        station = np.concatenate([station, [e[2] for e in extra]])[order]
        error = np.concatenate([error, np.array([e[3] for e in extra], np.uint8)])[order]
        values = np.concatenate([values, np.stack([e[4] for e in extra])])[order]
    n_ori = n_fields - 4
    rec = _Records(offset=offset.astype(np.int64), line=line_no.astype(np.int64), station=station.astype(np.int64),
                   error=error.astype(np.uint8), position=values[:, :3], orientation=values[:, 3:3 + n_ori],
                   clock=values[:, -1].astype(np.int64))
    problems.sort(key=lambda p: p.offset)
    return rec, problems, orientation


def _infer_clock(rec: _Records, rate_hz: float) -> Literal["timestamp", "frame_count"]:
    """Frame counts step by 1 per frame, millisecond timestamps by about 1000 / rate."""
    ck = rec.clock
    change = np.flatnonzero(np.diff(ck) != 0)
    steps = (ck[change + 1] - ck[change]) % _UINT32
    steps = steps[steps < _UINT32 // 2]
    if steps.size == 0:
        return "timestamp"
    med = float(np.median(steps))
    ms = 1000.0 / rate_hz
    return "frame_count" if abs(math.log(max(med, 1e-9))) < abs(math.log(max(med, 1e-9) / ms)) else "timestamp"


# ---------------------------------------------------------------------------------------------- frames
def _assemble(rec: _Records, fmt: LibertyFormat, problems: list[Problem], *, flagged_valid: bool,
              max_dropped_s: float, source: str, inferred: tuple[str, ...]) -> LibertyLog:
    n = rec.n
    st, ck = rec.station, rec.clock
    lines = rec.line
    # Raw frames: a new one where the clock changes or the station does not increase.
    new = np.ones(n, bool)
    new[1:] = (ck[1:] != ck[:-1]) | (st[1:] <= st[:-1])
    first = np.flatnonzero(new)
    raw_id = np.cumsum(new) - 1
    fclock = ck[first]
    period = fmt.clock_period
    max_steps = max(1, int(round(max_dropped_s * fmt.rate_hz)))
    dd = np.diff(fclock)
    mod = dd % _UINT32
    wrap = (dd < 0) & (mod > 0) & (mod <= (max_steps + 0.5) * period)
    step = np.where(wrap, mod, dd)
    inc = np.rint(step / period).astype(np.int64)
    back = step < 0
    stall = step == 0
    fwd = inc > max_steps
    inc[back | fwd | (inc < 1)] = 1
    frame_of_raw = np.concatenate([[0], np.cumsum(inc)]).astype(np.int64)
    n_frames = int(frame_of_raw[-1]) + 1
    unwrapped = fclock + _UINT32 * np.concatenate([[0], np.cumsum(wrap)])

    def place(j: int) -> tuple[int, int | None]:  # the offset and line of raw frame j's first record
        r = int(first[j])
        return int(rec.offset[r]), (int(lines[r]) if lines is not None else None)

    unit = "ms" if fmt.clock == "timestamp" else "frames"
    for j in np.flatnonzero(wrap).tolist():
        off, ln = place(j + 1)
        problems.append(Problem(ProblemKind.TIMESTAMP_WRAP, off, ln, None, int(frame_of_raw[j + 1]), 1,
                                f"clock wrapped from {int(fclock[j])} to {int(fclock[j + 1])} {unit} (uint32), "
                                f"unwrapped"))
    for j in np.flatnonzero(back | fwd | stall).tolist():
        off, ln = place(j + 1)
        what = ("went backwards" if back[j] else "did not advance" if stall[j] else
                f"jumped forward by {int(step[j])} {unit} (more than max_dropped_s = {max_dropped_s} s)")
        problems.append(Problem(ProblemKind.TIMESTAMP_JUMP, off, ln, None, int(frame_of_raw[j + 1]), 1,
                                f"clock {what}: {int(fclock[j])} -> {int(fclock[j + 1])} {unit}; the frame axis "
                                f"advances by one frame"))
    for j in np.flatnonzero(inc > 1).tolist():
        off, ln = place(j + 1)
        k = int(inc[j]) - 1
        problems.append(Problem(ProblemKind.DROPPED_FRAMES, off, ln, None, int(frame_of_raw[j]) + 1, k,
                                f"{k} frames missing ({int(fclock[j])} -> {int(fclock[j + 1])} {unit}), inserted "
                                f"as invalid"))
    clock = np.full(n_frames, -1, np.int64)
    clock[frame_of_raw] = unwrapped
    t0 = unwrapped[0] * (1e-3 if fmt.clock == "timestamp" else 1.0 / fmt.rate_hz)
    t = t0 + np.arange(n_frames) / fmt.rate_hz
    exists = np.zeros(n_frames, bool)
    exists[frame_of_raw] = True
    frame_offset = np.full(n_frames, -1, np.int64)
    frame_offset[frame_of_raw] = rec.offset[first]
    frame_line = None
    if lines is not None:
        frame_line = np.full(n_frames, -1, np.int64)
        frame_line[frame_of_raw] = lines[first]

    # Per station arrays (S, F, ...).
    stations = np.unique(st)
    n_st = len(stations)
    si = np.searchsorted(stations, st)
    fi = frame_of_raw[raw_id]
    present = np.zeros((n_st, n_frames), bool)
    present[si, fi] = True
    n_ori = rec.orientation.shape[1]
    pos = np.full((n_st, n_frames, 3), np.nan)
    pos[si, fi] = rec.position * fmt.unit_m
    ori = np.full((n_st, n_frames, n_ori), np.nan)
    ori[si, fi] = rec.orientation
    err = np.zeros((n_st, n_frames), np.uint8)
    err[si, fi] = rec.error
    roff = np.full((n_st, n_frames), -1, np.int64)
    roff[si, fi] = rec.offset
    rline = None
    if lines is not None:
        rline = np.full((n_st, n_frames), -1, np.int64)
        rline[si, fi] = lines

    with np.errstate(invalid="ignore"):
        finite = np.isfinite(pos).all(axis=-1) & np.isfinite(ori).all(axis=-1)
        nan = present & ~finite
        sat = present & finite & (np.linalg.norm(pos, axis=-1) > MAX_RANGE_M)
        if fmt.orientation == "quaternion":
            bad_ori = present & finite & (np.abs(np.linalg.norm(ori, axis=-1) - 1.0) > QUAT_NORM_TOL)
        else:
            lim = np.array([180.0, 90.0, 180.0]) + EULER_RANGE_TOL_DEG
            bad_ori = present & finite & (np.abs(ori) > lim).any(axis=-1)
    flagged = present & (err != 0)
    valid = present & finite & ~sat & ~bad_ori & (flagged_valid | ~flagged)

    def sample_problems(mask: np.ndarray, kind: ProblemKind, text: str) -> None:
        for s, a, b in _runs(mask):
            r = a
            off = int(roff[s, r])
            ln = int(rline[s, r]) if rline is not None else None
            extra = f" (error code {int(err[s, a])})" if kind is ProblemKind.ERROR_FLAG else ""
            problems.append(Problem(kind, off, ln, int(stations[s]), int(a), int(b - a),
                                    f"{text}{extra} in {b - a} frames"))

    sample_problems(nan, ProblemKind.NAN, "non-finite position or orientation")
    sample_problems(sat, ProblemKind.SATURATED, f"position farther than {MAX_RANGE_M} m from the source")
    sample_problems(bad_ori, ProblemKind.BAD_ORIENTATION,
                    f"quaternion norm off 1 by more than {QUAT_NORM_TOL}" if fmt.orientation == "quaternion"
                    else "Euler angle out of range (azimuth, roll +-180, elevation +-90 deg)")
    sample_problems(flagged, ProblemKind.ERROR_FLAG,
                    "non-zero error byte" + (" (kept valid)" if flagged_valid else " (marked invalid)"))
    # Sensor dropouts: a station absent from frames that exist (others are present there).
    n_exist = np.concatenate([[0], np.cumsum(exists)])
    next_exist = np.full(n_frames + 1, n_frames, np.int64)
    idx_exist = np.where(exists, np.arange(n_frames), n_frames)
    next_exist[:-1] = np.minimum.accumulate(idx_exist[::-1])[::-1]
    for s, a, b in _runs(~present):
        if n_exist[b] - n_exist[a] == 0:
            continue  # only inserted frames: reported as dropped frames
        k = int(next_exist[a])
        ln = int(frame_line[k]) if frame_line is not None else None
        edge = " (from the start)" if a == 0 else " (to the end)" if b == n_frames else ""
        problems.append(Problem(ProblemKind.SENSOR_DROPOUT, int(frame_offset[k]), ln, int(stations[s]), int(a),
                                int(b - a), f"station absent for {b - a} frames{edge}"))

    # Orientation to unit, continuous quaternions; NaN where not valid.
    q = _quat.euler_to_quat(ori) if fmt.orientation == "euler" else ori
    q = _quat.normalize(np.where(valid[..., None], q, np.nan))
    pos[~valid] = np.nan
    for s in range(n_st):
        q[s] = _quat.continuous(q[s], valid[s])

    # Frames of offset-only problems (resync, truncation): the frame of the next record (at the end of
    # the file: the last frame).
    done = []
    for p in problems:
        if p.frame is None:
            k = int(np.searchsorted(rec.offset, p.offset))
            frame = int(fi[k]) if k < n else n_frames - 1
            p = Problem(p.kind, p.offset, p.line, p.station, frame, p.count, p.message)
        done.append(p)
    done.sort(key=lambda p: (p.offset, p.frame if p.frame is not None else -1, p.station or 0))

    t.setflags(write=False)
    tracks = {}
    filled = np.zeros(n_frames, bool)
    filled.setflags(write=False)
    for s, number in enumerate(stations.tolist()):
        arrays = [pos[s], q[s], valid[s], present[s], err[s], roff[s]]
        for a in arrays:
            a.setflags(write=False)
        tracks[number] = StationTrack(station=number, t=t, position=arrays[0], quaternion=arrays[1], valid=arrays[2],
                                      filled=filled, present=arrays[3], error=arrays[4], offset=arrays[5])
    clock.setflags(write=False)
    log.info("%s: %d records, stations %s, %d frames (%.2f s), %d problems", source, n, stations.tolist(), n_frames,
             n_frames / fmt.rate_hz, len(done))
    return LibertyLog(stations=tuple(int(x) for x in stations), t=t, clock=clock, tracks=tracks, problems=done,
                      format=fmt, source=source, n_records=n, format_inferred=inferred)


def _runs(mask: np.ndarray) -> list[tuple[int, int, int]]:
    """(row, start, end) of every run of True along axis 1 of a 2-D mask, end exclusive."""
    if not mask.any():
        return []
    m = np.zeros((mask.shape[0], mask.shape[1] + 2), np.int8)
    m[:, 1:-1] = mask
    dm = np.diff(m, axis=1)
    rs, a = np.nonzero(dm == 1)
    re, b = np.nonzero(dm == -1)
    # Both in row-major order: the k-th start and end belong together.
    assert np.array_equal(rs, re)
    return list(zip(rs.tolist(), a.tolist(), b.tolist(), strict=True))


# ---------------------------------------------------------------------------------------------- gap filling
def _fill(lg: LibertyLog, limit_s: float) -> LibertyLog:
    rate = lg.rate_hz
    limit_frames = limit_s * rate * (1.0 + 1e-12)
    n_frames = lg.n_frames
    too_long: list[tuple[int, int, float, float]] = []
    plans = {}
    for number in lg.stations:
        tr = lg.tracks[number]
        runs = [(a, b) for _, a, b in _runs(~tr.valid[None])]
        interior = [(a, b) for a, b in runs if a > 0 and b < n_frames]
        long = [(a, b) for a, b in interior if (b - a) > limit_frames]
        too_long += [(number, a, float(lg.t[a]), (b - a) / rate) for a, b in long]
        plans[number] = [(a, b) for a, b in interior if (b - a) <= limit_frames]
    if too_long:
        st, frame, t0, dur = too_long[0]
        more = f" (and {len(too_long) - 1} more)" if len(too_long) > 1 else ""
        raise LibertyGapError(f"{lg.source}: station {st} has an invalid run of {dur:.4g} s ({round(dur * rate)} "
                              f"frames) from frame {frame} (t = {t0:.4f} s), longer than fill_gaps = {limit_s} s"
                              f"{more}; raise fill_gaps or read without it", too_long, limit_s)
    tracks = {}
    for number in lg.stations:
        tr = lg.tracks[number]
        if not plans[number]:
            tracks[number] = tr
            continue
        pos, q = tr.position.copy(), tr.quaternion.copy()
        valid, filled = tr.valid.copy(), np.zeros(n_frames, bool)
        idx = np.concatenate([np.arange(a, b) for a, b in plans[number]])
        lo = np.concatenate([np.full(b - a, a - 1) for a, b in plans[number]])
        hi = np.concatenate([np.full(b - a, b) for a, b in plans[number]])
        u = (idx - lo) / (hi - lo)
        pos[idx] = pos[lo] + u[:, None] * (pos[hi] - pos[lo])
        q[idx] = _quat.slerp(q[lo], q[hi], u)
        valid[idx] = True
        filled[idx] = True
        q = _quat.continuous(q, valid)
        for a in (pos, q, valid, filled):
            a.setflags(write=False)
        tracks[number] = StationTrack(station=number, t=tr.t, position=pos, quaternion=q, valid=valid, filled=filled,
                                      present=tr.present, error=tr.error, offset=tr.offset)
        log.info("%s: station %d: filled %d samples in %d gaps", lg.source, number, idx.size, len(plans[number]))
    return LibertyLog(stations=lg.stations, t=lg.t, clock=lg.clock, tracks=tracks, problems=lg.problems,
                      format=lg.format, source=lg.source, n_records=lg.n_records, format_inferred=lg.format_inferred)


# ---------------------------------------------------------------------------------------------- writing
StationData = Mapping[str, Any]


def _gather(data: LibertyLog | Mapping[int, StationData], t: Any) -> tuple[list[int], np.ndarray, np.ndarray,
                                                                            np.ndarray, np.ndarray, np.ndarray | None]:
    """stations, position (S, F, 3) [m], quaternion (S, F, 4), valid (S, F), error (S, F), t (F,) or None."""
    if isinstance(data, LibertyLog):
        stations = list(data.stations)
        tracks = [data.tracks[s] for s in stations]
        pos = np.stack([tr.position for tr in tracks])
        q = np.stack([tr.quaternion for tr in tracks])
        valid = np.stack([tr.valid for tr in tracks])
        err = np.stack([tr.error for tr in tracks])
        return stations, pos, q, valid, err, (data.t if t is None else t)
    if not isinstance(data, Mapping) or not data:
        raise InvalidInputError("write_liberty: data must be a LibertyLog or a non-empty mapping {station: "
                                f"{{'position': (F, 3) [m], 'quaternion': (F, 4) wxyz, 'valid'?: (F,), "
                                f"'error'?: (F,)}}}}, got {type(data).__name__}")
    stations = sorted(data)
    for s in stations:
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not 1 <= s <= MAX_STATION:
            raise InvalidInputError(f"write_liberty: station {s!r} is not a station number 1..{MAX_STATION}")
    pos_l, q_l, v_l, e_l = [], [], [], []
    n_frames = None
    for s in stations:
        sd = data[s]
        unknown = set(sd) - {"position", "quaternion", "valid", "error"}
        if unknown or "position" not in sd or "quaternion" not in sd:
            raise InvalidInputError(f"write_liberty: station {s} needs keys 'position' and 'quaternion' (optional "
                                    f"'valid', 'error'); got {sorted(sd)}")
        p = np.asarray(sd["position"], dtype=np.float64)
        q = np.asarray(sd["quaternion"], dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or q.shape != (len(p), 4):
            raise InvalidInputError(f"write_liberty: station {s}: position must be (F, 3) and quaternion (F, 4) wxyz; "
                                    f"got {p.shape} and {q.shape}")
        n_frames = len(p) if n_frames is None else n_frames
        if len(p) != n_frames:
            raise InvalidInputError(f"write_liberty: station {s} has {len(p)} frames, station {stations[0]} {n_frames}")
        v = np.asarray(sd.get("valid", np.ones(n_frames, bool)), dtype=bool)
        e = np.asarray(sd.get("error", np.zeros(n_frames, np.uint8)))
        if v.shape != (n_frames,) or e.shape != (n_frames,):
            raise InvalidInputError(f"write_liberty: station {s}: valid and error must be ({n_frames},); got "
                                    f"{v.shape} and {e.shape}")
        if np.any((e < 0) | (e > 255)) or not np.all(np.mod(e, 1) == 0):
            raise InvalidInputError(f"write_liberty: station {s}: error codes must be integers 0..255")
        pos_l.append(p)
        q_l.append(q)
        v_l.append(v)
        e_l.append(e.astype(np.uint8))
    return stations, np.stack(pos_l), np.stack(q_l), np.stack(v_l), np.stack(e_l), t


def encode_liberty(data: LibertyLog | Mapping[int, StationData], fmt: LibertyFormat = LibertyFormat(), *,
                   t: Any = None, command: str = "C") -> bytes:
    """The bytes of a Liberty log; see :func:`write_liberty`."""
    if not isinstance(fmt, LibertyFormat):
        raise InvalidInputError(f"fmt must be a LibertyFormat, got {type(fmt).__name__}")
    if not (isinstance(command, str) and len(command) == 1 and command.isascii() and command.isalpha()):
        raise InvalidInputError(f"command = {command!r}; must be one ASCII letter (the initiating command, e.g. 'C')")
    stations, pos, q, valid, err, t = _gather(data, t)
    n_frames = pos.shape[1]
    if t is None:
        t = np.arange(n_frames) / fmt.rate_hz
    t = np.asarray(t, dtype=np.float64)
    if t.shape != (n_frames,) or not np.isfinite(t).all():
        raise InvalidInputError(f"write_liberty: t must be ({n_frames},) finite seconds, got shape {t.shape}")
    ticks = t * 1000.0 if fmt.clock == "timestamp" else t * fmt.rate_hz
    if np.any(ticks < -0.5):
        raise InvalidInputError("write_liberty: t must be >= 0 (the device clock is a uint32)")
    clock = np.rint(ticks).astype(np.int64) % _UINT32
    fi, si = np.nonzero(valid.T)  # frame-major, stations ascending within a frame
    st = np.asarray(stations, np.int64)[si]
    p = pos[si, fi] / fmt.unit_m
    ori = q[si, fi] if fmt.orientation == "quaternion" else _quat.quat_to_euler(q[si, fi])
    ck = clock[fi]
    e = err[si, fi]
    if fmt.mode == "binary":
        recs = np.zeros(len(fi), _binary_dtype(fmt.orientation))
        recs["preamble"] = int.from_bytes(PREAMBLE, "little")
        recs["station"] = st
        recs["command"] = ord(command)
        recs["error"] = e
        recs["length"] = fmt.payload_bytes
        with np.errstate(over="ignore", invalid="ignore"):
            recs["position"] = p
            recs["orientation"] = ori
        recs["clock"] = ck
        return recs.tobytes()
    bad = (e != 0) & ((e < _ERROR_PRINTABLE[0]) | (e > _ERROR_PRINTABLE[1]))
    if bad.any():
        raise InvalidInputError(f"write_liberty: an ASCII record's error code must be a printable character code "
                                f"{_ERROR_PRINTABLE[0]}..{_ERROR_PRINTABLE[1]} (or 0: none); got {int(e[bad][0])}")
    ofmt = ASCII_QUATERNION_FORMAT if fmt.orientation == "quaternion" else ASCII_EULER_FORMAT
    line_fmt = " ".join([ASCII_POSITION_FORMAT] * 3 + [ofmt] * ori.shape[1] + [ASCII_CLOCK_FORMAT])
    heads = [f"{s:2d}{command}{chr(c) if c else ' '}" for s, c in zip(st.tolist(), e.tolist(), strict=True)]
    out = [h + line_fmt % (*pv, *ov, c) for h, pv, ov, c in zip(heads, p.tolist(), ori.tolist(), ck.tolist(),
                                                               strict=True)]
    return ("\r\n".join(out) + ("\r\n" if out else "")).encode("ascii")


def write_liberty(path: str | os.PathLike, data: LibertyLog | Mapping[int, StationData],
                  fmt: LibertyFormat = LibertyFormat(), *, t: Any = None, command: str = "C",
                  sidecar: bool = True) -> Path:
    """Write a clean Liberty log atomically (and its format sidecar ``<path>.format.json`` if ``sidecar``).

    ``data`` a :class:`LibertyLog`, or ``{station: {"position": (F, 3) [m], "quaternion": (F, 4) wxyz,
    "valid": (F,) bool, "error": (F,) uint8}}`` (``valid`` and ``error`` optional). One frame per row,
    at ``t`` (F,) [s] (default: ``log.t``, or ``k / fmt.rate_hz``); the clock written is
    ``round(t * 1000) mod 2^32`` [ms] or ``round(t * rate_hz) mod 2^32`` frames, so a ``t`` that jumps or
    passes 2^32 ms gives a log whose clock jumps or wraps. A frame's records are written in ascending
    station order; a sample with ``valid=False`` is not written at all (what the hardware does for a
    sensor that has vanished), a frame with no valid sample leaves a clock gap. Values are written as
    given, NaN and non-unit quaternions included; ``error`` sets the record's error byte (ASCII: the error
    character, a printable code). ``command`` the initiating command character of every record.
    """
    path = Path(path)
    payload = encode_liberty(data, fmt, t=t, command=command)
    atomic_write_bytes(path, payload)
    if sidecar:
        atomic_write_bytes(sidecar_path(path), (json.dumps(fmt.to_dict(), indent=2) + "\n").encode())
    log.info("wrote %s (%s, %d bytes)", path, fmt, len(payload))
    return path
