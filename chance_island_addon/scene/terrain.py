"""The terrain object: mesh from the heightmap, its attributes and its material."""

from __future__ import annotations

import time
from collections.abc import Callable

import bpy
import numpy as np

from ..core.terrain import TerrainMaps
from . import collections, terrain_mesh
from .materials import ensure_material

ROLE = "terrain"


def point_data(maps: TerrainMaps) -> dict[str, np.ndarray]:
    """The per-vertex attributes the terrain mesh carries, by attribute name."""
    out = {}
    for name, field in terrain_mesh.POINT_ATTRIBUTES.items():
        values = getattr(maps, field)
        if values is not None:  # flow and sediment are unknown for maps read back
            out[name] = values
    return out


def build_terrain(
    scene: bpy.types.Scene,
    maps: TerrainMaps,
    extra: dict[str, np.ndarray] | Callable[[], dict[str, np.ndarray]] | None = None,
) -> tuple[bpy.types.Object, float]:
    """Create or update the terrain object of ``scene`` from ``maps``.

    An existing terrain mesh of the same size is rewritten in place (positions and point
    attributes only), so regenerating at the same size does not rebuild topology.

    Parameters
    ----------
    scene:
        Target scene.
    maps:
        Generated heightmap and derived maps.
    extra:
        Further point attributes by name (land cover and wet ground, ``scene/rivers.py``),
        or a function giving them: called once the heightmap's own are written (the
        command line's worker may still be computing them meanwhile).

    Returns
    -------
    (bpy.types.Object, float)
        The terrain object and the seconds spent writing the mesh.
    """
    n = maps.params.size
    t0 = time.perf_counter()
    ob = collections.find_object(scene, ROLE)
    me = ob.data if ob is not None else None
    if not terrain_mesh.matches_grid(me, n):
        me = terrain_mesh.build_grid_mesh(f"{collections.PREFIX}Terrain", n, prepared=True)
    terrain_mesh.write_heights(me, maps.heights, maps.params.extent, point_data(maps), extra)
    seconds = time.perf_counter() - t0
    ob = collections.ensure_object(scene, "Terrain", ROLE, f"{collections.PREFIX}Terrain", me)
    mat = ensure_material("terrain")
    if not me.materials:
        me.materials.append(mat)
    elif me.materials[0] is not mat:
        me.materials[0] = mat
    ob["ci_extent"] = maps.params.extent
    ob["ci_height_max"] = float(maps.heights.max())
    # The material limits sand to the beach: coast distance over this width.
    ob["ci_beach_width"] = float(maps.params.beach_width)
    return ob, seconds
