"""Rain drops (seed 4.7): a geometry-nodes object in its own view layer.

The drops are made by the ``CI Rain Drops`` group (``node_groups/ci_rain_drops.json``)
on an empty mesh: streaks in a box around the scene's active camera, falling with the
scene time, each a quad turned to face the camera, shaded by ``CI Rain`` (alpha 0 at
the edges, 1 in the middle). With ``RainParams.cull`` only the drops inside the
camera's view frustum (widened by ``cull_margin`` and half a streak) are made: the
group deletes the others before it builds the quads. They live in the island's
"Rain" collection, which is

- excluded from every other view layer (the beauty render never sees a drop), and
- the only visible collection of the ``CI Rain`` view layer: there every other
  collection is a holdout (the island occludes the rain and renders black) and the
  world is overridden by a black one, so the layer's image *is* the drop strength.

The compositor (``scene/compositor.py``) combines that layer with the scene. With rain
off the layer is disabled (``use = False``) and no node reads it, so it costs nothing.
"""

from __future__ import annotations

import bpy

from .. import compat
from ..core.rain import RainParams, drop_count
from . import collections
from .collections import PREFIX
from .drivers import set_driver

LAYER_NAME = f"{PREFIX}Rain"
PART = "Rain"
ROLE = "rain"
GROUP_SPEC = "CI Rain Drops"
MATERIAL_SPEC = "CI Rain"
VOID_SPEC = "CI Rain Void"
MODIFIER = "CI Rain Drops"


def rain_layer(scene: bpy.types.Scene, create: bool = True) -> bpy.types.ViewLayer | None:
    """The scene's rain view layer (made on demand)."""
    layer = scene.view_layers.get(LAYER_NAME)
    if layer is None and create:
        layer = scene.view_layers.new(LAYER_NAME)
        layer.use = False
    return layer


def main_layers(scene: bpy.types.Scene) -> list[bpy.types.ViewLayer]:
    """Every view layer of the scene except ours (the user's beauty layers)."""
    return [vl for vl in scene.view_layers if vl.name != LAYER_NAME]


def _layer_child(layer_coll: bpy.types.LayerCollection, coll: bpy.types.Collection):
    for child in layer_coll.children:
        if child.collection == coll:
            return child
        found = _layer_child(child, coll)
        if found is not None:
            return found
    return None


def build_rain(scene: bpy.types.Scene, rain: RainParams, seed: int) -> bpy.types.Object:
    """Create or update the rain object, its collection and the rain view layer.

    Parameters
    ----------
    scene:
        The island's scene.
    rain:
        Rain settings.
    seed:
        Random seed of the drop positions (the island's seed, so renders repeat).

    Returns
    -------
    bpy.types.Object
        The rain object (role ``"rain"``).
    """
    from .. import nodes

    material = nodes.build_material(MATERIAL_SPEC)
    # Blended: EEVEE draws the soft alpha without dither noise at low sample counts.
    material.surface_render_method = "BLENDED"
    group = nodes.build_group(GROUP_SPEC)
    me = bpy.data.meshes.get(f"{PREFIX}Rain") or bpy.data.meshes.new(f"{PREFIX}Rain")
    ob = collections.ensure_object(scene, PART, ROLE, f"{PREFIX}Rain", me)
    mod = ob.modifiers.get(MODIFIER) or ob.modifiers.new(MODIFIER, "NODES")
    mod.node_group = group
    _set_inputs(ob, rain, seed)
    _setup_layers(scene, rain)
    return ob


def _set_inputs(ob: bpy.types.Object, rain: RainParams, seed: int) -> None:
    mod = ob.modifiers[MODIFIER]
    items = mod.node_group.interface.items_tree
    values = {
        "Count": drop_count(rain) if rain.enabled else 0,
        "Seed": int(seed) % (2**31 - 1),
        "Radius": rain.radius,
        "Speed": rain.speed,
        "Length": rain.drop_length,
        "Width": rain.drop_width,
        "Material": bpy.data.materials.get(MATERIAL_SPEC),
        "Min Pixels": rain.min_pixels,
        **_cull_inputs(ob, rain),
    }
    for name, value in values.items():
        compat.set_modifier_input(mod, items[name].identifier, value)
    _drive_pixel_tangent(ob, mod, items["Pixel Tan"].identifier)
    # A modifier input change is only seen after a tag (BLENDER5.md §4).
    ob.update_tag()


def _cull_inputs(ob: bpy.types.Object, rain: RainParams) -> dict[str, object]:
    """The group's culling inputs: switch, margin and the camera's half-angle tangents.

    The tangents come from the frame of the scene camera as it renders (render aspect,
    sensor fit and shift included: the largest corner offset over the frame's depth).
    Without a perspective camera nothing is culled.
    """
    scene = ob.users_scene[0] if ob.users_scene else bpy.context.scene
    cam = scene.camera
    if not rain.cull or cam is None or cam.type != "CAMERA" or cam.data.type != "PERSP":
        return {"Cull": False}
    frame = cam.data.view_frame(scene=scene)
    depth = max(abs(v.z) for v in frame)
    return {
        "Cull": True,
        "Tan X": max(abs(v.x) for v in frame) / depth,
        "Tan Y": max(abs(v.y) for v in frame) / depth,
        "Margin": rain.cull_margin,
    }


def _drive_pixel_tangent(ob: bpy.types.Object, mod, identifier: str) -> None:
    """Drive the group's Pixel Tan by the render width: ``2 tan(fov_x / 2) / pixels``.

    A driver on the scene's resolution, so the drops keep their width in pixels when the
    resolution changes after the build (and in a saved .blend, without Python).
    """
    scene = ob.users_scene[0] if ob.users_scene else bpy.context.scene
    cam = scene.camera
    tan_x = 0.4663
    if cam is not None and cam.type == "CAMERA" and cam.data.type == "PERSP":
        frame = cam.data.view_frame(scene=scene)
        tan_x = max(abs(v.x) for v in frame) / max(abs(v.z) for v in frame)
    span = f"{2.0 * tan_x:.6g}"
    set_driver(
        ob,
        compat.modifier_input_path(mod, identifier),
        -1,
        f"{span}/max(rx*pct/100,1)",
        variables=[
            ("rx", scene, "render.resolution_x"),
            ("pct", scene, "render.resolution_percentage"),
        ],
    )


def _setup_layers(scene: bpy.types.Scene, rain: RainParams) -> None:
    from .. import nodes

    rain_coll = collections.part_collection(scene, PART)
    for vl in main_layers(scene):
        lc = _layer_child(vl.layer_collection, rain_coll)
        if lc is not None:
            lc.exclude = True
    layer = rain_layer(scene)
    layer.use = rain.enabled
    void = bpy.data.worlds.get(f"{PREFIX}Rain Void") or bpy.data.worlds.new(f"{PREFIX}Rain Void")
    void = nodes.build_world(VOID_SPEC, void)
    layer.world_override = void
    root = collections.island_root(scene)
    # Everything but the rain occludes it: holdout (black, alpha 0), never excluded.
    for lc in layer.layer_collection.children:
        lc.exclude = False
        lc.holdout = lc.collection != root
    root_lc = _layer_child(layer.layer_collection, root)
    for lc in root_lc.children:
        lc.exclude = False
        lc.holdout = lc.collection != rain_coll


def apply_rain(scene: bpy.types.Scene, rain: RainParams, seed: int) -> None:
    """Live update: new drop settings and layer switch, without regenerating."""
    ob = collections.find_object(scene, ROLE)
    if ob is None or MODIFIER not in ob.modifiers:
        build_rain(scene, rain, seed)
        return
    _set_inputs(ob, rain, seed)
    _setup_layers(scene, rain)


def remove_rain_layer(scene: bpy.types.Scene) -> None:
    """Delete the rain view layer and its black world (the object goes with the island)."""
    layer = rain_layer(scene, create=False)
    if layer is not None:
        layer.world_override = None
        scene.view_layers.remove(layer)
    void = bpy.data.worlds.get(f"{PREFIX}Rain Void")
    if void is not None and void.users == 0:
        bpy.data.worlds.remove(void)
