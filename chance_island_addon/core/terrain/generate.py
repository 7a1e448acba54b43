"""The entry point: :func:`generate_terrain` runs the stages in order (DESIGN.md §3, §3b).

1. Seeder and land growth on the ``BASE_SIZE`` grid, then the zoom stack (``land``).
2. On the ``MOUNTAIN_SIZE`` level: walkers and mountain growth (``mountains``).
3. On the ``RELIEF_SIZE`` level: lagoon, shores, the skeleton and the uplift field
   (ranges where the walkers walked, rising inland, none at the shore; ``relief``),
   softened by the seed's smoothing (eq. 9).
4. The stream-power steady state against that uplift, solved on 64², 128², 256² and
   then at every zoom level up to the map's own resolution (``carve``).
5. At full resolution: the shore profile on the fine coast plus the carved relief, sea
   level, height scale and the derived maps.

Stages 1-3 run at fixed resolutions and draw their random numbers in a fixed order
before any finer zoom level draws, and the carving's generators come from one draw made
there, so one seed gives the same island, ranges and large valleys at every ``size``;
larger sizes add coastline detail and gullies of their own cell size.
"""

from __future__ import annotations

import math

import numpy as np

from ..raster import bounding_box
from . import memory
from .carve import carve, cone_drainage, resample_to
from .derived import coast_distance, slope
from .grid import (
    BASE_SIZE,
    MOUNTAIN_SIZE,
    REFERENCE_SIZE,
    RELIEF_SIZE,
    box_sum,
    resample_linear,
    resample_nearest,
    smooth,
    zoom_levels,
)
from .land import edge_falloff, growth_pass, seed_land, zoom
from .mountains import grow_mountains, walk_mountains
from .params import ProgressFn, TerrainMaps, TerrainParams
from .relief import (
    Relief,
    compose_relief,
    cone_centre,
    cone_field,
    fbm,
    ridge_field,
    shore_profile,
    stratovolcano,
)

__all__ = ["generate_terrain"]

_MAX_STRETCH = 1.75  # the final raise towards height_scale may always lift the top this much
_MOST_STRETCH = 2.0  # and never more than this
_STRETCH_MARGIN = 17.0  # the stretch stops where the median upper face would pass talus + this
_DOME_SIZE = 64  # cells per side of the grid the dome is blurred on
_DOME_RADIUS = 0.15  # the dome's blur radius (each of its box passes), a share of the extent
_DOME_PASSES = 3
_DOME_SHIFT = 0.5  # the dome starts this share of the beach width inland
_DOME_COAST = 0.05  # and fades in over this share of the extent
_CARVE_LEAST = 512  # the least size carved (smaller maps are averaged down from it)


def dome(h: np.ndarray, dist: np.ndarray, extent: float) -> np.ndarray:
    """A broad dome under the land of ``h``: 1 at its highest cell, 0 at the coast.

    The land's heights blurred far wider than any valley (box passes on a coarse grid,
    about a Gaussian), divided by their value at the highest cell and clipped to 1, so
    adding ``c × dome`` raises the top by exactly ``c`` and nothing above it; faded in
    from where ``dist`` is 0 (smoothstep over ``_DOME_COAST`` of the extent), so a caller
    passing the distance less part of the beach width keeps the beaches' slope.

    Parameters
    ----------
    h:
        Heights (metres), square.
    dist:
        Signed distance to the coast in metres (positive on land), ``h``'s shape.
    extent:
        Metres across the map.

    Returns
    -------
    numpy.ndarray
        Float32 ``h``'s shape, in ``[0, 1]``.
    """
    n = h.shape[0]
    m = min(_DOME_SIZE, n)
    coarse = resample_linear(np.maximum(h, np.float32(0.0)), m)
    r = max(1, int(round(_DOME_RADIUS * m)))
    for _ in range(_DOME_PASSES):
        coarse = box_sum(coarse, r) / np.float32((2 * r + 1) ** 2)
    g = resample_linear(coarse, n)
    top = float(g.flat[int(np.argmax(h))])
    if top <= 0.0:
        return np.zeros(h.shape, dtype=np.float32)
    g *= np.float32(1.0 / top)
    np.clip(g, 0.0, 1.0, out=g)
    fade = np.clip(dist * np.float32(1.0 / (_DOME_COAST * extent)), 0.0, 1.0)
    g *= fade * fade * (np.float32(3.0) - np.float32(2.0) * fade)
    return g


def _lagoon_mask(land: np.ndarray, lagoon: float) -> np.ndarray:
    """Interior cells to flood: distance to the coast above ``1 - lagoon`` of the most."""
    if lagoon <= 0.0:
        return np.zeros(land.shape, dtype=bool)
    inner = coast_distance(land, 1.0)
    top = float(inner.max())
    if top <= 0.0:
        return np.zeros(land.shape, dtype=bool)
    return land & (inner > (1.0 - lagoon) * top)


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
    memory.check_memory(params.size)
    with memory.small_pages():
        return _generate(params, progress)


def _generate(p: TerrainParams, progress: ProgressFn | None) -> TerrainMaps:
    n = p.size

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
    # Maps from 129² up to _CARVE_LEAST are carved at that size and averaged down: the
    # relief grid alone (the steady state at 256², the default size) left them soft,
    # without the gullies and valleys a finer level cuts. Smaller previews keep the
    # relief grid's.
    levels = zoom_levels(max(n, _CARVE_LEAST) if n > _CARVE_LEAST // 4 else n)
    own = zoom_levels(n)  # the map's own level: its coast
    ridge = footprint = land128 = None
    relief: Relief | None = None
    rain = lagoon = None
    cone: tuple[float, ...] | None = None
    erosion_seed = 0
    lands: dict[int, np.ndarray] = {}
    own_land = None
    for level in range(1, levels + 1):
        done = 0.05 + 0.3 * level / levels
        report(done, f"zooming to {BASE_SIZE << level}")
        land, direction = zoom(land, direction, p.coast_jitter, rng)
        f = edge_falloff(land.shape[0], p.margin)
        for _ in range(p.zoom_growth_passes):
            if land.shape[0] > RELIEF_SIZE and (box := bounding_box(land, 1)) is not None:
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
                if p.mountain_seeds > 0 and (c := cone_centre(land_r)) is not None:
                    cone = tuple(v / RELIEF_SIZE for v in c)
            else:
                ranges = resample_linear(ridge_field(ridge, footprint, land128, p), RELIEF_SIZE)
            relief = compose_relief(land_r, lagoon, ranges, p, rng)
            rain = np.float32(p.rainfall) * (0.7 + 0.6 * fbm(RELIEF_SIZE, 3, rng))
            # The erosion's own generators (one per level) come from this one draw, so
            # the finer levels' draws never shift the coarser ones'.
            erosion_seed = int(rng.integers(0, 2**62))
        if land.shape[0] > RELIEF_SIZE:
            assert lagoon is not None
            lands[land.shape[0]] = land & ~resample_nearest(lagoon, land.shape[0])
        if level == own:
            own_land = land
    del direction
    # The coast of the map's own level (a finer level carved only the relief).
    assert own_land is not None
    land = own_land
    assert relief is not None and rain is not None and lagoon is not None

    # Heights: the stream-power steady state against the uplift, carved level by level
    # up to the finest zoom level (the map's own resolution).
    carved = None
    if p.erosion_iterations == 0 or p.erosion_strength == 0.0:
        excess = relief.heights - relief.base
        area = np.full(excess.shape, (p.extent / RELIEF_SIZE) ** 2, dtype=np.float64)
        sediment = np.zeros_like(excess)
    else:
        carved = carve(relief, lands, rain, p, erosion_seed, report)
        excess, area, sediment = carved.excess, carved.area, carved.sediment
    del lands
    top = excess.shape[0]

    # Full-resolution land; the outermost ring is forced to water (it is an island).
    report(0.5, "shaping shores")
    land = resample_nearest(land, n) & ~resample_nearest(lagoon, n)
    ring = max(1, n // 128)
    land[:ring] = False
    land[-ring:] = False
    land[:, :ring] = False
    land[:, -ring:] = False
    cell = p.extent / (n - 1)
    if (
        carved is not None
        and carved.land.shape == land.shape
        and np.array_equal(carved.land, land)
    ):
        # The carving measured this very coast already (in cells).
        dist = carved.coast_cells * np.float32(cell)
    else:
        dist = coast_distance(land, cell)
    carved = None
    np.clip(dist, -2.0 * p.extent, 2.0 * p.extent, out=dist)

    # The shore profile on this map's own coast, plus the carved relief above it.
    h = shore_profile(dist, resample_linear(relief.cliff, n), p, resample_nearest(lagoon, n))
    # The seed's smoothing (eq. 9) softens the shore as it softened the skeleton; its
    # radius is in cells of a REFERENCE_SIZE map.
    h = smooth(h, p.smooth_passes, max(1, int(round(p.smooth_range * n / REFERENCE_SIZE))))
    excess = resample_to(excess, n)
    # The carved level's coast may differ from this map's by a cell of that level: fade
    # the relief in over two of its cells, so no land cell drops into the sea as a wall.
    fade = np.clip(dist / np.float32(2.0 * p.extent / top), 0.0, 1.0)
    excess *= fade * fade * (3.0 - 2.0 * fade)
    del fade
    if cone is None:
        h += excess
        if top > n:
            # Carved on a finer grid: the water is routed anew on this map's own surface,
            # so its channels are 8-connected down to its own sea.
            area, sediment = cone_drainage(h, land, cell, resample_linear(rain, n))
    else:
        # A volcano's cone is built by its eruptions, not lifted and carved: it stands on
        # the shore at its own angle of repose, with its crater and gullies, and its water
        # is routed anew on it.
        h = stratovolcano(h, dist, cone, p, cell, np.random.default_rng([erosion_seed, 1]))
        area, sediment = cone_drainage(h, land, cell)
    del excess
    report(0.65, "shaping land")
    # Land is where the land growth put it, at every size.
    np.maximum(h, np.float32(1e-3), out=h, where=land)
    np.minimum(h, np.float32(-1e-3), out=h, where=~land)

    # Step 6: height scale (the highest peak is height_scale) and sea level.
    report(0.8, "deriving maps")
    hs = np.float32(p.height_scale)
    peak = float(h.max())
    if cone is None and peak > 0.0 and relief.mountain.max() > 0.0:
        # Raise the top towards height_scale by k. The talus slope and the erosion may
        # keep a peak lower than the island could carry: the top rises as far as the
        # upper faces leave room below the talus angle + 5° (at least 75 %), and then
        # stays lower.
        upper = h > np.float32(0.5 * peak)
        s50, s99 = (
            [float(v) for v in np.percentile(slope(h, cell)[upper], (50.0, 99.0))]
            if upper.any()
            else (0.0, 0.0)
        )
        room = math.tan(math.radians(min(p.talus_angle + 5.0, 89.0))) / max(s99, 1e-6)
        most = max(_MAX_STRETCH, min(0.5 * (1.0 + room), _MOST_STRETCH))
        k = min(p.height_scale / peak, most)
        # Stretching the heights by a factor growing from 1 at the waterline (beach
        # slopes stay as set) to kq at the top keeps the valleys' shape (channel
        # concavity and spectrum are scale free) but makes the top faces 2 kq - 1 times
        # steeper: all of the raise by the stretch piled the hillslopes up at 40-46°
        # above 256², far beyond their critical angle. So the stretch goes as far as
        # the median upper face stays below talus + _STRETCH_MARGIN at the top, and a
        # broad dome under the uplands (zero behind the beach, one under the peak) makes
        # the rest: it keeps the slopes, give or take its own few degrees of tilt.
        steepest = math.tan(math.radians(min(p.talus_angle + _STRETCH_MARGIN, 89.0)))
        fit = 0.5 * (1.0 + steepest / max(s50, 1e-6))
        kq = min(k, max(fit, 1.0))
        if kq > 1.0:
            pos = np.maximum(h, np.float32(0.0))
            pos *= pos
            pos *= np.float32((kq - 1.0) / peak)
            h += pos
            del pos
        h += np.float32((k - kq) * peak) * dome(
            h, dist - np.float32(_DOME_SHIFT * p.beach_width), p.extent
        )
        if k < most:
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
    share = resample_linear(relief.mountain_share, n)
    mountain = np.where(h > 0, np.clip(share, 0.0, 1.0), 0.0).astype(np.float32)
    del share
    report(0.85, "slope")
    slope_map = slope(h, cell)
    report(0.9, "flow")
    flow = resample_to(np.log10(np.maximum(area, 1e-6)).astype(np.float32), n, peak=True)
    flow = flow.astype(np.float32, copy=False)
    sed = np.array(resample_to(sediment, n, peak=True), dtype=np.float32)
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
