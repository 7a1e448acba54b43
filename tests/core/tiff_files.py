"""A minimal GeoTIFF writer for the heightmap-import tests (no GDAL here)."""

from __future__ import annotations

import struct

import numpy as np


def geotiff_bytes(
    values: np.ndarray,
    pixel_scale: tuple[float, float, float],
    tiepoint: tuple[float, ...],
    nodata: float | None = None,
    geographic: bool = True,
) -> bytes:
    """A little-endian float32 GeoTIFF, one strip, with the tags a DEM places itself by.

    ModelPixelScale (33550), ModelTiepoint (33922), a GeoKeyDirectory (34735) naming the
    model type (2 geographic, 1 projected) and, when given, GDAL_NODATA (42113).
    """
    a = np.ascontiguousarray(values, dtype="<f4")
    rows, cols = a.shape
    data = a.tobytes()
    offset = 8 + len(data)
    entries: list[tuple[int, int, int, bytes]] = []
    blobs: list[bytes] = []

    def add(tag: int, kind: int, count: int, payload: bytes) -> None:
        nonlocal offset
        if len(payload) <= 4:
            entries.append((tag, kind, count, payload.ljust(4, b"\0")))
            return
        entries.append((tag, kind, count, struct.pack("<I", offset)))
        payload += b"\0" * (len(payload) & 1)  # values start on a word boundary
        blobs.append(payload)
        offset += len(payload)

    add(256, 4, 1, struct.pack("<I", cols))
    add(257, 4, 1, struct.pack("<I", rows))
    add(258, 3, 1, struct.pack("<H", 32))  # bits per sample
    add(259, 3, 1, struct.pack("<H", 1))  # no compression
    add(262, 3, 1, struct.pack("<H", 1))  # black is zero
    add(273, 4, 1, struct.pack("<I", 8))  # the strip starts after the header
    add(277, 3, 1, struct.pack("<H", 1))
    add(278, 4, 1, struct.pack("<I", rows))
    add(279, 4, 1, struct.pack("<I", len(data)))
    add(339, 3, 1, struct.pack("<H", 3))  # IEEE floats
    add(33550, 12, 3, struct.pack("<3d", *pixel_scale))
    add(33922, 12, 6, struct.pack("<6d", *tiepoint))
    add(34735, 3, 8, struct.pack("<8H", 1, 1, 0, 1, 1024, 0, 1, 2 if geographic else 1))
    if nodata is not None:
        text = f"{nodata:g}".encode() + b"\0"
        add(42113, 2, len(text), text)
    ifd = struct.pack("<H", len(entries))
    for tag, kind, count, value in entries:
        ifd += struct.pack("<HHI", tag, kind, count) + value
    ifd += struct.pack("<I", 0)
    return b"II" + struct.pack("<HI", 42, offset) + data + b"".join(blobs) + ifd
