"""The default shot (issue 25, item 4): lit from behind the camera, exposed for the hour,
the island large in the frame; a camera that can be aimed. Real renders read as pixels
through land masks rendered from the same camera (``land_measures``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from bpy_extras.object_utils import world_to_camera_view  # noqa: E402
from land_measures import land_masks, land_pixel_stats  # noqa: E402
from mathutils import Vector  # noqa: E402
from pixels import image_pixels  # noqa: E402

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core import sky as core_sky  # noqa: E402
from chance_island_addon.core import staging  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.scene import collections  # noqa: E402
from chance_island_addon.scene.render_engine import apply_render  # noqa: E402
from chance_island_addon.ui import props  # noqa: E402


def build(scene, values):
    params = IslandParams.from_values(values)
    props.write_params(scene, params)
    report = api.generate_island(scene, params)
    api.apply_look(scene)  # as the command line and the Generate button do
    scene.frame_set(scene.frame_start)
    return params, report


@pytest.fixture(scope="module")
def default_shot(addon, tmp_path_factory):
    """``make render``'s picture at 480x270 (the default island and camera, Cycles, 8
    samples) and its land masks."""
    folder = tmp_path_factory.mktemp("shot")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    params, report = build(scene, {})
    apply_render(scene, params.render)
    scene.render.engine = "CYCLES"
    scene.render.resolution_x, scene.render.resolution_y = 480, 270
    scene.render.resolution_percentage = 100
    scene.cycles.samples = 8
    scene.render.image_settings.file_format = "PNG"
    path = str(folder / "shot.png")
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    rgb = image_pixels(path, non_color=True)
    land, upland = land_masks(scene, folder)
    return scene, params, report, land_pixel_stats(rgb, land, upland)


def test_default_shot_frames_the_island_large(default_shot):
    """Land (terrain and plants above 0.3 m) covers 0.2-0.45 of the default frame
    (0.28 measured; today's main: 0.126, its box-fitted framing from a fixed pivot)."""
    stats = default_shot[3]
    assert 0.2 <= stats["island_share"] <= 0.45, stats


def test_default_shot_land_reads(default_shot):
    """The median Rec. 709 luma of the land's pixels is at least 0.12 (0.17 measured;
    main, with the golden-hour sun in front of the camera: 0.033)."""
    stats = default_shot[3]
    assert stats["land_luma"] >= 0.12, stats


def test_default_shot_has_the_sun_behind_the_camera(default_shot):
    """The camera stands on the sun's side of the island: the sun's direction and the
    island-to-camera direction, in the map plane, within the Sun Angle of each other."""
    scene, params, report, _ = default_shot
    sun = core_sky.sun_vector(params.sky.time_of_day, params.sky.latitude, params.sky.sun_heading)[
        :2
    ]
    bounds = staging.island_bounds(report.maps)
    out = np.array(scene.camera.matrix_world.translation)[:2] - bounds.centre[:2]
    cos = float(sun @ out / (np.linalg.norm(sun) * np.linalg.norm(out)))
    assert cos >= math.cos(math.radians(params.camera.sun_angle + 15.0)), cos


def _small(**parts):
    values = {"terrain": {"size": 64, "seed": 3}, "hierarchy": {"enabled": False}}
    values.update(parts)
    return values


def test_an_explicit_azimuth_still_wins(clean_scene):
    scene = clean_scene
    build(scene, _small(camera={"azimuth": 90.0}))
    assert scene.chance_island.camera.facing == "azimuth"
    m = np.array(scene.camera.matrix_world)
    look = -m[:3, 2]
    # Azimuth 90: the camera east of the island, looking west.
    assert look[0] < -0.9 * np.hypot(look[0], look[1]), look


def test_exposure_follows_the_hour(clean_scene):
    """The view exposure is driven by the sun's elevation (a saved file keeps it): the
    numpy curve at every frame of a short day, brighter with the sun low than at noon or
    by night."""
    scene = clean_scene
    params, _ = build(scene, _small(sky={"time_of_day": 0.0, "day_length": 48}))
    seen = {}
    for frame in range(1, 49, 4):
        scene.frame_set(frame)
        hour = core_sky.time_at_frame(params.sky, frame, scene.frame_start)
        el = float(core_sky.sun_elevation(hour, params.sky.latitude))
        want = float(core_sky.exposure(el))
        assert scene.view_settings.exposure == pytest.approx(want, abs=1e-4), hour
        seen[hour] = want
    noon, night = seen[12.0], seen[0.0]
    dusk = float(core_sky.exposure(math.radians(2.0)))
    assert dusk > night and dusk > noon


def test_long_lens_aimed_at_the_peak(clean_scene, tmp_path):
    """``--camera-lens 200 --camera-target peak``: the peak in the middle of the picture,
    seen from where the default lens stands, so it fills far more of the frame; the
    target is remembered in the saved .blend."""
    scene = clean_scene
    scene.render.resolution_x, scene.render.resolution_y = 160, 90
    _, report = build(scene, _small(camera={"target": "peak"}))
    stand = np.array(scene.camera.matrix_world.translation)
    build(scene, _small(camera={"target": "peak", "lens": 200.0}))
    cam = scene.camera
    np.testing.assert_allclose(np.array(cam.matrix_world.translation), stand, atol=1e-3)
    peak = staging.target_point("peak", report.maps)
    v = world_to_camera_view(scene, cam, Vector(peak.tolist()))
    assert abs(v.x - 0.5) < 1e-3 and abs(v.y - 0.5) < 1e-3 and v.z > 0
    # The framed default from the same spot would hold the whole island: not the case.
    bounds = staging.island_bounds(report.maps)
    edge = Vector((bounds.centre[0] + bounds.half[0], bounds.centre[1], 0.0))
    seen = world_to_camera_view(scene, cam, edge)
    assert not (0 < seen.x < 1 and 0 < seen.y < 1)
    path = str(tmp_path / "aimed.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    assert bpy.context.scene.chance_island.camera.target == "peak"
    assert props.read_params(bpy.context.scene).camera.lens == pytest.approx(200.0)


def test_gimbal_stands_on_a_plinth_on_the_land(clean_scene):
    """The gimbal is a monument: its column stands on the land under it and reaches up
    to just under the rings' sweep, the outer ring is a small share of the island and
    faces the camera at the first frame."""
    scene = clean_scene
    params, report = build(scene, {"terrain": {"size": 64, "seed": 3}})
    plinth = collections.find_object(scene, "gimbal_plinth")
    root = collections.find_object(scene, "gimbal")
    assert plinth is not None and root is not None
    foot = np.array(plinth.matrix_world.translation)
    top = foot[2] + max(v.co.z for v in plinth.data.vertices)
    maps = report.maps
    ground = float(
        maps.heights[
            int(round((foot[1] + maps.params.extent / 2) / maps.cell_size)),
            int(round((foot[0] + maps.params.extent / 2) / maps.cell_size)),
        ]
    )
    assert foot[2] <= ground + 1e-3 and ground > 0.0  # on the land, not floating
    centre = np.array(root.matrix_world.translation)
    np.testing.assert_allclose(centre[:2], foot[:2], atol=1e-6)
    ring = collections.find_object(scene, "gimbal_ring_1")
    outer = max(abs(v.co.x) for v in ring.data.vertices)
    assert top < centre[2] - outer  # under the turning rings
    assert outer < 0.06 * staging.island_bounds(maps).radius
    # At the first frame the outer ring shows the camera its face, not its edge.
    scene.frame_set(scene.frame_start)
    axis = np.array(ring.matrix_world.col[2][:3])
    towards = np.array(scene.camera.matrix_world.translation) - centre
    towards[2] = 0.0
    assert abs(axis @ towards) / np.linalg.norm(towards) > 0.95, axis
