"""Scattered rocks and bushes: numpy points, frustum-culled, instanced by geometry nodes.

The points (``core.scatter.scatter_points``) are culled against the camera's frusta
over the rendered frames (``scene/culling.py``) *before* they are written, so props
the camera never sees are never generated. What is written is a vertex-only mesh with
point attributes ``kind``, ``rotation`` and ``scale``; the ``CI Scatter Instances``
geometry-nodes group puts a rock or bush prototype on each point.
"""

from __future__ import annotations

import bpy
import numpy as np

from .. import compat, nodes
from ..core import scatter as core_scatter
from ..core.island import IslandParams
from ..core.terrain import TerrainMaps, TerrainParams
from . import collections
from .collections import PREFIX
from .hierarchy import mesh_from_arrays

PART = "Scatter"
ROLE = "scatter"
PROTO_ROLES = {"rock": "scatter_rock", "bush": "scatter_bush"}
GROUP = "CI Scatter Instances"
MATERIALS = {
    "rock": (f"{PREFIX}Scatter Rock", "CI Scatter Rock"),
    "bush": (f"{PREFIX}Scatter Bush", "CI Scatter Bush"),
}
SETTINGS_KEYS = ("density", "rock_size", "bush_size")


def _material(kind: str) -> bpy.types.Material:
    name, spec = MATERIALS[kind]
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    nodes.build_material(spec, mat)
    return mat


def _prototype(scene: bpy.types.Scene, kind: str) -> bpy.types.Object:
    verts, faces = core_scatter.rock_mesh() if kind == "rock" else core_scatter.bush_mesh()
    me = mesh_from_arrays(f"{PREFIX}Scatter {kind.title()}", verts, faces, _material(kind))
    ob = collections.ensure_object(
        scene, PART, PROTO_ROLES[kind], f"{PREFIX}Scatter {kind.title()}", me
    )
    # The prototype itself stays out of the picture: only its instances render.
    ob.hide_render = True
    ob.hide_viewport = False
    ob.location = (0.0, 0.0, 0.0)
    ob.display_type = "BOUNDS"
    return ob


def build_scatter(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> None:
    """Create the scatter object (all points; culling trims them later) or remove it.

    The settings used are stored on the object, so :func:`write_points` can
    regenerate the same candidates when the rendered frames change.
    """
    p = params.scatter
    if not p.enabled:
        remove_scatter(scene)
        return
    me = bpy.data.meshes.get(f"{PREFIX}Scatter Points") or bpy.data.meshes.new(
        f"{PREFIX}Scatter Points"
    )
    ob = collections.ensure_object(scene, PART, ROLE, f"{PREFIX}Scatter", me)
    for key in SETTINGS_KEYS:
        ob[f"ci_{key}"] = float(getattr(p, key))
    ob["ci_seed"] = int(params.terrain.seed)
    rock = _prototype(scene, "rock")
    bush = _prototype(scene, "bush")
    group = nodes.build_group(GROUP)
    mod = ob.modifiers.get("CI Scatter") or ob.modifiers.new("CI Scatter", "NODES")
    mod.node_group = group
    items = group.interface.items_tree
    compat.set_modifier_input(mod, items["Rock"].identifier, rock)
    compat.set_modifier_input(mod, items["Bush"].identifier, bush)
    write_points(ob, candidates(scene, maps))


def candidates(
    scene: bpy.types.Scene, maps: TerrainMaps | None = None
) -> core_scatter.ScatterPoints:
    """All scatter points before culling, from the settings stored on the scatter object.

    Without ``maps`` the terrain is read back from the terrain mesh's point attributes
    (``height``, ``slope``, ``land``), so re-culling for other frames needs no
    regeneration.
    """
    ob = collections.find_object(scene, ROLE)
    p = core_scatter.ScatterParams(**{k: float(ob[f"ci_{k}"]) for k in SETTINGS_KEYS})
    if maps is None:
        maps = maps_from_terrain(scene)
    return core_scatter.scatter_points(maps, p, int(ob["ci_seed"]))


def maps_from_terrain(scene: bpy.types.Scene) -> TerrainMaps:
    """The terrain maps the scatter needs, read back from the terrain object."""
    terrain = collections.find_object(scene, "terrain")
    me = terrain.data
    n = int(round(len(me.vertices) ** 0.5))
    arrays = {}
    for name in ("height", "slope", "land", "mountain", "coast_distance"):
        buf = np.empty(n * n, dtype=np.float32)
        me.attributes[name].data.foreach_get("value", buf)
        arrays[name] = buf.reshape(n, n)
    tp = TerrainParams(size=n, extent=float(terrain["ci_extent"]))
    return TerrainMaps(
        params=tp,
        heights=arrays["height"],
        slope=arrays["slope"],
        land=arrays["land"],
        mountain=arrays["mountain"],
        coast_distance=arrays["coast_distance"],
    )


def write_points(ob: bpy.types.Object, pts: core_scatter.ScatterPoints) -> None:
    """Replace the scatter mesh's points with ``pts`` (vertices plus attributes)."""
    me = ob.data
    me.clear_geometry()
    n = len(pts)
    me.vertices.add(n)
    if n:
        me.attributes["position"].data.foreach_set("vector", pts.positions.ravel())
    for name, dtype, values, field in (
        ("kind", "INT", pts.kind, "value"),
        ("rotation", "FLOAT_VECTOR", pts.rotation, "vector"),
        ("scale", "FLOAT", pts.scale, "value"),
    ):
        attr = me.attributes.get(name) or me.attributes.new(name, dtype, "POINT")
        if n:
            attr.data.foreach_set(field, np.ascontiguousarray(values).ravel())
    me.update()
    ob["ci_instances"] = n
    ob.update_tag()


def remove_scatter(scene: bpy.types.Scene) -> None:
    """Remove the scatter object, its prototypes and their data."""
    for role in (ROLE, *PROTO_ROLES.values()):
        ob = collections.find_object(scene, role)
        if ob is None:
            continue
        data = ob.data
        bpy.data.objects.remove(ob)
        collections.free_if_unused(data)
    for name, _ in MATERIALS.values():
        collections.free_if_unused(bpy.data.materials.get(name))
    group = bpy.data.node_groups.get(GROUP)
    if group is not None and group.users == 0:
        bpy.data.node_groups.remove(group)
