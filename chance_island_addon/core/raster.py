"""Square-window filters on ``[iy, ix]`` grids in O(n) whatever the window (pure numpy).

Rivers, banks, scree and crests reach a number of *metres*, so their windows grow in cells
with the map's resolution; a filter whose cost grew with the window would make a 4096² map
far dearer per cell than a 256² one. Running sums (:func:`box_mean`, :func:`dilate`) and
van Herk / Gil-Werman block extrema (:func:`square_min`) cost a few passes per cell at any
radius.
"""

from __future__ import annotations

import numpy as np

__all__ = ["shift", "box_mean", "dilate", "square_min"]


def shift(a: np.ndarray, dy: int, dx: int, fill) -> np.ndarray:
    """``out[y, x] = a[y + dy, x + dx]``, ``fill`` beyond the border.

    Parameters
    ----------
    a:
        ``(ny, nx)`` array.
    dy, dx:
        Offsets in cells.
    fill:
        Value of the cells shifted in from beyond the border.

    Returns
    -------
    numpy.ndarray
        Same shape and dtype as ``a``.
    """
    out = np.full_like(a, fill)
    ny, nx = a.shape
    ys = slice(max(dy, 0), ny + min(dy, 0))
    xs = slice(max(dx, 0), nx + min(dx, 0))
    yd = slice(max(-dy, 0), ny + min(-dy, 0))
    xd = slice(max(-dx, 0), nx + min(-dx, 0))
    out[yd, xd] = a[ys, xs]
    return out


def _running_sum(a: np.ndarray, r: int, axis: int, mode: str) -> np.ndarray:
    """Sum over ``2 r + 1`` cells along ``axis`` (``mode``: np.pad's, ``edge`` or ``constant``)."""
    pad = [(0, 0), (0, 0)]
    pad[axis] = (r + 1, r)
    p = np.pad(a, pad, mode=mode)
    n = a.shape[axis]
    if axis == 1:
        c = np.cumsum(p, axis=1)
        return c[:, 2 * r + 1 :] - c[:, :n]
    # Down the rows a cumulative sum strides through memory (several times slower than
    # along a row): slide the window one whole row at a time instead.
    out = np.empty(a.shape, dtype=p.dtype)
    acc = p[1 : 2 * r + 2].sum(axis=0)
    out[0] = acc
    for i in range(1, n):
        acc += p[i + 2 * r + 1]
        acc -= p[i]
        out[i] = acc
    return out


def box_mean(a: np.ndarray, radius: int) -> np.ndarray:
    """Mean over a square of side ``2 radius + 1`` (edges clamped), by running sums.

    Parameters
    ----------
    a:
        ``(ny, nx)`` array.
    radius:
        Half the side in cells (0 returns a float copy).

    Returns
    -------
    numpy.ndarray
        float64, same shape.
    """
    out = np.asarray(a, dtype=np.float64)
    r = int(radius)
    if r <= 0:
        return out.copy()
    out = _running_sum(_running_sum(out, r, 0, "edge"), r, 1, "edge")
    return out / float((2 * r + 1) ** 2)


def _bbox(mask: np.ndarray, margin: int) -> tuple[slice, slice] | None:
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    ny, nx = mask.shape
    return (
        slice(max(rows[0] - margin, 0), min(rows[-1] + margin + 1, ny)),
        slice(max(cols[0] - margin, 0), min(cols[-1] + margin + 1, nx)),
    )


def dilate(mask: np.ndarray, steps: int) -> np.ndarray:
    """``mask`` grown by ``steps`` cells (a square of side ``2 steps + 1``).

    Parameters
    ----------
    mask:
        bool ``(ny, nx)``.
    steps:
        Cells to grow by (0 returns a copy).

    Returns
    -------
    numpy.ndarray
        bool, same shape.
    """
    out = np.asarray(mask, bool).copy()
    r = int(steps)
    if r <= 2:  # a few shifted ORs (a square is separable)
        for _ in range(max(r, 0)):
            grown = out.copy()
            grown[1:] |= out[:-1]
            grown[:-1] |= out[1:]
            out = grown.copy()
            out[:, 1:] |= grown[:, :-1]
            out[:, :-1] |= grown[:, 1:]
        return out
    box = _bbox(out, r)
    if box is None:
        return out
    # Running counts over the mask's bounding box only (rivers and rock are sparse).
    part = out[box].astype(np.int32)
    count = _running_sum(_running_sum(part, r, 0, "constant"), r, 1, "constant")
    out[box] = count > 0
    return out


def _min_1d(a: np.ndarray, r: int, axis: int) -> np.ndarray:
    a = np.moveaxis(a, axis, -1)
    n = a.shape[-1]
    w = 2 * r + 1
    extra = -(n + 2 * r) % w
    p = np.pad(a, [(0, 0)] * (a.ndim - 1) + [(r, r + extra)], constant_values=np.inf)
    blocks = p.reshape(*p.shape[:-1], -1, w)
    ahead = np.minimum.accumulate(blocks, axis=-1).reshape(p.shape)
    behind = np.minimum.accumulate(blocks[..., ::-1], axis=-1)[..., ::-1].reshape(p.shape)
    # The window i .. i + w - 1 spans at most two blocks: the rest of the first, the start
    # of the second.
    out = np.minimum(behind[..., :n], ahead[..., w - 1 : w - 1 + n])
    return np.moveaxis(out, -1, axis)


def square_min(a: np.ndarray, radius: int) -> np.ndarray:
    """Minimum over a square of side ``2 radius + 1`` (``inf`` beyond the border).

    Parameters
    ----------
    a:
        float ``(ny, nx)``.
    radius:
        Half the side in cells.

    Returns
    -------
    numpy.ndarray
        Same shape, float.
    """
    out = np.asarray(a, dtype=np.float64)
    r = int(radius)
    if r <= 0:
        return out.copy()
    box = _bbox(np.isfinite(out) | (out < np.inf), r)
    if box is None:
        return out.copy()
    result = np.full(out.shape, np.inf)
    result[box] = _min_1d(_min_1d(out[box], r, 0), r, 1)
    return result
