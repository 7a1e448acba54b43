"""The camera, framed from the terrain's bounds (never from fixed coordinates).

The sun, world and sea that used to live here are built by ``sky.py`` and ``water.py``.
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


def build_camera(scene: bpy.types.Scene, maps: TerrainMaps) -> bpy.types.Object:
    """A camera that frames the whole island from 30° above the horizon, from the south."""
    cam_data = bpy.data.cameras.get(f"{PREFIX}Camera") or bpy.data.cameras.new(f"{PREFIX}Camera")
    cam_data.lens = 35.0
    ob = collections.ensure_object(scene, "Camera", "camera", f"{PREFIX}Camera", cam_data)
    centre, radius = land_bounds(maps)
    # The narrower field of view decides the distance at which the bounding sphere fits.
    aspect = scene.render.resolution_x / max(scene.render.resolution_y, 1)
    fov_x = 2.0 * math.atan(cam_data.sensor_width / (2.0 * cam_data.lens))
    fov_y = 2.0 * math.atan(math.tan(fov_x / 2.0) / aspect) if aspect >= 1 else fov_x
    fov = min(fov_x, fov_y)
    distance = radius / math.sin(fov / 2.0) * 0.95
    elevation = math.radians(30.0)
    offset = Vector((0.0, -math.cos(elevation), math.sin(elevation))) * distance
    ob.location = centre + offset
    ob.rotation_euler = (-offset).to_track_quat("-Z", "Y").to_euler()
    cam_data.clip_start = max(distance / 1000.0, 0.01)
    cam_data.clip_end = distance + maps.params.extent * 3.0
    if scene.camera is None or scene.camera.get(collections.ROLE_KEY):
        scene.camera = ob
    return ob
