"""A lighter terrain in the 3D viewport for large islands, every vertex in renders.

A 4096² island is 16.8 million vertices: the viewport redraws all of them on every
orbit. Above the render settings' ``viewport_resolution`` (vertices per side) the terrain
gets a geometry-nodes modifier (``CI Terrain Viewport``) that is on in the viewport and
off in renders and replaces the mesh by a coarser copy: a grid through every k-th vertex
(the last row and column always included, so the coast and the edges stay where they
are) carrying every point attribute of the full mesh sampled there, so the materials,
the cover and the lighting read the same attributes. The copy is a mesh of its own on an
object that is in no collection (only the modifier uses it); the modifier's Object Info
brings it in.

Why not a Decimate modifier: its Un-Subdivide took 2 s at 1024² and 38 s at 4096² per
evaluation, and its Collapse is slower still; the strided copy costs one pass over the
attributes when the island is built.
"""

from __future__ import annotations

import bpy
import numpy as np

from .. import compat, nodes
from . import collections, terrain, terrain_mesh

GROUP = "CI Terrain Viewport"
MODIFIER = "CI Terrain Viewport"
PROXY_KEY = "ci_viewport_proxy"
"""Custom property of the terrain object holding its viewport copy."""
LIMIT_KEY = "ci_viewport_resolution"
"""Custom property of the terrain object: the Viewport Resolution its copy was made for."""

# Attribute data types → (foreach name, components).
_TYPES = {
    "FLOAT": ("value", 1),
    "INT": ("value", 1),
    "BOOLEAN": ("value", 1),
    "INT8": ("value", 1),
    "FLOAT_VECTOR": ("vector", 3),
    "FLOAT2": ("vector", 2),
    "FLOAT_COLOR": ("color", 4),
    "BYTE_COLOR": ("color", 4),
}
_DTYPES = {"INT": np.int32, "BOOLEAN": bool, "INT8": np.int8}


def strided_indices(n: int, limit: int) -> np.ndarray:
    """Rows (and columns) of an ``n``-vertex side kept for at most ``limit`` per side.

    Every k-th index from 0, plus the last one, so the grid spans the whole island.
    """
    step = -(-(n - 1) // (limit - 1))  # ceil((n - 1) / (limit - 1))
    idx = np.arange(0, n, step, dtype=np.int64)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def _remove(ob: bpy.types.Object) -> None:
    mod = ob.modifiers.get(MODIFIER)
    if mod is not None:
        ob.modifiers.remove(mod)
    proxy = ob.get(PROXY_KEY)
    if isinstance(proxy, bpy.types.Object):
        del ob[PROXY_KEY]
        data = proxy.data
        bpy.data.objects.remove(proxy)
        if data is not None and data.users == 0:
            bpy.data.meshes.remove(data)


def _proxy_mesh(me: bpy.types.Mesh, n: int, idx: np.ndarray) -> bpy.types.Mesh:
    m = len(idx)
    name = f"{me.name} Viewport"
    proxy = terrain_mesh.build_grid_mesh(name, m)
    take = (idx[:, None] * n + idx[None, :]).ravel()
    for attr in me.attributes:
        if attr.domain != "POINT" or attr.name.startswith(".") or attr.data_type not in _TYPES:
            continue
        key, k = _TYPES[attr.data_type]
        values = np.empty(n * n * k, dtype=_DTYPES.get(attr.data_type, np.float32))
        attr.data.foreach_get(key, values)
        sampled = np.ascontiguousarray(values.reshape(n * n, k)[take]).ravel()
        target = proxy.attributes.get(attr.name)
        if target is None:
            target = proxy.attributes.new(attr.name, attr.data_type, "POINT")
        target.data.foreach_set(key, sampled)
    for mat in me.materials:
        proxy.materials.append(mat)
    proxy.update()
    return proxy


def update_viewport_terrain(
    scene: bpy.types.Scene, limit: int, rebuild: bool = True
) -> int | None:
    """Give the island's terrain a viewport copy of at most ``limit`` vertices per side.

    Parameters
    ----------
    scene:
        The island's scene.
    limit:
        Vertices per side; 0, or a terrain no larger, shows the full mesh (the copy and
        the modifier are removed).
    rebuild:
        Make the copy anew (the mesh changed); False keeps a copy made for the same
        ``limit`` (another render setting changed).

    Returns
    -------
    int or None
        Vertices per side the viewport shows, or None without a terrain.
    """
    ob = collections.find_object(scene, terrain.ROLE)
    if ob is None or ob.data is None:
        return None
    me = ob.data
    n = int(me.get(terrain_mesh.GRID_KEY, 0))
    if not rebuild and ob.get(LIMIT_KEY) == limit:
        proxy = ob.get(PROXY_KEY)
        if not isinstance(proxy, bpy.types.Object):
            return n
        return int(proxy.data.get(terrain_mesh.GRID_KEY, 0))
    _remove(ob)
    ob[LIMIT_KEY] = limit
    if limit <= 0 or n <= limit:
        return n
    idx = strided_indices(n, limit)
    proxy_me = _proxy_mesh(me, n, idx)
    proxy = bpy.data.objects.new(f"{collections.PREFIX}Terrain Viewport", proxy_me)
    ob[PROXY_KEY] = proxy
    group = nodes.build_group(GROUP)
    mod = ob.modifiers.new(MODIFIER, "NODES")
    mod.node_group = group
    mod.show_render = False
    compat.set_modifier_input(mod, group.interface.items_tree["Proxy"].identifier, proxy)
    # First in the stack: the lighting's per-vertex pass then runs on the lighter copy.
    ob.modifiers.move(ob.modifiers.find(MODIFIER), 0)
    return len(idx)
