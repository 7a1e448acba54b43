"""Terrain presets through Blender's preset mechanism: a menu plus add/remove buttons.

The built-in presets ship inside the add-on (``presets/terrain/*.py``, generated from
``core/presets.py``); presets the user adds are written by ``AddPresetBase`` to the user's
``scripts/presets/chance_island/terrain`` folder. The menu lists both.

Choosing one runs :class:`CHANCE_ISLAND_OT_execute_terrain_preset`, not Blender's
``script.execute_preset``: Blender runs the file line by line on the settings, so a line that
fails (a value out of range) leaves the lines before it applied, clamped or non-finite. Ours
reads the whole file first, checks every value, and stores all of them or none.
"""

from __future__ import annotations

import os

import bpy
from bl_operators.presets import AddPresetBase

from ..core import presets

PRESET_SUBDIR = os.path.join("chance_island", "terrain")
SHIPPED_DIR = os.path.join(os.path.dirname(os.path.dirname(__file__)), "presets", "terrain")


def search_paths() -> list[str]:
    """Folders the preset menu lists: the shipped presets first, then the user's."""
    return [SHIPPED_DIR, *bpy.utils.preset_paths(PRESET_SUBDIR)]


class CHANCE_ISLAND_OT_execute_terrain_preset(bpy.types.Operator):
    """Apply a terrain preset: every value it sets, or none when one of them is not valid"""

    bl_idname = "chance_island.execute_terrain_preset"
    bl_label = "Apply Terrain Preset"
    bl_options = {"REGISTER", "UNDO"}

    filepath: bpy.props.StringProperty(subtype="FILE_PATH", options={"SKIP_SAVE"})
    menu_idname: bpy.props.StringProperty(options={"SKIP_SAVE"})

    def execute(self, context):
        """Read the preset file, validate it whole, then store it (as ``execute_preset``)."""
        from . import props

        settings = context.scene.chance_island
        try:
            island = props.read_params(context.scene)
            current = {part: getattr(island, part) for part in presets.PRESET_PARTS}
            with open(self.filepath, encoding="utf-8") as fh:
                values = presets.read_preset_script(fh.read(), current, self.filepath)
            new = {
                part: presets.apply_preset_values(current[part], values[part])
                for part in presets.PRESET_PARTS
            }
        except Exception as err:  # the preset is the user's Python: any error refuses it
            name = os.path.basename(self.filepath)
            self.report({"ERROR"}, f"Chance Island: preset {name} not applied: {err}")
            return {"CANCELLED"}
        before = [
            (getattr(settings, part), name, getattr(getattr(settings, part), name))
            for part in presets.PRESET_PARTS
            for name in values[part]
        ]
        try:
            for part in presets.PRESET_PARTS:
                group = getattr(settings, part)
                for name in values[part]:
                    if getattr(group, name) != getattr(new[part], name):
                        setattr(group, name, getattr(new[part], name))
        except BaseException:
            for group, name, value in before:  # all or nothing, even here
                setattr(group, name, value)
            raise
        if self.menu_idname:
            # The menu shows the preset chosen last, and "remove" removes that one.
            menu = getattr(bpy.types, self.menu_idname)
            menu.bl_label = bpy.path.display_name(
                os.path.basename(self.filepath), title_case=False
            )
        return {"FINISHED"}


class CHANCE_ISLAND_MT_terrain_presets(bpy.types.Menu):
    """Terrain presets (built-in and your own)"""

    bl_label = "Terrain Presets"
    bl_idname = "CHANCE_ISLAND_MT_terrain_presets"
    preset_subdir = PRESET_SUBDIR
    preset_operator = CHANCE_ISLAND_OT_execute_terrain_preset.bl_idname

    def draw(self, context):
        """List the preset files of every search path; choosing one runs it."""
        self.path_menu(
            search_paths(),
            self.preset_operator,
            props_default={"menu_idname": self.bl_idname},
            filter_ext=lambda ext: ext.lower() == ".py",
        )


class CHANCE_ISLAND_OT_terrain_preset_add(AddPresetBase, bpy.types.Operator):
    """Add a terrain preset from the current settings, or remove the active one"""

    bl_idname = "chance_island.terrain_preset_add"
    bl_label = "Add Terrain Preset"
    preset_menu = CHANCE_ISLAND_MT_terrain_presets.bl_idname
    preset_subdir = PRESET_SUBDIR
    preset_defines = [presets.PRESET_DEFINE, presets.COVER_DEFINE]
    # Generated from the parameters, so new terrain fields are saved automatically; the
    # treeline and snowline heights go with the terrain (they belong to its kind of relief).
    preset_values = [f"settings.{name}" for name in presets.preset_values("Default")] + [
        f"cover.{name}" for name in presets.COVER_FIELDS
    ]


def draw_preset_header(layout) -> None:
    """The preset row of the panel header: menu, add and remove."""
    row = layout.row(align=True)
    row.menu(CHANCE_ISLAND_MT_terrain_presets.bl_idname, text="", icon="PRESET")
    row.operator(CHANCE_ISLAND_OT_terrain_preset_add.bl_idname, text="", icon="ADD")
    remove = row.operator(CHANCE_ISLAND_OT_terrain_preset_add.bl_idname, text="", icon="REMOVE")
    remove.remove_active = True


def shipped_path(name: str) -> str:
    """Path of the shipped preset file of built-in preset ``name``."""
    return os.path.join(SHIPPED_DIR, f"{name}.py")


CLASSES = (
    CHANCE_ISLAND_OT_execute_terrain_preset,
    CHANCE_ISLAND_MT_terrain_presets,
    CHANCE_ISLAND_OT_terrain_preset_add,
)
