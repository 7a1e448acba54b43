"""Rivers and lakes: which cells carry water, at what height, and how far the banks are wet.

Pure numpy, linear in the cells. The terrain's ``flow`` map (log10 of the drainage area in
m², :class:`~.terrain.TerrainMaps`) decides where the rivers are: a cell whose drainage
area is at least ``catchment`` of the island's land area is on a river. Only channels that
reach the sea (or a lake that does) are kept, so every river visibly runs to the coast.

- **Width** grows with the square root of the drainage area (the hydraulic-geometry rule
  of real rivers, width ∝ discharge^0.5): ``width`` metres at the threshold, at most
  ``max_width``.
- **Water surface**: ``depth`` metres above the channel's ground, falling to the sea level
  at the mouth; the vertices around a channel take the lowest level of the channel within
  their reach, or their own ground where that is lower, so the surface meets the banks
  where the ground rises above it and never floods a bank.
- **Lakes** are the depressions of the final heights that a priority fill would flood
  (the spill level of each basin), kept when they are at least ``lake_min_area`` square
  metres and ``lake_min_depth`` deep: a flat surface at the spill level. The fill runs on
  a grid of at most :data:`LAKE_GRID` cells a side (a fixed cost: lakes are large
  features), made with the minimum of each block, so a coarse pass is never higher than a
  real one and a lake never spills over its real rim.
- **Banks**: wetness 1 under the water falling to 0 at ``banks`` metres from it, for the
  terrain material (darker, glossier ground) and the scatter.

``scene/rivers.py`` turns :class:`RiverMaps` into a water mesh.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .params import param, validate_fields
from .raster import dilate, labels, shift
from .terrain.flow import outlets

__all__ = [
    "LAKE_GRID",
    "RiverParams",
    "RiverMaps",
    "river_maps",
    "fill_levels",
]

LAKE_GRID = 128
"""Largest side of the grid the lakes' spill levels are found on."""

_NEIGHBOURS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


@dataclasses.dataclass(frozen=True)
class RiverParams:
    """Rivers and lakes: how many, how wide, how deep, how far the banks are wet."""

    enabled: bool = param(
        True, "Rivers", "Water in the channels that drain to the sea", cli="rivers"
    )
    catchment: float = param(
        0.02,
        "Catchment",
        "Share of the island's land a channel must drain to carry a river (lower: more rivers)",
        minimum=0.0005,
        maximum=0.5,
        soft_max=0.1,
    )
    width: float = param(
        8.0,
        "Width",
        "Width of a river where it starts (it grows with the square root of the drained area)",
        unit="LENGTH",
        minimum=0.5,
        maximum=500.0,
    )
    max_width: float = param(
        32.0,
        "Max Width",
        "Widest a river gets near its mouth (never narrower than its Width)",
        unit="LENGTH",
        minimum=0.5,
        maximum=2000.0,
    )
    depth: float = param(
        0.6,
        "Depth",
        "Height of the river surface above the channel floor",
        unit="LENGTH",
        minimum=0.05,
        maximum=20.0,
    )
    banks: float = param(
        10.0,
        "Wet Banks",
        "Distance from the water over which the ground is wet (darker, glossier)",
        unit="LENGTH",
        minimum=0.0,
        maximum=200.0,
    )
    lakes: bool = param(True, "Lakes", "A flat lake at the spill level of every kept basin")
    lake_min_area: float = param(
        600.0,
        "Lake Min Area",
        "Smallest basin kept as a lake, square metres",
        minimum=0.0,
        maximum=1e8,
        soft_max=20000.0,
    )
    lake_min_depth: float = param(
        0.5,
        "Lake Min Depth",
        "Shallowest basin kept as a lake (its spill level over its lowest point)",
        unit="LENGTH",
        minimum=0.0,
        maximum=1000.0,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


@dataclasses.dataclass(frozen=True)
class RiverMaps:
    """Where the water is, on the terrain's ``[iy, ix]`` grid.

    Attributes
    ----------
    channel:
        bool, cells on a river's course (drainage above the threshold, reaching the sea).
    water:
        bool, vertices of the water surface (rivers with their banks' first ring, lakes
        with their shore ring).
    level:
        float32 metres, the water surface height at ``water`` vertices (NaN elsewhere).
    lake:
        bool, cells under a lake.
    lake_id:
        int32, ``0 .. lakes-1`` under a lake, -1 elsewhere.
    lake_levels:
        float32 ``(lakes,)`` spill level of each lake, metres.
    wet:
        float32 0..1, wet ground: 1 under and at the water, 0 beyond ``banks`` metres.
    """

    channel: np.ndarray
    water: np.ndarray
    level: np.ndarray
    lake: np.ndarray
    lake_id: np.ndarray
    lake_levels: np.ndarray
    wet: np.ndarray

    @property
    def lakes(self) -> int:
        """How many lakes."""
        return int(self.lake_levels.size)


def fill_levels(heights: np.ndarray, outlet: np.ndarray, max_rounds: int | None = None):
    """Spill levels: the lowest surface ≥ ``heights`` that drains to an ``outlet`` cell.

    Planchon and Darboux's fill (2001) vectorised: start at +inf except on the outlets, and
    lower every cell to the highest of its own height and its lowest neighbour's level until
    nothing changes. A depression ends at the level of its lowest pass (flat), everything
    else at its own height. Meant for the small grid of :data:`LAKE_GRID` cells.

    Parameters
    ----------
    heights:
        float ``(ny, nx)``.
    outlet:
        bool, cells where water leaves (the sea, the map border).
    max_rounds:
        Stop after this many rounds (default: the cell count, enough for any grid).

    Returns
    -------
    numpy.ndarray
        float64 levels, ``>= heights``.
    """
    h = heights.astype(np.float64)
    level = np.where(outlet, h, np.inf)
    rounds = h.size if max_rounds is None else int(max_rounds)
    for _ in range(rounds):
        low = level.copy()
        for dy, dx in _NEIGHBOURS:
            np.minimum(low, shift(level, dy, dx, np.inf), out=low)
        new = np.maximum(h, low)
        new[outlet] = h[outlet]
        if np.array_equal(new, level):
            break
        level = new
    return level


def _block_min(a: np.ndarray, block: int) -> np.ndarray:
    ny, nx = a.shape
    py, px = -ny % block, -nx % block
    padded = np.pad(a, ((0, py), (0, px)), mode="edge")
    return padded.reshape(padded.shape[0] // block, block, padded.shape[1] // block, block).min(
        axis=(1, 3)
    )


def _lakes(heights: np.ndarray, cell: float, p: RiverParams):
    """Lake id per cell (-1 none) and the spill level of each lake."""
    n = max(heights.shape)
    block = max(1, math.ceil(n / LAKE_GRID))
    coarse = _block_min(heights, block)
    outlet = outlets(coarse <= 0.0)
    level = fill_levels(coarse, outlet)
    pool = (level - coarse > 1e-4) & ~outlet
    ids = labels(pool)
    count = int(ids.max()) + 1
    empty = np.full(heights.shape, -1, np.int32), np.zeros(0, np.float32)
    if count == 0:
        return empty
    # One level per basin: the fill makes it flat, up to float rounding.
    flat = ids >= 0
    spill = np.full(count, -np.inf)
    np.maximum.at(spill, ids[flat], level[flat])
    # Basins far too small even counted in whole blocks never make a lake: drop them
    # before the full grid is touched (most islands have none left).
    blocks = np.bincount(ids[flat], minlength=count)
    big = blocks * (block * cell) ** 2 >= p.lake_min_area / 4
    ids = np.where(flat & big[np.maximum(ids, 0)], ids, -1)
    if not big.any():
        return empty
    # Back on the full grid, within the kept basins' bounding box: a cell is under the
    # lake of its block (or of a neighbouring block: a lake's edge runs through blocks)
    # when it lies below that lake's level.
    rows = np.flatnonzero((ids >= 0).any(axis=1))
    cols = np.flatnonzero((ids >= 0).any(axis=0))
    y0, y1 = max(rows[0] - 1, 0), min(rows[-1] + 2, ids.shape[0])
    x0, x1 = max(cols[0] - 1, 0), min(cols[-1] + 2, ids.shape[1])
    sub = heights[y0 * block : y1 * block, x0 * block : x1 * block]
    up = np.repeat(np.repeat(ids[y0:y1, x0:x1], block, 0), block, 1)[
        : sub.shape[0], : sub.shape[1]
    ]
    near = up.copy()
    for dy, dx in _NEIGHBOURS:
        other = shift(up, dy * block, dx * block, -1)
        np.maximum(near, np.where(near < 0, other, -1), out=near)
    cand = near >= 0
    lake_level = np.where(cand, spill[np.maximum(near, 0)], -np.inf)
    under = cand & (sub < lake_level) & (sub > 0.0)
    lake = np.where(under, near, -1)
    cells = np.bincount(lake[under], minlength=count)
    deepest = np.zeros(count)
    np.maximum.at(deepest, lake[under], (lake_level - sub)[under])
    keep = (cells * cell * cell >= max(p.lake_min_area, cell * cell)) & (
        deepest >= p.lake_min_depth
    )
    remap = np.full(count, -1, np.int32)
    remap[keep] = np.arange(int(keep.sum()), dtype=np.int32)
    out = np.full(heights.shape, -1, np.int32)
    out[y0 * block : y1 * block, x0 * block : x1 * block] = np.where(
        under, remap[np.maximum(lake, 0)], -1
    )
    return out, spill[keep].astype(np.float32)


def _touching(mask: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Cells of ``mask`` with a ``target`` cell among their 8 neighbours (sparse: O(mask))."""
    ny, nx = mask.shape
    iy, ix = np.nonzero(mask)
    hit = np.zeros(iy.size, bool)
    for dy, dx in _NEIGHBOURS:
        jy = np.clip(iy + dy, 0, ny - 1)
        jx = np.clip(ix + dx, 0, nx - 1)
        hit |= target[jy, jx]
    out = np.zeros(mask.shape, bool)
    out[iy[hit], ix[hit]] = True
    return out


def _river_levels(
    h: np.ndarray,
    flow: np.ndarray,
    channel: np.ndarray,
    threshold: float,
    cell_size: float,
    p: RiverParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Water level (inf where dry) and the cells a river covers.

    Each channel cell floods the square of its reach (half its width, at least a cell); a
    cell beside it takes the lowest level of the channel cells reaching it, or its own
    ground where that is lower, so the water floods no bank. Sparse: the cost is the
    squares' cells, never the whole map's.
    """
    ny, nx = h.shape
    cy, cx = np.nonzero(channel)
    hc = h[cy, cx].astype(np.float64)
    # Water stands ``depth`` over the channel floor, easing to the sea level at the mouth.
    own = hc + p.depth * np.clip(hc / p.depth, 0.0, 1.0)
    area = 10.0 ** flow[cy, cx].astype(np.float64)
    width = np.minimum(p.width * np.sqrt(area / threshold), max(p.max_width, p.width))
    reach = np.floor(np.maximum(width / (2 * cell_size), 1.0)).astype(np.int64)
    flat = np.full(ny * nx, np.inf)
    for r in np.unique(reach):
        sel = reach == r
        oy, ox = np.mgrid[-r : r + 1, -r : r + 1]
        yy = cy[sel, None] + oy.reshape(1, -1)
        xx = cx[sel, None] + ox.reshape(1, -1)
        ok = (yy >= 0) & (yy < ny) & (xx >= 0) & (xx < nx)
        values = np.broadcast_to(own[sel, None], yy.shape)
        np.minimum.at(flat, (yy * nx + xx)[ok], values[ok])
    level = flat.reshape(ny, nx)
    covered = level < np.inf
    level = np.minimum(level, h)
    level[cy, cx] = own  # a channel keeps its own level
    return level.astype(np.float32), covered


def river_maps(
    heights: np.ndarray, flow: np.ndarray | None, cell_size: float, p: RiverParams
) -> RiverMaps:
    """Rivers, lakes and wet banks of a terrain.

    Parameters
    ----------
    heights:
        float ``(n, n)`` metres, sea at ``<= 0``.
    flow:
        float ``(n, n)`` log10 of the drainage area in m² (None: no rivers, only lakes).
    cell_size:
        Metres between neighbouring cells.
    p:
        River settings (``enabled`` False gives empty maps).

    Returns
    -------
    RiverMaps
    """
    h = np.asarray(heights, dtype=np.float32)
    shape = h.shape
    none = np.zeros(shape, bool)
    lake_id = np.full(shape, -1, np.int32)
    lake_levels = np.zeros(0, np.float32)
    if not p.enabled:
        return RiverMaps(
            none, none.copy(), np.full(shape, np.nan, np.float32), none.copy(), lake_id,
            lake_levels, np.zeros(shape, np.float32),
        )  # fmt: skip
    land = h > 0.0
    sea = ~land
    if p.lakes:
        lake_id, lake_levels = _lakes(h, cell_size, p)
    lake = lake_id >= 0

    channel = none.copy()
    river = none.copy()
    level = np.full(shape, np.inf, np.float32)
    if flow is not None and land.any():
        flow = np.asarray(flow, dtype=np.float32)
        threshold = max(p.catchment * land.sum() * cell_size**2, 4 * cell_size**2)
        channel = land & ~lake & (flow >= np.float32(math.log10(threshold)))
        # Keep the channels that reach the sea or a lake (which reaches the sea itself).
        # The terrain's drainage is its own, full-resolution D8 routing (max-pooled where
        # the map is coarser than the carving), so every course is 8-connected down to
        # its mouth: no gaps to bridge or close, and a closing would only fill the corners
        # of bends and confluences and widen the rivers there.
        ids = labels(channel)
        if ids.max() >= 0:
            kept = np.zeros(int(ids.max()) + 1, bool)
            kept[ids[_touching(ids >= 0, sea | lake)]] = True
            channel &= kept[np.maximum(ids, 0)] & (ids >= 0)
        level, covered = _river_levels(h, flow, channel, threshold, cell_size, p)
        # On the sea the river meets it at the sea level (and ends there).
        river = covered & ~lake & ~(sea & ~dilate(channel, 1))
        level[river & sea] = 0.0

    water = river.copy()
    out_level = np.full(shape, np.nan, np.float32)
    out_level[river] = level[river]
    if lake_levels.size:
        lake_ring = dilate(lake, 1) & ~lake
        ring_id = np.full(shape, -1, np.int32)
        for dy, dx in _NEIGHBOURS:
            ring_id = np.maximum(ring_id, np.where(lake_ring, shift(lake_id, dy, dx, -1), -1))
        lake_cover = lake | (ring_id >= 0)
        cover_id = np.where(lake, lake_id, ring_id)
        water |= lake_cover
        out_level[lake_cover] = lake_levels[cover_id[lake_cover]]

    wet = water.astype(np.float32)
    if p.banks > 0.0 and water.any():
        # Falling linearly over ``banks`` metres: ring by ring (one cheap step each) up to
        # 12 rings, beyond in 8 rings of equal width (each a running-sum dilation, O(n) at
        # any width), all within the water's bounding box.
        cells = p.banks / cell_size
        rings = int(math.ceil(cells))
        by_step = rings <= 12
        rings = rings if by_step else 8
        near = water.copy()
        for k in range(1, rings + 1):
            radius = k if by_step else int(math.ceil(k * cells / rings))
            grown = dilate(near, 1) if by_step else dilate(water, radius)
            wet[grown & ~near] = max(0.0, 1.0 - radius / cells)
            near = grown
    return RiverMaps(channel, water, out_level, lake, lake_id, lake_levels, wet)
