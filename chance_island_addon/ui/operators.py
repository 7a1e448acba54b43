"""Operators: Generate Island and Randomize Seed. Thin: they call ``api``."""

from __future__ import annotations

import random

import bpy

from .. import api
from ..core.island import PARTS, regenerating_fields
from ..core.params import field_specs
from . import props


def _operator_fields() -> list[tuple[str, str, str]]:
    """``(part, field, operator property name)`` of every setting that needs regeneration.

    Terrain fields keep their own names (``size``, ``seed`` ...); other parts are
    prefixed with the part name so names never collide.
    """
    out = []
    for part in PARTS:
        for name in regenerating_fields(part):
            out.append((part, name, name if part == "terrain" else f"{part}_{name}"))
    return out


OPERATOR_FIELDS = _operator_fields()


def _operator_annotations() -> dict:
    annotations = {}
    for part, name, op_name in OPERATOR_FIELDS:
        f, spec = next((f, s) for f, s in field_specs(PARTS[part]) if f.name == name)
        annotations[op_name] = props.bpy_property(f, spec)
    return annotations


class CHANCE_ISLAND_OT_generate(bpy.types.Operator):
    """Build a new random island in this scene (replaces the previous island only)"""

    bl_idname = "chance_island.generate"
    bl_label = "Generate Island"
    bl_options = {"REGISTER", "UNDO"}
    __annotations__ = _operator_annotations()

    def invoke(self, context, event):
        """Start from the scene's settings, so the redo panel shows them."""
        settings = context.scene.chance_island
        for part, name, op_name in OPERATOR_FIELDS:
            setattr(self, op_name, getattr(getattr(settings, part), name))
        return self.execute(context)

    def execute(self, context):
        """Store the operator's values in the scene settings, then generate."""
        scene = context.scene
        settings = scene.chance_island
        for part, name, op_name in OPERATOR_FIELDS:
            group = getattr(settings, part)
            if self.properties.is_property_set(op_name):
                setattr(group, name, getattr(self, op_name))
            else:
                setattr(self, op_name, getattr(group, name))
        try:
            params = props.read_params(scene)
        except ValueError as err:
            self.report({"ERROR"}, f"Chance Island: {err}")
            return {"CANCELLED"}

        wm = context.window_manager
        workspace = context.workspace
        wm.progress_begin(0, 1000)

        def progress(fraction: float, stage: str) -> None:
            wm.progress_update(int(fraction * 1000))
            if workspace is not None:
                workspace.status_text_set(f"Chance Island: {stage} ({fraction:.0%})")

        try:
            report = api.generate_island(scene, params, progress=progress)
        except (ValueError, MemoryError) as err:
            self.report({"ERROR"}, f"Chance Island: {err}")
            return {"CANCELLED"}
        finally:
            wm.progress_end()
            if workspace is not None:
                workspace.status_text_set(None)
        self.report({"INFO"}, report.summary())
        return {"FINISHED"}


class CHANCE_ISLAND_OT_randomize_seed(bpy.types.Operator):
    """Pick a new random seed (press Generate Island to build it)"""

    bl_idname = "chance_island.randomize_seed"
    bl_label = "Randomize Seed"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        """Draw a seed from the OS: the one place where randomness is not seeded."""
        spec = next(s for f, s in field_specs(PARTS["terrain"]) if f.name == "seed")
        context.scene.chance_island.terrain.seed = random.SystemRandom().randint(
            int(spec.minimum), int(spec.maximum)
        )
        return {"FINISHED"}


CLASSES = (CHANCE_ISLAND_OT_generate, CHANCE_ISLAND_OT_randomize_seed)
