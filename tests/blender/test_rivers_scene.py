"""Rivers, lakes and land cover in the scene: evaluated geometry and a render read back."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from islands import small_island  # noqa: E402
from pixels import image_pixels  # noqa: E402

from chance_island_addon.core.raster import dilate, labels  # noqa: E402
from chance_island_addon.core.terrain import TerrainMaps, TerrainParams  # noqa: E402
from chance_island_addon.scene import collections, rivers  # noqa: E402

FAST = {"hierarchy": {"enabled": False}, "camera": {"culling": False}}


def build(scene, maps=None, **parts):
    params, report = small_island(
        scene, size=256, seed=1, base=FAST, frame_start=False, maps=maps, **parts
    )
    return params, report.maps


def river_vertices(scene, quads: bool = False):
    """Evaluated river surface: vertex positions and its face count (and its faces'
    vertex indices, ``(f, 4)``, with ``quads``)."""
    ob = collections.find_object(scene, rivers.ROLE)
    assert ob is not None, "no river object"
    me = ob.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    faces = len(me.polygons)
    corners = np.empty(len(me.loops), np.int64)
    me.loops.foreach_get("vertex_index", corners)
    sizes = np.empty(faces, np.int64)
    me.polygons.foreach_get("loop_total", sizes)
    ob.to_mesh_clear()
    if quads:
        assert (sizes == 4).all()
        return co.reshape(-1, 3), corners.reshape(-1, 4)
    return co.reshape(-1, 3), faces


def surface_pieces(maps, co, quads):
    """The river surface's faces as grid quads (by their lowest corner), its pieces
    (quads joined through a shared corner), and which cells are a corner of a face."""
    n = maps.heights.shape[0]
    iy, ix = grid_index(maps, co)
    quad = np.zeros((n - 1, n - 1), bool)
    quad[iy[quads].min(axis=1), ix[quads].min(axis=1)] = True
    covered = np.zeros((n, n), bool)
    covered[iy, ix] = True
    return quad, labels(quad), covered


def grid_index(maps, co):
    ij = np.round((co[:, :2] + maps.params.extent / 2) / maps.cell_size).astype(int)
    return ij[:, 1], ij[:, 0]


def test_rivers_carry_water_from_high_drainage_down_to_the_sea(clean_scene):
    params, maps = build(clean_scene)
    co, faces = river_vertices(clean_scene)
    assert faces >= 20
    iy, ix = grid_index(maps, co)
    land = maps.heights > 0
    # Where the drainage is high: each vertex within two cells of drainage far above the
    # land's typical one.
    high = np.zeros_like(maps.flow)
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            high = np.maximum(high, np.roll(maps.flow, (dy, dx), axis=(0, 1)))
    assert np.median(high[iy, ix]) > np.percentile(maps.flow[land], 95)
    # They reach the sea: water within a cell of the coastline, and none on the open sea.
    coast = maps.coast_distance[iy, ix]
    assert coast.min() < maps.cell_size
    assert coast.min() > -2 * maps.cell_size
    # The surface stands over the ground at its channel: a water layer, never buried.
    r, _ = rivers.waters(maps, params)
    on_channel = r.channel[iy, ix]
    depth = co[on_channel, 2] - maps.heights[iy[on_channel], ix[on_channel]]
    assert on_channel.sum() > 10 and depth.min() >= 0.0 and np.median(depth) > 0.3
    # Unbroken: the surface lies on every cell of the channels (the courses run on to the
    # sea), and each piece of it reaches the coast or a lake; no stretch floats inland.
    co, quads = river_vertices(clean_scene, quads=True)
    quad, pieces, covered = surface_pieces(maps, co, quads)
    channel = r.channel & land & ~r.lake
    assert covered[channel].mean() > 0.97, covered[channel].mean()
    ends = (maps.coast_distance < 2 * maps.cell_size) | dilate(r.lake, 1)
    ends = ends[:-1, :-1] | ends[1:, :-1] | ends[:-1, 1:] | ends[1:, 1:]  # any corner
    reach = np.zeros(pieces.max() + 1, bool)
    reach[pieces[quad & ends]] = True
    assert pieces.max() >= 0 and reach.all(), f"{(~reach).sum()} of {reach.size} pieces"
    # It lives in the island's collections and goes away, with its data, when switched off.
    ob = collections.find_object(clean_scene, rivers.ROLE)
    assert ob.users_collection[0].get("ci_part") == rivers.PART
    build(clean_scene, rivers={"enabled": False})
    assert collections.find_object(clean_scene, rivers.ROLE) is None
    assert not [m for m in bpy.data.meshes if m.name.startswith("CI Rivers")]
    assert bpy.data.materials.get("CI River") is None
    assert not [c for c in bpy.data.collections if c.get("ci_part") == rivers.PART]


def basin_maps(n: int = 48) -> TerrainMaps:
    """A plateau 4 m high in a sea, with a closed pit 1 m high in its middle."""
    h = np.full((n, n), 4.0, np.float32)
    h[:6], h[-6:], h[:, :6], h[:, -6:] = -5.0, -5.0, -5.0, -5.0
    h[18:30, 18:30] = 1.0
    land = (h > 0).astype(np.float32)
    tp = TerrainParams(size=n)
    cell = tp.extent / (n - 1)
    coast = np.where(h > 0, cell, -cell).astype(np.float32)
    zero = np.zeros((n, n), np.float32)
    return TerrainMaps(tp, h, zero, land, zero, coast, flow=None, sediment=None)


def test_a_closed_basin_holds_a_flat_lake_at_its_spill_level(clean_scene):
    maps = basin_maps()
    build(clean_scene, maps=maps, terrain={"size": 48, "seed": 1})
    co, faces = river_vertices(clean_scene)
    # The pit and its shore ring, flat at the plateau's height (where it would spill).
    assert len(co) == 14 * 14 and faces == 13 * 13
    np.testing.assert_array_equal(co[:, 2], 4.0)
    assert collections.find_object(clean_scene, rivers.ROLE)["ci_lakes"] == 1
    build(clean_scene, maps=maps, terrain={"size": 48, "seed": 1}, rivers={"lakes": False})
    assert river_vertices(clean_scene)[1] == 0


SIZE = 180


def land_window(maps, margin=4):
    """Square window of grid cells ``(y0, x0, span)`` holding the land, a margin around it.

    The top-down render frames this, not the whole extent: the carved terrain's valleys
    are one cell wide, and over the whole extent a pixel is wider than a cell (5.6 m
    against 3.9 m at 256²), so a valley's colour would be averaged with its slopes.
    """
    n = maps.heights.shape[0]
    iy, ix = np.nonzero(maps.heights > 0)
    span = int(max(iy.max() - iy.min(), ix.max() - ix.min())) + 2 * margin
    span = min(span, n - 1)
    y0 = int(np.clip((iy.min() + iy.max() - span) // 2, 0, n - 1 - span))
    x0 = int(np.clip((ix.min() + ix.max() - span) // 2, 0, n - 1 - span))
    return y0, x0, span


def top_down_render(scene, tmp_path, name, maps, window):
    """The window from straight above at noon: terrain and water only, Cycles 4 samples."""
    extent, cell = maps.params.extent, maps.cell_size
    y0, x0, span = window
    cam = scene.camera
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = span * cell
    cam.location = (
        -extent / 2 + (x0 + span / 2) * cell,
        -extent / 2 + (y0 + span / 2) * cell,
        500,
    )
    cam.rotation_euler = (0, 0, 0)
    cam.data.clip_end = 2000
    for ob in scene.objects:
        ob.hide_render = ob.get("ci_role") not in ("terrain", rivers.ROLE, "sun", "camera")
    scene.render.resolution_x = scene.render.resolution_y = SIZE
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 4
    scene.cycles.use_denoising = False
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.filepath = str(tmp_path / f"{name}.exr")
    bpy.ops.render.render(write_still=True)
    return image_pixels(scene.render.filepath)[..., :3]


def pixels_at(rgb, mask, window):
    y0, x0, span = window
    iy, ix = np.nonzero(mask)
    rows = np.round((iy - y0) / span * (SIZE - 1)).astype(int)
    cols = np.round((ix - x0) / span * (SIZE - 1)).astype(int)
    inside = (rows >= 0) & (rows < SIZE) & (cols >= 0) & (cols < SIZE)
    return rgb[rows[inside], cols[inside]]


def share(px, channel):
    return float((px[:, channel] / np.maximum(px.sum(axis=1), 1e-6)).mean())


def test_render_shows_blue_rivers_wet_banks_green_valleys_and_rock_on_steep_ground(
    clean_scene, tmp_path
):
    params, maps = build(
        clean_scene,
        sky={"time_of_day": 12.0, "animate": False},
        scatter={"enabled": False},
        water={"enabled": False},
        rivers={"catchment": 0.02},  # the larger rivers only: dry valleys stay to compare
        # A treeline at 30 m (this island's peak is 71 m; by default its forest reaches
        # the summits): open grass above it to compare with the forest floor.
        cover={"treeline_height": 30.0, "treeline_drop_height": 10.0},
    )
    window = land_window(maps)
    rgb = top_down_render(clean_scene, tmp_path, "island", maps, window)
    r, cover = rivers.waters(maps, params)
    land = maps.heights > 1.0
    dry = land & (r.wet == 0)
    # Rivers: the widest channels are bluer than their banks.
    wide = r.channel & (maps.flow >= np.percentile(maps.flow[r.channel], 50))
    banks = land & ~r.water & (r.wet > 0.2)
    river_px, bank_px = pixels_at(rgb, wide, window), pixels_at(rgb, banks, window)
    assert len(river_px) > 10 and len(bank_px) > 30
    assert share(river_px, 2) > share(bank_px, 2) + 0.04, (share(river_px, 2), share(bank_px, 2))
    # ... along their whole course, not on average: a channel with gaps in its water
    # (two faces in three missing: 75 %) fails where an unbroken one passes (98 %).
    bluer = river_px[:, 2] / np.maximum(river_px.sum(axis=1), 1e-6) > share(bank_px, 2) + 0.02
    assert bluer.mean() > 0.9, bluer.mean()
    # Banks are wet: darker than dry ground of the same cover.
    grassy = (cover.rock < 0.1) & (cover.scree < 0.1)
    dry_px = pixels_at(rgb, dry & grassy & (maps.flow < 2.2), window)
    bank_grass = pixels_at(rgb, banks & grassy, window)
    assert bank_grass.mean() < 0.85 * dry_px.mean(), (bank_grass.mean(), dry_px.mean())
    # Valleys (high drainage, still dry) greener than the open slopes between them.
    # (The banks' wetness darkens, it does not change the hue the shares measure.)
    inland = land & ~r.water & (r.wet < 0.5) & grassy
    inland &= (maps.sediment < 0.15) & (maps.coast_distance > 60.0)
    valley = pixels_at(rgb, inland & (maps.flow > 3.0), window)
    slope_px = pixels_at(rgb, inland & (maps.flow < 2.0), window)
    assert len(valley) > 10
    assert share(valley, 1) > share(slope_px, 1) + 0.015, (share(valley, 1), share(slope_px, 1))
    # Rock share rises with slope: steep ground is grey (low saturation), gentle is green.
    deg = np.degrees(np.arctan(maps.slope))

    def saturation(px):
        return float(((px.max(axis=1) - px.min(axis=1)) / np.maximum(px.max(axis=1), 1e-6)).mean())

    gentle = pixels_at(rgb, dry & (deg < 15) & (maps.heights > 5), window)
    steep = pixels_at(rgb, dry & (deg > 45), window)
    assert len(steep) > 30
    assert saturation(steep) < saturation(gentle) - 0.15, (saturation(steep), saturation(gentle))
    # The forest's ground is the dark floor under its canopy, open grass is lighter.
    open_ground = inland & (maps.flow < 2.2)
    under_trees = pixels_at(rgb, open_ground & (cover.forest > 0.9), window)
    open_grass = pixels_at(rgb, open_ground & (cover.forest < 0.1), window)
    assert len(under_trees) > 30 and len(open_grass) > 30
    assert under_trees.mean() < 0.75 * open_grass.mean(), (under_trees.mean(), open_grass.mean())
