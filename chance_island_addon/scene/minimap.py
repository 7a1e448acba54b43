"""Minimap (seed figure 1e): a second scene that looks straight down on the island.

The scene ``CI Minimap <scene>`` links the island's Terrain and Water collections (no
copies), has an orthographic camera framing the whole map from above
and a red arrow marker that follows the main scene's camera with two constraints
(Copy Location without Z, Copy Rotation of Z only). Constraints need no Python, so a
saved .blend keeps the marker moving per frame without the add-on, and an animated
camera moves it on every frame. The compositor renders this scene with a second
Render Layers node and lays it into a corner (``CI Minimap Inset``).

A map must read at every hour, so it is lit on its own, never by the island's sky:
a neutral grey world (``CI Minimap World``) and a high sun from the south-west
(``CI Minimap Sun``) that shades the relief; the island's sun, moon and lamps are not
in it. Its mean brightness at golden hour and at noon is the same.

The main camera is looked up as ``scene.camera`` each time the settings are applied,
never by name.
"""

from __future__ import annotations

import math

import bpy

from ..core.post import MinimapParams
from . import collections
from .collections import PREFIX

SCENE_KEY = "ci_minimap_of"
LINKED_PARTS = ("Terrain", "Water")
MAP_WORLD_COLOUR = (0.45, 0.47, 0.5)
"""Background and ambient light of the map (a neutral grey, the same at every hour)."""
MAP_SUN = (3.0, (math.radians(35.0), 0.0, math.radians(-45.0)))
"""Strength and rotation of the map's own sun: 55 degrees high, from the south-west."""
MARKER_SPEC = "CI Minimap Marker"


def minimap_scene(scene: bpy.types.Scene, create: bool = True) -> bpy.types.Scene | None:
    """The minimap scene belonging to ``scene`` (made on demand)."""
    for sc in bpy.data.scenes:
        if sc.get(SCENE_KEY) == scene.name and sc is not scene:
            return sc
    if not create:
        return None
    sc = bpy.data.scenes.new(f"{PREFIX}Minimap {scene.name}")
    sc[SCENE_KEY] = scene.name
    return sc


def _marker_mesh() -> bpy.types.Mesh:
    me = bpy.data.meshes.get(f"{PREFIX}Minimap Marker")
    if me is None:
        me = bpy.data.meshes.new(f"{PREFIX}Minimap Marker")
        # An arrow pointing along +Y (the heading after Copy Rotation Z), unit size.
        verts = [(0.0, 1.0, 0.0), (-0.6, -0.6, 0.0), (0.0, -0.25, 0.0), (0.6, -0.6, 0.0)]
        me.from_pydata(verts, [], [(0, 1, 2), (0, 2, 3)], shade_flat=False)
    return me


def _object(mini: bpy.types.Scene, name: str, data) -> bpy.types.Object:
    ob = bpy.data.objects.get(name)
    if ob is None:
        ob = bpy.data.objects.new(name, data)
    if ob.name not in mini.collection.objects:
        mini.collection.objects.link(ob)
    return ob


def build_minimap(
    scene: bpy.types.Scene, minimap: MinimapParams, extent: float, top: float
) -> bpy.types.Scene | None:
    """Create or update the minimap scene; with the minimap off, remove it.

    Parameters
    ----------
    scene:
        The island's scene.
    minimap:
        Minimap settings.
    extent:
        Width of the map in metres (the camera frames it).
    top:
        Highest terrain point in metres (the camera and marker sit above it).

    Returns
    -------
    bpy.types.Scene or None
        The minimap scene, or None when the minimap is off.
    """
    if not minimap.enabled:
        remove_minimap(scene)
        return None
    from .. import nodes

    mini = minimap_scene(scene)
    for part in LINKED_PARTS:
        coll = collections.part_collection(scene, part)
        if coll.name not in mini.collection.children:
            mini.collection.children.link(coll)
    lights = collections.part_collection(scene, "Lights")  # maps made before their own sun
    if lights.name in mini.collection.children:
        mini.collection.children.unlink(lights)
    mini.world = _map_world()
    sun_data = bpy.data.lights.get(f"{PREFIX}Minimap Sun")
    if sun_data is None or sun_data.type != "SUN":
        sun_data = bpy.data.lights.new(f"{PREFIX}Minimap Sun", "SUN")
    sun_data.energy = MAP_SUN[0]
    sun_data.angle = math.radians(10.0)
    sun = _object(mini, f"{PREFIX}Minimap Sun", sun_data)
    sun.rotation_euler = MAP_SUN[1]
    _copy_render_settings(scene, mini)

    cam_data = bpy.data.cameras.get(f"{PREFIX}Minimap Camera") or bpy.data.cameras.new(
        f"{PREFIX}Minimap Camera"
    )
    cam_data.type = "ORTHO"
    cam_data.sensor_fit = "VERTICAL"  # the whole map fits the inset's height
    cam_data.ortho_scale = extent
    height = max(top, 1.0) * 2.0 + extent * 0.1
    cam_data.clip_start = 0.1
    cam_data.clip_end = height * 2.0 + extent
    cam = _object(mini, f"{PREFIX}Minimap Camera", cam_data)
    cam.location = (0.0, 0.0, height)
    cam.rotation_euler = (0.0, 0.0, 0.0)  # looks down -Z, +Y is up in the image
    mini.camera = cam

    marker = _object(mini, f"{PREFIX}Minimap Marker", _marker_mesh())
    material = nodes.build_material(MARKER_SPEC)
    if not marker.data.materials:
        marker.data.materials.append(material)
    size = extent * 0.06
    marker.scale = (size, size, 1.0)
    marker.location = (0.0, 0.0, max(top, 0.0) + extent * 0.02)
    _follow(marker, scene.camera, extent)
    return mini


def _map_world() -> bpy.types.World:
    """The map's own world: a flat neutral grey, lighting and background alike."""
    world = bpy.data.worlds.get(f"{PREFIX}Minimap World")
    if world is None:
        world = bpy.data.worlds.new(f"{PREFIX}Minimap World")
    world.color = MAP_WORLD_COLOUR
    tree = world.node_tree
    if tree is not None:
        bg = tree.nodes.get("Background")
        if bg is not None:
            bg.inputs["Color"].default_value = (*MAP_WORLD_COLOUR, 1.0)
            bg.inputs["Strength"].default_value = 1.0
    return world


def _follow(marker: bpy.types.Object, camera: bpy.types.Object | None, extent: float) -> None:
    loc = marker.constraints.get("CI Follow Camera") or marker.constraints.new("COPY_LOCATION")
    loc.name = "CI Follow Camera"
    loc.use_z = False
    rot = marker.constraints.get("CI Camera Heading") or marker.constraints.new("COPY_ROTATION")
    rot.name = "CI Camera Heading"
    rot.use_x = rot.use_y = False
    loc.target = rot.target = camera
    # A camera outside the map is shown at the map's edge, still pointing its heading.
    edge = marker.constraints.get("CI Stay On Map") or marker.constraints.new("LIMIT_LOCATION")
    edge.name = "CI Stay On Map"
    half = extent * 0.44
    edge.use_min_x = edge.use_max_x = edge.use_min_y = edge.use_max_y = True
    edge.min_x, edge.max_x, edge.min_y, edge.max_y = -half, half, -half, half


def _copy_render_settings(scene: bpy.types.Scene, mini: bpy.types.Scene) -> None:
    src, dst = scene.render, mini.render
    dst.engine = src.engine
    dst.resolution_x, dst.resolution_y = src.resolution_x, src.resolution_y
    dst.resolution_percentage = src.resolution_percentage
    dst.dither_intensity = src.dither_intensity
    dst.film_transparent = False
    mini.view_settings.view_transform = scene.view_settings.view_transform
    mini.view_settings.look = scene.view_settings.look
    # A map needs no noise-free lighting: few samples keep the extra render cheap.
    mini.eevee.taa_render_samples = min(scene.eevee.taa_render_samples, 4)
    mini.eevee.use_shadows = False
    if hasattr(mini, "cycles") and hasattr(scene, "cycles"):
        mini.cycles.samples = min(scene.cycles.samples, 4)
        mini.cycles.use_denoising = False
        mini.cycles.device = scene.cycles.device
    mini.frame_current = scene.frame_current


def remove_minimap(scene: bpy.types.Scene) -> None:
    """Delete the minimap scene, its camera, marker and their data."""
    mini = minimap_scene(scene, create=False)
    if mini is None:
        return
    datas = []
    for ob in list(mini.collection.objects):
        datas.append(ob.data)
        datas.extend(s.material for s in ob.material_slots if s.material)
        bpy.data.objects.remove(ob)
    bpy.data.scenes.remove(mini)
    for data in datas:
        collections.free_if_unused(data)
    world = bpy.data.worlds.get(f"{PREFIX}Minimap World")
    if world is not None and world.users == 0:
        bpy.data.worlds.remove(world)
