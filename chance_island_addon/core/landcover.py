"""Land cover by exposure: forest to a treeline, bare rock on faces and crests, scree below.

Pure numpy, linear in the cells. One set of rules, shared by the terrain material (through
the mesh attributes ``rock``, ``scree``, ``forest`` and ``snow``) and the scatter (trees
only where ``forest`` is), so the ground under the trees and the trees agree:

- **rock** where the ground is too steep to hold soil (``rock_slope`` and steeper, on the
  hillside scale :data:`HILLSIDE_SCALE`: faces and cliffs; above the treeline from
  :data:`ALPINE_ROCK_DROP` degrees less) and on the steepest crests
  (ground standing above its surroundings within :data:`CREST_RADIUS` metres, on the
  upper half of the relief, within :data:`CREST_SLOPE_BELOW` degrees of ``rock_slope``),
  but not in the gullies, which keep their soil;
- **scree** on the slopes just below rock faces (faces at least :data:`FACE_SIZE` metres
  across; within :data:`SCREE_REACH` metres of them, lower than them, steeper than 15°);
- **snow** above ``snowline`` metres, less of it on steep rock;
- **forest** below the treeline: ``treeline_height`` metres above the sea on gentle
  ground, lower on steep, exposed ground (down by ``treeline_drop_height`` at 45°), never
  on rock, scree or snow, never steeper than ``forest_slope``.

The heights of the treeline and snowline are metres above the sea, as on real mountains:
a tropical island of 70-300 m is forest to its summits (rainforest holds slopes of
45-55°), and only a preset with high peaks (Alpine) reaches the treeline and the snow.

Slopes are taken on the hillside scale (heights averaged over about
:data:`HILLSIDE_SCALE` metres): on a fine map the walls of a gully one or two cells wide are
steep cell by cell, and would otherwise strip the soil from a hillside that holds a forest
(maps of 256² and coarser read their own slope).

Nothing here depends on the height alone over a whole mountain, so no cover makes
horizontal bands across it: each boundary follows slope, crests and the terrain's own
shape.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .params import param, validate_fields
from .raster import bounding_box, box_mean, dilate
from .terrain.derived import slope as slope_of

__all__ = [
    "CoverParams",
    "LandCover",
    "land_cover",
    "waters_and_cover",
    "cover_layers",
    "ALPINE_ROCK_DROP",
    "CREST_RADIUS",
    "CREST_SLOPE_BELOW",
    "CREST_TPI",
    "SNOW_BLEND",
    "TREELINE_BLEND",
    "FACE_SIZE",
    "HILLSIDE_SCALE",
    "SCREE_REACH",
]

CREST_RADIUS = 24.0
"""Metres over which a crest must stand above its surroundings."""

SCREE_REACH = 16.0
"""Metres below rock that scree reaches."""

FACE_SIZE = 12.0
"""Metres across a rock face must be to shed scree (the walls of one gully do not)."""

HILLSIDE_SCALE = 6.0
"""Metres over which the cover reads the slope (a 256² map's cells are 3.9 m: one cell)."""

CREST_TPI = (0.05, 0.1)
"""Height above the surroundings (share of the relief) over which a crest turns bare."""

CREST_SLOPE_BELOW = 14.0
"""Degrees below ``rock_slope`` from which a crest may be bare: only crests whose flanks
average that steep and 10° more (over half :data:`CREST_RADIUS`) are."""

TREELINE_BLEND = 8.0
"""Metres over which the forest thins out to nothing at the treeline."""

ALPINE_ROCK_DROP = 16.0
"""Degrees less steep the ground is bare rock from above the treeline (thin soil, no roots:
alpine slopes of 40° and more are rock)."""

SNOW_BLEND = 6.0
"""Metres below and above the snowline over which the snow sets in."""


@dataclasses.dataclass(frozen=True)
class CoverParams:
    """Where forest, rock, scree and snow are.

    Heights are metres above the sea, not shares of the highest peak: the island's own
    relief decides whether its summits reach the treeline or the snow (the defaults are a
    tropical island's, whose forest reaches every summit under about 2000 m). Settings of
    files made before (``treeline`` and ``treeline_drop`` as shares of the peak) are
    ignored: these are new settings with new names.
    """

    treeline_height: float = param(
        2500.0,
        "Treeline",
        "Highest forest on gentle ground, metres above the sea",
        unit="LENGTH",
        minimum=0.0,
        maximum=10000.0,
        soft_max=3000.0,
    )
    treeline_drop_height: float = param(
        40.0,
        "Treeline Drop",
        "How much lower the treeline is on steep, exposed slopes (at 45°), metres",
        unit="LENGTH",
        minimum=0.0,
        maximum=5000.0,
        soft_max=500.0,
    )
    snowline: float = param(
        4800.0,
        "Snowline",
        "Lowest lasting snow on gentle ground, metres above the sea (less on steep rock)",
        unit="LENGTH",
        minimum=0.0,
        maximum=10000.0,
        soft_max=5000.0,
    )
    forest_slope: float = param(
        54.0,
        "Forest Slope",
        "Steepest ground a forest or scrub grows on, degrees (rainforest holds 45-55°)",
        minimum=0.0,
        maximum=90.0,
    )
    rock_slope: float = param(
        56.0,
        "Rock Slope",
        "Ground this steep and steeper is bare rock, degrees",
        minimum=0.0,
        maximum=90.0,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


@dataclasses.dataclass(frozen=True)
class LandCover:
    """Cover shares per cell, float32 0..1 on the terrain's ``[iy, ix]`` grid."""

    rock: np.ndarray
    scree: np.ndarray
    forest: np.ndarray
    snow: np.ndarray | None = None
    """Lasting snow (the terrain material's ``snow``; None from older callers)."""


def _smooth(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Smoothstep from ``lo`` to ``hi``, float32, with in-place steps (these maps are big)."""
    t = np.subtract(x, np.float32(lo), dtype=np.float32)
    t *= np.float32(1.0 / (hi - lo))
    np.clip(t, 0.0, 1.0, out=t)
    out = np.multiply(t, t)
    t *= -2.0
    t += 3.0
    out *= t
    return out


def land_cover(
    heights: np.ndarray,
    slope: np.ndarray,
    cell_size: float,
    p: CoverParams,
    water: np.ndarray | None = None,
    flow: np.ndarray | None = None,
) -> LandCover:
    """Rock, scree and forest shares of every cell.

    Parameters
    ----------
    heights:
        float ``(n, n)`` metres, sea at ``<= 0``.
    slope:
        Rise over run, same shape; on maps with cells finer than half
        :data:`HILLSIDE_SCALE` the cover reads the slope of the heights averaged over that
        scale instead.
    cell_size:
        Metres between cells.
    p:
        Cover settings.
    water:
        Optional bool mask of rivers and lakes (no forest, rock or scree there).
    flow:
        Optional log10 drainage area in m²: gullies and valley floors (from 10^2.6 to
        10^3.4 m² drained) keep their soil even when steep, so they stay green.

    Returns
    -------
    LandCover
        With its ``snow``.
    """
    h = np.asarray(heights, dtype=np.float32)
    land = h > 0.0
    top = max(float(h.max()), 1e-6)
    rel = h / np.float32(top)
    hillside = int(HILLSIDE_SCALE // (2.0 * cell_size))
    if hillside:
        slope = slope_of(box_mean(h, hillside).astype(np.float32), cell_size)
    deg = np.degrees(np.arctan(np.asarray(slope, dtype=np.float32)))
    # Above the treeline no roots hold the soil: rock from ALPINE_ROCK_DROP degrees less.
    above = _smooth(h, p.treeline_height, p.treeline_height + 2.0 * TREELINE_BLEND)
    rock_at = np.float32(p.rock_slope) - np.float32(ALPINE_ROCK_DROP) * above
    steep = _smooth(deg - rock_at, -4.0, 4.0)
    # Crest: higher than the mean of its surroundings by a share of the relief, up high,
    # and steep itself: a knife-edge ridge is bare, a rounded summit keeps its soil and
    # its forest (rainforest grows over the crests of tropical ranges).
    radius = max(2, int(round(CREST_RADIUS / cell_size)))
    crest = np.zeros(h.shape, np.float32)
    high = bounding_box(rel > 0.35, radius)  # only the upper half of the relief can hold a crest
    if high is not None:
        tpi = ((h[high] - box_mean(h[high], radius)) / top).astype(np.float32)
        # The flanks' slope, averaged over the crest's surroundings: the apex of a knife
        # edge is level cell by cell.
        flanks = box_mean(deg[high], max(1, radius // 2))
        lo = p.rock_slope - CREST_SLOPE_BELOW
        crest[high] = (
            _smooth(tpi, *CREST_TPI)
            * _smooth(rel[high], 0.35, 0.55)
            * _smooth(flanks, lo, lo + 10.0)
        )
    soil = 1.0
    if flow is not None:
        soil = 1.0 - 0.85 * _smooth(np.asarray(flow, np.float32), 2.6, 3.4)
    rock = np.maximum(steep, crest) * land * soil
    # Scree: the ground below rock faces, within reach, on a slope that holds loose stones.
    # Only faces shed it: a crest standing on gentle ground does not, and taking crests as
    # sources would spread aprons down the whole upper half of a carved range, whose
    # summits are crests (at 256², 55-80 % of the ground from 0.2 to 0.5 of the peak).
    reach = max(1, int(round(SCREE_REACH / cell_size)))
    face = int(round(FACE_SIZE / (2.0 * cell_size)))
    rocky = steep * land * soil
    rocky = (box_mean(rocky, face) if face else rocky) > 0.5
    near = dilate(rocky, reach)
    below = np.zeros(h.shape, bool)
    box = bounding_box(rocky, reach)
    if box is not None:
        r_box, h_box = rocky[box], h[box]
        rock_height = box_mean(np.where(r_box, h_box, 0.0), reach) / np.maximum(
            box_mean(r_box, reach), 1e-9
        )
        below[box] = near[box] & ~(rock[box] > 0.5) & (h_box < rock_height)
    scree = below * _smooth(deg, 15.0, 25.0) * (1.0 - rock) * land
    # Snow above the snowline, less of it on steep rock (it slides off the faces).
    snow = _smooth(h, p.snowline - SNOW_BLEND, p.snowline + SNOW_BLEND)
    snow *= 1.0 - 0.45 * steep
    snow *= land
    treeline = p.treeline_height - p.treeline_drop_height * _smooth(deg, 15.0, 45.0)
    forest = (
        _smooth(treeline - h, 0.0, TREELINE_BLEND)
        * _smooth(p.forest_slope - deg, 0.0, 6.0)
        * (1.0 - rock)
        * (1.0 - scree)
        * (1.0 - snow)
        * land
    )
    if water is not None:
        dry = ~np.asarray(water, bool)
        rock, scree, forest, snow = rock * dry, scree * dry, forest * dry, snow * dry
    # float32 already (every factor is): no copy of full maps.
    return LandCover(*(a.astype(np.float32, copy=False) for a in (rock, scree, forest, snow)))


def waters_and_cover(maps, rivers_params, cover_params):
    """Rivers, lakes and land cover of a terrain, as the island builds them.

    Parameters
    ----------
    maps:
        The terrain (:class:`~.terrain.TerrainMaps`).
    rivers_params:
        :class:`~.rivers.RiverParams`.
    cover_params:
        :class:`CoverParams`.

    Returns
    -------
    (RiverMaps, LandCover)
        No forest, rock or scree under rivers and lakes; gullies keep their soil.
    """
    from .rivers import river_maps

    rivers = river_maps(maps.heights, maps.flow, maps.cell_size, rivers_params)
    cover = land_cover(
        maps.heights,
        maps.slope,
        maps.cell_size,
        cover_params,
        water=rivers.channel | rivers.lake,
        flow=maps.flow,
    )
    return rivers, cover


def cover_layers(rivers, cover: LandCover) -> dict[str, np.ndarray]:
    """The land cover and wet ground the terrain mesh carries, by attribute name.

    Parameters
    ----------
    rivers:
        :class:`~.rivers.RiverMaps` of :func:`waters_and_cover`.
    cover:
        Its :class:`LandCover`.

    Returns
    -------
    dict
        ``forest``, ``rock``, ``scree``, ``wet``: in the order the scatter reads them back
        from the mesh (its cache key is their digests in this order).
    """
    return {"forest": cover.forest, "rock": cover.rock, "scree": cover.scree, "wet": rivers.wet}
