"""Rivers and lakes as one water mesh, and the land-cover maps the terrain mesh carries.

The numpy work is in ``core/rivers.py`` (where the water is, at what level, wet banks) and
``core/landcover.py`` (rock, scree, forest). Both are computed once per build
(:func:`waters`) and shared: the terrain mesh stores ``rock``, ``scree``, ``forest`` and
``wet`` as point attributes (the terrain material and the scatter read them), and this
module writes the water surface: the faces of the terrain's grid whose four corners are
under water, at the water level, with ``ci_depth`` (water over the ground) and ``ci_lake``
point attributes for the ``CI River`` material.
"""

from __future__ import annotations

from collections.abc import Callable

import bpy
import numpy as np

from ..core.island import IslandParams
from ..core.landcover import LandCover, cover_layers, waters_and_cover
from ..core.raster import dilate
from ..core.rivers import RiverMaps
from ..core.terrain import TerrainMaps
from . import collections
from .materials import named_material

ROLE = "rivers"
PART = "Rivers"
MATERIAL = (f"{collections.PREFIX}River", "CI River")
COVER_ATTRIBUTES = ("rock", "scree", "forest", "wet")
"""Point attributes of the terrain mesh written from :func:`waters`."""

_LAST: list = []
"""``[maps, rivers params, cover params, (RiverMaps, LandCover)]`` of the latest build."""


def waters(maps: TerrainMaps, params: IslandParams) -> tuple[RiverMaps, LandCover]:
    """Rivers, lakes and land cover of ``maps`` (computed once per build, then reused).

    Parameters
    ----------
    maps:
        The island's terrain.
    params:
        The island's settings (``rivers`` and ``cover`` parts).

    Returns
    -------
    (RiverMaps, LandCover)
    """
    if _LAST and _LAST[0] is maps and _LAST[1] == params.rivers and _LAST[2] == params.cover:
        if not callable(_LAST[3]):
            return _LAST[3]
        result = _LAST[3]()  # being computed elsewhere: wait for it (None: compute here)
        if result is not None:
            _LAST[3] = result
            return result
    result = waters_and_cover(maps, params.rivers, params.cover)
    _LAST[:] = [maps, params.rivers, params.cover, result]
    return result


def prime(
    maps: TerrainMaps,
    params: IslandParams,
    result: tuple[RiverMaps, LandCover] | Callable[[], tuple[RiverMaps, LandCover] | None],
) -> None:
    """Hand :func:`waters` a result computed elsewhere (the command line's worker process).

    Parameters
    ----------
    maps:
        The terrain the result was computed from (the build must use this very object).
    params:
        The island's settings it was computed with.
    result:
        What :func:`~..core.landcover.waters_and_cover` returned for them, or a function
        returning it once it is there (called when first needed; None: computed here).
    """
    _LAST[:] = [maps, params.rivers, params.cover, result]


def built_cover(maps: TerrainMaps) -> dict[str, np.ndarray] | None:
    """The land cover and wet ground of the latest :func:`waters` when it was of this very
    ``maps`` (what :func:`terrain_attributes` gave the terrain mesh), else None."""
    if not _LAST or _LAST[0] is not maps or callable(_LAST[3]):
        return None
    return cover_layers(*_LAST[3])


def terrain_attributes(maps: TerrainMaps, params: IslandParams) -> dict[str, np.ndarray]:
    """The land-cover and wet-ground point attributes of the terrain mesh, by name.

    Those of :func:`~..core.landcover.cover_layers` (what the scatter reads back) and the
    ``snow`` the terrain material shows.
    """
    rivers, cover = waters(maps, params)
    layers = cover_layers(rivers, cover)
    if cover.snow is not None:
        layers["snow"] = cover.snow
    return layers


def water_faces(rivers: RiverMaps, heights: np.ndarray) -> np.ndarray:
    """Grid faces of the water surface as ``(f, 4)`` vertex indices (row-major grid).

    A face is kept when all four corners are water vertices and at least one corner's
    ground lies below the water level (faces entirely under the banks never show).
    """
    n = heights.shape[0]
    w = rivers.water
    quad = w[:-1, :-1] & w[:-1, 1:] & w[1:, 1:] & w[1:, :-1]
    level = np.where(w, rivers.level, -np.inf)
    wet = level > heights
    quad &= wet[:-1, :-1] | wet[:-1, 1:] | wet[1:, 1:] | wet[1:, :-1]
    iy, ix = np.nonzero(quad)
    v0 = iy * n + ix
    return np.column_stack([v0, v0 + 1, v0 + n + 1, v0 + n]).astype(np.int64)


def remove_rivers(scene: bpy.types.Scene) -> None:
    """Delete the river object, its mesh, its material and its collection when unused."""
    ob = collections.find_object(scene, ROLE)
    if ob is None:
        return
    me = ob.data
    materials = list(me.materials) if me is not None else []
    users = list(ob.users_collection)
    bpy.data.objects.remove(ob)
    collections.free_if_unused(me)
    for mat in materials:
        collections.free_if_unused(mat)
    for coll in users:
        if coll.get("ci_part") == PART and not coll.objects and not coll.children:
            bpy.data.collections.remove(coll)


def build_rivers(
    scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps
) -> bpy.types.Object | None:
    """Create or replace the rivers-and-lakes object (removed when off).

    An island without a river or lake still gets the object, with an empty mesh, so the
    island's data is the same from seed to seed.

    Parameters
    ----------
    scene:
        Target scene.
    params:
        The island's settings.
    maps:
        The island's terrain.

    Returns
    -------
    bpy.types.Object or None
    """
    rivers, _ = waters(maps, params)
    if not params.rivers.enabled:
        remove_rivers(scene)
        return None
    faces = water_faces(rivers, maps.heights)
    n = maps.heights.shape[0]
    used, inverse = np.unique(faces.reshape(-1), return_inverse=True)
    iy, ix = np.divmod(used, n)
    axis = (np.arange(n) * maps.cell_size - maps.params.extent / 2).astype(np.float64)
    level = rivers.level.reshape(-1)[used]
    co = np.column_stack([axis[ix], axis[iy], level]).astype(np.float32)
    old = collections.find_object(scene, ROLE)
    if old is not None and old.data is not None:
        # Out of the way of the new mesh's name; ensure_object frees it once swapped out.
        old.data.name = f"{collections.PREFIX}Rivers (old)"
    me = bpy.data.meshes.new(f"{collections.PREFIX}Rivers")
    me.from_pydata(co, [], inverse.reshape(-1, 4).tolist())
    me.validate()
    depth = (level - maps.heights.reshape(-1)[used]).astype(np.float32)
    lake = dilate(rivers.lake, 1).reshape(-1)[used]
    for name, values in (("ci_depth", depth), ("ci_lake", lake.astype(np.float32))):
        me.attributes.new(name, "FLOAT", "POINT").data.foreach_set("value", values)
    me.shade_smooth()
    me.materials.append(named_material(*MATERIAL))
    ob = collections.ensure_object(scene, PART, ROLE, f"{collections.PREFIX}Rivers", me)
    ob["ci_lakes"] = rivers.lakes
    return ob
