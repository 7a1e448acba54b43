"""Square-window filters on ``[iy, ix]`` grids in O(n) whatever the window (pure numpy).

Rivers, banks, scree and crests reach a number of *metres*, so their windows grow in cells
with the map's resolution; a filter whose cost grew with the window would make a 4096² map
far dearer per cell than a 256² one. Running sums (:func:`box_mean`, :func:`dilate`) cost
a few passes per cell at any radius, over the bounding box of what they grow. Also the
smooth ramp the maps and the node trees share (:func:`smoothstep`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["shift", "bounding_box", "box_mean", "dilate", "labels", "smoothstep"]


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


def bounding_box(mask: np.ndarray, margin: int) -> tuple[slice, slice] | None:
    """Slices of the smallest box holding every True cell of ``mask``, grown by ``margin``.

    Parameters
    ----------
    mask:
        bool ``(ny, nx)``.
    margin:
        Cells to add on every side (clipped at the border).

    Returns
    -------
    (slice, slice) or None
        None when ``mask`` is all False.
    """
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
    box = bounding_box(out, r) if r > 0 else None
    if box is None:
        return out
    if r <= 2:  # a few shifted ORs (a square is separable), within the bounding box
        part = out[box]
        for _ in range(r):
            grown = part.copy()
            grown[1:] |= part[:-1]
            grown[:-1] |= part[1:]
            part = grown.copy()
            part[:, 1:] |= grown[:, :-1]
            part[:, :-1] |= grown[:, 1:]
        out[box] = part
        return out
    # Running counts over the mask's bounding box only (rivers and rock are sparse).
    part = out[box].astype(np.int32)
    count = _running_sum(_running_sum(part, r, 0, "constant"), r, 1, "constant")
    out[box] = count > 0
    return out


def labels(mask: np.ndarray) -> np.ndarray:
    """Connected components of ``mask`` (8-neighbourhood) as labels, -1 outside.

    Label propagation with pointer jumping over the mask's cells only: each round every
    edge hooks the larger root under the smaller, then every label jumps to its root, so a
    chain of any length joins in a few rounds. Labels are ``0 .. k-1`` in order of each
    component's first cell (row-major).

    Parameters
    ----------
    mask:
        bool ``(ny, nx)``.

    Returns
    -------
    numpy.ndarray
        int32 ``(ny, nx)``.
    """
    ny, nx = mask.shape
    idx = np.flatnonzero(mask)
    out = np.full(mask.size, -1, dtype=np.int32)
    if idx.size == 0:
        return out.reshape(mask.shape)
    lookup = np.full(mask.size, -1, dtype=np.int64)
    lookup[idx] = np.arange(idx.size)
    iy, ix = np.divmod(idx, nx)
    us, vs = [], []
    for dy, dx in ((0, 1), (1, -1), (1, 0), (1, 1)):  # each undirected edge once
        jy, jx = iy + dy, ix + dx
        ok = (jy < ny) & (jx >= 0) & (jx < nx)
        j = np.full(idx.size, -1, dtype=np.int64)
        j[ok] = lookup[jy[ok] * nx + jx[ok]]
        has = j >= 0
        us.append(np.flatnonzero(has))
        vs.append(j[has])
    u = np.concatenate(us)
    v = np.concatenate(vs)
    lab = np.arange(idx.size, dtype=np.int64)
    while True:
        lu, lv = lab[u], lab[v]
        differ = lu != lv
        if not differ.any():
            break
        lu, lv = lu[differ], lv[differ]
        lo, hi = np.minimum(lu, lv), np.maximum(lu, lv)
        np.minimum.at(lab, hi, lo)  # hook each root under the smaller label
        while True:
            jumped = lab[lab]
            if np.array_equal(jumped, lab):
                break
            lab = jumped
    _, dense = np.unique(lab, return_inverse=True)
    out[idx] = dense.reshape(-1).astype(np.int32)
    return out.reshape(mask.shape)


def smoothstep(edge0: float, edge1: float, x: np.ndarray) -> np.ndarray:
    """Blender's Map Range SMOOTHSTEP from ``edge0`` to ``edge1`` (either order), 0..1.

    Parameters
    ----------
    edge0, edge1:
        Where the ramp is 0 and where it is 1 (``edge1 < edge0`` falls instead); not equal.
    x:
        Values (as float64).
    """
    t = np.clip((np.asarray(x, float) - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)
