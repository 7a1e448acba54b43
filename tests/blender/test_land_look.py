"""How the land reads in a render of the default island (issue 25's render measures).

The masks come from the same camera (``land_measures.land_masks``: emission by height), the
colours from a real Cycles render, read back as the 8-bit sRGB values a PNG stores.
"""

from __future__ import annotations

import pytest

bpy = pytest.importorskip("bpy")

from islands import render_size, small_island  # noqa: E402
from land_measures import land_masks, land_pixel_stats  # noqa: E402
from pixels import image_pixels, render_cycles  # noqa: E402

from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.ui import props  # noqa: E402


@pytest.fixture(scope="module")
def noon_stats(addon, tmp_path_factory):
    """The default preset's island of seed 7 at 512² at noon from the default camera, 480x270."""
    folder = tmp_path_factory.mktemp("land_look")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    small_island(scene, size=512, seed=7, sky={"time_of_day": 12.0, "animate": False})
    render_size(scene, 480, 270)
    render_cycles(scene, folder / "noon.png", samples=16, seed=0)
    rgb = image_pixels(folder / "noon.png", non_color=True)
    land, upland = land_masks(scene, folder)
    return land_pixel_stats(rgb, land, upland)


def test_noon_upland_is_green_not_grey(noon_stats):
    # Measured on 5.2.4: grey 0.09, white 0.002, green 0.60; before issue 25's cover (a
    # treeline at 0.7 of the peak, rock from 46° and on every crest, one grey rock):
    # 0.52, 0.008, 0.32.
    s = noon_stats
    assert s["upland_pixels"] > 500, s  # the mountains are in the frame
    assert s["upland_grey"] <= 0.2, s
    assert s["upland_white"] <= 0.01, s
    assert s["upland_green"] >= 0.55, s


def test_settings_of_older_files_still_load(clean_scene):
    """A file saved when the treeline was a share of the peak (``treeline = 0.7``) loads,
    and that share is not read as metres: the new settings have new names."""
    cover = clean_scene.chance_island.cover
    cover["treeline"] = 0.7  # as an older version stored it (an ID property now unread)
    cover["treeline_drop"] = 0.25
    params = props.read_params(clean_scene)
    assert params.cover.treeline_height == IslandParams().cover.treeline_height > 1000.0
    assert params.cover.treeline_drop_height == IslandParams().cover.treeline_drop_height
