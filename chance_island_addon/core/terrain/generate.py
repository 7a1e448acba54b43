"""The entry point: :func:`generate_terrain` runs the stages in order (DESIGN.md §3, §3b).

1. Seeder and land growth on the ``BASE_SIZE`` grid, then the zoom stack (``land``).
2. On the ``MOUNTAIN_SIZE`` level: walkers and mountain growth (``mountains``).
3. On the ``RELIEF_SIZE`` level: lagoon, shores, hills and ranges (``relief``), then
   hydraulic and thermal erosion (``erosion``).
4. At full resolution: the shore profile on the fine coast plus the resampled relief,
   the seed's smoothing (eq. 9), sea level, height scale and the derived maps.

Stages 1-3 run at fixed resolutions and draw their random numbers in a fixed order
before any finer zoom level draws, so one seed gives the same island, ranges and valleys
at every ``size``; larger sizes only add coastline detail.
"""

from __future__ import annotations

import numpy as np

from . import memory
from .derived import coast_distance, slope
from .erosion import _box, erode, thermal_erosion
from .grid import (
    BASE_SIZE,
    MOUNTAIN_SIZE,
    REFERENCE_SIZE,
    RELIEF_SIZE,
    resample_linear,
    resample_nearest,
    smooth,
    zoom_levels,
)
from .land import edge_falloff, growth_pass, seed_land, zoom
from .mountains import grow_mountains, walk_mountains
from .params import ProgressFn, TerrainMaps, TerrainParams
from .relief import Relief, compose_relief, cone_field, fbm, ridge_field, shore_profile

__all__ = ["generate_terrain"]

_HALF = RELIEF_SIZE // 2  # the coarser erosion grid: long valleys for little work
_MAX_STRETCH = 1.15  # most the final stretch to height_scale may steepen the top


def _lagoon_mask(land: np.ndarray, lagoon: float) -> np.ndarray:
    """Interior cells to flood: distance to the coast above ``1 - lagoon`` of the most."""
    if lagoon <= 0.0:
        return np.zeros(land.shape, dtype=bool)
    inner = coast_distance(land, 1.0)
    top = float(inner.max())
    if top <= 0.0:
        return np.zeros(land.shape, dtype=bool)
    return land & (inner > (1.0 - lagoon) * top)


def _erode_relief(
    relief: Relief, land: np.ndarray, p: TerrainParams, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Erode on half the relief grid, then (briefly) on the relief grid itself.

    Returns the eroded heights, the drainage area in m² and the sediment in metres, all
    on the relief grid.
    """
    n = land.shape[0]
    cell = p.extent / n
    rain = np.float32(p.rainfall) * (0.7 + 0.6 * fbm(n, 3, rng))
    h = relief.heights
    if p.erosion_iterations == 0 or (p.erosion_strength == 0.0 and p.thermal_iterations == 0):
        area = np.full(h.shape, cell * cell, dtype=np.float32)
        return h, area, np.zeros_like(h)
    # Most steps on the half grid: valleys as long as the island for a quarter of the
    # cells. The change it makes is resampled onto the relief grid.
    # Waves keep the beach: streams cut only inland of it (ramping in over a beach width).
    bw = max(p.beach_width, cell)
    erodibility = np.clip((relief.distance - bw) / np.float32(2.0 * bw), 0.0, 1.0)
    erodibility = erodibility.astype(np.float32)
    ero_c = erodibility.reshape(_HALF, 2, _HALF, 2).mean(axis=(1, 3))
    coarse = h.reshape(_HALF, 2, _HALF, 2).mean(axis=(1, 3))
    land_c = land.reshape(_HALF, 2, _HALF, 2).mean(axis=(1, 3)) > 0.5
    rain_c = rain.reshape(_HALF, 2, _HALF, 2).sum(axis=(1, 3))
    steps_c = max(1, (3 * p.erosion_iterations) // 4)
    ec = erode(
        coarse, land_c, p, rain_c, 2.0 * cell, steps_c, route_final=False, erodibility=ero_c
    )
    h = h + np.where(land, resample_linear(ec.heights - coarse, n), 0.0)
    sed = resample_linear(ec.sediment, n)
    steps_f = max(1, p.erosion_iterations - steps_c)
    ef = erode(h.astype(np.float32), land, p, rain, cell, steps_f, erodibility=erodibility)
    area = ef.area * np.float32(cell * cell)
    h = ef.heights
    # Bring the top back to the height scale here, before the last talus collapse, so
    # the final stretch at full resolution is tiny and cannot steepen faces again.
    top = float(h.max())
    if top > 0.0 and relief.mountain.max() > 0.0:
        base = relief.heights - relief.mountain
        base = np.minimum(base, h)
        h = np.where(land, base + (h - base) * np.float32(p.height_scale / top), h)
        h = thermal_erosion(h.astype(np.float32), land, cell, p.talus_angle, 0)
    return h, area, (sed + ef.sediment).astype(np.float32)


def generate_terrain(params: TerrainParams, progress: ProgressFn | None = None) -> TerrainMaps:
    """Generate an island heightmap (DESIGN.md §3 and §3b).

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
    memory.check_memory(n)

    def report(fraction: float, stage: str) -> None:
        if progress is not None:
            progress(fraction, stage)

    rng = np.random.default_rng(p.seed)

    # Steps 1-2 on the coarse grid: the island's shape.
    report(0.0, "seeding land")
    land, direction = seed_land(BASE_SIZE, p.land_seeds, p.margin, rng)
    report(0.02, "growing land")
    f = edge_falloff(BASE_SIZE, p.margin)
    for _ in range(p.land_passes):
        land, direction = growth_pass(
            land, direction, rng, chance=p.land_growth, bias=p.direction_bias, falloff=(f, f)
        )

    # Zoom stack: double, jitter the coast, grow a little; mountains at MOUNTAIN_SIZE,
    # relief and erosion at RELIEF_SIZE, before any finer level draws.
    levels = zoom_levels(n)
    ridge = footprint = land128 = None
    relief: Relief | None = None
    eroded = area = sediment = lagoon = None
    for level in range(1, levels + 1):
        done = 0.05 + 0.3 * level / levels
        report(done, f"zooming to {BASE_SIZE << level}")
        land, direction = zoom(land, direction, p.coast_jitter, rng)
        f = edge_falloff(land.shape[0], p.margin)
        for _ in range(p.zoom_growth_passes):
            if land.shape[0] > RELIEF_SIZE and (box := _box(land, 1)) is not None:
                # Finer levels only add coast detail: grow within the land's bounding
                # box (water further out has no land neighbour and cannot turn).
                by, bx = box
                sub_l, sub_d = growth_pass(
                    land[box],
                    direction[box],
                    rng,
                    chance=p.land_growth,
                    bias=p.direction_bias,
                    falloff=(f[by], f[bx]),
                )
                land[box] = sub_l
                direction[box] = sub_d
                continue
            land, direction = growth_pass(
                land, direction, rng, chance=p.land_growth, bias=p.direction_bias, falloff=(f, f)
            )
        if land.shape[0] == MOUNTAIN_SIZE:
            report(done, "seeding mountains")
            ridge = walk_mountains(land, p, rng)
            report(done, "growing mountains")
            footprint = grow_mountains(ridge, land, p, rng) > 0
            land128 = land
        if land.shape[0] == RELIEF_SIZE:
            assert ridge is not None and footprint is not None and land128 is not None
            report(done, "composing relief")
            lagoon = _lagoon_mask(land, p.lagoon)
            land_r = land & ~lagoon
            if p.crater > 0.0:
                ranges = cone_field(land_r, p) if p.mountain_seeds > 0 else 0.0 * land_r
            else:
                ranges = resample_linear(ridge_field(ridge, footprint, land128, p), RELIEF_SIZE)
            relief = compose_relief(land_r, lagoon, ranges, p, rng)
            report(done, "eroding")
            eroded, area, sediment = _erode_relief(relief, land_r, p, rng)
    del direction
    assert relief is not None and eroded is not None and lagoon is not None

    # Full-resolution land; the outermost ring is forced to water (it is an island).
    report(0.5, "shaping shores")
    land = resample_nearest(land, n) & ~resample_nearest(lagoon, n)
    ring = max(1, n // 128)
    land[:ring] = False
    land[-ring:] = False
    land[:, :ring] = False
    land[:, -ring:] = False
    cell = p.extent / (n - 1)
    dist = coast_distance(land, cell)
    np.clip(dist, -2.0 * p.extent, 2.0 * p.extent, out=dist)

    # The shore profile on this map's own coast, plus the coarse relief above it.
    excess = eroded - shore_profile(relief.distance, relief.cliff, p, relief.lagoon)
    h = shore_profile(dist, resample_linear(relief.cliff, n), p, resample_nearest(lagoon, n))
    excess = resample_linear(excess, n)
    # The fine coast wanders up to a coarse cell from the coarse one: fade the relief in
    # over three coarse cells of this map's own coast distance, so no land cell drops
    # into the sea as a wall.
    fade = np.clip(dist / np.float32(3.0 * p.extent / RELIEF_SIZE), 0.0, 1.0)
    excess *= fade * fade * (3.0 - 2.0 * fade)
    del fade
    h += excess
    del excess

    # Step 5: the seed's smoothing, radius measured in cells of a REFERENCE_SIZE map.
    report(0.65, "smoothing")
    r = max(1, int(round(p.smooth_range * n / REFERENCE_SIZE)))
    h = smooth(h, p.smooth_passes, r)
    # Land is where the land growth put it, at every size.
    np.maximum(h, np.float32(1e-3), out=h, where=land)
    np.minimum(h, np.float32(-1e-3), out=h, where=~land)

    # Step 6: height scale (the highest peak is height_scale) and sea level.
    report(0.8, "deriving maps")
    hs = np.float32(p.height_scale)
    peak = float(h.max())
    if peak > 0.0 and relief.mountain.max() > 0.0:
        # Stretch the heights so the top is height_scale, by a factor growing from 1 at
        # the waterline (beach slopes stay as set) to hs / peak at the top. The talus
        # collapse may have cut a peak that the island is too small to carry at the
        # talus angle: then the stretch stops at 15 % and the top stays lower.
        k = min(p.height_scale / peak, _MAX_STRETCH)
        pos = np.maximum(h, np.float32(0.0))
        pos *= pos
        pos *= np.float32((k - 1.0) / peak)
        h += pos
        del pos
        if k < _MAX_STRETCH:
            h[h == h.max()] = hs
    if p.sea_level != 0.0:
        h -= np.float32(p.sea_level) * hs
    # Keep the promise of open water at every border whatever the sea level.
    h[:ring] = np.minimum(h[:ring], np.float32(-1e-3))
    h[-ring:] = np.minimum(h[-ring:], np.float32(-1e-3))
    h[:, :ring] = np.minimum(h[:, :ring], np.float32(-1e-3))
    h[:, -ring:] = np.minimum(h[:, -ring:], np.float32(-1e-3))
    h = h.astype(np.float32, copy=False)
    land_f = (h > 0).astype(np.float32)
    if p.sea_level != 0.0:
        dist = coast_distance(land_f > 0, cell)
        np.clip(dist, -2.0 * p.extent, 2.0 * p.extent, out=dist)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = resample_linear(relief.mountain, n) / h
    mountain = np.where(h > 0, np.clip(share, 0.0, 1.0), 0.0).astype(np.float32)
    mountain[~np.isfinite(mountain)] = 0.0
    del share
    report(0.85, "slope")
    slope_map = slope(h, cell)
    report(0.9, "flow")
    flow = resample_linear(np.log10(np.maximum(area, 1e-6)).astype(np.float32), n)
    sed = resample_linear(sediment, n)
    np.maximum(sed, 0.0, out=sed)
    report(1.0, "done")
    return TerrainMaps(
        params=p,
        heights=h,
        slope=slope_map,
        land=land_f,
        mountain=mountain,
        coast_distance=dist,
        flow=flow,
        sediment=sed,
    )
