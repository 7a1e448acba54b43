"""Splat weights: how much sand, grass, rock and snow cover each cell (pure numpy).

This is the one definition of the terrain's surface classes; the exported splat map
(RGBA = sand, grass, rock, snow) uses it and the terrain material should match it.

Rules, with the fields of :class:`SplatThresholds`. Heights are fractions of the island's
``height_scale`` (``t = height / height_scale``); slope is rise over run (the ``slope`` map
of :class:`~chance_island_addon.core.terrain.TerrainMaps`).

1. Snow lies high up unless the ground is very steep:
   ``snow = smoothstep(snow_low, snow_low + snow_blend, t)
   * (1 - smoothstep(snow_slope_low, snow_slope_high, slope))``.
2. Rock covers steep ground not under snow:
   ``rock = (1 - snow) * smoothstep(rock_slope_low, rock_slope_high, slope)``.
3. The rest, ``1 - snow - rock``, is sand below ``sand_top`` (blending into grass up to
   ``sand_top + sand_blend``; every cell under water is sand) and grass above.

The four weights of a cell are >= 0 and sum to 1.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["CHANNELS", "SplatThresholds", "splat_weights", "smoothstep"]

CHANNELS = ("sand", "grass", "rock", "snow")
"""Order of the weights in the last axis (and of R, G, B, A in the splat map)."""


@dataclasses.dataclass(frozen=True)
class SplatThresholds:
    """Where one surface class gives way to the next (see the module docstring).

    Heights are fractions of ``height_scale``; slopes are rise over run.
    """

    sand_top: float = 0.03
    sand_blend: float = 0.03
    snow_low: float = 0.62
    snow_blend: float = 0.1
    rock_slope_low: float = 1.2
    rock_slope_high: float = 2.5
    snow_slope_low: float = 2.5
    snow_slope_high: float = 4.0


DEFAULT_THRESHOLDS = SplatThresholds()


def smoothstep(edge0: float, edge1: float, x: np.ndarray) -> np.ndarray:
    """GLSL/Blender ``smoothstep``: 0 below ``edge0``, 1 above ``edge1``, cubic between."""
    t = np.clip((x - edge0) / max(edge1 - edge0, 1e-12), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def splat_weights(
    heights: np.ndarray,
    slope: np.ndarray,
    height_scale: float,
    thresholds: SplatThresholds = DEFAULT_THRESHOLDS,
) -> np.ndarray:
    """Sand/grass/rock/snow weights of every cell.

    Parameters
    ----------
    heights:
        Metres above sea level, ``(N, M)``.
    slope:
        Rise over run, same shape.
    height_scale:
        The island's height scale in metres (heights are compared as fractions of it).
    thresholds:
        Class boundaries; the defaults are the ones the terrain material matches.

    Returns
    -------
    numpy.ndarray
        float32 ``(N, M, 4)`` in :data:`CHANNELS` order, each cell summing to 1.
    """
    th = thresholds
    t = heights.astype(np.float32) / np.float32(max(float(height_scale), 1e-6))
    s = slope.astype(np.float32)
    snow = smoothstep(th.snow_low, th.snow_low + th.snow_blend, t) * (
        1.0 - smoothstep(th.snow_slope_low, th.snow_slope_high, s)
    )
    rock = (1.0 - snow) * smoothstep(th.rock_slope_low, th.rock_slope_high, s)
    rest = 1.0 - snow - rock
    not_sand = smoothstep(th.sand_top, th.sand_top + th.sand_blend, t)
    out = np.empty((*heights.shape, 4), dtype=np.float32)
    out[..., 0] = rest * (1.0 - not_sand)
    out[..., 1] = rest * not_sand
    out[..., 2] = rock
    out[..., 3] = snow
    return out
