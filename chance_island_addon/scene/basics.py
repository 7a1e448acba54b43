"""Helpers shared by the builders: the land's bounds (never fixed coordinates).

The placeholder sun, world and sea that lived here are replaced by ``sky.py`` (physical
sky, sun and moon with the day-night cycle) and ``water.py`` (the animated sea).
"""

from __future__ import annotations

import math

import numpy as np
from mathutils import Vector

from ..core.terrain import TerrainMaps


def land_bounds(maps: TerrainMaps) -> tuple[Vector, float]:
    """Centre (metres) and bounding radius of the land, from the heightmap.

    Falls back to the whole map when there is no land.
    """
    extent = maps.params.extent
    iy, ix = np.nonzero(maps.heights > 0.0)
    if iy.size == 0:
        return Vector((0.0, 0.0, 0.0)), extent / 2.0
    cell = maps.cell_size
    x0, x1 = ix.min() * cell - extent / 2, ix.max() * cell - extent / 2
    y0, y1 = iy.min() * cell - extent / 2, iy.max() * cell - extent / 2
    top = float(maps.heights.max())
    centre = Vector(((x0 + x1) / 2, (y0 + y1) / 2, top / 3))
    radius = 0.5 * math.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2 + top**2)
    return centre, max(radius, cell)
