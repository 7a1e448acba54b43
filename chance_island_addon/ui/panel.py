"""The "Generate Island" panel in the 3D viewport's sidebar, and one sub-panel per part."""

from __future__ import annotations

import bpy

from ..core.island import PARTS
from ..core.params import field_specs

CATEGORY = "Chance Island"
# Fields drawn in the main panel; the rest of the terrain goes to its sub-panel.
MAIN_FIELDS = ("seed", "size")


class CHANCE_ISLAND_PT_generate(bpy.types.Panel):
    """Seed, size and the Generate button"""

    bl_label = "Generate Island"
    bl_idname = "CHANCE_ISLAND_PT_generate"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = CATEGORY

    def draw_header_preset(self, context):
        """Terrain presets in the header: menu, add, remove."""
        from .presets import draw_preset_header

        draw_preset_header(self.layout)

    def draw(self, context):
        """Draw seed (with randomize), size, Generate (or its progress) and Auto Update."""
        from .operators import draw_progress

        layout = self.layout
        settings = context.scene.chance_island
        terrain = settings.terrain
        row = layout.row(align=True)
        row.prop(terrain, "seed")
        row.operator("chance_island.randomize_seed", text="", icon="FILE_REFRESH")
        layout.prop(terrain, "size")
        if not draw_progress(layout):
            row = layout.row(align=True)
            row.operator("chance_island.generate", icon="WORLD")
            row.prop(settings, "auto_update", toggle=True, icon="FILE_REFRESH")


def draw_engine_choice(layout: bpy.types.UILayout, requested: str) -> None:
    """One line: the engine a render will use on this machine, and why."""
    from ..scene.render_engine import engine_choice

    choice = engine_choice(requested)
    icon = "SHADING_RENDERED" if choice.name == "eevee" else "RENDER_STILL"
    layout.label(text=f"Renders with {choice.label}", icon=icon)


def _sub_panel(part: str, skip: tuple[str, ...] = ()) -> type:
    names = [f.name for f, _ in field_specs(PARTS[part]) if f.name not in skip]

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        group = getattr(context.scene.chance_island, part)
        for name in names:
            layout.prop(group, name)
        if part == "render":
            draw_engine_choice(layout, group.engine)

    return type(
        f"CHANCE_ISLAND_PT_{part}",
        (bpy.types.Panel,),
        {
            "bl_label": part.replace("_", " ").title(),
            "bl_idname": f"CHANCE_ISLAND_PT_{part}",
            "bl_space_type": "VIEW_3D",
            "bl_region_type": "UI",
            "bl_category": CATEGORY,
            "bl_parent_id": CHANCE_ISLAND_PT_generate.bl_idname,
            "bl_options": {"DEFAULT_CLOSED"},
            "draw": draw,
            "__doc__": f"Chance Island {part} settings",
        },
    )


SUB_PANELS = tuple(_sub_panel(part, MAIN_FIELDS if part == "terrain" else ()) for part in PARTS)

CLASSES = (CHANCE_ISLAND_PT_generate, *SUB_PANELS)
