"""Grid helpers shared by the terrain stages: resampling, box sums, the seed's smoothing.

Conventions: arrays are indexed ``[iy, ix]``; square maps, cell centres at
``(i + 0.5) / n`` of the map width when resampling between zoom levels.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "BASE_SIZE",
    "MOUNTAIN_SIZE",
    "NEIGHBOURS",
    "REFERENCE_SIZE",
    "RELIEF_SIZE",
    "box_sum",
    "resample_linear",
    "resample_nearest",
    "smooth",
    "zoom_levels",
]

BASE_SIZE = 32
"""Cells per side of the coarse grid where the island's shape is grown (steps 1-2)."""
MOUNTAIN_SIZE = 128
"""Cells per side of the zoom level on which mountains walk and grow (steps 3-4)."""
REFERENCE_SIZE = 256
"""Map size in which ``smooth_range`` is measured (scaled by ``size / 256``)."""
RELIEF_SIZE = 256
"""Cells per side of the zoom level on which relief is composed and eroded."""

# Neighbour offsets (dy, dx) in the fixed order both growth versions sum in; the order
# matters for bit-identical float32 sums of the inherited direction.
NEIGHBOURS = ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1))


def zoom_levels(size: int) -> int:
    """Doublings from BASE_SIZE to the first power-of-two multiple >= size (and >= 256)."""
    levels = 0
    while BASE_SIZE << levels < max(size, RELIEF_SIZE):
        levels += 1
    return levels


def resample_nearest(a: np.ndarray, n: int) -> np.ndarray:
    """Nearest-neighbour resample of a square array to ``n`` per side (cell centres)."""
    m = a.shape[0]
    if m == n:
        return a
    idx = np.minimum(((np.arange(n) + 0.5) * (m / n)).astype(np.int64), m - 1)
    # take along the columns keeps the result C-ordered (``a[idx][:, idx]`` is a
    # Fortran-ordered array, and every operation mixing it with C-ordered maps then
    # strides through memory: 1.0 s instead of 0.34 s for the 4096² coast distance).
    return a.take(idx, axis=0).take(idx, axis=1)


def _linear_weights(m: int, n: int, part: slice) -> tuple[np.ndarray, ...]:
    idx = np.arange(n, dtype=np.float64)[part]
    pos = np.clip((idx + 0.5) * (m / n) - 0.5, 0.0, m - 1.0)
    i0 = np.minimum(pos.astype(np.int64), m - 2) if m > 1 else np.zeros(idx.size, np.int64)
    i1 = np.minimum(i0 + 1, m - 1)
    w = (pos - i0).astype(np.float32)
    return i0, i1, np.float32(1.0) - w, w


def resample_linear(
    a: np.ndarray, n: int, window: tuple[slice, slice] | None = None
) -> np.ndarray:
    """Bilinear resample of a square float array to ``n`` per side (cell centres).

    With ``window`` (rows, columns of the ``n × n`` result), only that part is made.
    """
    m = a.shape[0]
    rows, cols_part = window if window is not None else (slice(None), slice(None))
    y0, y1, yv, yw = _linear_weights(m, n, rows)
    x0, x1, xv, xw = _linear_weights(m, n, cols_part)
    a = a.astype(np.float32, copy=False)
    # Columns first, on the small array; then whole rows, which are contiguous copies
    # (gathering columns of the large result would be several times slower).
    cols = a[:, x0] * xv[None, :]
    cols += a[:, x1] * xw[None, :]
    out = np.empty((y0.size, x0.size), dtype=np.float32)
    np.take(cols, y0, axis=0, out=out)
    out *= yv[:, None]
    tmp = np.take(cols, y1, axis=0)
    tmp *= yw[:, None]
    out += tmp
    return out


def box_sum_rows(a: np.ndarray, r: int) -> np.ndarray:
    """Sum over a window of ``2r+1`` cells along each row (edge cells repeated)."""
    ny, nx = a.shape
    # float64 cumulative sums along the contiguous axis (fast, and the difference of
    # two large sums stays exact enough); a leading 0 column makes it a plain subtraction.
    c = np.empty((ny, nx + 2 * r + 1), dtype=np.float64)
    c[:, 0] = 0.0
    c[:, 1 : r + 1] = a[:, :1]
    c[:, r + 1 : r + 1 + nx] = a
    c[:, r + 1 + nx :] = a[:, -1:]
    np.cumsum(c, axis=1, out=c)
    return np.subtract(c[:, 2 * r + 1 :], c[:, :nx], dtype=np.float32)


def box_sum(a: np.ndarray, r: int) -> np.ndarray:
    """Sum over the ``(2r+1)²`` square around each cell, separably.

    Rows first (:func:`box_sum_rows`), then the columns by one cumulative sum down the
    whole array (the same running sums as along the rows of a transposed copy, without
    the two transposes).
    """
    rows = box_sum_rows(a, r)
    ny, nx = rows.shape
    c = np.empty((ny + 2 * r + 1, nx), dtype=np.float64)
    c[0] = 0.0
    c[1 : r + 1] = rows[:1]
    c[r + 1 : r + 1 + ny] = rows
    c[r + 1 + ny :] = rows[-1:]
    del rows
    np.cumsum(c, axis=0, out=c)
    return np.subtract(c[2 * r + 1 :], c[:ny], dtype=np.float32)


def smooth(h: np.ndarray, passes: int, r: int) -> np.ndarray:
    """Seed eq. 9, ``h = (h + mean of the neighbours within r cells) / 2``, ``passes`` times."""
    k = np.float32((2 * r + 1) ** 2 - 1)
    for _ in range(passes):
        if r == 1:
            # 3x3 neighbourhood: eight slices are cheaper than two cumulative sums.
            hp = np.pad(h, 1, mode="edge")
            n0, n1 = h.shape
            s = hp[0:n0, 0:n1] + hp[0:n0, 1 : n1 + 1]
            for dy, dx in ((0, 2), (1, 0), (1, 2), (2, 0), (2, 1), (2, 2)):
                s += hp[dy : dy + n0, dx : dx + n1]
            del hp
        else:
            # Separable box sum via cumulative sums: cost independent of r.
            s = box_sum(h, r)
            s -= h
        s /= k
        s += h
        s *= np.float32(0.5)
        h = s
    return h
