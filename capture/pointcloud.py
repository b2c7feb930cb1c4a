"""Point cloud files: PLY (through trimesh, binary little-endian) and PCD (own reader and writer).

PCD (the Point Cloud Library's format) is a text header::

    VERSION 0.7
    FIELDS x y z rgb
    SIZE 4 4 4 4
    TYPE F F F U
    COUNT 1 1 1 1
    WIDTH 640
    HEIGHT 480
    VIEWPOINT 0 0 0 1 0 0 0
    POINTS 307200
    DATA binary

followed by an ``ascii`` body (one point per line), a ``binary`` body (packed little-endian records,
point after point) or a ``binary_compressed`` one: ``uint32`` compressed size, ``uint32`` raw size, then
the LZF-compressed fields one after the other (all x, then all y, ...). TYPE is I (signed), U (unsigned)
or F (float); SIZE in bytes; COUNT values per field; VIEWPOINT is the acquisition pose
``tx ty tz qw qx qy qz`` (scalar first). LZF (Marc Lehmann's liblzf format) is implemented here
(:func:`lzf_decompress`, :func:`lzf_compress`), compiled with numba.

Points are ``(n, 3)`` float64 [m] in the frame the file uses; PCL marks missing points of an organised
cloud with NaN coordinates, which are kept. Colours are ``(n, 3)`` uint8 RGB; PCL's ``rgb`` field packs
them as ``0x00RRGGBB`` in 4 bytes (written as ``U``; a ``F``-typed ``rgb``, as older PCL writes it, is
read by reinterpreting the bits).
"""

from __future__ import annotations

import io
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numba
import numpy as np

from electrograsp._cache import atomic_write_bytes
from electrograsp.errors import InvalidInputError

__all__ = [
    "PCD_DATA_KINDS",
    "PointCloud",
    "PointCloudFormatError",
    "lzf_compress",
    "lzf_decompress",
    "read_pcd",
    "read_ply",
    "read_point_cloud",
    "write_pcd",
    "write_ply",
    "write_point_cloud",
]

log = logging.getLogger(__name__)

#: PCD body encodings.
PCD_DATA_KINDS = ("ascii", "binary", "binary_compressed")
PcdData = Literal["ascii", "binary", "binary_compressed"]
#: Header keys in the order PCD v0.7 writes them; a reader needs FIELDS, SIZE, TYPE, WIDTH, HEIGHT, DATA.
_PCD_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA")
_PCD_TYPES = {"I": "i", "U": "u", "F": "f"}
#: LZF limits (liblzf): back-references reach 8192 bytes back and copy 3..264 bytes; literal runs <= 32.
_LZF_MAX_OFFSET = 1 << 13
_LZF_MAX_REF = (1 << 8) + (1 << 3)
_LZF_MAX_LITERAL = 1 << 5
_LZF_HASH_BITS = 14
#: The identity viewpoint ``tx ty tz qw qx qy qz``.
_IDENTITY_VIEWPOINT = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)


class PointCloudFormatError(InvalidInputError):
    """A point cloud file that cannot be read or data that cannot be written: missing file, bad header,
    truncated body, corrupt compression, wrong array shapes."""


@dataclass(frozen=True, eq=False)
class PointCloud:
    """Points with optional per-point colours, normals and other scalar fields.

    ``width`` x ``height`` is the organisation (an image-shaped cloud from a depth camera, row-major);
    ``height = 1`` for an unorganised cloud. ``viewpoint`` is PCD's acquisition pose
    ``tx ty tz qw qx qy qz`` (scalar first).
    """

    points: np.ndarray  # (n, 3) float64 [m]; NaN rows are missing points of an organised cloud
    colors: np.ndarray | None = None  # (n, 3) uint8 RGB
    normals: np.ndarray | None = None  # (n, 3) float64 unit normals
    fields: dict[str, np.ndarray] = field(default_factory=dict)  # other per-point fields, each (n,) or (n, k)
    width: int | None = None  # columns of an organised cloud; None: n (unorganised)
    height: int = 1  # rows of an organised cloud
    viewpoint: tuple[float, ...] = _IDENTITY_VIEWPOINT  # PCD VIEWPOINT tx ty tz qw qx qy qz

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise PointCloudFormatError(f"points must be (n, 3), got shape {pts.shape}")
        object.__setattr__(self, "points", pts)
        n = len(pts)
        if self.colors is not None:
            c = np.asarray(self.colors)
            if c.shape != (n, 3) and c.shape != (n, 4):
                raise PointCloudFormatError(f"colors must be (n, 3) RGB for {n} points, got shape {c.shape}")
            if c.dtype.kind == "f":
                c = np.clip(np.rint(c * 255.0 if c.max(initial=0) <= 1.0 else c), 0, 255)
            object.__setattr__(self, "colors", c[:, :3].astype(np.uint8))
        if self.normals is not None:
            nrm = np.asarray(self.normals, dtype=np.float64)
            if nrm.shape != (n, 3):
                raise PointCloudFormatError(f"normals must be (n, 3) for {n} points, got shape {nrm.shape}")
            object.__setattr__(self, "normals", nrm)
        fields = {}
        for name, values in self.fields.items():
            arr = np.asarray(values)
            if arr.shape[:1] != (n,) or arr.ndim > 2:
                raise PointCloudFormatError(f"field {name!r} must be (n,) or (n, k) for {n} points, got {arr.shape}")
            fields[str(name)] = arr
        object.__setattr__(self, "fields", fields)
        width = n if self.width is None else int(self.width)
        if width * int(self.height) != n:
            raise PointCloudFormatError(f"width x height = {width} x {self.height} does not match {n} points")
        object.__setattr__(self, "width", width)
        vp = tuple(float(x) for x in self.viewpoint)
        if len(vp) != 7:
            raise PointCloudFormatError(f"viewpoint must have 7 values tx ty tz qw qx qy qz, got {len(vp)}")
        object.__setattr__(self, "viewpoint", vp)

    def __len__(self) -> int:
        return len(self.points)

    def finite(self) -> PointCloud:
        """The unorganised cloud of the points with finite coordinates."""
        keep = np.all(np.isfinite(self.points), axis=1)
        return PointCloud(self.points[keep], None if self.colors is None else self.colors[keep],
                          None if self.normals is None else self.normals[keep],
                          {k: v[keep] for k, v in self.fields.items()}, viewpoint=self.viewpoint)


def _as_cloud(cloud: PointCloud | np.ndarray) -> PointCloud:
    return cloud if isinstance(cloud, PointCloud) else PointCloud(np.asarray(cloud))


# ---------------------------------------------------------------------- LZF
@numba.njit(cache=True)
def _lzf_decompress(src: np.ndarray, out_len: int) -> tuple[np.ndarray, int]:  # pragma: no cover - numba
    out = np.empty(out_len, dtype=np.uint8)
    ip, op, n = 0, 0, len(src)
    while ip < n:
        ctrl = np.int64(src[ip])
        ip += 1
        if ctrl < 32:  # literal run of ctrl + 1 bytes
            ctrl += 1
            if op + ctrl > out_len or ip + ctrl > n:
                return out, -1
            out[op:op + ctrl] = src[ip:ip + ctrl]
            op += ctrl
            ip += ctrl
        else:  # back-reference: length (3 bits, extended by a byte), offset (13 bits)
            length = ctrl >> 5
            ref = op - ((ctrl & 0x1F) << 8) - 1
            if length == 7:
                if ip >= n:
                    return out, -2
                length += np.int64(src[ip])
                ip += 1
            if ip >= n:
                return out, -2
            ref -= np.int64(src[ip])
            ip += 1
            length += 2
            if op + length > out_len:
                return out, -1
            if ref < 0:
                return out, -3
            for _ in range(length):  # byte by byte: the source may overlap the output
                out[op] = out[ref]
                op += 1
                ref += 1
    return out, op


@numba.njit(cache=True)
def _lzf_compress(src: np.ndarray) -> np.ndarray:  # pragma: no cover - numba
    n = len(src)
    out = np.empty(n + n // 32 + 16, dtype=np.uint8)
    htab = np.full(1 << 14, -1, dtype=np.int64)
    op = 1  # out[0] is the control byte of the first literal run
    lit_ctrl = 0
    lit = 0
    ip = 0
    while ip < n:
        matched = False
        if ip + 2 < n:
            h = ((np.int64(src[ip]) << 16) | (np.int64(src[ip + 1]) << 8) | np.int64(src[ip + 2]))
            h = ((h * 2654435761) >> 10) & ((1 << 14) - 1)
            ref = htab[h]
            htab[h] = ip
            off = ip - ref - 1
            if (ref >= 0 and off < 8192 and src[ref] == src[ip] and src[ref + 1] == src[ip + 1]
                    and src[ref + 2] == src[ip + 2]):
                maxlen = min(264, n - ip)
                length = 3
                while length < maxlen and src[ref + length] == src[ip + length]:
                    length += 1
                if lit:
                    out[lit_ctrl] = lit - 1
                else:
                    op -= 1  # the reserved control byte is not needed
                code = length - 2
                if code < 7:
                    out[op] = (off >> 8) + (code << 5)
                    op += 1
                else:
                    out[op] = (off >> 8) + (7 << 5)
                    out[op + 1] = code - 7
                    op += 2
                out[op] = off & 0xFF
                op += 1
                lit = 0
                lit_ctrl = op
                op += 1
                ip += length
                matched = True
        if not matched:
            out[op] = src[ip]
            op += 1
            ip += 1
            lit += 1
            if lit == 32:
                out[lit_ctrl] = 31
                lit = 0
                lit_ctrl = op
                op += 1
    if lit:
        out[lit_ctrl] = lit - 1
    else:
        op -= 1
    return out[:op]


def lzf_decompress(data: bytes, size: int) -> bytes:
    """Decompress LZF ``data`` (liblzf's format, as PCL's ``binary_compressed`` uses it) to ``size`` bytes.

    Raises :class:`PointCloudFormatError` when the stream is corrupt or does not decode to ``size`` bytes.
    """
    src = np.frombuffer(data, dtype=np.uint8)
    if size == 0:
        if len(src):
            raise PointCloudFormatError(f"LZF stream of {len(src)} bytes for an empty payload")
        return b""
    out, n = _lzf_decompress(src, int(size))
    if n < 0:
        reason = {-1: "output overrun", -2: "truncated back-reference", -3: "back-reference before the start"}[n]
        raise PointCloudFormatError(f"corrupt LZF stream ({reason})")
    if n != size:
        raise PointCloudFormatError(f"LZF stream decodes to {n} bytes, the header says {size}")
    return out.tobytes()


def lzf_compress(data: bytes) -> bytes:
    """Compress ``data`` to an LZF stream (greedy, one hash probe per position) that :func:`lzf_decompress`
    and liblzf read."""
    if not data:
        return b""
    return _lzf_compress(np.frombuffer(data, dtype=np.uint8)).tobytes()


# ---------------------------------------------------------------------- PCD
@dataclass(frozen=True)
class _PcdHeader:
    fields: tuple[str, ...]
    sizes: tuple[int, ...]
    types: tuple[str, ...]
    counts: tuple[int, ...]
    width: int
    height: int
    viewpoint: tuple[float, ...]
    points: int
    data: str

    def dtype(self) -> np.dtype:
        cols = []
        for i, (name, size, kind, count) in enumerate(zip(self.fields, self.sizes, self.types, self.counts,
                                                          strict=True)):
            base = np.dtype(f"<{_PCD_TYPES[kind]}{size}")
            cols.append((f"{name}#{i}", base, (count,)) if count > 1 else (f"{name}#{i}", base))
        return np.dtype(cols)


def _parse_pcd_header(lines: list[str], path: str) -> _PcdHeader:
    values: dict[str, list[str]] = {}
    for line in lines:
        tokens = line.split()
        key = tokens[0].upper()
        if key not in _PCD_KEYS:
            raise PointCloudFormatError(f"{path}: unknown PCD header line {line!r} (keys: {' '.join(_PCD_KEYS)})")
        values[key] = tokens[1:]
    for key in ("FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "DATA"):
        if key not in values:
            raise PointCloudFormatError(f"{path}: PCD header has no {key} line")
    fields = tuple(values["FIELDS"])
    n = len(fields)

    def ints(key: str, default: list[str] | None = None) -> tuple[int, ...]:
        tokens = values.get(key, default)
        try:
            out = tuple(int(t) for t in tokens)  # type: ignore[union-attr]
        except ValueError:
            raise PointCloudFormatError(f"{path}: PCD {key} must be integers, got {tokens}") from None
        return out

    sizes, counts = ints("SIZE"), ints("COUNT", ["1"] * n)
    types = tuple(t.upper() for t in values["TYPE"])
    if not (len(sizes) == len(types) == len(counts) == n) or n == 0:
        raise PointCloudFormatError(
            f"{path}: PCD FIELDS ({n}), SIZE ({len(sizes)}), TYPE ({len(types)}) and COUNT ({len(counts)}) "
            "must list the same number of entries"
        )
    for name, size, kind, count in zip(fields, sizes, types, counts, strict=True):
        if kind not in _PCD_TYPES or size not in ((4, 8) if kind == "F" else (1, 2, 4, 8)) or count < 1:
            raise PointCloudFormatError(
                f"{path}: PCD field {name!r} has TYPE {kind} SIZE {size} COUNT {count}; valid: TYPE I/U with "
                "SIZE 1, 2, 4, 8, TYPE F with SIZE 4, 8, COUNT >= 1"
            )
    (width,), (height,) = ints("WIDTH"), ints("HEIGHT")
    points = ints("POINTS", [str(width * height)])[0]
    if width < 0 or height < 0 or points != width * height:
        raise PointCloudFormatError(f"{path}: PCD POINTS {points} differs from WIDTH x HEIGHT = {width} x {height}")
    try:
        viewpoint = tuple(float(t) for t in values.get("VIEWPOINT", [str(x) for x in _IDENTITY_VIEWPOINT]))
    except ValueError:
        raise PointCloudFormatError(f"{path}: PCD VIEWPOINT must be 7 numbers") from None
    if len(viewpoint) != 7:
        raise PointCloudFormatError(f"{path}: PCD VIEWPOINT must be 7 numbers tx ty tz qw qx qy qz")
    data = values["DATA"][0].lower() if values["DATA"] else ""
    if data not in PCD_DATA_KINDS:
        raise PointCloudFormatError(f"{path}: PCD DATA {data!r} is not one of {', '.join(PCD_DATA_KINDS)}")
    return _PcdHeader(fields, sizes, types, counts, width, height, viewpoint, points, data)


def _split_header(raw: bytes, path: str) -> tuple[list[str], int]:
    lines, pos = [], 0
    while True:
        end = raw.find(b"\n", pos)
        if end < 0:
            raise PointCloudFormatError(f"{path}: PCD header ends before its DATA line")
        line = raw[pos:end].decode("ascii", errors="replace").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        lines.append(line)
        if line.split()[0].upper() == "DATA":
            return lines, pos


def read_pcd(path: str | os.PathLike) -> PointCloud:
    """Read a PCD file (ascii, binary or binary_compressed body).

    ``x y z`` become ``points``; ``rgb`` / ``rgba`` become ``colors``; ``normal_x normal_y normal_z``
    become ``normals``; every other field (except PCL's ``_`` padding) goes to ``fields``. Raises
    :class:`PointCloudFormatError` for a missing file, a malformed header, a truncated body or a corrupt
    compressed block.
    """
    p = Path(path)
    if not p.is_file():
        raise PointCloudFormatError(f"PCD file {str(p)!r} does not exist")
    raw = p.read_bytes()
    lines, start = _split_header(raw, str(p))
    header = _parse_pcd_header(lines, str(p))
    dtype = header.dtype()
    n = header.points
    body = raw[start:]
    if header.data == "ascii":
        ncols = sum(header.counts)
        text = body.decode("ascii", errors="replace").split()
        if len(text) < n * ncols:
            raise PointCloudFormatError(f"{p}: PCD ascii body has {len(text)} values, expected {n} x {ncols}")
        try:
            table = np.array(text[: n * ncols], dtype=np.float64).reshape(n, ncols)
        except ValueError as exc:
            raise PointCloudFormatError(f"{p}: PCD ascii body has a non-numeric value ({exc})") from None
        rec = np.zeros(n, dtype=dtype)
        col = 0
        for name in dtype.names:
            count = dtype[name].shape[0] if dtype[name].shape else 1
            chunk = table[:, col:col + count]
            rec[name] = chunk if count > 1 else chunk[:, 0]
            col += count
    elif header.data == "binary":
        need = n * dtype.itemsize
        if len(body) < need:
            raise PointCloudFormatError(f"{p}: PCD binary body has {len(body)} bytes, expected {need} (truncated)")
        rec = np.frombuffer(body[:need], dtype=dtype).copy()
    else:
        if len(body) < 8:
            raise PointCloudFormatError(f"{p}: PCD binary_compressed body is shorter than its 8-byte size header")
        csize, usize = (int(x) for x in np.frombuffer(body[:8], dtype="<u4"))
        if len(body) < 8 + csize:
            raise PointCloudFormatError(f"{p}: PCD compressed block has {len(body) - 8} bytes, header says {csize}")
        if usize != n * dtype.itemsize:
            raise PointCloudFormatError(
                f"{p}: PCD uncompressed size {usize} differs from {n} points x {dtype.itemsize} bytes"
            )
        flat = lzf_decompress(body[8:8 + csize], usize)
        rec = np.zeros(n, dtype=dtype)
        offset = 0
        for name in dtype.names:  # field after field ("structure of arrays")
            sub = dtype[name]
            nbytes = n * sub.itemsize
            rec[name] = np.frombuffer(flat[offset:offset + nbytes], dtype=sub.base).reshape((n, *sub.shape))
            offset += nbytes
    return _cloud_from_record(rec, header)


def _cloud_from_record(rec: np.ndarray, header: _PcdHeader) -> PointCloud:
    by_name: dict[str, np.ndarray] = {}
    for i, name in enumerate(header.fields):
        if name == "_":  # PCL's padding
            continue
        by_name[name] = rec[f"{name}#{i}"]
    n = len(rec)
    missing = [k for k in "xyz" if k not in by_name]
    if missing:
        raise PointCloudFormatError(f"PCD has no {' '.join(missing)} field (fields: {' '.join(header.fields)})")
    points = np.stack([by_name.pop(k).astype(np.float64) for k in "xyz"], axis=1) if n else np.zeros((0, 3))
    colors = None
    for key in ("rgb", "rgba"):
        if key in by_name:
            packed = by_name.pop(key)
            bits = packed.astype(np.float32).view(np.uint32) if packed.dtype.kind == "f" else packed.astype(np.uint32)
            colors = np.stack([(bits >> 16) & 0xFF, (bits >> 8) & 0xFF, bits & 0xFF], axis=1).astype(np.uint8)
            break
    normals = None
    if all(f"normal_{k}" in by_name for k in "xyz"):
        normals = np.stack([by_name.pop(f"normal_{k}").astype(np.float64) for k in "xyz"], axis=1)
    return PointCloud(points, colors, normals, by_name, width=header.width, height=header.height,
                      viewpoint=header.viewpoint)


def write_pcd(path: str | os.PathLike, cloud: PointCloud | np.ndarray, *, data: PcdData = "binary",
              dtype: type | str = np.float32) -> Path:
    """Write ``cloud`` (a :class:`PointCloud` or ``(n, 3)`` points) as PCD v0.7, atomically.

    Coordinates and normals are written as ``dtype`` (float32, PCL's default, or float64); colours as a
    packed ``rgb`` field (U4 ``0x00RRGGBB``); other fields with their own dtype. ``data`` picks the body:
    ``"ascii"``, ``"binary"`` or ``"binary_compressed"`` (LZF). Returns the path.
    """
    cloud = _as_cloud(cloud)
    if data not in PCD_DATA_KINDS:
        raise InvalidInputError(f"data must be one of {', '.join(PCD_DATA_KINDS)}, got {data!r}")
    real = np.dtype(dtype)
    if real not in (np.dtype(np.float32), np.dtype(np.float64)):
        raise InvalidInputError(f"dtype must be float32 or float64, got {real}")
    columns: list[tuple[str, np.ndarray]] = [(k, cloud.points[:, i].astype(real)) for i, k in enumerate("xyz")]
    if cloud.colors is not None:
        c = cloud.colors.astype(np.uint32)
        columns.append(("rgb", (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]))
    if cloud.normals is not None:
        columns += [(f"normal_{k}", cloud.normals[:, i].astype(real)) for i, k in enumerate("xyz")]
    for name, values in cloud.fields.items():
        if not name or any(ch.isspace() for ch in name):
            raise InvalidInputError(f"PCD field names cannot be empty or contain spaces, got {name!r}")
        arr = np.asarray(values)
        if arr.dtype.kind not in "iuf" or arr.dtype.kind == "f" and arr.dtype.itemsize not in (4, 8):
            arr = arr.astype(np.float64)
        if arr.dtype.kind == "b":
            arr = arr.astype(np.uint8)
        columns.append((name, arr))
    n = len(cloud)
    kinds = {"f": "F", "i": "I", "u": "U"}
    names, sizes, types, counts, cols = [], [], [], [], []
    for name, arr in columns:
        arr = np.asarray(arr)
        arr = arr.reshape(n, -1) if arr.ndim > 1 else arr
        names.append(name)
        sizes.append(arr.dtype.itemsize)
        types.append(kinds[arr.dtype.kind])
        counts.append(arr.shape[1] if arr.ndim > 1 else 1)
        cols.append(arr.astype(arr.dtype.newbyteorder("<")))
    vp = " ".join(f"{x:.17g}" for x in cloud.viewpoint)
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(names)}\nSIZE {' '.join(map(str, sizes))}\nTYPE {' '.join(types)}\n"
        f"COUNT {' '.join(map(str, counts))}\nWIDTH {cloud.width}\nHEIGHT {cloud.height}\nVIEWPOINT {vp}\n"
        f"POINTS {n}\nDATA {data}\n"
    )
    buf = io.BytesIO()
    buf.write(header.encode("ascii"))
    if data == "ascii":
        lines = []
        for i in range(n):
            parts = []
            for arr in cols:
                row = np.atleast_1d(arr[i])
                parts += [repr(float(x)) if arr.dtype.kind == "f" else str(int(x)) for x in row]
            lines.append(" ".join(parts))
        buf.write(("\n".join(lines) + ("\n" if lines else "")).encode("ascii"))
    else:
        rec_dtype = np.dtype([(f"c{i}", a.dtype, a.shape[1:]) for i, a in enumerate(cols)])
        if data == "binary":
            rec = np.zeros(n, dtype=rec_dtype)
            for i, arr in enumerate(cols):
                rec[f"c{i}"] = arr
            buf.write(rec.tobytes())
        else:
            flat = b"".join(np.ascontiguousarray(arr).tobytes() for arr in cols)
            packed = lzf_compress(flat)
            buf.write(np.array([len(packed), len(flat)], dtype="<u4").tobytes())
            buf.write(packed)
    p = Path(path)
    atomic_write_bytes(p, buf.getvalue())
    return p


# ---------------------------------------------------------------------- PLY
def read_ply(path: str | os.PathLike) -> PointCloud:
    """Read the vertices of a PLY file (point cloud or mesh, ascii or binary) with trimesh.

    Vertex colours (``red green blue``) and normals (``nx ny nz``) are kept when present.
    """
    import trimesh

    p = Path(path)
    if not p.is_file():
        raise PointCloudFormatError(f"PLY file {str(p)!r} does not exist")
    try:
        loaded = trimesh.load(str(p), file_type="ply", process=False)
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types on malformed files
        raise PointCloudFormatError(f"{p}: not a readable PLY file ({type(exc).__name__}: {exc})") from None
    points = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64).reshape(-1, 3)
    raw = loaded.metadata.get("_ply_raw", {}).get("vertex", {}).get("data")
    colors = normals = None
    names = raw.dtype.names if raw is not None and raw.dtype.names else ()
    if raw is not None and len(raw) == len(points):
        if all(k in names for k in ("red", "green", "blue")):
            colors = np.stack([raw[k] for k in ("red", "green", "blue")], axis=1).astype(np.uint8)
        if all(k in names for k in ("nx", "ny", "nz")):
            normals = np.stack([raw[k] for k in ("nx", "ny", "nz")], axis=1).astype(np.float64)
    return PointCloud(points, colors, normals)


def write_ply(path: str | os.PathLike, cloud: PointCloud | np.ndarray) -> Path:
    """Write ``cloud`` (a :class:`PointCloud` or ``(n, 3)`` points) as a binary little-endian PLY via trimesh,
    atomically: float32 ``x y z``, ``nx ny nz`` when there are normals, uchar RGBA when there are colours.
    Other fields are not written (PLY has no standard names for them)."""
    import trimesh
    from trimesh.exchange.ply import export_ply

    cloud = _as_cloud(cloud)
    kwargs = {}
    if cloud.colors is not None:
        rgba = np.concatenate([cloud.colors, np.full((len(cloud), 1), 255, np.uint8)], axis=1)
        kwargs["vertex_colors"] = rgba
    if cloud.normals is not None:
        kwargs["vertex_normals"] = cloud.normals
    mesh = trimesh.Trimesh(vertices=cloud.points, faces=np.zeros((0, 3), dtype=np.int64), process=False, **kwargs)
    data = export_ply(mesh, encoding="binary", vertex_normal=cloud.normals is not None)
    p = Path(path)
    atomic_write_bytes(p, data)
    return p


# ---------------------------------------------------------------------- by extension
def read_point_cloud(path: str | os.PathLike) -> PointCloud:
    """Read a ``.pcd`` or ``.ply`` file by its extension."""
    suffix = Path(path).suffix.lower()
    if suffix == ".pcd":
        return read_pcd(path)
    if suffix == ".ply":
        return read_ply(path)
    raise PointCloudFormatError(f"unsupported point cloud extension {suffix!r} of {str(path)!r}; valid: .pcd, .ply")


def write_point_cloud(path: str | os.PathLike, cloud: PointCloud | np.ndarray, **kwargs: object) -> Path:
    """Write a ``.pcd`` (keyword arguments of :func:`write_pcd`) or ``.ply`` file by its extension."""
    suffix = Path(path).suffix.lower()
    if suffix == ".pcd":
        return write_pcd(path, cloud, **kwargs)  # type: ignore[arg-type]
    if suffix == ".ply":
        return write_ply(path, cloud)
    raise PointCloudFormatError(f"unsupported point cloud extension {suffix!r} of {str(path)!r}; valid: .pcd, .ply")
