"""How the land reads in a render: masks by height from the same camera, and pixel measures.

Issue 25's render measures. :func:`land_masks` renders the scene a second time with every
surface of the land (terrain, rivers, plants) replaced by an emission that encodes its
height (red: above :data:`LAND_HEIGHT`, green: above :data:`UPLAND_SHARE` of the peak),
everything else hidden and no sky, so each pixel of a beauty render from the same camera
can be told land, upland or neither. :func:`land_pixel_stats` reads a beauty render
(8-bit sRGB values, as a PNG stores them) through those masks:

- ``island_share``: land pixels / frame;
- ``land_luma``: median Rec. 709 luma of the land pixels (sRGB values, 0..1);
- ``upland_grey``: upland pixels with HSV saturation < 0.12 and value 0.12..0.78;
- ``upland_white``: upland pixels with saturation < 0.12 and value > 0.78;
- ``upland_green``: upland pixels with hue 60..170° and saturation > 0.15.
"""

from __future__ import annotations

import os

import bpy
import numpy as np
from pixels import image_pixels

from chance_island_addon.scene import collections

__all__ = [
    "LAND_HEIGHT",
    "LAND_ROLES",
    "UPLAND_SHARE",
    "beach_mask",
    "hsv",
    "land_masks",
    "land_pixel_stats",
    "luma709",
]

LAND_HEIGHT = 0.3
"""Metres above the sea from which a surface is land (the beach's wet edge is not)."""

UPLAND_SHARE = 0.35
"""Share of the highest peak above which land is upland."""

LAND_ROLES = ("terrain", "rivers", "scatter")
"""Roles of the objects that make the land (plants are the scatter's instances)."""

_MASK_MATERIAL = "CI Test Land Mask"


def _mask_material(land_z: float, upland_z: float) -> bpy.types.Material:
    """Emission (1, 0, 0) above ``land_z`` world metres, (1, 1, 0) above ``upland_z`` too."""
    mat = bpy.data.materials.get(_MASK_MATERIAL) or bpy.data.materials.new(_MASK_MATERIAL)
    nt = mat.node_tree
    nt.nodes.clear()
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    xyz = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(geo.outputs["Position"], xyz.inputs[0])
    land = nt.nodes.new("ShaderNodeMath")
    land.operation = "GREATER_THAN"
    land.inputs[1].default_value = land_z
    upland = nt.nodes.new("ShaderNodeMath")
    upland.operation = "GREATER_THAN"
    upland.inputs[1].default_value = upland_z
    nt.links.new(xyz.outputs["Z"], land.inputs[0])
    nt.links.new(xyz.outputs["Z"], upland.inputs[0])
    rgb = nt.nodes.new("ShaderNodeCombineXYZ")
    nt.links.new(land.outputs[0], rgb.inputs["X"])
    nt.links.new(upland.outputs[0], rgb.inputs["Y"])
    emit = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(rgb.outputs[0], emit.inputs["Color"])
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(emit.outputs[0], out.inputs["Surface"])
    return mat


def _render_mask(
    scene: bpy.types.Scene, folder: str | os.PathLike, mat: bpy.types.Material, name: str
) -> np.ndarray:
    """Render the land's objects with ``mat`` (no sky, Standard view, one centre ray)."""
    layer = scene.view_layers[0]
    hidden = {}
    for ob in scene.objects:
        role = str(ob.get(collections.ROLE_KEY, ""))
        if role not in LAND_ROLES and not role.startswith("scatter_"):
            hidden[ob.name] = ob.hide_render
            ob.hide_render = True
    saved = {
        "world": scene.world,
        "override": layer.material_override,
        "transparent": scene.render.film_transparent,
        "compositing": scene.render.use_compositing,
        "engine": scene.render.engine,
        "samples": scene.cycles.samples,
        "denoise": scene.cycles.use_denoising,
        "filter": scene.cycles.filter_width,
        "view": scene.view_settings.view_transform,
        "look": scene.view_settings.look,
        "exposure": scene.view_settings.exposure,
        "gamma": scene.view_settings.gamma,
        "format": scene.render.image_settings.file_format,
        "path": scene.render.filepath,
    }
    try:
        scene.world = None
        layer.material_override = mat
        scene.render.film_transparent = True
        scene.render.use_compositing = False
        scene.render.engine = "CYCLES"
        scene.cycles.samples = 1
        scene.cycles.use_denoising = False
        scene.cycles.filter_width = 0.01  # one ray through the pixel centre: a sharp mask
        scene.view_settings.view_transform = "Standard"
        scene.view_settings.look = "None"
        scene.view_settings.exposure = 0.0
        scene.view_settings.gamma = 1.0
        scene.render.image_settings.file_format = "OPEN_EXR"
        path = os.path.join(str(folder), name)
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True, scene=scene.name)
        px = image_pixels(path)
    finally:
        scene.world = saved["world"]
        layer.material_override = saved["override"]
        scene.render.film_transparent = saved["transparent"]
        scene.render.use_compositing = saved["compositing"]
        scene.render.engine = saved["engine"]
        scene.cycles.samples = saved["samples"]
        scene.cycles.use_denoising = saved["denoise"]
        scene.cycles.filter_width = saved["filter"]
        scene.view_settings.view_transform = saved["view"]
        scene.view_settings.look = saved["look"]
        scene.view_settings.exposure = saved["exposure"]
        scene.view_settings.gamma = saved["gamma"]
        scene.render.image_settings.file_format = saved["format"]
        scene.render.filepath = saved["path"]
        for name, state in hidden.items():
            scene.objects[name].hide_render = state
        bpy.data.materials.remove(mat)
    return px


def land_masks(
    scene: bpy.types.Scene, folder: str | os.PathLike, peak: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Land and upland masks of ``scene`` from its camera, at its render resolution.

    Renders once with Cycles (one ray through each pixel centre, no sky, no compositor,
    Standard view) and puts every setting it changes back.

    Parameters
    ----------
    scene:
        A generated island scene (camera, frame and resolution as for the beauty render).
    folder:
        Where the mask image (``land_mask.exr``) is written.
    peak:
        Height of the highest peak in metres above the sea; by default the island's own
        (``scene["ci_terrain_top"]``).

    Returns
    -------
    (land, upland)
        bool ``(h, w)`` arrays, rows bottom-up like :func:`pixels.image_pixels`: land above
        :data:`LAND_HEIGHT`, upland above :data:`UPLAND_SHARE` of the peak.
    """
    terrain = collections.find_object(scene, "terrain")
    if peak is None:
        peak = float(scene.get("ci_terrain_top", terrain.get("ci_height_max", 1.0)))
    base = float(terrain.matrix_world.translation.z) if terrain is not None else 0.0
    mat = _mask_material(base + LAND_HEIGHT, base + UPLAND_SHARE * peak)
    px = _render_mask(scene, folder, mat, "land_mask.exr")
    land = (px[..., 0] > 0.5) & (px[..., 3] > 0.5)
    upland = land & (px[..., 1] > 0.5)
    return land, upland


def _beach_material(land_z: float, width: float) -> bpy.types.Material:
    """Emission 1 on terrain above ``land_z`` within ``width`` of the coast (its
    ``land`` and ``coast_distance`` attributes; plants have neither and stay 0)."""
    mat = bpy.data.materials.new(_MASK_MATERIAL)
    nt = mat.node_tree
    nt.nodes.clear()

    def op(operation, a, b):
        m = nt.nodes.new("ShaderNodeMath")
        m.operation = operation
        for i, v in enumerate((a, b)):
            if isinstance(v, float):
                m.inputs[i].default_value = v
            else:
                nt.links.new(v, m.inputs[i])
        return m.outputs[0]

    def attr(name):
        node = nt.nodes.new("ShaderNodeAttribute")
        node.attribute_name = name
        return node.outputs["Fac"]

    geo = nt.nodes.new("ShaderNodeNewGeometry")
    xyz = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(geo.outputs["Position"], xyz.inputs[0])
    beach = op("LESS_THAN", attr("coast_distance"), width)
    beach = op("MULTIPLY", beach, op("GREATER_THAN", attr("land"), 0.5))
    beach = op("MULTIPLY", beach, op("GREATER_THAN", xyz.outputs["Z"], land_z))
    emit = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(beach, emit.inputs["Color"])
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(emit.outputs[0], out.inputs["Surface"])
    return mat


def beach_mask(
    scene: bpy.types.Scene, folder: str | os.PathLike, share: float = 0.6
) -> np.ndarray:
    """Visible beach pixels of ``scene`` from its camera: bool ``(h, w)``, rows bottom-up.

    Beach: terrain above :data:`LAND_HEIGHT` within ``share`` of the material's beach width
    (``ci_beach_width``: where it paints sand) of the coast, not hidden by plants.
    """
    terrain = collections.find_object(scene, "terrain")
    base = float(terrain.matrix_world.translation.z)
    width = share * float(terrain["ci_beach_width"])
    px = _render_mask(scene, folder, _beach_material(base + LAND_HEIGHT, width), "beach.exr")
    return (px[..., 0] > 0.5) & (px[..., 3] > 0.5)


def luma709(rgb: np.ndarray) -> np.ndarray:
    """Rec. 709 luma of ``(..., 3)`` sRGB-encoded values."""
    rgb = np.asarray(rgb, np.float64)
    return rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722


def hsv(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue (degrees 0..360), saturation and value (0..1) of ``(..., 3)`` RGB values."""
    rgb = np.asarray(rgb, np.float64)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    value = rgb.max(axis=-1)
    chroma = value - rgb.min(axis=-1)
    sat = np.where(value > 0, chroma / np.maximum(value, 1e-12), 0.0)
    c = np.maximum(chroma, 1e-12)
    hue = np.where(
        value == r,
        ((g - b) / c) % 6.0,
        np.where(value == g, (b - r) / c + 2.0, (r - g) / c + 4.0),
    )
    hue = np.where(chroma > 0, hue * 60.0, 0.0)
    return hue, sat, value


def land_pixel_stats(rgb: np.ndarray, land: np.ndarray, upland: np.ndarray) -> dict[str, float]:
    """Issue 25's measures of a beauty render through :func:`land_masks`' masks.

    Parameters
    ----------
    rgb:
        ``(h, w, 3)`` (or 4: alpha is ignored) 8-bit sRGB values scaled to 0..1, e.g.
        ``image_pixels(png, non_color=True)``, rows as the masks.
    land, upland:
        The masks of :func:`land_masks`.

    Returns
    -------
    dict
        ``island_share``, ``land_luma``, ``upland_grey``, ``upland_white``,
        ``upland_green`` (upland shares are 0 when no pixel is upland), and the pixel
        counts ``land_pixels`` and ``upland_pixels``.
    """
    rgb = np.asarray(rgb)[..., :3]
    land, upland = np.asarray(land, bool), np.asarray(upland, bool)
    stats = {
        "island_share": float(land.mean()),
        "land_luma": float(np.median(luma709(rgb[land]))) if land.any() else 0.0,
        "land_pixels": int(land.sum()),
        "upland_pixels": int(upland.sum()),
    }
    hue, sat, value = hsv(rgb[upland])
    n = max(int(upland.sum()), 1)
    grey = (sat < 0.12) & (value >= 0.12) & (value <= 0.78)
    stats["upland_grey"] = float(grey.sum() / n)
    stats["upland_white"] = float(((sat < 0.12) & (value > 0.78)).sum() / n)
    stats["upland_green"] = float(((hue >= 60.0) & (hue <= 170.0) & (sat > 0.15)).sum() / n)
    return stats
