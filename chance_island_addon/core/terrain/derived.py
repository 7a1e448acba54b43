"""Step 6: the maps derived from the heights (slope, coast distance, coastline dimension)."""

from __future__ import annotations

import math

import numpy as np

from .grid import NEIGHBOURS as _NEIGHBOURS

__all__ = ["coast_box_dimension", "coast_distance", "slope"]


def coast_distance(land: np.ndarray, cell_size: float = 1.0) -> np.ndarray:
    """Approximate signed distance to the coast with a two-pass 3x3 chamfer transform.

    The coastline runs between land and water cells, so a cell next to the other kind
    is half a cell from it. Each raster pass handles a whole row at once: the
    previous-row terms are slices and the within-row chain ``d[x] = min(d[x],
    d[x-1] + 1)`` is ``x + minimum.accumulate(d - x)``. Error against the Euclidean
    distance is below 8 %.

    Parameters
    ----------
    land:
        Bool ``(ny, nx)``, True on land.
    cell_size:
        Metres between neighbouring cells.

    Returns
    -------
    numpy.ndarray
        Float32 metres, positive on land, negative at sea. A map with no coast gets
        ``+inf`` (all land) or ``-inf`` (all water).
    """
    ny, nx = land.shape
    lp = np.pad(land, 1, mode="edge")
    edge = np.zeros(land.shape, dtype=bool)
    for dy, dx in _NEIGHBOURS[:4]:
        edge |= lp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx] != land
    del lp
    # One column of +inf either side: the diagonal terms of a row are then one minimum of
    # two slices of the row before (min(a + r, b + r) = min(a, b) + r exactly).
    dp = np.full((ny, nx + 2), np.inf, dtype=np.float32)
    np.copyto(dp[:, 1:-1], np.float32(0.5), where=edge)
    del edge
    diag = np.float32(math.sqrt(2.0))
    ramp = np.arange(nx, dtype=np.float32)
    row = np.empty(nx, dtype=np.float32)
    tmp = np.empty(nx, dtype=np.float32)

    def from_row(cur: np.ndarray, prev: np.ndarray) -> None:
        np.minimum(prev[:-2], prev[2:], out=tmp)
        np.add(tmp, diag, out=tmp)
        np.minimum(cur, tmp, out=cur)
        np.add(prev[1:-1], 1.0, out=tmp)
        np.minimum(cur, tmp, out=cur)

    # Forward pass: top-left to bottom-right.
    for y in range(ny):
        cur = dp[y, 1:-1]
        if y > 0:
            from_row(cur, dp[y - 1])
        np.subtract(cur, ramp, out=row)
        np.minimum.accumulate(row, out=row)
        row += ramp
        np.minimum(cur, row, out=cur)
    # Backward pass: bottom-right to top-left (the right-to-left chain on reversed views).
    for y in range(ny - 1, -1, -1):
        cur = dp[y, 1:-1]
        if y < ny - 1:
            from_row(cur, dp[y + 1])
        rev = cur[::-1]
        np.subtract(rev, ramp, out=row)
        np.minimum.accumulate(row, out=row)
        row += ramp
        np.minimum(rev, row, out=rev)
    d = np.multiply(dp[:, 1:-1], np.float32(cell_size))
    del dp
    np.negative(d, out=d, where=~land)
    return d


def slope(h: np.ndarray, cell_size: float) -> np.ndarray:
    """Gradient magnitude (rise over run) by central differences, one-sided at edges."""
    gy = np.empty_like(h)
    gx = np.empty_like(h)
    np.subtract(h[2:], h[:-2], out=gy[1:-1])
    gy[1:-1] *= np.float32(0.5)
    gy[0] = h[1] - h[0]
    gy[-1] = h[-1] - h[-2]
    np.subtract(h[:, 2:], h[:, :-2], out=gx[:, 1:-1])
    gx[:, 1:-1] *= np.float32(0.5)
    gx[:, 0] = h[:, 1] - h[:, 0]
    gx[:, -1] = h[:, -1] - h[:, -2]
    gy *= gy
    gx *= gx
    gx += gy
    del gy
    np.sqrt(gx, out=gx)
    gx /= np.float32(cell_size)
    return gx


def coast_box_dimension(land: np.ndarray) -> float:
    """Box-counting dimension of the coastline of a land mask.

    Coast cells are land cells with a water 4-neighbour. Boxes of 2, 4, 8 ... cells
    (up to an eighth of the map) are laid over the grid; the dimension is the slope of
    ``log(boxes touching the coast)`` over ``log(1 / box size)``.

    Parameters
    ----------
    land:
        Bool or 0/1 array ``(n, n)``.

    Returns
    -------
    float
        About 1.0 for a smooth outline, up to 2.0 for a space-filling one; ``nan``
        when there is no coast or the map is too small (under 32 cells).
    """
    land = np.asarray(land) > 0
    n = min(land.shape)
    lp = np.pad(land, 1, mode="edge")
    ny, nx = land.shape
    water_nb = np.zeros(land.shape, dtype=bool)
    for dy, dx in _NEIGHBOURS[:4]:
        water_nb |= ~lp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]
    coast = land & water_nb
    sizes, counts = [], []
    s = 2
    while s <= n // 8:
        cy, cx = (ny // s) * s, (nx // s) * s
        boxes = coast[:cy, :cx].reshape(cy // s, s, cx // s, s).any(axis=(1, 3))
        c = int(boxes.sum())
        if c > 0:
            sizes.append(s)
            counts.append(c)
        s *= 2
    if len(sizes) < 2:
        return float("nan")
    slope = np.polyfit(np.log(1.0 / np.array(sizes)), np.log(np.array(counts)), 1)[0]
    return float(slope)
