"""Scripting entry points shared by the UI operators and ``scripts/``.

Typical use from a script::

    from chance_island_addon import api
    from chance_island_addon.core.island import IslandParams

    params = IslandParams.from_values({"terrain": {"seed": 7, "size": 256}})
    report = api.generate_island(bpy.context.scene, params)
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import bpy

from .core.island import IslandParams
from .core.terrain import TerrainMaps, generate_terrain
from .scene import basics, camera, collections, culling, hierarchy, scatter, terrain
from .scene import compositor as post_effects

ProgressFn = Callable[[float, str], None]


@dataclasses.dataclass
class GenerationReport:
    """What one generation did, for the operator's report and the CLI's log."""

    seed: int
    size: int
    land_fraction: float
    timings: dict[str, float]
    maps: TerrainMaps
    culling: culling.CullReport | None = None

    def summary(self) -> str:
        """One line: seed, size, land fraction and the time of each stage."""
        times = ", ".join(f"{k} {v:.2f} s" for k, v in self.timings.items())
        return f"Island seed {self.seed}, {self.size}², land {self.land_fraction:.0%} ({times})"


def generate_island(
    scene: bpy.types.Scene,
    params: IslandParams,
    progress: ProgressFn | None = None,
) -> GenerationReport:
    """Build (or rebuild) the island of ``scene`` from ``params``.

    The heightmap is computed before anything in the scene changes, so a failure there
    leaves the previous island as it was. Only our own collection tree is modified.

    Parameters
    ----------
    scene:
        Target scene.
    params:
        Validated settings of every part.
    progress:
        Optional ``progress(fraction, stage)`` callback.

    Returns
    -------
    GenerationReport
    """

    def report_progress(fraction: float, stage: str) -> None:
        if progress is not None:
            progress(fraction, stage)

    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    maps = generate_terrain(
        params.terrain, progress=lambda f, stage: report_progress(0.8 * f, stage)
    )
    timings["heightmap"] = time.perf_counter() - t0

    report_progress(0.8, "terrain mesh")
    _, timings["mesh"] = terrain.build_terrain(scene, maps)

    for index, (stage, step) in enumerate(BUILD_STEPS):
        report_progress(0.85 + 0.15 * index / len(BUILD_STEPS), stage)
        t0 = time.perf_counter()
        step(scene, params, maps)
        timings[stage] = time.perf_counter() - t0
    # Culling last: it needs every object in place (see cull_for_frames).
    t0 = time.perf_counter()
    culling.store_settings(
        scene, params.camera.culling, params.camera.cull_margin * params.terrain.extent
    )
    cull_report = cull_for_frames(scene)
    timings["culling"] = time.perf_counter() - t0
    report_progress(1.0, "done")

    scene["ci_last_seed"] = params.terrain.seed
    return GenerationReport(
        seed=params.terrain.seed,
        size=params.terrain.size,
        land_fraction=float((maps.heights > 0).mean()),
        timings=timings,
        maps=maps,
        culling=cull_report,
    )


def _build_basics(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> None:
    basics.build_sun(scene)
    basics.build_world(scene)
    basics.build_sea(scene, maps)


def _build_post(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> None:
    # Rain, post effects and minimap: all live settings, applied from the scene's values.
    scene["ci_terrain_top"] = float(maps.heights.max())
    post_effects.clear_trail_history(scene)
    post_effects.build_compositor(scene, seed=params.terrain.seed)


BuildStep = Callable[[bpy.types.Scene, IslandParams, TerrainMaps], None]

BUILD_STEPS: list[tuple[str, BuildStep]] = [
    ("lights and sea", _build_basics),
    ("camera", camera.build_camera),
    ("hierarchy", hierarchy.build_hierarchy),
    ("scatter", scatter.build_scatter),
    ("rain, effects and minimap", _build_post),
]
"""Stage name → builder, run in order after the terrain mesh. A part adds one line here."""


def apply_live(scene: bpy.types.Scene, part: str) -> None:
    """Apply a setting that needs no regeneration (time of day, shading, effects ...).

    Parameters
    ----------
    scene:
        The scene whose setting changed.
    part:
        The part whose settings changed.
    """
    # No live settings exist yet; parts that add them register their appliers here.
    handler = LIVE_APPLIERS.get(part)
    if handler is not None and collections.island_root(scene, create=False) is not None:
        handler(scene)


def _apply_post(scene: bpy.types.Scene) -> None:
    # Earlier frames of the trail were made with the old settings: forget them.
    post_effects.clear_trail_history(scene)
    post_effects.build_compositor(scene)


LIVE_APPLIERS: dict[str, Callable[[bpy.types.Scene], None]] = {
    "rain": _apply_post,
    "effects": _apply_post,
    "minimap": _apply_post,
}
"""Part name → function that re-applies that part's live settings to a scene."""


def cull_for_frames(scene: bpy.types.Scene, frames: list[int] | None = None) -> culling.CullReport:
    """Frustum-cull the island for the frames that will be rendered.

    ``generate_island`` culls for the scene's frame range; a front end that renders
    other frames (``scripts/render.py --render-frame``) calls this again with them.

    Parameters
    ----------
    scene:
        A scene with an island.
    frames:
        Frames to be rendered (default: the scene's frame range).

    Returns
    -------
    culling.CullReport
        Counts for the log (``report.summary()``).
    """
    return culling.cull_for_frames(scene, frames)


def prepare_frame(scene: bpy.types.Scene) -> None:
    """Call after ``scene.frame_set(f)`` and before rendering it (the motion trail's history)."""
    post_effects.prepare_frame(scene)


def remove_island(scene: bpy.types.Scene) -> None:
    """Delete the island of ``scene`` and the data only it used."""
    collections.remove_island(scene)
    post_effects.remove_compositor(scene)
