"""Operators: Generate Island and Randomize Seed. Thin: they call ``api``."""

from __future__ import annotations

import random

import bpy

from .. import api
from ..core import presets
from ..core.island import PARTS, regenerating_fields
from ..core.params import field_specs
from . import props

REDO_FIELDS = (
    "seed",
    "size",
    "extent",
    "height_scale",
    "land_seeds",
    "mountain_seeds",
    "hills",
    "erosion_strength",
    "sea_level",
)
"""Terrain settings the Adjust Last Operation panel shows (the sidebar has them all)."""

KEEP_SETTINGS = "CURRENT"
"""The preset choice that leaves the terrain settings as they are."""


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
    choices = [(KEEP_SETTINGS, "Current Settings", "Keep the terrain settings as they are")]
    choices += [
        (name.upper(), name, f"The built-in {name} terrain preset") for name in presets.PRESETS
    ]
    annotations["preset"] = bpy.props.EnumProperty(
        name="Preset",
        description="A built-in terrain preset applied to the terrain settings (seed and "
        "size are kept)",
        items=choices,
        default=KEEP_SETTINGS,
        options={"SKIP_SAVE"},
    )
    # The preset whose values the terrain settings already hold: choosing a preset in the
    # Adjust Last Operation panel applies it once, so a later edit of one of its values
    # (the height, say) is kept instead of being overwritten by the preset again.
    annotations["applied_preset"] = bpy.props.StringProperty(
        default=KEEP_SETTINGS, options={"HIDDEN", "SKIP_SAVE"}
    )
    return annotations


class CHANCE_ISLAND_OT_generate(bpy.types.Operator):
    """Build a new random island in this scene (replaces the previous island only)"""

    bl_idname = "chance_island.generate"
    bl_label = "Generate Island"
    bl_options = {"REGISTER", "UNDO"}
    __annotations__ = _operator_annotations()

    def invoke(self, context, event):
        """Start from the scene's settings, then generate in the background (Esc cancels).

        Without a window (background mode, scripts) this is a plain :meth:`execute`.
        """
        settings = context.scene.chance_island
        for part, name, op_name in OPERATOR_FIELDS:
            setattr(self, op_name, getattr(getattr(settings, part), name))
        if bpy.app.background or context.window is None:
            return self.execute(context)
        if RUNNING.runner is not None:
            self.report({"WARNING"}, "Chance Island: a generation is already running")
            return {"CANCELLED"}
        params = self._store_and_read(context)
        if params is None:
            return {"CANCELLED"}
        wm = context.window_manager
        self._runner = GenerateRunner(context.scene, params)
        self._timer = wm.event_timer_add(TIMER_STEP, window=context.window)
        RUNNING.start(self._runner, context)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        """Advance the generation on timer events; Esc cancels (the old island stays)."""
        result = self._runner.handle(event.type)
        if result in {"FINISHED", "CANCELLED"}:
            context.window_manager.event_timer_remove(self._timer)
            RUNNING.stop(context)
            if self._runner.error is not None:
                self.report({"ERROR"}, f"Chance Island: {self._runner.error}")
            elif result == "CANCELLED":
                self.report({"WARNING"}, "Chance Island: cancelled, the previous island was kept")
            else:
                self.report({"INFO"}, self._runner.build.report.summary())
            return {result}
        RUNNING.update(context)
        return {result}

    def draw(self, context):
        """The Adjust Last Operation panel: the preset and the main terrain settings."""
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(self, "preset")
        for name in REDO_FIELDS:
            layout.prop(self, name)
        layout.label(text="Every setting: sidebar › Chance Island", icon="INFO")

    def _apply_preset(self) -> None:
        """Write the chosen preset's values into the operator's terrain fields, once."""
        if self.preset == self.applied_preset:
            return
        self.applied_preset = self.preset
        if self.preset == KEEP_SETTINGS:
            return
        for name, value in presets.preset_values(self.preset).items():
            setattr(self, name, value)
        for name, value in presets.preset_cover_values(self.preset).items():
            setattr(self, f"cover_{name}", value)

    def _store_and_read(self, context):
        scene = context.scene
        settings = scene.chance_island
        self._apply_preset()
        previous = []
        for part, name, op_name in OPERATOR_FIELDS:
            group = getattr(settings, part)
            if self.properties.is_property_set(op_name) or (
                part in presets.PRESET_PARTS and self.applied_preset != KEEP_SETTINGS
            ):
                previous.append((group, name, getattr(group, name)))
                setattr(group, name, getattr(self, op_name))
            else:
                setattr(self, op_name, getattr(group, name))
        try:
            return props.read_params(scene)
        except ValueError as err:
            # A bad value (NaN ...) never stays in the scene's settings.
            for group, name, value in previous:
                setattr(group, name, value)
            self.report({"ERROR"}, f"Chance Island: {err}")
            return None

    def execute(self, context):
        """Store the operator's values in the scene settings, then generate (blocking)."""
        scene = context.scene
        params = self._store_and_read(context)
        if params is None:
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
        except (ValueError, MemoryError, api.GenerationError) as err:
            self.report({"ERROR"}, f"Chance Island: {err}")
            return {"CANCELLED"}
        finally:
            wm.progress_end()
            if workspace is not None:
                workspace.status_text_set(None)
        api.apply_look(scene)
        self.report({"INFO"}, report.summary())
        return {"FINISHED"}


TIMER_STEP = 0.05
"""Seconds between two modal steps of a running generation."""


class GenerateRunner:
    """The modal operator's logic, free of Blender events so tests can drive it.

    ``handle(event_type)`` gets Blender's event type string: ``"TIMER"`` advances the
    generation, ``"ESC"`` cancels it, anything else passes through to the UI. Returns the
    operator result (``"RUNNING_MODAL"``, ``"PASS_THROUGH"``, ``"FINISHED"``,
    ``"CANCELLED"``). The heightmap runs in a worker thread; once it is done, the build
    steps run in one go on this thread (bpy is not thread-safe, and doing them in one
    step means no undo or edit can slip in between two of them).
    """

    def __init__(self, scene: bpy.types.Scene, params) -> None:
        self.build = api.IslandBuild(scene, params, threaded=True, poll=0.0)
        self._stages = self.build.stages()
        self.error: str | None = None

    @property
    def fraction(self) -> float:
        """Progress of the running generation, 0..1."""
        return self.build.fraction

    @property
    def stage(self) -> str:
        """Name of the current stage."""
        return self.build.stage

    def handle(self, event_type: str) -> str:
        """React to one event (see the class docstring)."""
        if event_type == "ESC":
            self.cancel()
            return "CANCELLED"
        if event_type != "TIMER":
            return "PASS_THROUGH"
        try:
            next(self._stages)
            if self.build.heightmap_done:
                for _ in self._stages:  # heightmap done: build everything now
                    pass
            else:
                return "RUNNING_MODAL"
        except StopIteration:
            pass
        except (ValueError, MemoryError, api.GenerationError) as err:
            self.error = str(err)
            return "CANCELLED"
        api.apply_look(self.build.scene)
        return "FINISHED"

    def cancel(self) -> None:
        """Stop the generation; the scene is left as it was before it started."""
        self.build.cancel()
        self._stages.close()


class _Running:
    """The generation in progress (one at a time), for the panel and the status bar."""

    def __init__(self) -> None:
        self.runner: GenerateRunner | None = None

    def start(self, runner: GenerateRunner, context) -> None:
        self.runner = runner
        bpy.types.STATUSBAR_HT_header.prepend(draw_status_progress)
        self.update(context)

    def update(self, context) -> None:
        runner = self.runner
        if runner is None:
            return
        if context.workspace is not None:
            context.workspace.status_text_set(
                f"Chance Island: {runner.stage} ({runner.fraction:.0%}), Esc to cancel"
            )
        context.window_manager.progress_update(int(runner.fraction * 1000))
        for window in context.window_manager.windows:
            for area in window.screen.areas:
                if area.type in {"VIEW_3D", "STATUSBAR"}:
                    area.tag_redraw()

    def stop(self, context) -> None:
        self.runner = None
        try:
            bpy.types.STATUSBAR_HT_header.remove(draw_status_progress)
        except ValueError:
            pass
        if context.workspace is not None:
            context.workspace.status_text_set(None)
        self.update(context)


RUNNING = _Running()


def draw_progress(layout) -> bool:
    """Draw the running generation's progress bar into ``layout``; False when none runs."""
    runner = RUNNING.runner
    if runner is None:
        return False
    layout.progress(
        factor=runner.fraction, type="BAR", text=f"{runner.stage} ({runner.fraction:.0%})"
    )
    layout.label(text="Esc to cancel", icon="CANCEL")
    return True


def draw_status_progress(self, context) -> None:
    """Status bar: a progress bar while an island is being generated."""
    runner = RUNNING.runner
    if runner is not None:
        self.layout.progress(
            factor=runner.fraction, type="BAR", text=f"Chance Island: {runner.stage}"
        )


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


def draw_add_menu(self, context) -> None:
    """Add › Mesh: the Chance Island entry (a new island from the scene's settings)."""
    self.layout.operator(CHANCE_ISLAND_OT_generate.bl_idname, text="Chance Island", icon="WORLD")


ADD_MENUS = (("VIEW3D_MT_mesh_add", draw_add_menu),)
"""``(menu type name, draw function)`` of each Blender menu the add-on appends to."""


CLASSES = (CHANCE_ISLAND_OT_generate, CHANCE_ISLAND_OT_randomize_seed)
