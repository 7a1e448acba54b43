"""Add › Mesh › Chance Island, and the operator's Adjust Last Operation panel."""

from __future__ import annotations

import pytest

bpy = pytest.importorskip("bpy")

from chance_island_addon.core import presets  # noqa: E402
from chance_island_addon.ui import operators  # noqa: E402


class _Recorder:
    """A stand-in for a ``UILayout`` that records what a draw function puts in it."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple, dict]] = []
        self.use_property_split = False
        self.use_property_decorate = True

    def __getattr__(self, name):
        def record(*args, **kwargs):
            self.calls.append((name, args, kwargs))
            return self

        return record


def _menu_draw_functions(menu: str) -> list:
    # Blender keeps a menu's appended draw functions on the class once one is appended.
    return list(getattr(bpy.types, menu)._dyn_ui_initialize())


def test_add_mesh_menu_holds_chance_island_and_unregister_removes_it(addon):
    assert operators.draw_add_menu in _menu_draw_functions("VIEW3D_MT_mesh_add")
    menu = type("Menu", (), {"layout": _Recorder()})()
    operators.draw_add_menu(menu, bpy.context)
    (call,) = menu.layout.calls
    assert call[0] == "operator"
    assert call[1] == ("chance_island.generate",)
    assert call[2]["text"] == "Chance Island"
    addon.unregister()
    try:
        assert operators.draw_add_menu not in _menu_draw_functions("VIEW3D_MT_mesh_add")
    finally:
        addon.register()
    assert operators.draw_add_menu in _menu_draw_functions("VIEW3D_MT_mesh_add")


def test_adjust_last_operation_panel_shows_the_preset_and_main_terrain_settings(addon):
    rna = bpy.ops.chance_island.generate.get_rna_type()
    fake = type("Op", (), {"layout": _Recorder()})()
    operators.CHANCE_ISLAND_OT_generate.draw(fake, bpy.context)
    drawn = [args[1] for name, args, _ in fake.layout.calls if name == "prop"]
    assert drawn[0] == "preset"
    assert drawn[1:] == list(operators.REDO_FIELDS)
    for name in drawn:
        assert name in rna.properties, name
    items = {item.identifier for item in rna.properties["preset"].enum_items}
    assert items == {operators.KEEP_SETTINGS} | {n.upper() for n in presets.PRESETS}


def test_preset_chosen_in_the_operator_applies_once_and_keeps_seed_and_size(clean_scene):
    terrain = clean_scene.chance_island.terrain
    terrain.land_seeds = 60
    assert bpy.ops.chance_island.generate(preset="ATOLL", size=24, seed=5) == {"FINISHED"}
    terrain = bpy.context.scene.chance_island.terrain
    for name, value in presets.preset_values("Atoll").items():
        assert getattr(terrain, name) == pytest.approx(value), name
    cover = bpy.context.scene.chance_island.cover
    for name, value in presets.preset_cover_values("Atoll").items():
        assert getattr(cover, name) == pytest.approx(value), name
    assert (terrain.seed, terrain.size) == (5, 24)
    # The preset is not remembered: the next plain run keeps the settings as they are.
    terrain.height_scale = 31.0
    assert bpy.ops.chance_island.generate(size=24, seed=6) == {"FINISHED"}
    assert bpy.context.scene.chance_island.terrain.height_scale == pytest.approx(31.0)
