"""Erosion on the relief grid: stream-power incision, sediment deposition, talus relaxation.

Hydraulic erosion is the stream-power law ``dh/dt = -K (rain·A)^m S`` solved implicitly
along a D8 flow tree (Braun & Willett 2013), so a step is stable whatever its size. The
flow tree is routed over the depression-filled surface, so every land cell drains to the
sea and valleys form a connected network. Sediment eroded upstream travels down the tree
and is laid down where a stream's carrying capacity (discharge × slope) drops: at the
foot of slopes (fans) and on valley floors. Thermal erosion moves material off faces
steeper than the talus angle.

Everything is vectorised: the flow tree's cells are sorted by their distance to the
outlet (list ranking by pointer jumping), and each sweep runs level by level over
contiguous slices, so the Python loop has one turn per *level* (the longest flow path in
cells), never one per cell. The erosion runs on fixed grids (``RELIEF_SIZE`` and half of
it), so the same seed carves the same valleys at every map size.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .grid import NEIGHBOURS
from .params import TerrainParams

__all__ = [
    "ErosionResult",
    "FlowTree",
    "erode",
    "fill_depressions",
    "flow_accumulation",
    "flow_tree",
    "thermal_erosion",
]

_DIST = np.array([math.hypot(dy, dx) for dy, dx in NEIGHBOURS], dtype=np.float32)
_M = 0.5  # drainage-area exponent of the stream-power law (m/n = 0.5, the usual value)
_K = 0.03  # incision per step of a stream draining one cell, at strength 1
_COLLAPSE_MARGIN = 5.0  # degrees above the talus angle where faces collapse
_CAPACITY = 0.25  # carrying capacity per unit discharge (cells) and drop (m)


def _box(mask: np.ndarray, pad: int) -> tuple[slice, slice] | None:
    """The bounding box of ``mask`` grown by ``pad`` cells (clipped), or None if empty."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    ny, nx = mask.shape
    return (
        slice(max(0, rows[0] - pad), min(ny, rows[-1] + pad + 1)),
        slice(max(0, cols[0] - pad), min(nx, cols[-1] + pad + 1)),
    )


def fill_depressions(
    h: np.ndarray, outlet: np.ndarray, eps: float = 1e-3, max_passes: int | None = None
) -> np.ndarray:
    """The lowest surface >= ``h`` that drains every cell to an ``outlet`` cell.

    Planchon & Darboux (2001), vectorised: start from +inf off the outlets and lower every
    cell to ``max(h, min over neighbours of (their level + eps × distance))`` until
    nothing changes. Each pass is a handful of whole-array operations; the number of
    passes is about the longest path from an outlet in cells.

    Parameters
    ----------
    h:
        Float heights ``(ny, nx)``.
    outlet:
        Bool, where water leaves the map (the sea, the border).
    eps:
        Drop per cell of distance forced across filled areas, so they still drain.
    max_passes:
        Safety bound on the passes (default ``4 * (ny + nx)``).

    Returns
    -------
    numpy.ndarray
        Filled heights (float32); equal to ``h`` wherever ``h`` already drains.
    """
    h = h.astype(np.float32, copy=False)
    box = _box(~outlet, 1)
    if box is None:
        return h.copy()
    if box != (slice(0, h.shape[0]), slice(0, h.shape[1])):
        # Everything outside the box is an outlet: fill only the box (an island is a
        # small part of its map), keeping the outlets round it as its rim.
        out = h.copy()
        out[box] = fill_depressions(h[box], outlet[box], eps, max_passes)
        return out
    ny, nx = h.shape
    w = np.where(outlet, h, np.float32(np.inf)).astype(np.float32)
    wp = np.full((ny + 2, nx + 2), np.inf, dtype=np.float32)
    cand = np.empty_like(w)
    tmp = np.empty_like(w)
    steps = [(dy, dx, np.float32(eps * d)) for (dy, dx), d in zip(NEIGHBOURS, _DIST, strict=True)]
    for _ in range(max_passes or 4 * (ny + nx)):
        wp[1:-1, 1:-1] = w
        cand.fill(np.inf)
        for dy, dx, e in steps:
            np.add(wp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx], e, out=tmp)
            np.minimum(cand, tmp, out=cand)
        np.minimum(cand, w, out=cand)
        np.maximum(cand, h, out=cand)
        cand[outlet] = h[outlet]
        if np.array_equal(cand, w):
            break
        w, cand = cand, w
    return w


@dataclasses.dataclass(frozen=True)
class FlowTree:
    """A D8 flow tree with its cells sorted by distance (in steps) to their outlet.

    Arrays are flat over the grid. ``order[bounds[k]:bounds[k + 1]]`` are the cells ``k``
    steps from their outlet; ``recpos`` is each sorted cell's receiver as a position in
    ``order`` (a cell's receiver is always one level closer to the outlet).
    """

    receiver: np.ndarray
    distance: np.ndarray
    """Cells from each cell to its receiver (1 or √2; 1 for outlets)."""
    order: np.ndarray
    recpos: np.ndarray
    bounds: np.ndarray


def flow_tree(surface: np.ndarray, outlet: np.ndarray) -> FlowTree:
    """Steepest-descent (D8) receivers of ``surface`` and their level ordering.

    Parameters
    ----------
    surface:
        Float heights, normally depression-filled so every cell has a lower neighbour.
    outlet:
        Bool cells that are their own receiver (the sea, the border).

    Returns
    -------
    FlowTree
        The tree; cells without a lower neighbour are outlets too.
    """
    ny, nx = surface.shape
    nn = ny * nx
    sp = np.pad(surface.astype(np.float32, copy=False), 1, constant_values=np.inf)
    best = np.zeros((ny, nx), dtype=np.float32)
    which = np.full((ny, nx), -1, dtype=np.int64)
    for k, (dy, dx) in enumerate(NEIGHBOURS):
        drop = (surface - sp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]) / _DIST[k]
        better = drop > best
        best = np.where(better, drop, best)
        which[better] = k
    which[outlet] = -1
    idx = np.arange(nn, dtype=np.int64)
    offs = np.array([dy * nx + dx for dy, dx in NEIGHBOURS], dtype=np.int64)
    flat = which.ravel()
    has = flat >= 0
    rec = idx.copy()
    rec[has] += offs[flat[has]]
    dist = np.ones(nn, dtype=np.float32)
    dist[has] = _DIST[flat[has]]
    # List ranking by pointer jumping: depth = steps to the outlet, in log2(N) passes.
    depth = has.astype(np.int32)
    ptr = rec.copy()
    while True:
        nxt = ptr[ptr]
        if np.array_equal(nxt, ptr):
            break
        depth += depth[ptr]
        ptr = nxt
    order = np.argsort(depth, kind="stable")
    bounds = np.zeros(int(depth.max()) + 2, dtype=np.int64)
    np.cumsum(np.bincount(depth), out=bounds[1:])
    inv = np.empty(nn, dtype=np.int64)
    inv[order] = idx
    recpos = inv[rec[order]]
    return FlowTree(receiver=rec, distance=dist, order=order, recpos=recpos, bounds=bounds)


def flow_accumulation(tree: FlowTree, weight: np.ndarray) -> np.ndarray:
    """Sum of ``weight`` over every cell upstream of each cell (itself included).

    With ``weight`` = cell area this is the drainage area. One sweep from the farthest
    level to the outlets, one vectorised scatter-add per level.
    """
    acc = weight.ravel()[tree.order].astype(np.float64)
    b, rp = tree.bounds, tree.recpos
    for k in range(len(b) - 2, 0, -1):
        s, e = b[k], b[k + 1]
        np.add.at(acc, rp[s:e], acc[s:e])
    out = np.empty_like(acc)
    out[tree.order] = acc
    return out.reshape(weight.shape).astype(np.float32)


def _neighbour_min(h: np.ndarray) -> np.ndarray:
    ny, nx = h.shape
    hp = np.pad(h, 1, constant_values=np.inf)
    m = np.full(h.shape, np.inf, dtype=np.float32)
    for dy, dx in NEIGHBOURS:
        np.minimum(m, hp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx], out=m)
    return m


def thermal_erosion(
    h: np.ndarray, mask: np.ndarray, cell: float, talus_deg: float, iterations: int
) -> np.ndarray:
    """Relax slopes steeper than the talus angle.

    Two parts. First ``iterations`` passes of talus creep: towards every lower
    8-neighbour, a cell sheds half its height in excess of the talus slope (split eight
    ways), keeping the volume. Creep only moves the ends of a long steep face, so then
    the faces that are still too steep collapse: a cell is lowered to at most the talus
    slope above its lowest neighbour, repeated until no face exceeds it (the debris is
    carried off, as rockfall into the streams would).

    Parameters
    ----------
    h:
        Heights in metres.
    mask:
        Bool cells that may erode (land).
    cell:
        Metres between neighbouring cells.
    talus_deg:
        Steepest stable slope in degrees.
    iterations:
        Creep passes (0: collapse only).

    Returns
    -------
    numpy.ndarray
        The relaxed heights (float32).
    """
    h = h.astype(np.float32, copy=True)
    box = _box(mask, 2)
    if box is None:
        return h
    if box != (slice(0, h.shape[0]), slice(0, h.shape[1])):
        # Only mask cells give material away, and it lands at most one cell off them.
        h[box] = thermal_erosion(h[box], mask[box], cell, talus_deg, iterations)
        return h
    ny, nx = h.shape
    tan_t = math.tan(math.radians(talus_deg))
    limits = [np.float32(tan_t * cell * d) for d in _DIST]
    gain = np.zeros((ny + 2, nx + 2), dtype=np.float32)
    for _ in range(iterations):
        hp = np.pad(h, 1, mode="edge")
        gain.fill(0.0)
        loss = np.zeros_like(h)
        for k, (dy, dx) in enumerate(NEIGHBOURS):
            nb = hp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]
            move = h - nb
            move -= limits[k]
            np.maximum(move, 0.0, out=move)
            move *= np.float32(0.5 / 8.0)
            move[~mask] = 0.0
            loss += move
            gain[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx] += move
        h -= loss
        h += gain[1:-1, 1:-1]
    # Collapse: h <= min over neighbours of (their height + rise), to a fixed point. The
    # rise is a few degrees above the talus angle: creep shapes the faces (rounded), the
    # collapse only trims what creep leaves too steep (its planes would read as facets).
    tan_c = math.tan(math.radians(min(talus_deg + _COLLAPSE_MARGIN, 89.0)))
    limits = [np.float32(tan_c * cell * d) for d in _DIST]
    hp = np.full((ny + 2, nx + 2), np.inf, dtype=np.float32)
    cap = np.empty_like(h)
    tmp = np.empty_like(h)
    for _ in range(ny + nx):
        hp[1:-1, 1:-1] = h
        cap.fill(np.inf)
        for k, (dy, dx) in enumerate(NEIGHBOURS):
            np.add(hp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx], limits[k], out=tmp)
            np.minimum(cap, tmp, out=cap)
        over = mask & (h > cap)
        if not over.any():
            break
        h[over] = cap[over]
    return h


@dataclasses.dataclass(frozen=True)
class ErosionResult:
    """Eroded heights and the maps the look uses (all on the erosion grid)."""

    heights: np.ndarray
    area: np.ndarray
    """Drainage area in cells (rain-weighted), from the final surface."""
    sediment: np.ndarray
    """Metres laid down by streams."""


def _stream_power_step(
    h: np.ndarray, tree: FlowTree, area: np.ndarray, strength: np.ndarray
) -> np.ndarray:
    """One implicit stream-power step ``h_i' = (h_i + F h_r') / (1 + F)`` up the tree."""
    f = np.float32(_K) * strength.ravel()[tree.order] * area.ravel()[tree.order] ** np.float32(_M)
    f /= tree.distance[tree.order]
    g = (1.0 / (1.0 + f)).astype(np.float32)
    fg = (f * g).astype(np.float32)
    hs = h.ravel()[tree.order].astype(np.float32)
    b, rp = tree.bounds, tree.recpos
    for k in range(1, len(b) - 1):
        s, e = b[k], b[k + 1]
        seg = hs[s:e]
        tmp = hs[rp[s:e]]
        tmp *= fg[s:e]
        seg *= g[s:e]
        seg += tmp
    out = np.empty_like(hs)
    out[tree.order] = hs
    return out.reshape(h.shape)


def _deposit(
    h: np.ndarray, eroded: np.ndarray, tree: FlowTree, area: np.ndarray, share: float
) -> tuple[np.ndarray, np.ndarray]:
    """Route eroded material down the tree, laying down what exceeds the capacity."""
    order, b, rp = tree.order, tree.bounds, tree.recpos
    hs = h.ravel()[order].astype(np.float32)
    load = eroded.ravel()[order].astype(np.float32)
    a = area.ravel()[order]
    dist = tree.distance[order]
    laid = np.zeros_like(hs)
    for k in range(len(b) - 2, 0, -1):
        s, e = b[k], b[k + 1]
        r = rp[s:e]
        drop = hs[s:e] - hs[r]
        cap = np.float32(_CAPACITY) * a[s:e] * np.maximum(drop, 0.0) / dist[s:e]
        dep = np.float32(share) * np.maximum(load[s:e] - cap, 0.0)
        # Never build a cell above its receiver's level plus half the drop: fans, not walls.
        np.minimum(dep, np.maximum(0.5 * drop, 0.0), out=dep)
        hs[s:e] += dep
        laid[s:e] += dep
        np.add.at(load, r, load[s:e] - dep)
    out_h = np.empty_like(hs)
    out_h[order] = hs
    out_l = np.empty_like(laid)
    out_l[order] = laid
    return out_h.reshape(h.shape), out_l.reshape(h.shape)


def erode(
    h: np.ndarray,
    land: np.ndarray,
    p: TerrainParams,
    rain: np.ndarray,
    cell: float,
    iterations: int,
    route_final: bool = True,
    erodibility: np.ndarray | None = None,
) -> ErosionResult:
    """Hydraulic then thermal erosion of a relief grid.

    Parameters
    ----------
    h:
        Heights in metres (the sea is ``h <= 0`` or ``~land``).
    land:
        Bool land cells (only these erode; the sea and the border are outlets).
    p:
        Parameters (``erosion_strength``, ``deposition``, ``talus_angle``,
        ``thermal_iterations``).
    rain:
        Float32 rain per cell (a seeded field around ``p.rainfall``).
    cell:
        Metres between neighbouring cells.
    iterations:
        Hydraulic steps on this grid.
    route_final:
        Route the flow once more over the final surface for ``area`` (else ``area`` is
        that of the last routing).
    erodibility:
        Optional 0..1 factor on the incision per cell (0 keeps a beach as waves made it).

    Returns
    -------
    ErosionResult
        Eroded heights, drainage area (cells, rain-weighted) and sediment (m).
    """
    sea = h.astype(np.float32, copy=True)
    # The sea is the base level: streams cut down to the waterline, never below it.
    h = np.where(land, sea, np.float32(0.0)).astype(np.float32)
    outlet = ~land
    outlet[0, :] = outlet[-1, :] = True
    outlet[:, 0] = outlet[:, -1] = True
    sediment = np.zeros_like(h)
    strength = np.full(h.shape, np.float32(p.erosion_strength), dtype=np.float32)
    if erodibility is not None:
        strength *= erodibility.astype(np.float32)
    # The drop forced across filled hollows, relative to the heights so that a map scaled
    # in extent and height routes its water the same way.
    eps = 1e-6 * max(float(np.abs(h).max()), 1e-3)
    area = rain
    refill = max(1, iterations // 2)
    tree = None
    for it in range(iterations):
        if tree is None or it % refill == 0:
            # Routing over the filled surface: every cell drains to the sea.
            tree = flow_tree(fill_depressions(h, outlet, eps), outlet)
            area = flow_accumulation(tree, rain)
        before = h
        h = _stream_power_step(h, tree, area, strength)
        if p.deposition > 0.0:
            eroded = np.maximum(before - h, 0.0)
            h, laid = _deposit(h, eroded, tree, area, p.deposition)
            sediment += laid
    if p.thermal_iterations:
        h = thermal_erosion(h, land, cell, p.talus_angle, p.thermal_iterations)
    if route_final:
        tree = flow_tree(fill_depressions(h, outlet, eps), outlet)
        area = flow_accumulation(tree, rain)
    h = np.where(land, h, sea).astype(np.float32)
    return ErosionResult(heights=h, area=area, sediment=sediment)
