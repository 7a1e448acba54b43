"""Island heightmap generation (the seed's section 4.3, made exact in DESIGN.md §3).

Pure numpy and the standard library (never bpy or mathutils). All randomness comes
from one ``numpy.random.Generator`` made from ``TerrainParams.seed`` and passed down
explicitly, so the same parameters give bit-identical arrays.

Conventions
-----------
- Arrays are indexed ``[iy, ix]``; ``iy`` grows along +Y and ``ix`` along +X.
- The map is ``extent`` metres wide, centred on the origin; cell spacing is
  ``extent / (size - 1)``.
- Heights are metres relative to sea level: water covers every cell with height <= 0.

The six steps
-------------
1. Seeder: ``land_seeds`` points near the centre, each with a direction value
   d in [0, 1) (d < 0.5 leans to width-wise growth, d >= 0.5 depth-wise).
2. Land growth: :func:`growth_pass`, ``land_passes`` synchronous passes on a coarse
   ``BASE_SIZE`` grid, then a *zoom stack*: double the resolution, jitter the coast
   and run ``zoom_growth_passes`` more passes per level until the map size is reached.
   Pass counts therefore never grow with ``size``: the island's shape is decided on
   the coarse grid and only detail is added at the finer levels (total cost O(N²)).
3. Mountain seeder: snake-like walkers on the ``MOUNTAIN_SIZE`` level of the stack.
4. Mountain growth: ``mountain_passes`` passes from a decreasing start height.
5. Smoothing: ``smooth_passes`` of ``h = (h + mean of neighbours) / 2`` (seed eq. 9)
   with a radius of ``smooth_range`` cells *of a REFERENCE_SIZE map* (scaled to N).
6. Sea level, height scale and the derived maps (slope, land, mountain, coast
   distance).

Because the coarse stages (steps 1, 3 and 4) run at fixed resolutions and draw their
random numbers first, the same seed gives the same island outline and ranges at every
``size``; larger sizes only add finer coastline detail.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable

import numpy as np

from .params import param, validate_fields

__all__ = [
    "BASE_SIZE",
    "MOUNTAIN_SIZE",
    "REFERENCE_SIZE",
    "ProgressFn",
    "TerrainMaps",
    "TerrainParams",
    "TerrainTooLargeError",
    "coast_box_dimension",
    "coast_distance",
    "estimate_memory_bytes",
    "generate_terrain",
    "growth_pass",
    "growth_pass_reference",
]

ProgressFn = Callable[[float, str], None]
"""Called as ``progress(fraction_done, stage_name)``; fraction in [0, 1]."""

BASE_SIZE = 32
"""Cells per side of the coarse grid where the island's shape is grown (steps 1-2)."""
MOUNTAIN_SIZE = 128
"""Cells per side of the zoom level on which mountains walk and grow (steps 3-4)."""
REFERENCE_SIZE = 256
"""Map size in which ``smooth_range`` is measured (scaled by ``size / 256``)."""

# Heights of the flat continent and the sea floor before smoothing, in units of the
# highest mountain (1.0). Land and sea are nearly symmetric about 0 so that smoothing
# (a local mean) keeps the coastline where the land growth put it.
_LOWLAND = 0.06
_SHELF = -0.06
_DEEP_SEA = 0.25  # extra depth far from land, so the sea floor falls away from the coast

# Bytes per cell of the peak working set: tracemalloc measured about 40 B/cell at
# 2048² (160 MiB) and 4096² (640 MiB); 56 leaves a 40 % margin for allocator slack.
_BYTES_PER_CELL = 56
_FIXED_BYTES = 64 * 2**20


@dataclasses.dataclass(frozen=True)
class TerrainParams:
    """Every knob of the terrain generator, validated on construction.

    Pass counts and ranges are measured on fixed grids (``BASE_SIZE`` for the land,
    ``MOUNTAIN_SIZE`` for mountains, ``REFERENCE_SIZE`` for smoothing), so one set of
    parameters gives the same island shape at any ``size``.
    """

    size: int = param(
        256, "Size", "Heightmap cells per side", minimum=16, maximum=8192, soft_max=4096
    )
    seed: int = param(
        1,
        "Seed",
        "Random seed: the same seed gives the same island",
        minimum=0,
        maximum=2**31 - 1,
    )
    extent: float = param(
        1000.0,
        "Extent",
        "Width of the whole map",
        unit="LENGTH",
        minimum=10.0,
        maximum=100000.0,
    )
    height_scale: float = param(
        120.0,
        "Height Scale",
        "Height of the highest peak above the generated zero level",
        unit="LENGTH",
        minimum=1.0,
        maximum=10000.0,
    )
    land_seeds: int = param(
        8,
        "Land Seeds",
        "Number of points the continent grows from (close seeds merge into one landmass)",
        minimum=1,
        maximum=64,
    )
    land_passes: int = param(
        15,
        "Land Passes",
        "Land growth passes on the coarse 32-cell grid: more passes give a larger island",
        minimum=0,
        maximum=40,
    )
    land_growth: float = param(
        0.4,
        "Land Growth",
        "Chance that a water cell fully surrounded by land turns to land in one pass",
        minimum=0.0,
        maximum=1.0,
    )
    direction_bias: float = param(
        0.5,
        "Direction Bias",
        "Extra growth chance along the direction (width or depth) its land neighbours lean to",
        minimum=0.0,
        maximum=1.0,
    )
    margin: float = param(
        0.1,
        "Border Margin",
        "Fraction of the map width at each border where land cannot grow (open sea)",
        minimum=0.02,
        maximum=0.4,
    )
    coast_jitter: float = param(
        0.8,
        "Coast Jitter",
        "Chance per zoom level that a cell copies a random neighbour, roughening the coast",
        minimum=0.0,
        maximum=1.0,
    )
    zoom_growth_passes: int = param(
        1,
        "Zoom Growth Passes",
        "Land growth passes after each doubling of the resolution, adding coastal detail",
        minimum=0,
        maximum=4,
    )
    mountain_seeds: int = param(
        3,
        "Mountain Seeds",
        "Number of mountain ranges started on land (each may branch into child ranges)",
        minimum=0,
        maximum=32,
    )
    mountain_passes: int = param(
        7,
        "Mountain Passes",
        "Mountain growth passes on the 128-cell grid: more passes give wider ranges",
        minimum=0,
        maximum=32,
    )
    mountain_length: float = param(
        0.35,
        "Range Length",
        "Longest walk of one mountain range, as a fraction of the map width",
        minimum=0.01,
        maximum=2.0,
    )
    mountain_growth: float = param(
        0.6,
        "Mountain Growth",
        "Chance that a land cell fully surrounded by mountain turns to mountain per pass",
        minimum=0.0,
        maximum=1.0,
    )
    child_range_chance: float = param(
        0.04,
        "Child Range Chance",
        "Chance per step that a mountain range spawns a child range walking on its own",
        minimum=0.0,
        maximum=0.5,
    )
    trend_keep: float = param(
        0.85,
        "Trend Keep",
        "Chance per step that a range keeps rising or falling as in its last step",
        minimum=0.0,
        maximum=1.0,
    )
    heading_keep: float = param(
        0.8,
        "Heading Keep",
        "Chance per step that a range keeps its heading instead of turning",
        minimum=0.0,
        maximum=1.0,
    )
    smooth_passes: int = param(
        1,
        "Smooth Passes",
        "Smoothing passes, each setting a height to the mean of itself and its neighbours",
        minimum=0,
        maximum=16,
    )
    smooth_range: float = param(
        1.0,
        "Smooth Range",
        "Smoothing radius in cells of a 256-cell map (scaled with the size, at least one)",
        minimum=0.25,
        maximum=16.0,
    )
    lagoon: float = param(
        0.0,
        "Lagoon",
        "Floods this fraction of the island's interior (by distance to the coast), leaving "
        "a ring of land around a shallow lagoon as in an atoll; 0 = off",
        minimum=0.0,
        maximum=0.95,
    )
    sea_level: float = param(
        0.0,
        "Sea Level",
        "Water surface as a fraction of the height scale: raising it floods the lowland",
        minimum=-0.05,
        maximum=0.5,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


@dataclasses.dataclass(frozen=True)
class TerrainMaps:
    """The generated heightmap and the per-cell data derived from it.

    All arrays are float32 of shape ``(size, size)``.
    """

    params: TerrainParams
    heights: np.ndarray
    """Metres above sea level (negative under water)."""
    slope: np.ndarray
    """Steepness as the gradient magnitude (rise over run, 0 = flat)."""
    land: np.ndarray
    """1 on land, 0 in water (may be fractional at the coast)."""
    mountain: np.ndarray
    """0..1, how much of a cell's height comes from mountain ranges."""
    coast_distance: np.ndarray
    """Metres to the nearest coast, positive on land, negative at sea."""

    @property
    def cell_size(self) -> float:
        """Distance between neighbouring cells in metres."""
        return self.params.extent / (self.params.size - 1)


class TerrainTooLargeError(ValueError, MemoryError):
    """A size whose working arrays would not fit into this machine's memory.

    A ``ValueError`` (so front ends report it like any bad parameter) and a
    ``MemoryError`` (so callers can tell it apart).
    """


# ---------------------------------------------------------------------------
# Memory
# ---------------------------------------------------------------------------


def estimate_memory_bytes(size: int) -> int:
    """Estimate the peak memory :func:`generate_terrain` needs for ``size`` cells per side.

    Parameters
    ----------
    size:
        Cells per side of the heightmap.

    Returns
    -------
    int
        Bytes of the peak working set (output arrays included), slightly pessimistic.
    """
    # The coarse stages are tiny; everything that scales lives at full resolution, and
    # the largest zoom level (up to 2x the size per side) holds only two small masks.
    top = BASE_SIZE << _zoom_levels(max(int(size), 1))
    cells = max(size * size, top * top // 2)
    return int(_FIXED_BYTES + _BYTES_PER_CELL * cells)


def _physical_memory_bytes() -> int | None:
    """Total physical memory from ``os.sysconf``, or None where it is not available."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def _check_memory(size: int) -> None:
    need = estimate_memory_bytes(size)
    have = _physical_memory_bytes()
    if have is not None and need > have:
        raise TerrainTooLargeError(
            f"TerrainParams.size = {size}: needs about {need / 2**30:.1f} GiB of memory, "
            f"but this machine has {have / 2**30:.1f} GiB; choose a smaller size"
        )


# ---------------------------------------------------------------------------
# Step 2: land growth (one synchronous pass), vectorised and reference versions
# ---------------------------------------------------------------------------

# Neighbour offsets (dy, dx) in the fixed order both growth versions sum in; the order
# matters for bit-identical float32 sums of the inherited direction.
_NEIGHBOURS = ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1))


def _growth_table(chance: float, bias: float) -> np.ndarray:
    """Growth probability for every (width, depth, corner, lean) count combination.

    Index ``cw * 45 + cd * 15 + cg * 3 + lean`` with ``cw`` (E/W land, 0..2), ``cd``
    (N/S land, 0..2), ``cg`` (corner land, 0..4) and ``lean`` 0 (tie), 1 (more
    width-leaning neighbours) or 2 (more depth-leaning). A table makes the vectorised
    pass and the reference loop agree bit for bit.
    """
    table = np.zeros(135, dtype=np.float32)
    for cw in range(3):
        for cd in range(3):
            for cg in range(5):
                base = (cw + cd + 0.5 * cg) / 6.0
                for lean in range(3):
                    # The seed: a width-leaning neighbourhood with a high width count
                    # grows more easily, likewise for depth.
                    extra = cw / 2.0 if lean == 1 else cd / 2.0 if lean == 2 else 0.0
                    p = chance * base + bias * extra if base > 0 else 0.0
                    table[cw * 45 + cd * 15 + cg * 3 + lean] = min(1.0, p)
    return table


def growth_pass(
    land: np.ndarray,
    direction: np.ndarray,
    rng: np.random.Generator,
    *,
    chance: float = 0.4,
    bias: float = 0.5,
    falloff: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run one synchronous land growth pass over the whole grid (vectorised).

    For every water cell, land among its 8 neighbours is counted: N/S neighbours in a
    depth counter, E/W in a width counter, corners in a generic counter, and the land
    neighbours' direction values in a direction counter. The chance of becoming land
    is ``chance * (width + depth + corners / 2) / 6`` plus ``bias * width / 2`` when
    width-leaning neighbours are the majority (``bias * depth / 2`` for depth-leaning).
    New land inherits the mean direction of its land neighbours. Outside the grid is
    water.

    Parameters
    ----------
    land:
        Bool ``(ny, nx)``, True on land.
    direction:
        Float32 ``(ny, nx)`` direction values in [0, 1) (meaningful on land only).
    rng:
        Random generator; exactly one ``rng.random(land.shape, dtype=np.float32)`` draw.
    chance, bias:
        Growth chance of a fully surrounded cell and the directional extra chance.
    falloff:
        Optional ``(fy, fx)`` float32 1-D factors multiplied into the chance (rows,
        columns), used to keep land away from the border.

    Returns
    -------
    tuple of numpy.ndarray
        The new ``(land, direction)``; the inputs are not modified.
    """
    ny, nx = land.shape
    u = rng.random(land.shape, dtype=np.float32)
    # One zero-padded copy per quantity, then the 8 neighbours are plain slices.
    lp = np.zeros((ny + 2, nx + 2), dtype=np.uint8)
    lp[1:-1, 1:-1] = land
    wp = np.zeros((ny + 2, nx + 2), dtype=np.uint8)
    wp[1:-1, 1:-1] = land & (direction < 0.5)
    dp = np.zeros((ny + 2, nx + 2), dtype=np.float32)
    np.multiply(direction, land, out=dp[1:-1, 1:-1])

    def nb(a: np.ndarray, k: int) -> np.ndarray:
        dy, dx = _NEIGHBOURS[k]
        return a[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]

    cd = nb(lp, 0) + nb(lp, 1)
    cw = nb(lp, 2) + nb(lp, 3)
    cg = nb(lp, 4) + nb(lp, 5)
    cg += nb(lp, 6)
    cg += nb(lp, 7)
    total = cd + cw
    total += cg
    nw = nb(wp, 0).copy()
    dsum = nb(dp, 0).copy()
    for k in range(1, 8):
        nw += nb(wp, k)
        dsum += nb(dp, k)
    # lean: 1 where width-leaning neighbours are the majority, 2 where depth-leaning.
    nw2 = nw * np.uint8(2)
    idx = (nw2 > total).view(np.uint8) + (nw2 < total).view(np.uint8) * np.uint8(2)
    idx += cg * np.uint8(3)
    idx += cd * np.uint8(15)
    idx += cw * np.uint8(45)
    p = _growth_table(chance, bias)[idx]
    if falloff is not None:
        fy, fx = falloff
        p *= fy[:, None]
        p *= fx[None, :]
    grow = u < p
    grow &= ~land
    new_land = land | grow
    # Mean direction of the land neighbours (total > 0 wherever grow is True).
    inherited = dsum / np.maximum(total, 1).astype(np.float32)
    new_dir = np.where(grow, inherited, direction).astype(np.float32, copy=False)
    return new_land, new_dir


def growth_pass_reference(
    land: np.ndarray,
    direction: np.ndarray,
    rng: np.random.Generator,
    *,
    chance: float = 0.4,
    bias: float = 0.5,
    falloff: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run one land growth pass with plain Python loops (the same rule as :func:`growth_pass`).

    Deliberately unoptimised: it exists to check :func:`growth_pass` and to measure the
    vectorised speed-up in the benchmark. It draws the same random numbers, so given
    equal generators both return equal arrays.

    Parameters
    ----------
    land, direction, rng, chance, bias, falloff:
        As for :func:`growth_pass`.

    Returns
    -------
    tuple of numpy.ndarray
        The new ``(land, direction)``.
    """
    ny, nx = land.shape
    u = rng.random(land.shape, dtype=np.float32)
    table = _growth_table(chance, bias)
    new_land = land.copy()
    new_dir = direction.astype(np.float32, copy=True)
    for iy in range(ny):
        for ix in range(nx):
            if land[iy, ix]:
                continue
            counts = [0] * 8
            width_leaning = 0
            dsum = np.float32(0.0)
            for k, (dy, dx) in enumerate(_NEIGHBOURS):
                y, x = iy + dy, ix + dx
                if 0 <= y < ny and 0 <= x < nx and land[y, x]:
                    counts[k] = 1
                    width_leaning += bool(direction[y, x] < 0.5)
                    dsum = np.float32(dsum + np.float32(direction[y, x]))
            cd = counts[0] + counts[1]
            cw = counts[2] + counts[3]
            cg = counts[4] + counts[5] + counts[6] + counts[7]
            total = cd + cw + cg
            lean = 1 if 2 * width_leaning > total else 2 if 2 * width_leaning < total else 0
            p = table[cw * 45 + cd * 15 + cg * 3 + lean]
            if falloff is not None:
                p = np.float32(np.float32(p * falloff[0][iy]) * falloff[1][ix])
            if u[iy, ix] < p:
                new_land[iy, ix] = True
                new_dir[iy, ix] = np.float32(dsum / np.float32(max(total, 1)))
    return new_land, new_dir


# ---------------------------------------------------------------------------
# Steps 1-2: seeder and zoom stack
# ---------------------------------------------------------------------------


def _edge_falloff(n: int, margin: float) -> np.ndarray:
    """1-D growth factor: 0 within ``margin`` of the border, ramping to 1 further in."""
    x = (np.arange(n, dtype=np.float64) + 0.5) / n  # 0..1 across the map
    edge = np.minimum(x, 1.0 - x)  # distance to the nearer border, fraction of width
    ramp = 0.25  # soft and wide, so the coast neither runs straight nor squares off
    return np.clip((edge - margin) / ramp, 0.0, 1.0).astype(np.float32)


def _seed_land(
    n: int, count: int, margin: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Step 1: plant ``count`` land points with random direction values near the centre."""
    land = np.zeros((n, n), dtype=bool)
    direction = np.zeros((n, n), dtype=np.float32)
    # Seeds cluster in the central 70 % of the allowed area so they merge into one
    # dominant landmass; the growth falloff keeps the margin clear.
    half = 0.7 * (0.5 - margin)
    pos = rng.uniform(0.5 - half, 0.5 + half, size=(count, 2))
    d = rng.random(count, dtype=np.float32)
    ij = np.clip((pos * n).astype(np.int64), 0, n - 1)
    land[ij[:, 0], ij[:, 1]] = True
    direction[ij[:, 0], ij[:, 1]] = d
    return land, direction


def _zoom(
    land: np.ndarray, direction: np.ndarray, jitter: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Double the resolution and jitter the coast (a cell copies a random 4-neighbour).

    Only cells that have a 4-neighbour of the other kind can change, and those all
    lie in coarse cells on the coast, so the random draws and the copying are done
    for those cells alone: the cost follows the coast length, not the area.
    """
    ny, nx = land.shape
    big_l = np.empty((2 * ny, 2 * nx), dtype=bool)
    big_d = np.empty((2 * ny, 2 * nx), dtype=np.float32)
    for oy in (0, 1):
        for ox in (0, 1):
            big_l[oy::2, ox::2] = land
            big_d[oy::2, ox::2] = direction
    if jitter <= 0.0:
        return big_l, big_d
    lp = np.pad(land, 1, mode="edge")
    coarse_edge = np.zeros(land.shape, dtype=bool)
    for dy, dx in _NEIGHBOURS[:4]:
        coarse_edge |= lp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx] != land
    cy, cx = np.nonzero(coarse_edge)
    # The four fine cells of every coast cell, in a fixed (deterministic) order.
    fy = (2 * cy[:, None] + np.array([0, 0, 1, 1])).ravel()
    fx = (2 * cx[:, None] + np.array([0, 1, 0, 1])).ravel()
    # One draw decides both whether a cell jitters (r < jitter) and which neighbour it
    # copies (r / jitter is uniform on [0, 1) given r < jitter).
    r = rng.random(fy.size)
    sel = r < jitter
    fy, fx = fy[sel], fx[sel]
    k = np.minimum((r[sel] * (4.0 / jitter)).astype(np.int64), 3)
    offsets = np.array(_NEIGHBOURS[:4], dtype=np.int64)
    sy = np.clip(fy + offsets[k, 0], 0, 2 * ny - 1)
    sx = np.clip(fx + offsets[k, 1], 0, 2 * nx - 1)
    # Gather all sources before writing: the jitter is synchronous.
    src_l = big_l[sy, sx]
    src_d = big_d[sy, sx]
    big_l[fy, fx] = src_l
    big_d[fy, fx] = src_d
    return big_l, big_d


def _resample_nearest(a: np.ndarray, n: int) -> np.ndarray:
    """Nearest-neighbour resample of a square array to ``n`` per side (cell centres)."""
    m = a.shape[0]
    if m == n:
        return a
    idx = np.minimum(((np.arange(n) + 0.5) * (m / n)).astype(np.int64), m - 1)
    return a[idx][:, idx]


def _resample_linear(a: np.ndarray, n: int) -> np.ndarray:
    """Bilinear resample of a square float array to ``n`` per side (cell centres)."""
    m = a.shape[0]
    pos = np.clip((np.arange(n, dtype=np.float64) + 0.5) * (m / n) - 0.5, 0.0, m - 1.0)
    i0 = np.minimum(pos.astype(np.int64), m - 2) if m > 1 else np.zeros(n, np.int64)
    i1 = np.minimum(i0 + 1, m - 1)
    w = (pos - i0).astype(np.float32)
    rows = a[i0] * (1.0 - w)[:, None] + a[i1] * w[:, None]
    out = rows[:, i0] * (1.0 - w)[None, :]
    out += rows[:, i1] * w[None, :]
    return out.astype(np.float32, copy=False)


# ---------------------------------------------------------------------------
# Steps 3-4: mountains
# ---------------------------------------------------------------------------


def _walk_mountains(land: np.ndarray, p: TerrainParams, rng: np.random.Generator) -> np.ndarray:
    """Step 3: snake-like walkers that stamp ridge heights (0 where no ridge)."""
    n = land.shape[0]
    ridge = np.zeros(land.shape, dtype=np.float32)
    if p.mountain_seeds == 0:
        return ridge
    # Start only well inside the land (all 8 neighbours land), else anywhere on land.
    lp = np.pad(land, 1)
    inner = land.copy()
    for dy, dx in _NEIGHBOURS:
        inner &= lp[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n]
    cells = np.flatnonzero(inner) if inner.any() else np.flatnonzero(land)
    if cells.size == 0:
        return ridge
    max_steps = max(2, int(round(p.mountain_length * n)))
    max_walkers = 8 * p.mountain_seeds  # child ranges branch a lot: cap the total
    step_h = 0.06
    # Walker state: y, x, heading (radians), height, trend (+1 / -1), steps left.
    walkers: list[tuple[float, float, float, float, float, int]] = []
    starts = cells[rng.integers(0, cells.size, size=p.mountain_seeds)]
    for c in starts:
        walkers.append(
            (
                float(c // n),
                float(c % n),
                float(rng.uniform(0.0, 2.0 * math.pi)),
                float(rng.uniform(0.55, 0.85)),
                1.0 if rng.random() < 0.5 else -1.0,
                max_steps,
            )
        )
    spawned = len(walkers)
    while walkers:
        y, x, heading, h, trend, steps = walkers.pop()
        # Draw this walker's random numbers in one block (fast and deterministic).
        draws = rng.random((steps, 5))
        for s in range(steps):
            iy, ix = int(round(y)), int(round(x))
            if not (0 <= iy < n and 0 <= ix < n) or not land[iy, ix]:
                break  # reached the coast
            if h > ridge[iy, ix]:
                ridge[iy, ix] = h
            r_trend, r_head, r_turn, r_child, r_side = draws[s]
            if r_trend >= p.trend_keep:
                trend = -trend  # the seed: mostly keep rising/falling as last time
            h += trend * step_h
            if h > 1.0 or h < 0.35:
                trend = -trend
                h = min(1.0, max(0.35, h))
            if r_head >= p.heading_keep:
                # Turn 20-60 degrees to a random side: snake-like ridges.
                turn = math.radians(20.0 + 40.0 * r_turn)
                heading += turn if r_side < 0.5 else -turn
            if r_child < p.child_range_chance and spawned < max_walkers:
                spawned += 1
                side = math.pi / 2 if r_side < 0.5 else -math.pi / 2
                child_steps = max(2, int((steps - s) * 0.6))
                walkers.append((y, x, heading + side, h * 0.9, -1.0, child_steps))
            y += math.sin(heading)
            x += math.cos(heading)
    return ridge


def _grow_mountains(
    ridge: np.ndarray, land: np.ndarray, p: TerrainParams, rng: np.random.Generator
) -> np.ndarray:
    """Step 4: grow ranges outwards on land from a start height that drops every pass."""
    n = land.shape[0]
    m = ridge.copy()
    passes = p.mountain_passes
    decay = np.float32(0.88)  # a flank is a little lower than the cells it grew from
    for k in range(passes):
        # The seed: start high and decrease with every pass, so ranges get slopes.
        cap = np.float32(1.0 - (k + 1) / (passes + 1))
        has = m > 0
        hp = np.zeros((n + 2, n + 2), dtype=np.uint8)
        hp[1:-1, 1:-1] = has
        mp = np.zeros((n + 2, n + 2), dtype=np.float32)
        mp[1:-1, 1:-1] = m
        count = np.zeros((n, n), dtype=np.float32)
        hsum = np.zeros((n, n), dtype=np.float32)
        for i, (dy, dx) in enumerate(_NEIGHBOURS):
            weight = np.float32(1.0 if i < 4 else 0.5)  # corners count half, as for land
            count += hp[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n] * weight
            hsum += mp[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n]
        nbr = np.zeros((n, n), dtype=np.float32)
        for dy, dx in _NEIGHBOURS:
            nbr += hp[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n]
        u = rng.random((n, n), dtype=np.float32)
        grow = (u < np.float32(p.mountain_growth) * count / np.float32(3.0)) & land & ~has
        mean = hsum / np.maximum(nbr, 1)
        m = np.where(grow, np.minimum(cap, mean * decay), m).astype(np.float32)
    return m


# ---------------------------------------------------------------------------
# Step 5: smoothing
# ---------------------------------------------------------------------------


def _box_sum_rows(a: np.ndarray, r: int) -> np.ndarray:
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


def _box_sum(a: np.ndarray, r: int) -> np.ndarray:
    """Sum over the ``(2r+1)²`` square around each cell, separably.

    Cumulative sums down the columns of a C-ordered array are several times slower
    than along rows, so the column pass runs on a transposed copy.
    """
    rows = _box_sum_rows(a, r)
    cols = _box_sum_rows(np.ascontiguousarray(rows.T), r)
    del rows
    return np.ascontiguousarray(cols.T)


def _smooth(h: np.ndarray, passes: int, r: int) -> np.ndarray:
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
            s = _box_sum(h, r)
            s -= h
        s /= k
        s += h
        s *= np.float32(0.5)
        h = s
    return h


# ---------------------------------------------------------------------------
# Step 6: derived maps
# ---------------------------------------------------------------------------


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
    d = np.where(edge, np.float32(0.5), np.float32(np.inf)).astype(np.float32)
    del edge
    diag = np.float32(math.sqrt(2.0))
    ramp = np.arange(nx, dtype=np.float32)
    row = np.empty(nx, dtype=np.float32)
    tmp = np.empty(nx, dtype=np.float32)
    # Forward pass: top-left to bottom-right.
    for y in range(ny):
        cur = d[y]
        if y > 0:
            prev = d[y - 1]
            np.minimum(cur, prev + 1.0, out=cur)
            np.add(prev[:-1], diag, out=tmp[1:])
            np.minimum(cur[1:], tmp[1:], out=cur[1:])
            np.add(prev[1:], diag, out=tmp[:-1])
            np.minimum(cur[:-1], tmp[:-1], out=cur[:-1])
        np.subtract(cur, ramp, out=row)
        np.minimum.accumulate(row, out=row)
        row += ramp
        np.minimum(cur, row, out=cur)
    # Backward pass: bottom-right to top-left (the right-to-left chain on reversed views).
    for y in range(ny - 1, -1, -1):
        cur = d[y]
        if y < ny - 1:
            nxt = d[y + 1]
            np.minimum(cur, nxt + 1.0, out=cur)
            np.add(nxt[:-1], diag, out=tmp[1:])
            np.minimum(cur[1:], tmp[1:], out=cur[1:])
            np.add(nxt[1:], diag, out=tmp[:-1])
            np.minimum(cur[:-1], tmp[:-1], out=cur[:-1])
        rev = cur[::-1]
        np.subtract(rev, ramp, out=row)
        np.minimum.accumulate(row, out=row)
        row += ramp
        np.minimum(rev, row, out=rev)
    d *= np.float32(cell_size)
    np.negative(d, out=d, where=~land)
    return d


def _slope(h: np.ndarray, cell_size: float) -> np.ndarray:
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


# ---------------------------------------------------------------------------
# The generator
# ---------------------------------------------------------------------------


def _flood_lagoon(h: np.ndarray, land_small: np.ndarray, lagoon: float) -> np.ndarray:
    """Sink the island's interior to a shallow lagoon, leaving an outer ring (an atoll).

    The interior is measured on the ``MOUNTAIN_SIZE`` land mask (so the ring has the
    same shape at every size): cells whose distance to the coast exceeds
    ``1 - lagoon`` of the largest distance become shelf-deep water.
    """
    inner = coast_distance(land_small, 1.0)
    top = float(inner.max())
    if top <= 0.0:
        return h
    depth = _resample_linear(
        np.clip(inner / np.float32(top), 0.0, 1.0).astype(np.float32), h.shape[0]
    )
    return np.where(depth > np.float32(1.0 - lagoon), np.minimum(h, np.float32(_SHELF)), h)


def _zoom_levels(size: int) -> int:
    """Doublings from BASE_SIZE to the first power-of-two multiple >= size (and >= 128)."""
    levels = 0
    while BASE_SIZE << levels < max(size, MOUNTAIN_SIZE):
        levels += 1
    return levels


def generate_terrain(params: TerrainParams, progress: ProgressFn | None = None) -> TerrainMaps:
    """Generate an island heightmap (DESIGN.md §3, the seed's six steps).

    Parameters
    ----------
    params:
        Validated terrain parameters.
    progress:
        Optional callback ``progress(fraction, stage)``, called between stages.

    Returns
    -------
    TerrainMaps
        Heights and derived maps, float32 ``(size, size)``; bit-identical for equal
        parameters.

    Raises
    ------
    TerrainTooLargeError
        (a ``ValueError``) when the working arrays would not fit into physical memory;
        the message gives the estimate.
    """
    p = params
    n = p.size
    _check_memory(n)

    def report(fraction: float, stage: str) -> None:
        if progress is not None:
            progress(fraction, stage)

    rng = np.random.default_rng(p.seed)

    # Steps 1-2 on the coarse grid: the island's shape.
    report(0.0, "seeding land")
    land, direction = _seed_land(BASE_SIZE, p.land_seeds, p.margin, rng)
    report(0.02, "growing land")
    f = _edge_falloff(BASE_SIZE, p.margin)
    for _ in range(p.land_passes):
        land, direction = growth_pass(
            land, direction, rng, chance=p.land_growth, bias=p.direction_bias, falloff=(f, f)
        )

    # Zoom stack: double, jitter the coast, grow a little; mountains at MOUNTAIN_SIZE.
    levels = _zoom_levels(n)
    mountains_small: np.ndarray | None = None
    land_small: np.ndarray | None = None
    for level in range(1, levels + 1):
        done = 0.05 + 0.45 * level / levels
        report(done, f"zooming to {BASE_SIZE << level}")
        land, direction = _zoom(land, direction, p.coast_jitter, rng)
        f = _edge_falloff(land.shape[0], p.margin)
        for _ in range(p.zoom_growth_passes):
            land, direction = growth_pass(
                land, direction, rng, chance=p.land_growth, bias=p.direction_bias, falloff=(f, f)
            )
        if land.shape[0] == MOUNTAIN_SIZE:
            # Steps 3-4 here, before the finer levels draw, so ranges do not depend on N.
            report(done, "seeding mountains")
            ridge = _walk_mountains(land, p, rng)
            report(done, "growing mountains")
            mountains_small = _grow_mountains(ridge, land, p, rng)
            land_small = land
    del direction
    assert mountains_small is not None and land_small is not None

    # Full-resolution land; the outermost ring is forced to water (it is an island).
    land = _resample_nearest(land, n).copy()
    ring = max(1, n // 128)
    land[:ring] = False
    land[-ring:] = False
    land[:, :ring] = False
    land[:, -ring:] = False

    # Flat continent plus mountains, sea floor falling away from the land.
    report(0.55, "composing heights")
    far = _smooth(land_small.astype(np.float32), 3, max(2, MOUNTAIN_SIZE // 16))
    h = _resample_linear(mountains_small, n)
    depth = _resample_linear(far, n)
    h *= np.float32(1.0 - _LOWLAND)
    h += np.float32(_LOWLAND)
    depth *= np.float32(_DEEP_SEA)
    depth -= np.float32(_DEEP_SEA - _SHELF)
    h = np.where(land, h, np.minimum(depth, np.float32(_SHELF)))
    del depth
    if p.lagoon > 0.0:
        h = _flood_lagoon(h, land_small, p.lagoon)

    # Step 5: smoothing, radius measured in cells of a REFERENCE_SIZE map.
    report(0.65, "smoothing")
    r = max(1, int(round(p.smooth_range * n / REFERENCE_SIZE)))
    h = _smooth(h, p.smooth_passes, r)

    # Step 6: sea level and height scale, then the derived maps.
    report(0.8, "deriving maps")
    peak = max(float(h.max()), 0.25)  # a flat island is not stretched to full height
    h -= np.float32(p.sea_level * peak)
    h *= np.float32(p.height_scale / peak)
    # Keep the promise of open water at every border whatever the sea level.
    h[:ring] = np.minimum(h[:ring], np.float32(-1e-3))
    h[-ring:] = np.minimum(h[-ring:], np.float32(-1e-3))
    h[:, :ring] = np.minimum(h[:, :ring], np.float32(-1e-3))
    h[:, -ring:] = np.minimum(h[:, -ring:], np.float32(-1e-3))
    cell = p.extent / (n - 1)
    land_f = (h > 0).astype(np.float32)
    # Mountain share: the part of a land cell's height above the flat continent.
    low = np.float32(p.height_scale * (_LOWLAND - p.sea_level) / peak)
    with np.errstate(divide="ignore", invalid="ignore"):
        mountain = np.where(h > max(low, 0.0), 1.0 - np.maximum(low, 0) / h, 0.0)
    mountain = np.clip(mountain, 0.0, 1.0).astype(np.float32)
    report(0.85, "slope")
    slope = _slope(h, cell)
    report(0.9, "coast distance")
    dist = coast_distance(land_f > 0, cell)
    # A map without any coast (all sea) has no finite distance; the map diagonal keeps
    # the array finite for shaders and mesh attributes.
    np.clip(dist, -2.0 * p.extent, 2.0 * p.extent, out=dist)
    report(1.0, "done")
    return TerrainMaps(
        params=p, heights=h, slope=slope, land=land_f, mountain=mountain, coast_distance=dist
    )
