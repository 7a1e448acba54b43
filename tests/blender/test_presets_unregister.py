"""Preset menu, add/remove user presets, and unregistering with an island in the scene."""

from __future__ import annotations

import os

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from pixels import image_pixels  # noqa: E402

from chance_island_addon.core import presets  # noqa: E402
from chance_island_addon.ui import presets as ui_presets  # noqa: E402


def apply_preset(**kw):
    """The operator the preset menu runs for a preset file."""
    category, name = ui_presets.CHANCE_ISLAND_MT_terrain_presets.preset_operator.split(".")
    return getattr(getattr(bpy.ops, category), name)(**kw)


def test_shipped_preset_applies_through_the_menus_operator(clean_scene):
    settings = clean_scene.chance_island.terrain
    settings.seed, settings.size, settings.land_seeds = 99, 48, 60
    path = ui_presets.shipped_path("Atoll")
    menu = ui_presets.CHANCE_ISLAND_MT_terrain_presets.bl_idname
    assert apply_preset(filepath=path, menu_idname=menu) == {"FINISHED"}
    for name, value in presets.preset_values("Atoll").items():
        assert getattr(settings, name) == pytest.approx(value), name
    assert (settings.seed, settings.size) == (99, 48)  # kept
    assert getattr(bpy.types, menu).bl_label == "Atoll"


def test_user_preset_add_list_remove(clean_scene, tmp_path, monkeypatch):
    user = tmp_path / "scripts"
    real_preset_paths = bpy.utils.preset_paths

    def user_resource(kind, path="", create=False):
        target = user / path
        if create:
            target.mkdir(parents=True, exist_ok=True)
        return str(target)

    def preset_paths(subdir):
        mine = user / "presets" / subdir
        return ([str(mine)] if mine.is_dir() else []) + real_preset_paths(subdir)

    monkeypatch.setattr(bpy.utils, "user_resource", user_resource)
    monkeypatch.setattr(bpy.utils, "preset_paths", preset_paths)
    settings = clean_scene.chance_island.terrain
    settings.land_seeds, settings.lagoon = 17, 0.3
    assert bpy.ops.chance_island.terrain_preset_add(name="My Reef") == {"FINISHED"}
    written = user / "presets" / "chance_island" / "terrain" / "My_Reef.py"
    assert written.is_file()
    assert str(written.parent) in ui_presets.search_paths()
    assert ui_presets.SHIPPED_DIR == ui_presets.search_paths()[0]
    settings.land_seeds, settings.lagoon = 1, 0.0
    menu = ui_presets.CHANCE_ISLAND_MT_terrain_presets.bl_idname
    assert apply_preset(filepath=str(written), menu_idname=menu) == {"FINISHED"}
    assert (settings.land_seeds, settings.lagoon) == (17, pytest.approx(0.3))
    assert bpy.ops.chance_island.terrain_preset_add(remove_active=True) == {"FINISHED"}
    assert not written.exists()


BAD_PRESET = """import bpy
settings = bpy.context.scene.chance_island.terrain
settings.erosion_strength = float("nan")
settings.height_scale = 1.0e9
settings.mountain_seeds = 3
settings.land_seeds = 2**40
"""


@pytest.mark.parametrize(
    "text, why",
    [
        (BAD_PRESET, "allowed range"),
        (BAD_PRESET.replace("1.0e9", "100.0").replace("2**40", "7"), "finite"),
        (BAD_PRESET.replace("2**40", "7") + "settings.no_such = 1\n", "no 'no_such'"),
        (BAD_PRESET.replace("2**40", "1 / 0"), "division by zero"),
    ],
)
def test_a_preset_that_fails_half_way_applies_nothing(clean_scene, tmp_path, text, why):
    settings = clean_scene.chance_island.terrain
    before = {name: getattr(settings, name) for name in presets.preset_values("Default")}
    path = tmp_path / "Broken.py"
    path.write_text(text)
    menu = ui_presets.CHANCE_ISLAND_MT_terrain_presets.bl_idname
    with pytest.raises(RuntimeError, match=why):
        apply_preset(filepath=str(path), menu_idname=menu)
    after = {name: getattr(settings, name) for name in before}
    assert after == before
    # A good preset after it still applies whole.
    path.write_text(BAD_PRESET.replace('float("nan")', "0.5").replace("1.0e9", "90.0")
                    .replace("2**40", "7"))  # fmt: skip
    assert apply_preset(filepath=str(path), menu_idname=menu) == {"FINISHED"}
    assert (settings.erosion_strength, settings.height_scale) == (0.5, 90.0)
    assert (settings.mountain_seeds, settings.land_seeds) == (3, 7)


def test_panel_header_has_preset_menu_add_and_remove(clean_scene):
    log = []

    class Layout:
        def __getattr__(self, name):
            def record(*args, **kw):
                log.append((name, args[0] if args else None, kw.get("icon")))
                return self

            return record

    bpy.types.CHANCE_ISLAND_PT_generate.draw_header_preset(
        type("P", (), {"layout": Layout()})(), bpy.context
    )
    assert ("menu", ui_presets.CHANCE_ISLAND_MT_terrain_presets.bl_idname, "PRESET") in log
    assert ("operator", "chance_island.terrain_preset_add", "ADD") in log
    assert ("operator", "chance_island.terrain_preset_add", "REMOVE") in log


def render(scene, path):
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 2
    scene.cycles.device = "CPU"
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    return image_pixels(path).ravel()


def test_unregister_with_island_leaves_scene_renderable(clean_scene, addon, tmp_path):
    bpy.ops.chance_island.generate(size=48, seed=6)
    scene = bpy.context.scene
    before = render(scene, str(tmp_path / "before.png"))
    addon.unregister()
    try:
        assert not hasattr(bpy.types, "CHANCE_ISLAND_OT_generate")
        after = render(bpy.context.scene, str(tmp_path / "after.png"))
    finally:
        addon.register()
    assert np.abs(after - before).max() <= 1 / 255 + 1e-6
    assert before.reshape(-1, 4)[:, :3].std() > 0.02  # the island is in the picture
    assert os.path.exists(tmp_path / "after.png")
