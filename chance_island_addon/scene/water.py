"""The sea: a grid around and through the island, displaced by a wind sea.

Two Ocean modifiers (Blender's FFT ocean, settings from :func:`..core.water.ocean_tiles`)
displace the grid; their time follows the frame by a simple-expression driver, so the sea
plays in a saved .blend without the add-on. Geometry nodes (``CI Sea Waves``) then scale
that displacement per vertex by what the vertex knows of the water (the gain of depth,
shelter and grid spacing, written here from the heightmap once per setting), let a swell
refracted over the shelf (its phase solved here from the depth, ``core.water.sea_phase``)
take over from it in shallow water, add the seed's sine detail, and store the
breaking-foam lines, the whitecaps and the normal maps' scrolling coordinates.

The material (``CI Water``) mixes the two scrolling normal maps 70 % / 30 % (fading with
distance, where the surface turns into a rough mirror of the sky), colours the water by
its depth over the terrain (a packed image of the heightmap), lays foam along the shore
(within ``foam_depth`` of the waterline, a lace that drifts with the ripples), on the
breaking lines and on the whitecaps, and reflects the sky with the Principled BSDF's
Fresnel.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable

import bpy
import numpy as np

from .. import compat
from ..core import water as core_water
from ..core.terrain import TerrainMaps
from ..core.water import (
    FAR_SEA,
    NORMAL_SCROLL,
    NORMAL_TURN,
    SEA_SCALE,
    WaterParams,
    far_sea_rings,
    sea_axis,
)
from . import collections, drivers, images, terrain_mesh
from .collections import PREFIX
from .handoff import Handoff
from .materials import ensure_material

ROLE = "sea"
FAR_ROLE = "sea_far"
MODIFIER = "CI Sea Waves"
OCEANS = ("CI Ocean A", "CI Ocean B")
CAP_RESOLVED = 0.1
"""The whitecaps' resolution bounds as a share of the far waves': a cap is about a tenth
of the peak wavelength."""


def _set_point(me: bpy.types.Mesh, name: str, kind: str, values: np.ndarray) -> None:
    attr = me.attributes.get(name) or me.attributes.new(name, kind, "POINT")
    attr.data.foreach_set("vector" if kind == "FLOAT_VECTOR" else "value", values.ravel())


_GIVEN = Handoff()
"""The sea grid's maps offered by :func:`prime`."""


def prime(
    maps: TerrainMaps,
    params: WaterParams,
    result: dict[str, np.ndarray] | Callable[[], dict[str, np.ndarray] | None],
) -> None:
    """Hand the next :func:`build_water` its sea grid's maps computed elsewhere.

    The command line's worker process computes them (numpy only) while this process
    builds the parts before the sea.

    Parameters
    ----------
    maps:
        The terrain they were computed from (the build must use this very object).
    params:
        The water settings they were computed with.
    result:
        What :func:`~..core.water.sea_grid` returned for them, or a function returning it
        once it is there (called when the sea is built; None: computed here).
    """
    _GIVEN.offer(maps, params, result)


def _sea_mesh(
    resolution: int, maps: TerrainMaps, grid: dict[str, np.ndarray] | None = None
) -> bpy.types.Mesh:
    extent = maps.params.extent
    name = f"{PREFIX}Sea"
    me = bpy.data.meshes.get(name)
    crc = zlib.crc32(np.ascontiguousarray(maps.heights).tobytes())
    key = f"3 {resolution} {extent} {crc}"  # 3: the refracted swell's attributes
    if me is not None and me.get("ci_sea") == key:
        return me
    new = terrain_mesh.build_grid_mesh(f"{name} new", resolution, uv=False)
    axis = sea_axis(resolution, extent)
    xx, yy = np.meshgrid(axis, axis)
    co = np.stack([xx, yy, np.zeros_like(xx)], axis=-1).astype(np.float32)
    new.attributes["position"].data.foreach_set("vector", co.ravel())
    # What the waves know of the water under each vertex (CI Sea Waves reads them).
    _set_point(new, "ci_rest", "FLOAT_VECTOR", co)
    info = grid
    if info is None:
        info = core_water.sea_vertex_maps(maps.heights, extent, axis, maps.coast_distance)
    for attr in ("depth", "shelter", "spacing", "edge"):
        _set_point(new, f"ci_{attr}", "FLOAT", info[attr])
    new.update()
    if me is not None:
        # Rename the old one out of the way; ensure_object frees it once swapped out.
        me.name = f"{name} old"
    new.name = name
    new["ci_sea"] = key
    return new


def far_reach(extent: float) -> float:
    """Radius of the far-field sea (metres): the camera's far clip must reach it."""
    return FAR_SEA * extent


def _far_sea_mesh(extent: float) -> bpy.types.Mesh:
    """The flat far-field ring around the sea grid, out to :func:`far_reach`."""
    name = f"{PREFIX}Sea Far"
    key = f"{extent}"
    me = bpy.data.meshes.get(name)
    if me is not None and me.get("ci_sea_far") == key:
        return me
    verts, quads = far_sea_rings(SEA_SCALE * extent, far_reach(extent))
    new = bpy.data.meshes.new(f"{name} new")
    new.from_pydata(verts.tolist(), [], quads.tolist())
    # The water material's two normal-map coordinates (the grid's modifier writes them,
    # scrolling); here fixed: seen from this far, mip-mapping and samples average them.
    turn = math.radians(NORMAL_TURN)
    turned = verts.copy()
    turned[:, 0] = verts[:, 0] * math.cos(turn) - verts[:, 1] * math.sin(turn)
    turned[:, 1] = verts[:, 0] * math.sin(turn) + verts[:, 1] * math.cos(turn)
    for (tile, _), attr, co in zip(
        NORMAL_SCROLL, ("ci_uv_a", "ci_uv_b"), (verts, turned), strict=True
    ):
        uv = new.attributes.new(attr, "FLOAT_VECTOR", "POINT")
        uv.data.foreach_set("vector", (co / tile).astype(np.float32).ravel())
    new.shade_smooth()
    if me is not None:
        me.name = f"{name} old"
    new.name = name
    new["ci_sea_far"] = key
    return new


def build_water(
    scene: bpy.types.Scene, params: WaterParams, maps: TerrainMaps
) -> bpy.types.Object | None:
    """Create or update the sea object, its waves modifier and its material.

    Parameters
    ----------
    scene:
        Target scene.
    params:
        Water settings (``enabled`` False removes the sea).
    maps:
        The island's heightmap (sea size and depth colours).
    """
    from .. import nodes

    extent = maps.params.extent
    if not params.enabled:
        for role in (ROLE, FAR_ROLE):
            ob = collections.find_object(scene, role)
            if ob is not None:
                me = ob.data
                bpy.data.objects.remove(ob)
                collections.free_if_unused(me)
        return None
    images.ensure_normal_maps()
    images.ensure_depth_image(maps)
    grid = _GIVEN.take(maps, params)
    me = _sea_mesh(params.resolution, maps, grid)
    ob = collections.ensure_object(scene, "Water", ROLE, f"{PREFIX}Sea", me)
    ob.location = (0.0, 0.0, 0.0)
    ob.scale = (1.0, 1.0, 1.0)
    ob["ci_extent"] = float(extent)
    mat = ensure_material("water")
    if not me.materials:
        me.materials.append(mat)
    elif me.materials[0] is not mat:
        me.materials[0] = mat
    ob["ci_ocean_seed"] = int(maps.params.seed) % 100000
    for i, name in enumerate(OCEANS):
        ocean = ob.modifiers.get(name)
        if ocean is None:
            ocean = ob.modifiers.new(name, "OCEAN")
        ocean.geometry_mode = "DISPLACE"
        # Never baked: no cache folder. The default (``cache_ocean`` in this session's
        # temporary folder) is a path outside the file that farm packers (BAT) list as a
        # dependency; an empty path is one Blender's path walk skips.
        ocean.filepath = ""
        # The oceans first, then the gain: the lighting step (added later) must see
        # the displaced surface.
        ob.modifiers.move(ob.modifiers.find(name), i)
        # The ocean's time in seconds.
        _drive_by_seconds(ob, f'modifiers["{name}"].time', -1, scene)
    group = nodes.build_group(MODIFIER)
    mod = ob.modifiers.get(MODIFIER)
    if mod is None:
        mod = ob.modifiers.new(MODIFIER, "NODES")
    ob.modifiers.move(ob.modifiers.find(MODIFIER), len(OCEANS))
    mod.node_group = group
    # The sea beyond the grid, to the horizon: flat, few vertices, the same material.
    far = collections.ensure_object(
        scene, "Water", FAR_ROLE, f"{PREFIX}Sea Far", _far_sea_mesh(extent)
    )
    far["ci_extent"] = float(extent)
    if not far.data.materials:
        far.data.materials.append(mat)
    elif far.data.materials[0] is not mat:
        far.data.materials[0] = mat
    apply_water(scene, params, grid)
    return ob


def _drive_by_seconds(
    owner: bpy.types.ID, path: str, index: int, scene: bpy.types.Scene, speed: float | None = None
) -> None:
    # The scene time in seconds (frame / fps), times ``speed``: a simple expression, so a
    # saved file plays without Python.
    expression = "frame * base / fps" + ("" if speed is None else f" * {speed:.4f}")
    variables = [("fps", scene, "render.fps"), ("base", scene, "render.fps_base")]
    drivers.set_driver(owner, path, index, expression, variables)


def _socket(group: bpy.types.NodeTree, name: str) -> str:
    return group.interface.items_tree[name].identifier


_SCALES: dict[tuple, list[float]] = {}
"""Measured heights of the Ocean tiles at ``wave_scale`` 1, by their settings."""


def _configure(ocean: bpy.types.Modifier, tile: dict, params: WaterParams, seed: int) -> None:
    ocean.spectrum = params.spectrum
    ocean.wind_velocity = max(params.wind_speed, 0.01)
    ocean.fetch_jonswap = params.fetch
    ocean.spatial_size = tile["spatial_size"]
    ocean.wave_scale_min = tile["wave_scale_min"]
    ocean.wave_direction = math.radians(params.wind_direction) + tile["turn"]
    # A wind sea: most energy along the wind, waves against it damped.
    ocean.wave_alignment = 0.6
    ocean.damping = 0.5
    ocean.depth = 200.0
    ocean.choppiness = params.choppiness
    ocean.random_seed = seed
    ocean.resolution = ocean.viewport_resolution = 9


def _ocean_scales(tiles: list[dict], params: WaterParams, seeds: list[int]) -> list[float]:
    """Standard deviation (m) of each ocean tile's heights at ``wave_scale`` 1.

    Blender's Ocean amplitude is in its own units: a probe grid over exactly one tile
    per tile, in one scratch scene, measures it, so the sea's height can follow
    :func:`..core.water.significant_height`. Cached by the settings.
    """
    key = (
        params.spectrum,
        round(params.wind_speed, 4),
        round(params.fetch, 4),
        round(params.choppiness, 4),
        tuple((t["spatial_size"], round(t["wave_scale_min"], 4)) for t in tiles),
        tuple(seeds),
    )
    if key in _SCALES:
        return _SCALES[key]
    n = 48
    probe = bpy.data.scenes.new(f"{PREFIX}ocean probe")
    made = []
    try:
        for tile, seed in zip(tiles, seeds, strict=True):
            me = terrain_mesh.build_grid_mesh(f"{PREFIX}ocean probe", n, uv=False)
            axis = (np.arange(n) * (tile["spatial_size"] / n)).astype(np.float32)
            xx, yy = np.meshgrid(axis, axis)
            co = np.stack([xx, yy, np.zeros_like(xx)], axis=-1)
            me.attributes["position"].data.foreach_set("vector", co.ravel())
            ob = bpy.data.objects.new(f"{PREFIX}ocean probe", me)
            made.append((ob, me))
            probe.collection.objects.link(ob)
            ocean = ob.modifiers.new("probe", "OCEAN")
            ocean.geometry_mode = "DISPLACE"
            _configure(ocean, tile, params, seed)
            ocean.choppiness = 0.0
            ocean.time = 0.0
        layer = probe.view_layers[0]
        # A scratch scene's layer has a depsgraph once updated (only the probes in it).
        layer.update()
        values = []
        for ob, _ in made:
            ev = ob.evaluated_get(layer.depsgraph)
            pos = np.empty(n * n * 3, np.float32)
            ev.data.attributes["position"].data.foreach_get("vector", pos)
            values.append(float(np.std(pos[2::3])))
    finally:
        for ob, me in made:
            bpy.data.objects.remove(ob)
            bpy.data.meshes.remove(me)
        bpy.data.scenes.remove(probe)
    _SCALES[key] = values
    return values


def _read_point(me: bpy.types.Mesh, name: str) -> np.ndarray | None:
    attr = me.attributes.get(name)
    if attr is None:
        return None
    out = np.empty(len(me.vertices), np.float32)
    attr.data.foreach_get("value", out)
    return out


def _wave_attributes(
    ob: bpy.types.Object,
    wavelength: float,
    height: float,
    direction: float,
    grid: dict[str, np.ndarray] | None = None,
):
    """Write what the sea's vertices do to the current wind sea on its mesh: the
    refracted swell's phase (``ci_phase``) and share (``ci_swell``), the waves' gain
    (``ci_wave_gain``), the grid's fade (``ci_fade``, the material's too) and the surf
    zone (``ci_surf``), from the mesh's own depth, shelter, spacing and edge; only when
    the wave or the mesh changed (:func:`..core.water.sea_phase` takes about 0.07 s at
    the default 384^2, the rest a few ms). ``grid``: all of them computed for this wave
    already (:func:`..core.water.sea_grid`)."""
    me = ob.data
    maps = grid
    if maps is None:
        maps = {k: _read_point(me, f"ci_{k}") for k in ("depth", "shelter", "spacing", "edge")}
        if any(v is None for v in maps.values()):
            return
    base = me.get("ci_sea", "")
    extent = float(ob.get("ci_extent", 1000.0))
    key = f"{base} {wavelength:.3f} {direction:.4f}"
    window = _read_point(me, "ci_window") if grid is None else grid["window"]
    if me.get("ci_phase_key") != key or window is None:
        if grid is not None:
            phase = grid["phase"]
        else:
            n = int(round(math.sqrt(len(me.vertices))))
            phase, window = core_water.sea_phase(
                maps["depth"], sea_axis(n, extent), extent, wavelength, direction
            )
        _set_point(me, "ci_phase", "FLOAT", phase)
        _set_point(me, "ci_window", "FLOAT", window)
        me["ci_phase_key"] = key
    gain_key = f"{key} {height:.4f}"
    if me.get("ci_gain_key") != gain_key:
        gains = grid
        if gains is None:
            gains = core_water.wave_gains(
                maps["depth"],
                maps["shelter"],
                maps["spacing"],
                maps["edge"],
                window,
                2.0 * math.pi / wavelength,
                height,
            )
        for name, attr in (
            ("gain", "ci_wave_gain"),
            ("fade", "ci_fade"),
            ("swell", "ci_swell"),
            ("surf", "ci_surf"),
        ):
            _set_point(me, attr, "FLOAT", gains[name])
        me["ci_gain_key"] = gain_key
        me.update()


def _fade_spacing(ob: bpy.types.Object) -> float:
    """The sea grid's vertex spacing (m) where its waves start to fade toward its border."""
    n = int(round(math.sqrt(len(ob.data.vertices))))
    axis = sea_axis(n, float(ob.get("ci_extent", 1000.0))).astype(np.float64)
    step = np.gradient(axis)
    start = (1.0 - core_water.EDGE_TAPER) * axis[-1]
    return float(np.interp(start, axis[n // 2 :], step[n // 2 :]))


def apply_water(
    scene: bpy.types.Scene, params: WaterParams, grid: dict[str, np.ndarray] | None = None
) -> None:
    """Push the live water settings into the oceans, the modifier and the material.

    ``grid``: the sea grid's maps for ``params`` when already computed
    (:func:`..core.water.sea_grid`).
    """
    ob = collections.find_object(scene, ROLE)
    if ob is None:
        return
    lam, hs = core_water.sea_wave(params)
    seed = int(ob.get("ci_ocean_seed", 0))
    tiles = core_water.ocean_tiles(params.wind_speed, params.fetch, params.spectrum)
    coverage = core_water.whitecap_coverage(params.wind_speed, params.whitecaps)
    cap = core_water.whitecap_threshold(coverage, hs)
    seeds = [seed * 2 + i for i in range(len(OCEANS))]
    sigmas = _ocean_scales(tiles, params, seeds) if hs > 0.0 else [1.0] * len(OCEANS)
    for name, tile, tile_seed, sigma in zip(OCEANS, tiles, seeds, sigmas, strict=True):
        ocean = ob.modifiers.get(name)
        if ocean is None:
            continue
        on = hs > 0.0
        ocean.show_viewport = ocean.show_render = on
        if not on:
            continue
        _configure(ocean, tile, params, tile_seed)
        # Each tile carries its share of the variance of the wanted sea (Hs = 4 sigma).
        ocean.wave_scale = (hs / 4.0) * math.sqrt(tile["share"]) / max(sigma, 1e-6)
    _wave_attributes(ob, lam, hs, math.radians(params.wind_direction), grid)
    mod = ob.modifiers.get(MODIFIER)
    if mod is not None and mod.node_group is not None:
        g = mod.node_group
        for name, value in (
            ("Wave Height", params.wave_height),
            ("Wave Speed", params.wave_speed),
            ("Ripple Speed", params.ripple_speed),
            ("Peak Wavenumber", 2.0 * math.pi / lam),
            ("Sea Height", hs),
            ("Whitecap Height", cap[0]),
            ("Whitecap Sharpness", cap[1]),
        ):
            compat.set_modifier_input(mod, _socket(g, name), float(value))
    mat = ob.data.materials[0] if ob.data.materials else None
    if mat is not None and mat.node_tree is not None:
        nt = mat.node_tree.nodes
        nt["normal_strength"].outputs[0].default_value = params.normal_strength
        nt["deep"].outputs[0].default_value = (*params.deep_colour, 1.0)
        nt["shallow"].outputs[0].default_value = (*params.shallow_colour, 1.0)
        nt["shallow_depth"].outputs[0].default_value = params.shallow_depth
        nt["foam_strength"].outputs[0].default_value = params.foam
        nt["foam_depth"].outputs[0].default_value = params.foam_depth
        # The far sea's roughness: the waves it no longer draws, more of them in a wind.
        nt["rough_far"].inputs[1].default_value = core_water.far_roughness(params.wind_speed)
        # Where the grid's waves fade out, their slopes go on as roughness ...
        nt["rough_lost"].inputs[1].default_value = core_water.fade_roughness(params.wind_speed)
        # ... once a pixel no longer resolves them; until then a bump carries them on.
        far = core_water.far_waves(hs, lam, math.radians(params.wind_direction), _fade_spacing(ob))
        nt["far_map"].inputs["Scale"].default_value = far["size"]
        nt["far_map"].inputs["Rotation"].default_value = (
            0.0,
            0.0,
            math.radians(params.wind_direction),
        )
        nt["far_bump"].inputs["Distance"].default_value = far["distance"]
        nt["resolved"].inputs["From Min"].default_value = far["resolved"][0]
        nt["resolved"].inputs["From Max"].default_value = far["resolved"][1]
        # Whitecaps: past the grid the far waves' crests carry them (the same height in
        # sigmas); once a pixel spans a tenth of what it spans when the far waves fade
        # (the caps are about a tenth of a wavelength), their mean coverage instead.
        nt["cap_sigmas"].outputs[0].default_value = cap[0] * cap[1]
        nt["cap_mean"].outputs[0].default_value = coverage
        nt["cap_res"].inputs["From Min"].default_value = CAP_RESOLVED * far["resolved"][0]
        nt["cap_res"].inputs["From Max"].default_value = CAP_RESOLVED * far["resolved"][1]
        # The far waves drift with the sea's (a simple expression: plays without Python).
        for axis, speed in enumerate(far["velocity"]):
            _drive_by_seconds(
                mat.node_tree, 'nodes["far_map"].inputs[1].default_value', axis, scene, speed
            )
    ob.update_tag()
