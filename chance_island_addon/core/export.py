"""Heightmap export in formats other tools read (pure Python: zlib, struct, numpy)."""

from __future__ import annotations

import dataclasses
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
