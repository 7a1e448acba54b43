"""Scripting entry points shared by the UI operators and ``scripts/``.

Typical use from a script::

    from chance_island_addon import api
    from chance_island_addon.core.island import IslandParams

    params = IslandParams.from_values({"terrain": {"seed": 7, "size": 256}})
    report = api.generate_island(bpy.context.scene, params)
    # One setting changed: only the stages that read it rerun (the panel's Auto Update).
    report = api.update_island(bpy.context.scene, params.replace("scatter", density=0.5))
"""

from __future__ import annotations

import dataclasses
import json
import threading
import time
import uuid
from collections.abc import Callable, Iterator

import bpy
import numpy as np

from .core.island import IslandParams
from .core.params import field_specs, from_mapping
from .core.terrain import TerrainMaps, generate_terrain
from .scene import (
    camera,
    collections,
    culling,
    hierarchy,
    lighting,
    render_engine,
    rivers,
    scatter,
    selfcontained,
    sky,
    terrain,
    terrain_mesh,
    terrain_viewport,
    transaction,
    water,
)
from .scene import compositor as post_effects

ProgressFn = Callable[[float, str], None]


@dataclasses.dataclass
class GenerationReport:
    """What one generation did, for the operator's report and the CLI's log."""

    seed: int
    size: int
    land_fraction: float
    timings: dict[str, float]
    maps: TerrainMaps
    culling: culling.CullReport | None = None

    def summary(self) -> str:
        """One line: seed, size, land fraction and the time of each stage."""
        times = ", ".join(f"{k} {v:.2f} s" for k, v in self.timings.items())
        return f"Island seed {self.seed}, {self.size}², land {self.land_fraction:.0%} ({times})"


MapsSource = Callable[[], "TerrainMaps | None"]
"""A heightmap being computed elsewhere: called once, returns it (None: compute it here)."""


def generate_island(
    scene: bpy.types.Scene,
    params: IslandParams,
    progress: ProgressFn | None = None,
    maps: TerrainMaps | MapsSource | None = None,
) -> GenerationReport:
    """Build (or rebuild) the island of ``scene`` from ``params``.

    The heightmap is computed before anything in the scene changes, and the new island is
    built beside the previous one and swapped in only when every build step succeeded
    (``scene/transaction.py``): a failure anywhere leaves the previous island as it was.
    Only our own collection tree and data are modified.

    Parameters
    ----------
    scene:
        Target scene.
    params:
        Validated settings of every part.
    progress:
        Optional ``progress(fraction, stage)`` callback.
    maps:
        The heightmap of ``params.terrain``, when it was computed elsewhere; None computes
        it. Or a function returning it (or None: computed here then), called once the
        steps that need no heightmap (:data:`PREPARE_STEPS`) are built: the command line
        computes the heightmap in a worker process meanwhile.

    Returns
    -------
    GenerationReport

    Raises
    ------
    ValueError, MemoryError
        Bad parameters, ``maps`` of other terrain settings, or a size too large for this
        machine (nothing changed).
    GenerationError
        A build step failed (the previous island was restored).
    """
    build = IslandBuild(scene, params, progress=progress, maps=maps)
    for _ in build.stages():
        pass
    assert build.report is not None
    return build.report


class GenerationError(RuntimeError):
    """A build step failed; the previous island was restored. The message names the step."""


class HeightmapCancelledError(Exception):
    """Raised inside the heightmap thread to stop it between two of its stages."""


class IslandBuild:
    """One generation, run as a sequence of stages that can be stopped between any two.

    :meth:`stages` is a generator of ``(fraction, stage name)``; iterating it to the end
    builds the island and sets :attr:`report`. Closing it early (``gen.close()``, what
    the modal operator does on Esc) or a failure in any stage leaves the scene exactly as
    it was. With ``threaded=True`` the heightmap (pure numpy, no bpy) is computed in a
    worker thread and the generator yields while it runs, so a modal operator can keep
    the UI responsive; every bpy call stays on the calling thread.

    Parameters
    ----------
    scene:
        Target scene.
    params:
        Validated settings of every part.
    progress:
        Optional ``progress(fraction, stage)`` callback, called on the calling thread.
    threaded:
        Compute the heightmap in a worker thread.
    poll:
        With ``threaded``, seconds each resume waits for the worker before yielding.
    maps:
        A heightmap of ``params.terrain`` computed elsewhere, used instead of computing it,
        or a function returning one (see :func:`generate_island`).
    only:
        Stage names to run (a partial rebuild, see :func:`update_island`); None runs all.
        The other stages keep what the previous build left in the scene.
    """

    HEIGHTMAP_SHARE = 0.8
    """Fraction of the progress bar the heightmap takes."""

    def __init__(
        self,
        scene: bpy.types.Scene,
        params: IslandParams,
        progress: ProgressFn | None = None,
        threaded: bool = False,
        poll: float = 0.05,
        maps: TerrainMaps | MapsSource | None = None,
        only: frozenset[str] | None = None,
    ) -> None:
        self.scene = scene
        self._given_maps = maps
        self._requested = params
        self.only = only
        self.params = params
        self.progress = progress
        self.threaded = threaded
        self.poll = poll
        self.report: GenerationReport | None = None
        self.fraction = 0.0
        self.stage = "starting"
        self.heightmap_done = False
        self._cancel = threading.Event()

    def _report(self, fraction: float, stage: str) -> tuple[float, str]:
        self.fraction, self.stage = fraction, stage
        if self.progress is not None:
            self.progress(fraction, stage)
        return fraction, stage

    def cancel(self) -> None:
        """Ask a running heightmap thread to stop at its next stage."""
        self._cancel.set()

    def _checked(self, maps: TerrainMaps) -> TerrainMaps:
        if maps.params != self.params.terrain:
            raise ValueError("the given heightmap was made with other terrain settings")
        return maps

    def _pending_maps(self) -> TerrainMaps:
        """The heightmap of a :data:`MapsSource` (computed here when it gives none)."""
        source, self._given_maps = self._given_maps, None
        maps = source()
        if maps is None:
            for _ in self._heightmap():
                pass
            return self._maps
        return self._checked(maps)

    def _heightmap(self) -> Iterator[tuple[float, str]]:
        share = self.HEIGHTMAP_SHARE
        if self._given_maps is not None:
            self._maps = self._checked(self._given_maps)
            return
        if self.params.heightmap.file:
            # A real heightmap: read and dressed here (errors before anything is built);
            # the terrain's size, extent and height scale become the file's.
            from .heightmap_io import imported_island

            self.params, self._maps = imported_island(self.params)
            return
        if not self.threaded:
            self._maps = generate_terrain(
                self.params.terrain, progress=lambda f, s: self._report(share * f, s)
            )
            return
        latest: list[tuple[float, str]] = [(0.0, "heightmap")]
        result: dict[str, object] = {}

        def worker_progress(fraction: float, stage: str) -> None:
            if self._cancel.is_set():
                raise HeightmapCancelledError()
            latest.append((share * fraction, stage))

        def worker() -> None:
            try:
                result["maps"] = generate_terrain(self.params.terrain, progress=worker_progress)
            except BaseException as err:  # handed to the main thread below
                result["error"] = err

        thread = threading.Thread(target=worker, name="chance-island-heightmap", daemon=True)
        thread.start()
        try:
            while thread.is_alive():
                thread.join(self.poll)
                yield self._report(*latest[-1])
        finally:
            if thread.is_alive():  # closed early: stop the worker, wait for it to end
                self._cancel.set()
                thread.join()
        if "error" in result:
            raise result["error"]  # type: ignore[misc]
        self._maps = result["maps"]  # type: ignore[assignment]

    def stages(self) -> Iterator[tuple[float, str]]:
        """Run the generation, yielding ``(fraction, stage)`` between stages.

        Raises
        ------
        ValueError, MemoryError
            From the heightmap (nothing changed).
        GenerationError
            A build step failed (the previous island was restored).
        """
        params, scene = self.params, self.scene
        timings: dict[str, float] = {}
        # A heightmap still being computed elsewhere is asked for only after the steps
        # that need none: they are built meanwhile.
        pending = callable(self._given_maps)
        maps: TerrainMaps | None = None
        if not pending:
            t0 = time.perf_counter()
            yield self._report(0.0, "heightmap")
            yield from self._heightmap()
            maps = self._maps
            params = self.params  # an imported heightmap sets the terrain's scale
            self.heightmap_done = True
            timings["heightmap"] = time.perf_counter() - t0

        steps: list[tuple[str, BuildStep]] = [
            (stage, lambda scene, params, maps, step=step: step(scene, params))
            for stage, step in PREPARE_STEPS
        ]
        if pending:
            steps.append(("heightmap", None))
        steps += list(BUILD_STEPS)
        cull: list = []

        def cull_step(scene, params, maps):
            # Culling last: it needs every object in place (see cull_for_frames).
            culling.store_settings(
                scene, params.camera.culling, params.camera.cull_margin * params.terrain.extent
            )
            cull.append(culling.cull_for_frames(scene, maps=maps))

        steps.append(("culling", cull_step))
        steps.append(("packing images", _finish_scene))
        if self.only is not None:
            steps = [(stage, step) for stage, step in steps if stage in self.only]
        done = False
        txn = transaction.IslandTransaction(scene)
        txn.begin()
        try:
            for index, (stage, step) in enumerate(steps):
                share = self.HEIGHTMAP_SHARE
                yield self._report(share + (1.0 - share) * index / len(steps), stage)
                t0 = time.perf_counter()
                if step is None:  # the pending heightmap: wait for it here
                    maps = self._pending_maps()
                    self.heightmap_done = True
                    timings[stage] = time.perf_counter() - t0
                    continue
                try:
                    result = step(scene, params, maps)
                except (ValueError, MemoryError):
                    raise
                except Exception as err:
                    raise GenerationError(
                        f"building {stage} failed ({type(err).__name__}: {err}); "
                        "the previous island was kept"
                    ) from err
                timings[stage] = time.perf_counter() - t0
                if stage == "terrain mesh" and isinstance(result, float):
                    timings["mesh"] = result
            txn.commit()
            done = True
        finally:
            if not done:
                txn.rollback()
        scene["ci_last_seed"] = params.terrain.seed
        scene["ci_last_terrain"] = json.dumps(dataclasses.asdict(params.terrain))
        _remember_build(scene, self._requested, params, maps)
        self._report(1.0, "done")
        self.report = GenerationReport(
            seed=params.terrain.seed,
            size=params.terrain.size,
            land_fraction=float((maps.heights > 0).mean()),
            timings=timings,
            maps=maps,
            culling=cull[0] if cull else None,
        )


def _build_terrain_step(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> float:
    # The land cover last: the heightmap's own attributes are written while it may still
    # be being computed elsewhere (the command line's worker).
    _, seconds = terrain.build_terrain(
        scene, maps, lambda: rivers.terrain_attributes(maps, params)
    )
    return seconds


def _finish_scene(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> None:
    # A saved .blend must render without the add-on: pack every image the island uses.
    selfcontained.pack_island_images(scene)
    # Last: the viewport's copy samples every attribute the steps wrote on the terrain.
    terrain_viewport.update_viewport_terrain(scene, params.render.viewport_resolution)


def _apply_render(scene: bpy.types.Scene) -> None:
    settings = part_params(scene, "render")
    render_engine.apply_render(scene, settings)
    # The copy is remade only when its resolution changed (not for an engine change).
    terrain_viewport.update_viewport_terrain(scene, settings.viewport_resolution, rebuild=False)


def _build_post(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> None:
    # Rain, post effects and minimap: all live settings, applied from the scene's values.
    scene["ci_terrain_top"] = float(maps.heights.max())
    post_effects.clear_trail_history(scene)
    post_effects.build_compositor(scene, seed=params.terrain.seed)
    render_engine.apply_render(scene, params.render)


def _prepare_shared_data(scene: bpy.types.Scene, params: IslandParams) -> None:
    # The materials and node groups the later steps use, made (or appended from the node
    # cache) before the heightmap is there; those steps find them current and reuse them.
    from . import nodes
    from .scene import materials

    materials.ensure_material("terrain")  # and the packed normal maps
    if params.water.enabled:
        materials.ensure_material("water")
        nodes.build_group(water.MODIFIER)
    if params.rivers.enabled:
        materials.named_material(*rivers.MATERIAL)
    if params.hierarchy.enabled:
        for kind in hierarchy.MATERIALS:
            hierarchy.material(kind)
    nodes.build_group(lighting.GROUP)


PrepareStep = Callable[[bpy.types.Scene, IslandParams], None]

PREPARE_STEPS: list[tuple[str, PrepareStep]] = [
    ("sky", lambda scene, params: sky.build_sky(scene, params.sky)),
    ("materials and node groups", _prepare_shared_data),
    ("scatter prototypes", scatter.build_scatter_objects),
]
"""Stage name → builder of a part that needs no heightmap, run first (in order)."""

BuildStep = Callable[[bpy.types.Scene, IslandParams, TerrainMaps], None]

BUILD_STEPS: list[tuple[str, BuildStep]] = [
    # The heightmap alone first; the terrain mesh and what follows need its land cover
    # too (rivers.waters), which the command line's worker computes meanwhile.
    ("water", lambda scene, params, maps: water.build_water(scene, params.water, maps)),
    ("camera", camera.build_camera),
    ("hierarchy", hierarchy.build_hierarchy),
    ("terrain mesh", _build_terrain_step),
    ("rivers and lakes", rivers.build_rivers),
    ("scatter", scatter.place_scatter),
    (
        "lighting",
        lambda scene, params, maps: lighting.build_lighting(scene, params.lighting, maps),
    ),
    ("rain, effects and minimap", _build_post),
]
"""Stage name → builder, run in order after the :data:`PREPARE_STEPS`. A part adds one line
here (and its heightmap-free part to :data:`PREPARE_STEPS`)."""


def apply_live(scene: bpy.types.Scene, part: str) -> None:
    """Apply a setting that needs no regeneration (time of day, shading, effects ...).

    Parameters
    ----------
    scene:
        The scene whose setting changed.
    part:
        The part whose settings changed.
    """
    # No live settings exist yet; parts that add them register their appliers here.
    handler = LIVE_APPLIERS.get(part)
    if handler is not None and collections.island_root(scene, create=False) is not None:
        handler(scene)


def part_params(scene: bpy.types.Scene, part: str):
    """The validated params record of one part, read from the scene's settings."""
    from .core.island import PARTS

    group = getattr(scene.chance_island, part)
    cls = PARTS[part]
    return from_mapping(cls, {f.name: getattr(group, f.name) for f, _ in field_specs(cls)})


def _apply_post(scene: bpy.types.Scene) -> None:
    # Earlier frames of the trail were made with the old settings: forget them.
    post_effects.clear_trail_history(scene)
    post_effects.build_compositor(scene)


def _apply_effects(scene: bpy.types.Scene) -> None:
    # One effect value: written into its node; a toggle (a new chain layout) rebuilds.
    post_effects.clear_trail_history(scene)
    if not post_effects.update_effect_values(scene):
        post_effects.build_compositor(scene)


LIVE_APPLIERS: dict[str, Callable[[bpy.types.Scene], None]] = {
    "rain": _apply_post,
    "effects": _apply_effects,
    "minimap": _apply_post,
    "sky": lambda scene: sky.apply_sky(scene, part_params(scene, "sky")),
    "water": lambda scene: water.apply_water(scene, part_params(scene, "water")),
    "lighting": lambda scene: lighting.apply_lighting(scene, part_params(scene, "lighting")),
    "render": _apply_render,
}
"""Part name → function that re-applies that part's live settings to a scene."""


# ---------------------------------------------------------------------------
# Partial rebuilds (the panel's Auto Update): rerun only the steps a change reaches
# ---------------------------------------------------------------------------

MAPS = "maps"
"""What :data:`STEP_READS` calls the heightmap (made from the ``terrain`` and
``heightmap`` parts)."""

HEIGHTMAP_PARTS = frozenset({"terrain", "heightmap"})
"""The parts the heightmap is computed from: a change of one reruns it."""

STEP_READS: dict[str, frozenset[str]] = {
    "sky": frozenset({"sky"}),
    # The materials it makes depend on which parts are switched on.
    "materials and node groups": frozenset({"water", "rivers", "hierarchy"}),
    # The prototypes' shapes and the scatter object's settings: two terrain fields only.
    "scatter prototypes": frozenset({"scatter", "terrain.seed", "terrain.beach_width"}),
    "water": frozenset({"water", MAPS}),
    "camera": frozenset({"camera", "sky", MAPS}),  # the still shot faces the sun's side
    "hierarchy": frozenset({"hierarchy", "camera", "sky", MAPS}),
    # The land cover and wet ground the terrain mesh carries (rivers.terrain_attributes).
    "terrain mesh": frozenset({"rivers", "cover", MAPS}),
    "rivers and lakes": frozenset({"rivers", "cover", MAPS}),
    "scatter": frozenset({"scatter", "terrain", "rivers", "cover", MAPS}),
    "lighting": frozenset({"lighting", MAPS}),
    "rain, effects and minimap": frozenset({"rain", "effects", "minimap", "render", MAPS}),
}
"""Stage name → the parts (``"scatter"``), single settings (``"terrain.seed"``) and
:data:`MAPS` its builder reads. A changed regenerating setting reruns every stage that reads
it or its part; culling and packing always run."""

STEP_AFTER: dict[str, frozenset[str]] = {
    # Lighting attaches its modifiers to the objects of these stages.
    "lighting": frozenset(
        {"sky", "water", "terrain mesh", "scatter prototypes", "hierarchy", "rivers and lakes"}
    ),
    # The scatter reads the land cover back from the terrain mesh and fills the prototypes.
    "scatter": frozenset({"terrain mesh", "scatter prototypes"}),
    "hierarchy": frozenset({"camera"}),
    "rain, effects and minimap": frozenset({"camera"}),
}
"""Stage name → earlier stages whose objects it reads: it reruns when one of them does."""

ALWAYS_STEPS = frozenset({"culling", "packing images"})
"""Stages of every partial rebuild: they read every object of the island."""


def stages_for(changed: set[str] | frozenset[str]) -> frozenset[str]:
    """The build stages a change of the ``changed`` parts must rerun.

    Parameters
    ----------
    changed:
        Changed regenerating settings as ``"part.field"`` (:func:`changed_settings`), or
        whole parts (``"scatter"``: any of its settings).

    Returns
    -------
    frozenset of str
        Stage names of :data:`PREPARE_STEPS`, :data:`BUILD_STEPS`, ``"heightmap"`` (when
        the heightmap must be recomputed) and :data:`ALWAYS_STEPS`; only the latter when
        nothing changed.
    """
    from .core.island import regenerating_fields

    reads = set()
    for name in changed:
        part, _, field = name.partition(".")
        reads.add(part)
        if field:
            reads.add(name)
        else:
            reads.update(f"{part}.{f}" for f in regenerating_fields(part))
    if reads & HEIGHTMAP_PARTS:
        reads.add(MAPS)
    run = set(ALWAYS_STEPS)
    if MAPS in reads:
        run.add("heightmap")
    for stage, _ in [*PREPARE_STEPS, *BUILD_STEPS]:  # in build order: upstream first
        if STEP_READS[stage] & reads or STEP_AFTER.get(stage, frozenset()) & run:
            run.add(stage)
    return frozenset(run)


def changed_parts(old: IslandParams, new: IslandParams) -> set[str]:
    """Parts whose regenerating (non-live) settings differ between ``old`` and ``new``."""
    return {name.partition(".")[0] for name in changed_settings(old, new)}


def changed_settings(old: IslandParams, new: IslandParams) -> set[str]:
    """``"part.field"`` of every regenerating (non-live) setting that differs."""
    from .core.island import PARTS, regenerating_fields

    out = set()
    for part in PARTS:
        a, b = old.parts[part], new.parts[part]
        out.update(
            f"{part}.{name}"
            for name in regenerating_fields(part)
            if getattr(a, name) != getattr(b, name)
        )
    return out


@dataclasses.dataclass
class _Built:
    requested: IslandParams
    built: IslandParams
    maps: TerrainMaps


BUILD_KEY = "ci_build"
"""Scene ID property naming the build whose island the scene holds (undo restores it)."""

_BUILDS: dict[str, _Built] = {}
"""Build name → its settings and heightmap, for :func:`update_island` (the latest few)."""

_KEEP_BUILDS = 3
"""Builds kept in memory: the latest, and those one or two undo steps back."""

_counter = [0]
_SESSION = uuid.uuid4().hex[:12]
"""Names builds of this Blender session only: a saved file's name never matches another's."""


def _remember_build(
    scene: bpy.types.Scene, requested: IslandParams, built: IslandParams, maps: TerrainMaps
) -> None:
    _counter[0] += 1
    key = f"{_SESSION}.{_counter[0]}"
    _BUILDS[key] = _Built(requested, built, maps)
    while len(_BUILDS) > _KEEP_BUILDS:
        del _BUILDS[next(iter(_BUILDS))]
    scene[BUILD_KEY] = key


def last_build(scene: bpy.types.Scene) -> tuple[IslandParams, TerrainMaps] | None:
    """Settings and heightmap of the island ``scene`` holds, when this session built it.

    Returns
    -------
    (IslandParams, TerrainMaps) or None
        The settings it was asked for and its heightmap; None after a file was loaded,
        for a scene without island, or for one built too many builds ago.
    """
    if collections.island_root(scene, create=False) is None:
        return None
    record = _BUILDS.get(str(scene.get(BUILD_KEY, "")))
    return None if record is None else (record.requested, record.maps)


def update_island(
    scene: bpy.types.Scene, params: IslandParams, progress: ProgressFn | None = None
) -> GenerationReport:
    """Bring the island of ``scene`` up to ``params``, rerunning only what changed.

    Compares ``params`` with the settings of the island in the scene (:func:`last_build`)
    and reruns the stages :func:`stages_for` names, reusing the heightmap when neither
    the terrain nor the heightmap part changed. The result is the island
    :func:`generate_island` builds from ``params`` (the tests compare the two); a scene
    whose island this session did not build (a loaded file) gets a full generation.

    Parameters
    ----------
    scene:
        Target scene.
    params:
        Validated settings of every part.
    progress:
        Optional ``progress(fraction, stage)`` callback.

    Returns
    -------
    GenerationReport
        Its ``timings`` name the stages that ran.

    Raises
    ------
    ValueError, MemoryError, GenerationError
        As :func:`generate_island` (the previous island is kept).
    """
    record = _BUILDS.get(str(scene.get(BUILD_KEY, "")))
    if record is None or collections.island_root(scene, create=False) is None:
        return generate_island(scene, params, progress=progress)
    changed = changed_settings(record.requested, params)
    only = stages_for(changed)
    maps: TerrainMaps | None = None
    if not {name.partition(".")[0] for name in changed} & HEIGHTMAP_PARTS:
        maps = record.maps
    requested = params
    if maps is not None:
        # The heightmap and the scale an imported one gave the terrain are kept.
        params = IslandParams(
            {**params.parts, **{part: record.built.parts[part] for part in HEIGHTMAP_PARTS}}
        )
    build = IslandBuild(scene, params, progress=progress, maps=maps, only=only)
    build._requested = requested  # what the next update compares with
    for _ in build.stages():
        pass
    assert build.report is not None
    return build.report


def apply_look(scene: bpy.types.Scene) -> None:
    """The island's colour management: AgX with its Punchy look, tuned once for every hour,
    and an exposure the hour drives (a driver: the day's animation keeps it right).

    The Generate operator and ``scripts/render.py`` call it after a build; scripts calling
    :func:`generate_island` keep their scene's own view transform unless they call it.
    """
    sky.apply_colour_management(scene, part_params(scene, "sky"))


def cull_for_frames(scene: bpy.types.Scene, frames: list[int] | None = None) -> culling.CullReport:
    """Frustum-cull the island for the frames that will be rendered.

    ``generate_island`` culls for the scene's frame range; a front end that renders
    other frames (``scripts/render.py --render-frame``) calls this again with them.

    Parameters
    ----------
    scene:
        A scene with an island.
    frames:
        Frames to be rendered (default: the scene's frame range).

    Returns
    -------
    culling.CullReport
        Counts for the log (``report.summary()``).
    """
    return culling.cull_for_frames(scene, frames)


def prepare_frame(scene: bpy.types.Scene) -> None:
    """Call after ``scene.frame_set(f)`` and before rendering it (the motion trail's history)."""
    post_effects.prepare_frame(scene)


def remove_island(scene: bpy.types.Scene) -> None:
    """Delete the island of ``scene`` and the data only it used."""
    collections.remove_island(scene)
    post_effects.remove_compositor(scene)


# ---------------------------------------------------------------------------
# Exports of the island in the scene (what the panel's Export sub-panel calls)
# ---------------------------------------------------------------------------


def island_heights(scene: bpy.types.Scene) -> tuple[np.ndarray, np.ndarray, dict]:
    """Heights and slope of the scene's terrain, read from its mesh, and its settings.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, dict)
        Heights and slope ``[iy, ix]`` in metres / rise over run, and ``extent``,
        ``seed`` and ``height_scale`` of the generation that built it.

    Raises
    ------
    ValueError
        When the scene has no island.
    """
    ob = collections.find_object(scene, terrain.ROLE)
    if ob is None or ob.data is None:
        raise ValueError("this scene has no island: generate one first")
    me = ob.data
    n = int(me.get(terrain_mesh.GRID_KEY, 0))
    out = []
    for name in ("height", "slope"):
        values = np.empty(len(me.vertices), dtype=np.float32)
        me.attributes[name].data.foreach_get("value", values)
        out.append(values.reshape(n, n))
    last = json.loads(scene.get("ci_last_terrain", "{}"))
    info = {
        "extent": float(ob.get("ci_extent", last.get("extent", 1000.0))),
        "seed": int(scene.get("ci_last_seed", 0)),
        "height_scale": float(last.get("height_scale", ob.get("ci_height_max", 1.0))),
    }
    return out[0], out[1], info


def export_heightmap(
    scene: bpy.types.Scene, path: str, size: int | None = None, engine: str | None = None
) -> list[str]:
    """Write the island's heightmap (format from the extension) and its JSON sidecar.

    Parameters
    ----------
    scene:
        A scene with an island.
    path:
        ``.png``, ``.r16``/``.raw`` or ``.exr``.
    size:
        Samples per side (resampled); None keeps the island's.
    engine:
        ``unity`` (RAW tiles of at most 4097), ``unreal`` (its landscape sizes) or
        ``godot`` (half-float EXR or RAW); the sidecar says what to enter in its importer.

    Returns
    -------
    list of str
        The files written.
    """
    from .engine_export import export_heightmap as write

    heights, _, info = island_heights(scene)
    files, _ = write(
        path, heights, extent=info["extent"], seed=info["seed"], size=size, engine=engine
    )
    return files


def export_splat(scene: bpy.types.Scene, path: str, size: int | None = None) -> list[str]:
    """Write the island's RGBA splat map (sand, grass, rock, snow weights) as a PNG.

    Each weight also goes to its own 8-bit grey PNG beside it (``<stem>_sand.png`` ...),
    what engines that import one map per terrain layer read.

    Returns
    -------
    list of str
        The files written.
    """
    from .core.export import export_splat_file

    heights, slope, info = island_heights(scene)
    ob = collections.find_object(scene, terrain.ROLE)
    me = ob.data
    coast = beach = None
    attr = me.attributes.get("coast_distance")
    if attr is not None and "ci_beach_width" in ob:
        # Sand only on the beach, as the material has it (islands saved before the
        # beach profile keep the height-only rule).
        coast = np.empty(len(me.vertices), dtype=np.float32)
        attr.data.foreach_get("value", coast)
        coast = coast.reshape(heights.shape)
        beach = float(ob["ci_beach_width"])
    cover = {}
    for name in ("rock", "snow"):  # the land cover the material shows (core/landcover.py)
        if name in me.attributes:
            values = np.empty(len(me.vertices), dtype=np.float32)
            me.attributes[name].data.foreach_get("value", values)
            cover[name] = values.reshape(heights.shape)
    weights = export_splat_file(
        path,
        heights,
        slope,
        size=size,
        coast_distance=coast,
        beach_width=beach,
        rock_cover=cover.get("rock"),
        snow_cover=cover.get("snow"),
    )
    from .engine_export import export_splat_layers

    return [path, *export_splat_layers(path, weights)]
