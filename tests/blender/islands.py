"""The small island most Blender tests build: one place instead of a copy in each module.

:func:`small_island` is the builder (a module's own helper calls it with the module's
defaults); the ``small_island`` fixture (tests/blender/conftest.py) hands it to a test,
bound to a fresh empty scene.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import bpy

from chance_island_addon import api, compat
from chance_island_addon.core.island import IslandParams
from chance_island_addon.ui import props

QUIET = {
    "sky": {"time_of_day": 12.0, "animate": False},
    "hierarchy": {"enabled": False, "orbit_light": False, "lighthouse": False},
    "rain": {"enabled": False},
}
"""Settings by part for tests of the land alone: a still noon sky, no gimbal, no rain
(merge the parts a module also switches off)."""


def render_size(scene: bpy.types.Scene, width: int, height: int) -> None:
    """Test renders of ``scene`` at ``width`` × ``height`` pixels, without dithering (the
    pixels compare exactly)."""
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.dither_intensity = 0.0


def empty_scene(width: int, height: int) -> bpy.types.Scene:
    """An empty file's scene set up for test renders of ``width`` × ``height`` pixels.

    :func:`render_size`, and no anisotropic filtering (software OpenGL is pathologically
    slow with it, see scripts/render.py); the view transform is the file's.
    """
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    render_size(scene, width, height)
    compat.set_anisotropic_filtering(scene, "FILTER_0")
    return scene


class Island(NamedTuple):
    """What :func:`small_island` built: the settings and the generation's report."""

    params: IslandParams
    report: Any


def small_island(
    scene,
    *,
    size: int = 64,
    seed: int = 3,
    base: dict[str, dict] | None = None,
    write: bool = True,
    frame_start: bool = True,
    maps: Any = None,
    **parts: dict,
) -> Island:
    """Generate an island in ``scene``: ``size``² cells of seed ``seed`` (64², seed 3).

    Parameters
    ----------
    scene:
        The scene (an empty file's, e.g. the ``clean_scene`` fixture).
    size, seed:
        The terrain's resolution and seed.
    base:
        Settings by part every build of a module starts from (e.g. parts switched off
        to keep it fast), under ``parts``.
    write:
        Store the settings in the scene's properties too (as the panel has them); off,
        the scene keeps the settings it had.
    frame_start:
        Go to the first frame after the build (drivers and moves evaluated there).
    maps:
        A terrain (or a function returning it) to build from instead of generating one.
    **parts:
        Settings by part (``terrain={"extent": 500.0}``, ``sky={...}``), each merged
        into the defaults field by field.
    """
    values: dict[str, dict] = {"terrain": {"size": size, "seed": seed}}
    for layer in (base or {}, parts):
        for part, fields in layer.items():
            values.setdefault(part, {}).update(fields)
    params = IslandParams.from_values(values)
    if write:
        props.write_params(scene, params)
    report = api.generate_island(scene, params, maps=maps)
    if frame_start:
        scene.frame_set(scene.frame_start)
    return Island(params, report)
