"""Camera, sun, world and a plain sea plane, so the first render shows the island.

Later parts (sky, water, hierarchy) replace these with richer builders; every object
here is framed from the terrain's bounds, never from fixed coordinates.
"""

from __future__ import annotations

import math

import bpy
import numpy as np
from mathutils import Vector

from ..core.terrain import TerrainMaps
from . import collections
from .collections import PREFIX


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


def build_sun(scene: bpy.types.Scene) -> bpy.types.Object:
    """A warm sun 35° above the horizon."""
    light = bpy.data.lights.get(f"{PREFIX}Sun") or bpy.data.lights.new(f"{PREFIX}Sun", "SUN")
    light.energy = 4.0
    light.color = (1.0, 0.95, 0.88)
    light.angle = math.radians(1.0)
    ob = collections.ensure_object(scene, "Lights", "sun", f"{PREFIX}Sun", light)
    ob.rotation_euler = (math.radians(55.0), 0.0, math.radians(35.0))
    return ob


def build_world(scene: bpy.types.Scene) -> None:
    """Give the scene a plain sky-blue world when it has none (never replaces the user's)."""
    if scene.world is not None:
        return
    world = bpy.data.worlds.get(f"{PREFIX}World") or bpy.data.worlds.new(f"{PREFIX}World")
    background = world.node_tree.nodes.get("Background")
    if background is not None:
        background.inputs["Color"].default_value = (0.45, 0.62, 0.85, 1.0)
        background.inputs["Strength"].default_value = 1.0
    scene.world = world


def build_sea(scene: bpy.types.Scene, maps: TerrainMaps) -> bpy.types.Object:
    """A flat sea plane at z = 0 reaching well past the map, so the horizon is water."""
    from .materials import ensure_material

    half = maps.params.extent * 2.0
    me = bpy.data.meshes.get(f"{PREFIX}Sea")
    if me is None:
        me = bpy.data.meshes.new(f"{PREFIX}Sea")
        me.from_pydata(
            [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [], [(0, 1, 2, 3)], shade_flat=False
        )
    ob = collections.ensure_object(scene, "Water", "sea", f"{PREFIX}Sea", me)
    ob.scale = (half, half, 1.0)
    mat = ensure_material("water")
    if not me.materials:
        me.materials.append(mat)
    return ob
