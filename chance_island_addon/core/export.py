"""Heightmap export in formats other tools read (pure Python: zlib, struct, numpy)."""

from __future__ import annotations

import dataclasses
import json
import os
import struct
import zlib

import numpy as np


@dataclasses.dataclass(frozen=True)
class HeightMapping:
    """Linear map of stored integers to metres: ``h = low + v / v_max * (high - low)``."""

    low: float
    high: float
    v_max: int = 65535

    def describe(self) -> str:
        """One line for logs: what 0 and the maximum value mean in metres."""
        return f"0 = {self.low:.3f} m, {self.v_max} = {self.high:.3f} m (linear)"

    def to_metres(self, values: np.ndarray) -> np.ndarray:
        """Convert stored integers back to metres."""
        span = self.high - self.low
        return self.low + values.astype(np.float64) / self.v_max * span


def quantize_heights(heights: np.ndarray) -> tuple[np.ndarray, HeightMapping]:
    """Map heights linearly onto 0..65535 (lowest cell → 0, highest → 65535).

    Returns
    -------
    (numpy.ndarray, HeightMapping)
        uint16 array of the same shape, and the mapping used.
    """
    low, high = float(heights.min()), float(heights.max())
    span = high - low
    if span <= 0.0:
        values = np.zeros(heights.shape, dtype=np.uint16)
    else:
        scaled = (heights.astype(np.float64) - low) / span * 65535.0
        values = np.clip(np.rint(scaled), 0, 65535).astype(np.uint16)
    return values, HeightMapping(low, high)


def png16_bytes(values: np.ndarray) -> bytes:
    """Encode a ``(rows, cols)`` uint16 array as a 16-bit greyscale PNG (first row on top)."""
    if values.ndim != 2 or values.dtype != np.uint16:
        raise ValueError("png16_bytes expects a 2-D uint16 array")
    rows, cols = values.shape
    # PNG stores 16-bit samples big-endian; each scanline starts with filter type 0.
    raw = np.empty((rows, 1 + cols * 2), dtype=np.uint8)
    raw[:, 0] = 0
    raw[:, 1:] = values.astype(">u2").view(np.uint8).reshape(rows, cols * 2)

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", cols, rows, 16, 0, 0, 0, 0)
    return b"".join(
        (
            b"\x89PNG\r\n\x1a\n",
            chunk(b"IHDR", header),
            chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)),
            chunk(b"IEND", b""),
        )
    )


def heightmap_png16(heights: np.ndarray) -> tuple[bytes, HeightMapping]:
    """A 16-bit PNG of a heightmap indexed ``[iy, ix]``, north (+Y) at the top of the image."""
    values, mapping = quantize_heights(heights)
    return png16_bytes(np.ascontiguousarray(values[::-1])), mapping


# ---------------------------------------------------------------------------
# Engine-ready exports: RAW 16-bit, 32-bit float EXR, RGBA splat PNG, sidecar, resampling
# ---------------------------------------------------------------------------

HEIGHTMAP_FORMATS = {".png": "png16", ".r16": "r16", ".raw": "r16", ".exr": "exr32"}
"""File extension → heightmap format written for it."""


def heightmap_format(path: str) -> str:
    """The heightmap format for ``path`` from its extension.

    Raises
    ------
    ValueError
        For an extension no format is known for (the message lists the known ones).
    """
    ext = path[path.rfind(".") :].lower() if "." in path.rsplit("/", 1)[-1] else ""
    try:
        return HEIGHTMAP_FORMATS[ext]
    except KeyError:
        known = ", ".join(HEIGHTMAP_FORMATS)
        raise ValueError(f"{path!r}: unknown heightmap extension {ext!r}, use {known}") from None


def unity_size(n: int) -> int:
    """The smallest ``2**k + 1`` that is >= ``n`` (Unity terrain heightmap resolutions)."""
    k = max(0, int(n) - 2).bit_length()
    return (1 << k) + 1


def resample(a: np.ndarray, n: int) -> np.ndarray:
    """Bilinear resample of ``a`` (``(rows, cols[, channels])``) to ``n`` × ``n`` samples.

    Corner samples map onto corner samples (the map's extent is kept), so resampling to
    the same size returns the values unchanged.
    """
    if n < 2:
        raise ValueError(f"export size {n}: need at least 2 samples per side")
    rows, cols = a.shape[:2]
    if (rows, cols) == (n, n):
        return a.copy()

    def axis(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = np.linspace(0.0, m - 1.0, n)
        i0 = np.clip(np.floor(x).astype(np.int64), 0, max(m - 2, 0))
        i1 = np.minimum(i0 + 1, m - 1)
        return i0, i1, (x - i0).astype(np.float64)

    y0, y1, fy = axis(rows)
    x0, x1, fx = axis(cols)
    a64 = a.astype(np.float64)
    extra = (None,) * (a.ndim - 2)
    fxb = fx[(None, slice(None), *extra)]
    # ``take`` keeps the rows C-ordered (``a[y0][:, x0]`` is Fortran-ordered, and every
    # product after it would stride through memory).
    rows0, rows1 = a64.take(y0, axis=0), a64.take(y1, axis=0)
    top = rows0.take(x0, axis=1) * (1 - fxb) + rows0.take(x1, axis=1) * fxb
    bottom = rows1.take(x0, axis=1) * (1 - fxb) + rows1.take(x1, axis=1) * fxb
    fyb = fy[(slice(None), None, *extra)]
    return (top * (1 - fyb) + bottom * fyb).astype(a.dtype)


def r16_bytes(values: np.ndarray) -> bytes:
    """RAW 16-bit little-endian samples, first row first (Unity/Unreal ``.r16``)."""
    if values.ndim != 2 or values.dtype != np.uint16:
        raise ValueError("r16_bytes expects a 2-D uint16 array")
    return np.ascontiguousarray(values).astype("<u2").tobytes()


def heightmap_r16(heights: np.ndarray) -> tuple[bytes, HeightMapping]:
    """RAW 16-bit heightmap indexed ``[iy, ix]``, north (+Y) row first, like the PNG."""
    values, mapping = quantize_heights(heights)
    return r16_bytes(np.ascontiguousarray(values[::-1])), mapping


def read_r16(data: bytes, size: int) -> np.ndarray:
    """Decode :func:`r16_bytes` output of a ``size`` × ``size`` map (uint16, file row order)."""
    if len(data) != size * size * 2:
        raise ValueError(f"RAW 16-bit data of {len(data)} bytes is not {size}x{size}")
    return np.frombuffer(data, dtype="<u2").reshape(size, size).astype(np.uint16)


_EXR_MAGIC = 20000630


def exr_bytes(channels: dict[str, np.ndarray]) -> bytes:
    """An uncompressed scanline OpenEXR file with 32-bit float channels (first row on top).

    Parameters
    ----------
    channels:
        Channel name (e.g. ``"Y"`` or ``"R"``, ``"G"``, ``"B"``) → 2-D array, all the same
        shape. Channels are stored in alphabetical order, as the format requires.
    """
    if not channels:
        raise ValueError("exr_bytes needs at least one channel")
    names = sorted(channels)
    arrays = [np.ascontiguousarray(channels[k], dtype="<f4") for k in names]
    rows, cols = arrays[0].shape
    if any(a.shape != (rows, cols) for a in arrays):
        raise ValueError("all EXR channels must have the same shape")

    def attr(name: str, kind: str, value: bytes) -> bytes:
        return (
            name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value
        )

    chlist = b"".join(k.encode() + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1) for k in names)
    window = struct.pack("<iiii", 0, 0, cols - 1, rows - 1)
    header = b"".join(
        (
            struct.pack("<ii", _EXR_MAGIC, 2),
            attr("channels", "chlist", chlist + b"\0"),
            attr("compression", "compression", b"\0"),
            attr("dataWindow", "box2i", window),
            attr("displayWindow", "box2i", window),
            attr("lineOrder", "lineOrder", b"\0"),
            attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)),
            attr("screenWindowCenter", "v2f", struct.pack("<ff", 0.0, 0.0)),
            attr("screenWindowWidth", "float", struct.pack("<f", 1.0)),
            b"\0",
        )
    )
    line_bytes = cols * 4 * len(names)
    table_start = len(header)
    first_chunk = table_start + 8 * rows
    offsets = first_chunk + np.arange(rows, dtype=np.uint64) * np.uint64(8 + line_bytes)
    # Each chunk: y, byte count, then one scanline of every channel in turn.
    chunks = np.empty((rows, 8 + line_bytes), dtype=np.uint8)
    chunks[:, 0:4] = np.arange(rows, dtype="<i4").view(np.uint8).reshape(rows, 4)
    chunks[:, 4:8] = np.frombuffer(struct.pack("<i", line_bytes), dtype=np.uint8)
    for c, a in enumerate(arrays):
        start = 8 + c * cols * 4
        chunks[:, start : start + cols * 4] = a.view(np.uint8).reshape(rows, cols * 4)
    return header + offsets.astype("<u8").tobytes() + chunks.tobytes()


def read_exr(data: bytes) -> dict[str, np.ndarray]:
    """Decode an uncompressed scanline EXR of 32-bit float channels (as :func:`exr_bytes`).

    Raises
    ------
    ValueError
        For anything else (compressed, tiled, half or uint channels).
    """
    magic, version = struct.unpack_from("<ii", data, 0)
    if magic != _EXR_MAGIC or version & 0xFF != 2 or version & 0x200:
        raise ValueError("not a single-part scanline OpenEXR file")
    pos = 8
    attrs: dict[str, bytes] = {}
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode()
        kind_end = data.index(b"\0", end + 1)
        (size,) = struct.unpack_from("<i", data, kind_end + 1)
        attrs[name] = data[kind_end + 5 : kind_end + 5 + size]
        pos = kind_end + 5 + size
    pos += 1
    if attrs.get("compression") != b"\0":
        raise ValueError("only uncompressed EXR files are supported")
    names = []
    chl = attrs["channels"]
    p = 0
    while chl[p] != 0:
        end = chl.index(b"\0", p)
        pixel_type = struct.unpack_from("<i", chl, end + 1)[0]
        if pixel_type != 2:
            raise ValueError("only 32-bit float EXR channels are supported")
        names.append(chl[p:end].decode())
        p = end + 17
    x0, y0, x1, y1 = struct.unpack("<iiii", attrs["dataWindow"])
    rows, cols = y1 - y0 + 1, x1 - x0 + 1
    offsets = np.frombuffer(data, dtype="<u8", count=rows, offset=pos)
    out = {k: np.empty((rows, cols), dtype=np.float32) for k in names}
    for offset in offsets:
        y, _ = struct.unpack_from("<ii", data, int(offset))
        line = np.frombuffer(data, dtype="<f4", count=cols * len(names), offset=int(offset) + 8)
        for c, k in enumerate(names):
            out[k][y - y0] = line[c * cols : (c + 1) * cols]
    return out


def heightmap_exr(heights: np.ndarray) -> bytes:
    """32-bit float EXR of heights in metres (channel ``Y``), north (+Y) row on top."""
    return exr_bytes({"Y": np.ascontiguousarray(heights[::-1], dtype=np.float32)})


def png_rgba8_bytes(rgba: np.ndarray) -> bytes:
    """Encode a ``(rows, cols, 4)`` uint8 array as an 8-bit RGBA PNG (first row on top)."""
    if rgba.ndim != 3 or rgba.shape[2] != 4 or rgba.dtype != np.uint8:
        raise ValueError("png_rgba8_bytes expects a (rows, cols, 4) uint8 array")
    rows, cols, _ = rgba.shape
    raw = np.empty((rows, 1 + cols * 4), dtype=np.uint8)
    raw[:, 0] = 0
    raw[:, 1:] = rgba.reshape(rows, cols * 4)
    return _png(struct.pack(">IIBBBBB", cols, rows, 8, 6, 0, 0, 0), raw.tobytes())


def _png(header: bytes, raw: bytes) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    return b"".join(
        (
            b"\x89PNG\r\n\x1a\n",
            chunk(b"IHDR", header),
            chunk(b"IDAT", zlib.compress(raw, 6)),
            chunk(b"IEND", b""),
        )
    )


def read_png(data: bytes) -> np.ndarray:
    """Decode a PNG written by this module (filter 0, one IDAT): 16-bit grey or 8-bit RGBA.

    Returns
    -------
    numpy.ndarray
        uint16 ``(rows, cols)`` or uint8 ``(rows, cols, 4)``, first row on top.
    """
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG file")
    pos, idat, header = 8, b"", b""
    while pos < len(data):
        (length,) = struct.unpack_from(">I", data, pos)
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            header = body
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    cols, rows, depth, colour = struct.unpack(">IIBB", header[:10])
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8)
    if (depth, colour) == (16, 0):
        lines = raw.reshape(rows, 1 + cols * 2)
        if lines[:, 0].any():
            raise ValueError("only unfiltered PNG scanlines are supported")
        return lines[:, 1:].copy().view(">u2").astype(np.uint16).reshape(rows, cols)
    if (depth, colour) == (8, 6):
        lines = raw.reshape(rows, 1 + cols * 4)
        if lines[:, 0].any():
            raise ValueError("only unfiltered PNG scanlines are supported")
        return lines[:, 1:].reshape(rows, cols, 4).copy()
    raise ValueError(f"unsupported PNG (bit depth {depth}, colour type {colour})")


def splat_png(weights: np.ndarray) -> bytes:
    """RGBA PNG of splat weights ``(N, N, 4)`` in [0, 1], north (+Y) row on top."""
    values = np.clip(np.rint(weights[::-1] * 255.0), 0, 255).astype(np.uint8)
    return png_rgba8_bytes(np.ascontiguousarray(values))


def heightmap_file(heights: np.ndarray, fmt: str) -> tuple[bytes, HeightMapping | None]:
    """The file contents of a heightmap in format ``fmt`` (``png16``, ``r16``, ``exr32``).

    Returns
    -------
    (bytes, HeightMapping or None)
        The data and, for the integer formats, the mapping of values to metres.
    """
    if fmt == "png16":
        return heightmap_png16(heights)
    if fmt == "r16":
        return heightmap_r16(heights)
    if fmt == "exr32":
        return heightmap_exr(heights), None
    raise ValueError(f"unknown heightmap format {fmt!r}")


def sidecar(
    heights: np.ndarray,
    fmt: str,
    *,
    extent: float,
    seed: int,
    source_size: int,
    mapping: HeightMapping | None = None,
) -> dict:
    """The JSON sidecar of a heightmap export: height range, size, extent, seed, layout.

    Parameters
    ----------
    heights:
        The exported heights (metres, after any resampling).
    fmt:
        ``png16``, ``r16`` or ``exr32``.
    extent:
        Width of the map in metres.
    seed:
        The island's seed.
    source_size:
        Cells per side of the generated heightmap (before resampling).
    mapping:
        Integer formats: the mapping of stored values to metres.
    """
    rows, cols = heights.shape
    info = {
        "format": fmt,
        "width": int(cols),
        "height": int(rows),
        "min_height_m": float(heights.min()),
        "max_height_m": float(heights.max()),
        "sea_level_m": 0.0,
        "extent_m": float(extent),
        "cell_size_m": float(extent) / max(cols - 1, 1),
        "seed": int(seed),
        "source_size": int(source_size),
        "row_order": "first row is the north (+Y) edge",
    }
    if mapping is not None:
        info["value_max"] = mapping.v_max
        info["value_to_metres"] = (
            "min_height_m + value / value_max * (max_height_m - min_height_m)"
        )
        info["min_height_m"], info["max_height_m"] = mapping.low, mapping.high
    if fmt == "r16":
        info["byte_order"] = "little-endian"
    if fmt == "exr32":
        info["channel"] = "Y (metres above sea level)"
    return info


def check_finite(name: str, values: np.ndarray) -> None:
    """Refuse a map with NaN or infinite values before anything is written.

    A non-finite height would quantise to a blank (all-zero) 16-bit file, and the sidecar's
    ``NaN`` is not JSON that strict parsers read: an export of such a map is refused whole.

    Raises
    ------
    ValueError
        Naming how many values are NaN, +inf and -inf.
    """
    values = np.asarray(values)
    finite = np.isfinite(values)
    if finite.all():
        return
    nan = int(np.isnan(values).sum())
    pos = int(np.isposinf(values).sum())
    neg = int(np.isneginf(values).sum())
    raise ValueError(
        f"the island's {name} hold {values.size - int(finite.sum())} non-finite values "
        f"({nan} NaN, {pos} +inf, {neg} -inf) of {values.size}: nothing was written "
        "(generate the island again)"
    )


def sidecar_json(info: dict) -> bytes:
    """The sidecar as strict JSON: a NaN or infinity raises instead of writing ``NaN``."""
    return (json.dumps(info, indent=2, allow_nan=False) + "\n").encode()


def write_file_atomically(path: str, data: bytes) -> None:
    """Write ``data`` via a temporary file in the same folder: never a partial ``path``."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = f"{path}.partial"
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def sidecar_path(path: str) -> str:
    """Where the JSON sidecar of the heightmap ``path`` goes (``<path>.json``)."""
    return f"{path}.json"


def export_heightmap_files(
    path: str,
    heights: np.ndarray,
    *,
    extent: float,
    seed: int,
    size: int | None = None,
) -> tuple[list[str], dict]:
    """Write a heightmap (format from the extension) and its JSON sidecar.

    Parameters
    ----------
    path:
        Target file: ``.png`` (16-bit), ``.r16``/``.raw`` (16-bit little-endian) or
        ``.exr`` (32-bit float).
    heights:
        Metres above sea level, indexed ``[iy, ix]``.
    extent, seed:
        Written to the sidecar.
    size:
        Samples per side of the written map (bilinear resampling); None keeps the size.

    Returns
    -------
    (list of str, dict)
        The files written, and the sidecar's content.
    """
    fmt = heightmap_format(path)
    check_finite("heights", heights)
    source = heights.shape[0]
    if size is not None and size != source:
        heights = resample(heights.astype(np.float32), int(size))
    data, mapping = heightmap_file(heights, fmt)
    info = sidecar(heights, fmt, extent=extent, seed=seed, source_size=source, mapping=mapping)
    text = sidecar_json(info)  # before the heightmap: a value JSON cannot hold writes nothing
    write_file_atomically(path, data)
    side = sidecar_path(path)
    try:
        write_file_atomically(side, text)
    except BaseException:
        os.remove(path)  # never leave half of an export behind
        raise
    return [path, side], info


def export_splat_file(
    path: str,
    heights: np.ndarray,
    slope: np.ndarray,
    size: int | None = None,
    coast_distance: np.ndarray | None = None,
    beach_width: float | None = None,
    rock_cover: np.ndarray | None = None,
    snow_cover: np.ndarray | None = None,
) -> np.ndarray:
    """Write the RGBA splat map (sand, grass, rock, snow) of a heightmap as a PNG.

    ``coast_distance`` and ``beach_width`` (optional) limit sand to the beach, as the
    terrain material does (see :func:`~.splat.splat_weights`); ``rock_cover`` and
    ``snow_cover`` (optional) are the land cover's bare-rock and snow shares the material
    reads.

    Returns
    -------
    numpy.ndarray
        The weights written, ``(n, n, 4)`` float32, rows as in ``heights``.
    """
    from .splat import splat_weights

    if not path.lower().endswith(".png"):
        raise ValueError(f"{path!r}: the splat map is written as PNG, use a .png path")
    check_finite("heights", heights)
    check_finite("slopes", slope)
    weights = splat_weights(
        heights,
        slope,
        coast_distance=coast_distance,
        beach_width=beach_width,
        rock_cover=rock_cover,
        snow_cover=snow_cover,
    )
    if size is not None and size != heights.shape[0]:
        weights = resample(weights, int(size))
    write_file_atomically(path, splat_png(weights))
    return weights
