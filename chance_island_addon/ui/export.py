"""Export operators (heightmap, splat map) and the Export sub-panel. Thin: they call ``api``."""

from __future__ import annotations

import os

import bpy
from bpy_extras.io_utils import ExportHelper

from .. import api
from ..core.engines import unity_terrain_size
from ..core.export import HEIGHTMAP_FORMATS
from . import panel

ENGINES = (
    ("NONE", "None", "The plain export: the island's samples, or the size chosen below"),
    ("UNITY", "Unity", "RAW (.raw, .r16) of 33-4097 a side; larger maps in <name>_<x>_<z> tiles"),
    ("UNREAL", "Unreal", "One of Unreal's landscape sizes (.png or .r16), with its scale"),
    ("GODOT", "Godot", "Half-float EXR (or .r16) for the hterrain importer"),
)

SIZE_MODES = (
    ("SAME", "Island Size", "As many samples per side as the island's heightmap"),
    ("UNITY", "Unity (2\u207f+1)", "The next 2\u207f+1 samples per side (Unity terrains)"),
    ("CUSTOM", "Custom", "A size of your choice"),
)


def _size(op, scene) -> int | None:
    if op.size_mode == "SAME":
        return None
    heights, _, _ = api.island_heights(scene)
    if op.size_mode != "UNITY":
        return op.custom_size
    return unity_terrain_size(heights.shape[0])


class _ExportBase(ExportHelper):
    size_mode: bpy.props.EnumProperty(name="Size", items=SIZE_MODES, default="SAME")
    custom_size: bpy.props.IntProperty(
        name="Samples", description="Samples per side", default=513, min=2, max=16385
    )

    @classmethod
    def poll(cls, context):
        """Only when the scene has an island."""
        from ..scene import collections, terrain

        return collections.find_object(context.scene, terrain.ROLE) is not None

    def run(self, context, write) -> set[str]:
        try:
            write(context.scene, self.filepath, _size(self, context.scene))
        except (ValueError, OSError) as err:
            self.report({"ERROR"}, f"Chance Island: {err}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Chance Island: wrote {self.filepath}")
        return {"FINISHED"}


class CHANCE_ISLAND_OT_export_heightmap(_ExportBase, bpy.types.Operator):
    """Export the heightmap for game engines: 16-bit PNG, RAW .r16 or 32-bit float EXR"""

    bl_idname = "chance_island.export_heightmap"
    bl_label = "Export Heightmap"
    filename_ext = ".png"
    filter_glob: bpy.props.StringProperty(
        default=";".join(f"*{e}" for e in HEIGHTMAP_FORMATS), options={"HIDDEN"}
    )

    def check(self, context):
        """Keep a known extension the user typed (.r16, .exr ...) instead of forcing .png."""
        ext = os.path.splitext(self.filepath)[1].lower()
        if ext in HEIGHTMAP_FORMATS:
            return False
        return super().check(context)

    engine: bpy.props.EnumProperty(
        name="Engine",
        description="Shape the export for a game engine's terrain importer",
        items=ENGINES,
        default="NONE",
    )

    def execute(self, context):
        """Write the heightmap (or its tiles) and its JSON sidecar (``<file>.json``)."""
        engine = None if self.engine == "NONE" else self.engine.lower()

        def write(scene, path, size):
            api.export_heightmap(scene, path, None if engine else size, engine=engine)

        return self.run(context, write)


class CHANCE_ISLAND_OT_export_splat(_ExportBase, bpy.types.Operator):
    """Export the splat map: RGBA PNG with the sand, grass, rock and snow weights"""

    bl_idname = "chance_island.export_splat"
    bl_label = "Export Splat Map"
    filename_ext = ".png"
    filter_glob: bpy.props.StringProperty(default="*.png", options={"HIDDEN"})

    def execute(self, context):
        """Write the splat map."""
        return self.run(context, api.export_splat)


class CHANCE_ISLAND_PT_export(bpy.types.Panel):
    """Export the island for game engines and other terrain tools"""

    bl_label = "Export"
    bl_idname = "CHANCE_ISLAND_PT_export"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = panel.CATEGORY
    bl_parent_id = panel.CHANCE_ISLAND_PT_generate.bl_idname
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        """Two buttons that open a file browser."""
        col = self.layout.column(align=True)
        col.operator(CHANCE_ISLAND_OT_export_heightmap.bl_idname, icon="IMAGE_DATA")
        col.operator(CHANCE_ISLAND_OT_export_splat.bl_idname, icon="TEXTURE")


CLASSES = (
    CHANCE_ISLAND_OT_export_heightmap,
    CHANCE_ISLAND_OT_export_splat,
    CHANCE_ISLAND_PT_export,
)
