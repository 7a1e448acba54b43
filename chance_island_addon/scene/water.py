"""The sea: a grid around and through the island, displaced by animated waves.

Geometry nodes (``CI Sea Waves``) move the vertices with the scene time, so the waves play
in a saved .blend with no driver; the material (``CI Water``) mixes two scrolling normal
maps 70 % / 30 %, colours the water by its depth over the terrain (a packed image of the
heightmap), lays foam along the shore (within ``foam_depth`` of the waterline, a lace that
drifts with the ripples) and reflects the sky with the Principled BSDF's Fresnel.
"""

from __future__ import annotations

import bpy
import numpy as np

from .. import compat
from ..core.terrain import TerrainMaps
from ..core.water import FAR_SEA, NORMAL_SCROLL, WaterParams, far_sea_rings
from . import collections, images, terrain_mesh
from .collections import PREFIX
from .materials import ensure_material

ROLE = "sea"
FAR_ROLE = "sea_far"
MODIFIER = "CI Sea Waves"
SEA_SCALE = 3.0
"""Half-width of the sea in map extents: far enough that the camera sees water to the horizon."""


def sea_axis(resolution: int, extent: float) -> np.ndarray:
    """Vertex coordinates along one side of the sea grid, dense at the island.

    ``x = R * (0.2 u + 0.8 u^3)`` for ``u`` in [-1, 1] and ``R = SEA_SCALE * extent``:
    the spacing at the centre is a fifth of a uniform grid's, and grows towards the far
    sea, where the camera sees the waves only as a texture.
    """
    u = np.linspace(-1.0, 1.0, resolution)
    return (SEA_SCALE * extent * (0.2 * u + 0.8 * u**3)).astype(np.float32)


def _sea_mesh(resolution: int, extent: float) -> bpy.types.Mesh:
    name = f"{PREFIX}Sea"
    me = bpy.data.meshes.get(name)
    key = f"{resolution} {extent}"
    if me is not None and me.get("ci_sea") == key:
        return me
    new = terrain_mesh.build_grid_mesh(f"{name} new", resolution)
    axis = sea_axis(resolution, extent)
    xx, yy = np.meshgrid(axis, axis)
    co = np.stack([xx, yy, np.zeros_like(xx)], axis=-1).astype(np.float32)
    new.attributes["position"].data.foreach_set("vector", co.ravel())
    new.update()
    if me is not None:
        # Rename the old one out of the way; ensure_object frees it once swapped out.
        me.name = f"{name} old"
    new.name = name
    new["ci_sea"] = key
    return new


def far_reach(extent: float) -> float:
    """Radius of the far-field sea (metres): the camera's far clip must reach it."""
    return FAR_SEA * extent


def _far_sea_mesh(extent: float) -> bpy.types.Mesh:
    """The flat far-field ring around the sea grid, out to :func:`far_reach`."""
    name = f"{PREFIX}Sea Far"
    key = f"{extent}"
    me = bpy.data.meshes.get(name)
    if me is not None and me.get("ci_sea_far") == key:
        return me
    verts, quads = far_sea_rings(SEA_SCALE * extent, far_reach(extent))
    new = bpy.data.meshes.new(f"{name} new")
    new.from_pydata(verts.tolist(), [], quads.tolist())
    # The water material's two normal-map coordinates (the grid's modifier writes them,
    # scrolling); here fixed: seen from this far, mip-mapping and samples average them.
    for (tile, _), attr in zip(NORMAL_SCROLL, ("ci_uv_a", "ci_uv_b"), strict=True):
        uv = new.attributes.new(attr, "FLOAT_VECTOR", "POINT")
        uv.data.foreach_set("vector", (verts / tile).astype(np.float32).ravel())
    new.shade_smooth()
    if me is not None:
        me.name = f"{name} old"
    new.name = name
    new["ci_sea_far"] = key
    return new


def build_water(
    scene: bpy.types.Scene, params: WaterParams, maps: TerrainMaps
) -> bpy.types.Object | None:
    """Create or update the sea object, its waves modifier and its material.

    Parameters
    ----------
    scene:
        Target scene.
    params:
        Water settings (``enabled`` False removes the sea).
    maps:
        The island's heightmap (sea size and depth colours).
    """
    from .. import nodes

    extent = maps.params.extent
    if not params.enabled:
        for role in (ROLE, FAR_ROLE):
            ob = collections.find_object(scene, role)
            if ob is not None:
                me = ob.data
                bpy.data.objects.remove(ob)
                collections.free_if_unused(me)
        return None
    images.ensure_normal_maps()
    images.ensure_depth_image(maps)
    me = _sea_mesh(params.resolution, extent)
    ob = collections.ensure_object(scene, "Water", ROLE, f"{PREFIX}Sea", me)
    ob.location = (0.0, 0.0, 0.0)
    ob.scale = (1.0, 1.0, 1.0)
    ob["ci_extent"] = float(extent)
    mat = ensure_material("water")
    if not me.materials:
        me.materials.append(mat)
    elif me.materials[0] is not mat:
        me.materials[0] = mat
    group = nodes.build_group(MODIFIER)
    mod = ob.modifiers.get(MODIFIER)
    if mod is None:
        mod = ob.modifiers.new(MODIFIER, "NODES")
        # Waves first: the lighting step (added later) must see the displaced surface.
        ob.modifiers.move(len(ob.modifiers) - 1, 0)
    mod.node_group = group
    # The sea beyond the grid, to the horizon: flat, few vertices, the same material.
    far = collections.ensure_object(
        scene, "Water", FAR_ROLE, f"{PREFIX}Sea Far", _far_sea_mesh(extent)
    )
    far["ci_extent"] = float(extent)
    if not far.data.materials:
        far.data.materials.append(mat)
    elif far.data.materials[0] is not mat:
        far.data.materials[0] = mat
    apply_water(scene, params)
    return ob


def _socket(group: bpy.types.NodeTree, name: str) -> str:
    return group.interface.items_tree[name].identifier


def apply_water(scene: bpy.types.Scene, params: WaterParams) -> None:
    """Push the live water settings into the modifier and the material."""
    ob = collections.find_object(scene, ROLE)
    if ob is None:
        return
    mod = ob.modifiers.get(MODIFIER)
    if mod is not None and mod.node_group is not None:
        g = mod.node_group
        for name, value in (
            ("Wave Height", params.wave_height),
            ("Wave Speed", params.wave_speed),
            ("Ripple Speed", params.ripple_speed),
        ):
            compat.set_modifier_input(mod, _socket(g, name), float(value))
    mat = ob.data.materials[0] if ob.data.materials else None
    if mat is not None and mat.node_tree is not None:
        nt = mat.node_tree.nodes
        for key in ("normal_a", "normal_b"):
            nt[key].inputs["Strength"].default_value = params.normal_strength
        nt["deep"].outputs[0].default_value = (*params.deep_colour, 1.0)
        nt["shallow"].outputs[0].default_value = (*params.shallow_colour, 1.0)
        nt["shallow_depth"].outputs[0].default_value = params.shallow_depth
        nt["foam_strength"].outputs[0].default_value = params.foam
        nt["foam_depth"].outputs[0].default_value = params.foam_depth
    ob.update_tag()
