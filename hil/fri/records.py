"""Per-cycle records of an FRI session, as seen by the remote and by the mock KRC, and their files.

::

    from hil.fri.records import load_records, save_records

    recs = remote.records()                 # structured array, one row per answered measurement
    recs["t_recv"], recs["seq"], recs["state"], recs["quality"], recs["commanded"], recs["measured"]
    save_records("run.npz", recs, events=remote_events, meta={"robot": "kuka_lwr4"})
    recs, events, meta = load_records("run.npz")

Fields of :data:`RECORD_DTYPE` (remote side, one row per answered measurement):

- ``t_recv``, ``t_send`` [s] ``time.perf_counter()`` when the measurement arrived and the answer left;
- ``seq`` the KRC's ``sendSeqCount``, ``krc_time`` [s] the KRC's unwrapped cycle count times its cycle
  (the time base of the safety layer), ``gap`` measurements never seen before this one, ``our_seq`` our
  answer's ``sendSeqCount``;
- ``state``, ``quality``, ``error``, ``warning``, ``miss_counter``, ``answer_rate``, ``latency``,
  ``jitter`` [s] as the KRC reported them;
- ``request`` the handshake request sent (:class:`~hil.fri.handshake.Request`), ``phase`` the remote's
  phase (:class:`~hil.fri.remote.Phase`), ``plan_index`` the plan sample commanded (-1: none),
  ``holding`` whether the safety layer held;
- ``setpoint`` (cmdJntPos + cmdJntPosFriOffset), ``measured`` (msrJntPos) and ``commanded`` (our jntPos),
  (7,) [rad].

:data:`KRC_RECORD_DTYPE` (mock KRC side, one row per measurement sent): ``t_deadline``, ``t_send`` [s]
(perf_counter), ``seq``, ``answered`` (an answer to this packet arrived within a cycle), ``latency`` [s]
(of the answer, also when it came too late; nan when none came), ``state``, ``quality``,
``miss_counter``, ``error``, ``warning`` (as sent in that packet), ``setpoint`` and ``measured`` (7,) [rad].

Files are ``.npz`` written atomically (:func:`electrograsp._cache.atomic_write_bytes`) with the events
and a metadata record as JSON.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from electrograsp._cache import atomic_write_bytes
from electrograsp.errors import InvalidInputError

from .packets import N_JOINTS

__all__ = ["KRC_RECORD_DTYPE", "RECORD_DTYPE", "RecordLog", "load_records", "save_records"]

RECORD_DTYPE = np.dtype([
    ("t_recv", "f8"), ("t_send", "f8"), ("seq", "u2"), ("krc_time", "f8"), ("gap", "u4"), ("our_seq", "u2"),
    ("state", "u1"), ("quality", "u1"), ("error", "u2"), ("warning", "u2"), ("miss_counter", "u4"),
    ("answer_rate", "f4"), ("latency", "f4"), ("jitter", "f4"), ("request", "u1"), ("phase", "u1"),
    ("plan_index", "i8"), ("holding", "?"),
    ("setpoint", "f8", (N_JOINTS,)), ("measured", "f8", (N_JOINTS,)), ("commanded", "f8", (N_JOINTS,)),
])

KRC_RECORD_DTYPE = np.dtype([
    ("t_deadline", "f8"), ("t_send", "f8"), ("seq", "u2"), ("answered", "?"), ("latency", "f8"),
    ("state", "u1"), ("quality", "u1"), ("miss_counter", "u4"), ("error", "u2"), ("warning", "u2"),
    ("setpoint", "f8", (N_JOINTS,)), ("measured", "f8", (N_JOINTS,)),
])


class RecordLog:
    """A growable structured array in fixed-size chunks (appending never copies what is stored, so a
    real-time loop never stalls on a reallocation): :meth:`append` a row tuple, :meth:`array` the rows."""

    def __init__(self, dtype: np.dtype, chunk: int = 8192, max_rows: int | None = None) -> None:
        self.dtype = np.dtype(dtype)
        self.chunk = int(chunk)
        self._chunks: list[np.ndarray] = [np.empty(self.chunk, dtype=self.dtype)]
        self._i = 0  # rows in the last chunk
        self._n = 0
        self.max_rows = max_rows
        self.dropped = 0

    def __len__(self) -> int:
        return self._n

    def append(self, row: tuple) -> None:
        if self.max_rows is not None and self._n >= self.max_rows:
            self.dropped += 1
            return
        if self._i == self.chunk:
            self._chunks.append(np.empty(self.chunk, dtype=self.dtype))
            self._i = 0
        self._chunks[-1][self._i] = row
        self._i += 1
        self._n += 1

    def array(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Rows ``start:stop`` (a copy)."""
        stop = self._n if stop is None else max(0, min(stop, self._n))
        start = max(0, min(start, stop))
        parts = []
        for k in range(start // self.chunk, (stop - 1) // self.chunk + 1 if stop > start else start // self.chunk):
            lo = max(start - k * self.chunk, 0)
            hi = min(stop - k * self.chunk, self.chunk)
            parts.append(self._chunks[k][lo:hi])
        return np.concatenate(parts) if parts else np.empty(0, dtype=self.dtype)


def _events_json(events) -> list[dict[str, Any]]:
    out = []
    for e in events:
        d = e._asdict() if hasattr(e, "_asdict") else dict(e)
        d["kind"] = getattr(d["kind"], "value", d["kind"])
        d = {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in d.items()}
        out.append(d)
    return out


def save_records(path, records: np.ndarray, events=(), meta: dict[str, Any] | None = None,
                 krc_records: np.ndarray | None = None) -> Path:
    """Write ``records`` (and the mock's ``krc_records``), the safety ``events`` and ``meta`` to ``path`` (.npz)."""
    path = Path(path)
    arrays = {"records": np.asarray(records)}
    if krc_records is not None:
        arrays["krc_records"] = np.asarray(krc_records)
    info = {"events": _events_json(events), "meta": meta or {}, "format": "electrograsp.hil.fri.records/1"}
    arrays["__info__"] = np.frombuffer(json.dumps(info, default=str).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())
    return path


def load_records(path) -> tuple[np.ndarray, list[dict[str, Any]], dict[str, Any]]:
    """``(records, events, meta)`` of a file from :func:`save_records` (``meta["krc_records"]`` holds the
    mock's records when saved)."""
    try:
        with np.load(Path(path), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise InvalidInputError(f"{path} is not a records file ({type(exc).__name__}: {exc})") from exc
    if "__info__" not in arrays or "records" not in arrays:
        raise InvalidInputError(f"{path} is not a records file written by hil.fri.records.save_records")
    info = json.loads(arrays["__info__"].tobytes().decode())
    meta = dict(info.get("meta", {}))
    if "krc_records" in arrays:
        meta["krc_records"] = arrays["krc_records"]
    return arrays["records"], info.get("events", []), meta
