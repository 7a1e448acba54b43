"""Large islands: a lighter terrain in the viewport, every vertex in renders."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from islands import QUIET  # noqa: E402

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.core.terrain import TerrainMaps, TerrainParams  # noqa: E402
from chance_island_addon.scene import collections, terrain, terrain_viewport  # noqa: E402

QUICK = {
    **QUIET,
    "scatter": {"enabled": False},
    "water": {"enabled": False},
    "rivers": {"enabled": False},
}


def _terrain(scene):
    return collections.find_object(scene, terrain.ROLE)


def _viewport_vertices(ob) -> int:
    dg = bpy.context.evaluated_depsgraph_get()
    return len(ob.evaluated_get(dg).data.vertices)


def _render_vertices(scene, ob, tmp_path) -> list[tuple[str, int]]:
    """The terrain's evaluated vertex count in the render's own depsgraph."""
    seen = []

    def during_render(scene, depsgraph=None):
        if depsgraph is not None and depsgraph.mode == "RENDER":
            seen.append(len(ob.evaluated_get(depsgraph).data.vertices))

    bpy.app.handlers.frame_change_post.append(during_render)
    try:
        scene.render.engine = "CYCLES"
        scene.cycles.samples = 1
        scene.render.resolution_x = scene.render.resolution_y = 8
        scene.render.filepath = str(tmp_path / "tiny.png")
        bpy.ops.render.render(write_still=True)
    finally:
        bpy.app.handlers.frame_change_post.remove(during_render)
    return seen


def test_a_large_island_shows_a_lighter_terrain_and_renders_every_vertex(clean_scene, tmp_path):
    values = {**QUICK, "terrain": {"size": 640, "seed": 2}, "render": {"viewport_resolution": 128}}
    api.generate_island(clean_scene, IslandParams.from_values(values))
    ob = _terrain(clean_scene)
    side = len(terrain_viewport.strided_indices(640, 128))
    assert side <= 128
    assert _viewport_vertices(ob) == side * side
    assert _render_vertices(clean_scene, ob, tmp_path) == [640 * 640]
    # The copy carries every point attribute of the full mesh, sampled at its vertices.
    dg = bpy.context.evaluated_depsgraph_get()
    shown = ob.evaluated_get(dg).data
    idx = terrain_viewport.strided_indices(640, 128)
    for name in ("height", "slope", "forest", "rock"):
        full = np.empty(640 * 640, np.float32)
        ob.data.attributes[name].data.foreach_get("value", full)
        part = np.empty(side * side, np.float32)
        shown.attributes[name].data.foreach_get("value", part)
        np.testing.assert_array_equal(part, full.reshape(640, 640)[np.ix_(idx, idx)].ravel())
    # A live change of the setting: every vertex again, then a lighter one again.
    settings = clean_scene.chance_island.render
    settings.viewport_resolution = 0
    assert _viewport_vertices(ob) == 640 * 640
    assert terrain_viewport.MODIFIER not in ob.modifiers
    settings.viewport_resolution = 64
    assert _viewport_vertices(ob) == len(terrain_viewport.strided_indices(640, 64)) ** 2
    # Another render setting keeps the copy (it is made anew only for a new resolution).
    copy = ob[terrain_viewport.PROXY_KEY]
    settings.engine = "cycles"
    assert ob[terrain_viewport.PROXY_KEY] == copy
    assert _viewport_vertices(ob) == len(terrain_viewport.strided_indices(640, 64)) ** 2
    # Regenerating keeps one copy; removing the island leaves none behind.
    api.generate_island(clean_scene, IslandParams.from_values(values))
    copies = [o for o in bpy.data.objects if o.name.startswith("CI Terrain Viewport")]
    assert len(copies) == 1
    api.remove_island(clean_scene)
    assert not [o for o in bpy.data.objects if o.name.startswith("CI Terrain Viewport")]
    assert not [m for m in bpy.data.meshes if m.name.endswith("Viewport")]


def test_a_4096_island_shows_at_most_the_viewport_resolution(clean_scene):
    n = 4096
    y, x = np.mgrid[-1 : 1 : n * 1j, -1 : 1 : n * 1j].astype(np.float32)
    h = (120.0 * (1.0 - 1.6 * np.hypot(x, y))).astype(np.float32)
    zeros = np.zeros_like(h)
    maps = TerrainMaps(
        params=TerrainParams(size=n, extent=4000.0),
        heights=h,
        slope=zeros,
        land=(h > 0).astype(np.float32),
        mountain=zeros,
        coast_distance=h,
    )
    ob, _ = terrain.build_terrain(clean_scene, maps)
    del h, zeros, y, x
    shown = terrain_viewport.update_viewport_terrain(clean_scene, 1024)
    assert shown == len(terrain_viewport.strided_indices(n, 1024)) <= 1024
    assert _viewport_vertices(ob) == shown * shown
    assert len(ob.data.vertices) == n * n
    mod = ob.modifiers[terrain_viewport.MODIFIER]
    assert mod.show_viewport and not mod.show_render  # renders take every vertex
