"""Splat weights: how much sand, grass, rock and snow cover each cell (pure numpy).

The exported splat map (RGBA = sand, grass, rock, snow) uses these weights, and they are the
terrain material's own (``node_groups/ci_terrain.json``) without its noise: the constants
of :class:`SplatThresholds` are the material's Map Range bounds, and a test reads them back
from the spec so the two cannot drift apart.

With ``h`` the height in metres, ``t = h / peak`` (``peak``: the map's highest point, which
the material reads as the object's ``ci_height_max``) and ``slope`` rise over run:

1. ``grass = max(smoothstep(grass_low_m, grass_high_m, h),
   smoothstep(beach_low, beach_high, coast_distance / beach_width))`` and
   ``sand = 1 - grass``: sand where the ground is low *and* within the beach width of
   the coast (the beach profile), grass above the sand line or beyond the beach;
2. ``rock = smoothstep(rock_slope_low, rock_slope_high, slope)`` covers both;
3. ``snow = smoothstep(snow_cover_low, snow_cover_high, snow_cover)`` covers all, from
   the land cover's snow share (``core/landcover.py``: above its snowline in metres, less
   on steep rock), the terrain's ``snow`` attribute the material reads; maps without it
   (older islands) keep the earlier material's rule,
   ``smoothstep(snow_low, snow_high, t) * (1 - snow_rock_cut * rock)``.

So the weights are ``sand (1-g)(1-r)(1-s)``, ``grass g(1-r)(1-s)``, ``rock r(1-s)``,
``snow s``: each >= 0, summing to 1. Cells under water are sand, or rock where steep.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["CHANNELS", "SplatThresholds", "splat_weights", "smoothstep"]

CHANNELS = ("sand", "grass", "rock", "snow")
"""Order of the weights in the last axis (and of R, G, B, A in the splat map)."""


@dataclasses.dataclass(frozen=True)
class SplatThresholds:
    """Where one surface class gives way to the next (see the module docstring)."""

    grass_low_m: float = 1.2
    grass_high_m: float = 3.5
    beach_low: float = 0.8
    beach_high: float = 1.2
    rock_slope_low: float = 0.68
    rock_slope_high: float = 0.95
    rock_cover_low: float = 0.35
    rock_cover_high: float = 0.65
    snow_cover_low: float = 0.35
    snow_cover_high: float = 0.65
    snow_low: float = 0.72
    snow_high: float = 0.80
    snow_rock_cut: float = 0.6


DEFAULT_THRESHOLDS = SplatThresholds()


def smoothstep(edge0: float, edge1: float, x: np.ndarray) -> np.ndarray:
    """GLSL/Blender ``smoothstep``: 0 below ``edge0``, 1 above ``edge1``, cubic between."""
    t = np.clip((x - edge0) / max(edge1 - edge0, 1e-12), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def splat_weights(
    heights: np.ndarray,
    slope: np.ndarray,
    peak: float | None = None,
    thresholds: SplatThresholds = DEFAULT_THRESHOLDS,
    coast_distance: np.ndarray | None = None,
    beach_width: float | None = None,
    rock_cover: np.ndarray | None = None,
    snow_cover: np.ndarray | None = None,
) -> np.ndarray:
    """Sand/grass/rock/snow weights of every cell, as the terrain material mixes them.

    Parameters
    ----------
    heights:
        Metres above sea level, ``(N, M)``.
    slope:
        Rise over run, same shape.
    peak:
        Height the snow line is measured against; default ``heights.max()``, what the
        material uses.
    thresholds:
        Class boundaries; the defaults are the material's.
    coast_distance, beach_width:
        Signed metres to the coast (same shape) and the terrain's beach width: beyond
        the beach there is no sand whatever the height. Without them only the height
        decides (older maps).
    rock_cover:
        The land cover's bare-rock share (``core/landcover.py``, the terrain's ``rock``
        attribute): rock from ``rock_cover_low`` to ``rock_cover_high`` of it, as the
        material has it. Without it the slope decides (older maps).
    snow_cover:
        The land cover's snow share (the terrain's ``snow`` attribute): snow from
        ``snow_cover_low`` to ``snow_cover_high`` of it, as the material has it. Without it
        the share of the peak decides (older maps).

    Returns
    -------
    numpy.ndarray
        float32 ``(N, M, 4)`` in :data:`CHANNELS` order, each cell summing to 1.
    """
    th = thresholds
    h = heights.astype(np.float32)
    top = float(h.max()) if peak is None else float(peak)
    t = h / np.float32(max(top, 1e-6))
    grass = smoothstep(th.grass_low_m, th.grass_high_m, h)
    if coast_distance is not None and beach_width is not None:
        rel = coast_distance.astype(np.float32) / np.float32(max(beach_width, 1e-6))
        grass = np.maximum(grass, smoothstep(th.beach_low, th.beach_high, rel))
    if rock_cover is not None:
        rock = smoothstep(th.rock_cover_low, th.rock_cover_high, rock_cover.astype(np.float32))
    else:
        rock = smoothstep(th.rock_slope_low, th.rock_slope_high, slope.astype(np.float32))
    if snow_cover is not None:
        snow = smoothstep(th.snow_cover_low, th.snow_cover_high, snow_cover.astype(np.float32))
    else:
        snow = smoothstep(th.snow_low, th.snow_high, t) * (1.0 - th.snow_rock_cut * rock)
    out = np.empty((*heights.shape, 4), dtype=np.float32)
    out[..., 0] = (1.0 - grass) * (1.0 - rock) * (1.0 - snow)
    out[..., 1] = grass * (1.0 - rock) * (1.0 - snow)
    out[..., 2] = rock * (1.0 - snow)
    out[..., 3] = snow
    return out
