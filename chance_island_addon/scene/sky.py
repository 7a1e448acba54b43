"""Sky and day-night cycle: the physical sky world, the sun and the moon.

The sun and the Sky Texture's sun are driven by the same simple expressions of
``frame`` (:func:`..core.sky.driver_expressions`), so they move together over
``day_length`` frames and a saved .blend plays the day without Python. A live change of
a sky setting rewrites the expressions; nothing is regenerated.
"""

from __future__ import annotations

import math

import bpy

from ..core import sky as core_sky
from ..core.rain import Weather
from ..core.sky import SkyParams
from . import collections
from .collections import PREFIX
from .drivers import set_driver

WORLD_SPEC = "CI Sky"
WORLD_NAME = f"{PREFIX}Sky"
WORLD_MAP_RESOLUTION = 256
"""Cycles' world importance-map size (see :func:`build_sky`)."""
SKY_FILL_PROP = "ci_sky_fill"
"""Scene property: the sky's fill (core.sky.sky_fill), driven by the hour."""
OVERCAST_PATH = 'node_tree.nodes["overcast"].outputs[0].default_value'
"""On our world: the overcast amount the weather sets (the sun's driver reads it)."""


def build_sky(scene: bpy.types.Scene, params: SkyParams) -> bpy.types.World:
    """Create or update the island's world, sun and moon, and their drivers.

    Parameters
    ----------
    scene:
        Target scene; it gets our world (the user's own world is left in bpy.data).
    params:
        Sky settings.

    Returns
    -------
    bpy.types.World
    """
    from .. import nodes

    world = bpy.data.worlds.get(WORLD_NAME) or bpy.data.worlds.new(WORLD_NAME)
    world = nodes.build_world(WORLD_SPEC, world)
    scene.world = world
    cycles_world = getattr(world, "cycles", None)  # absent when Cycles is not loaded
    if cycles_world is not None:
        # Cycles rebuilds the world's importance map for every frame it renders: at the
        # automatic 1024 x 512 our procedural sky costs about 2 s a frame on the CPU, at
        # WORLD_MAP_RESOLUTION 0.1 s. The sky is smooth; the sun and moon are lamps.
        cycles_world.sampling_method = "MANUAL"
        cycles_world.sample_map_resolution = WORLD_MAP_RESOLUTION
    for role, name, angle in (("sun", "Sun", 0.6), ("moon", "Moon", 0.5)):
        light = bpy.data.lights.get(f"{PREFIX}{name}")
        if light is None or light.type != "SUN":
            light = bpy.data.lights.new(f"{PREFIX}{name}", "SUN")
        light.angle = math.radians(angle)
        collections.ensure_object(scene, "Lights", role, f"{PREFIX}{name}", light)
    apply_sky(scene, params)
    return world


EXPOSURE_PATH = "view_settings.exposure"
"""On the scene: the view exposure, driven by the hour (:func:`..core.sky.exposure`)."""


def apply_colour_management(scene: bpy.types.Scene, params: SkyParams | None = None) -> None:
    """The view transform and look tuned once for all hours (core.sky), and the exposure
    driven by the sun's elevation (``params``; without them the day's exposure)."""
    view = scene.view_settings
    try:
        view.view_transform = core_sky.VIEW_TRANSFORM
        view.look = core_sky.LOOK
    except TypeError:  # a colour configuration without AgX or its looks: keep the user's
        pass
    if params is None:
        try:
            scene.driver_remove(EXPOSURE_PATH)
        except TypeError:
            pass
        view.exposure = core_sky.EXPOSURE
        return
    expr = core_sky.driver_expressions(params, scene.frame_start)["exposure"]
    set_driver(scene, EXPOSURE_PATH, -1, expr)


def _exposure_driven(scene: bpy.types.Scene) -> bool:
    anim = scene.animation_data
    return anim is not None and anim.drivers.find(EXPOSURE_PATH) is not None


def apply_sky(scene: bpy.types.Scene, params: SkyParams) -> None:
    """(Re)write the day-night drivers and the sky values from ``params`` (live)."""
    world = scene.world
    sun = collections.find_object(scene, "sun")
    moon = collections.find_object(scene, "moon")
    if world is None or sun is None or moon is None or world.name != WORLD_NAME:
        return
    expr = core_sky.driver_expressions(params, scene.frame_start)
    tree = world.node_tree
    # "zenith" is the clear sky straight up: the overcast grey's level (weather).
    for key in ("sky", "zenith"):
        tree.nodes[key].sky_type = params.sky_type
        set_driver(tree, f'nodes["{key}"].sun_elevation', -1, expr["elevation"])
        set_driver(tree, f'nodes["{key}"].sun_rotation', -1, expr["azimuth"])
    tree.nodes["sky_strength"].outputs[0].default_value = params.sky_strength
    tree.nodes["stars"].outputs[0].default_value = params.stars
    edge, inside = core_sky.moon_disc_range(params.moon_size)
    disc = tree.nodes["moon_disc"]
    disc.inputs["From Min"].default_value = edge
    disc.inputs["From Max"].default_value = inside
    for i, axis in enumerate("xyz"):
        set_driver(tree, f'nodes["moon_dir"].inputs[{i}].default_value', -1, expr[f"moon_{axis}"])
    set_driver(tree, 'nodes["night"].outputs[0].default_value', -1, expr["night"])
    set_driver(tree, 'nodes["depression"].outputs[0].default_value', -1, expr["depression"])
    sun.rotation_euler = (0.0, 0.0, 0.0)
    moon.rotation_euler = (0.0, 0.0, 0.0)
    set_driver(sun, "rotation_euler", 0, expr["sun_rot_x"])
    set_driver(sun, "rotation_euler", 2, expr["sun_rot_z"])
    set_driver(moon, "rotation_euler", 0, expr["moon_rot_x"])
    set_driver(moon, "rotation_euler", 2, expr["moon_rot_z"])
    # The clouds dim the sun: its driver reads the world's overcast amount (weather).
    overcast = (core_sky.OVERCAST_VARIABLE, world, OVERCAST_PATH)
    set_driver(sun.data, "energy", -1, expr["sun_energy"], variables=[overcast])
    for i, ch in enumerate("rgb"):
        set_driver(sun.data, "color", i, expr[f"sun_{ch}"])
    # The sky's fill at this hour: the Phong and Gouraud models' ambient term reads it
    # (a scene property, so every island material sees it: CI Shading Models).
    if SKY_FILL_PROP not in scene or len(scene[SKY_FILL_PROP]) != 3:
        scene[SKY_FILL_PROP] = (0.0, 0.0, 0.0)
    for i, ch in enumerate("rgb"):
        set_driver(scene, f'["{SKY_FILL_PROP}"]', i, expr[f"fill_{ch}"])
    moon.data.color = core_sky.MOON_COLOUR
    set_driver(moon.data, "energy", -1, expr["moon_energy"])
    apply_lamp_drivers(scene, params)
    if _exposure_driven(scene):  # the island's look is applied: its exposure follows
        apply_colour_management(scene, params)
    # Make the values right at once (a render or the viewport re-evaluates anyway).
    tree.update_tag()
    sun.update_tag()
    moon.update_tag()


def apply_weather(scene: bpy.types.Scene, weather: Weather) -> None:
    """Set the weather (live): the world's overcast amount, the terrain's wetness and
    the rain on the sea.

    The sun's energy driver reads the overcast amount, so the sun dims with it (also in a
    saved .blend, with no Python); the world greys its sky and hides the stars and moon.

    Parameters
    ----------
    scene:
        The island's scene.
    weather:
        What the weather does (:func:`..core.rain.weather_of`).
    """
    world = scene.world
    if world is not None and world.name == WORLD_NAME and "overcast" in world.node_tree.nodes:
        world.node_tree.nodes["overcast"].outputs[0].default_value = weather.overcast
        world.node_tree.update_tag()
        sun = collections.find_object(scene, "sun")
        if sun is not None:
            sun.data.update_tag()
    terrain = collections.find_object(scene, "terrain")
    mat = terrain.active_material if terrain is not None else None
    if mat is not None and mat.node_tree is not None and "wetness" in mat.node_tree.nodes:
        mat.node_tree.nodes["wetness"].outputs[0].default_value = weather.wetness
        mat.node_tree.update_tag()
    # Rain on the sea: drops pit the surface (rougher, a blurred sky in it) and the
    # water under a dark sky reads darker (the CI Water material's "wet" value).
    sea = collections.find_object(scene, "sea")
    mat = sea.active_material if sea is not None else None
    if mat is not None and mat.node_tree is not None and "wet" in mat.node_tree.nodes:
        mat.node_tree.nodes["wet"].outputs[0].default_value = weather.overcast
        mat.node_tree.update_tag()


LAMP_POWER_KEY = "ci_night_energy"
"""On a light's data: its power at night; the hierarchy's lamps carry it (dim by day)."""


def apply_lamp_drivers(scene: bpy.types.Scene, params: SkyParams) -> None:
    """Drive every island lamp that has a night power by the day-night state.

    ``energy = night power * lamps`` (:func:`..core.sky.lamp_factor` as a simple
    expression of the frame), so a saved .blend dims them by day with no Python.
    """
    root = collections.island_root(scene, create=False)
    if root is None:
        return
    expr = core_sky.driver_expressions(params, scene.frame_start)["lamps"]
    for ob in root.all_objects:
        if ob.type == "LIGHT" and LAMP_POWER_KEY in ob.data:
            power = float(f"{float(ob.data[LAMP_POWER_KEY]):.6g}")
            set_driver(ob.data, "energy", -1, f"{power!r}*({expr})")
