"""Rendering with Cycles and reading the images back as pixels, for the tests that look."""

from __future__ import annotations

import os

import bpy
import numpy as np


def image_pixels(path: str | os.PathLike, non_color: bool = False) -> np.ndarray:
    """The pixels of an image file as Blender reads it: ``(h, w, 4)`` float32, rows bottom-up.

    Parameters
    ----------
    path:
        The image file (PNG, EXR, JPEG ...).
    non_color:
        Read the file as Non-Color data (the raw stored values, no colour transform).
    """
    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        if non_color:
            img.colorspace_settings.name = "Non-Color"
        w, h = img.size
        px = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
        return px.reshape(h, w, 4)
    finally:
        bpy.data.images.remove(img)


def render_cycles(
    scene: bpy.types.Scene, path: str | os.PathLike, samples: int = 1, seed: int | None = None
) -> np.ndarray:
    """Render ``scene`` with Cycles on the CPU, undenoised, and return :func:`image_pixels`.

    Parameters
    ----------
    scene:
        The scene (its resolution and camera as they are).
    path:
        Where the image goes: ``.exr`` writes OpenEXR, anything else PNG.
    samples:
        Samples per pixel.
    seed:
        Cycles' sampling seed; None keeps the scene's.
    """
    scene.render.engine = "CYCLES"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.device = "CPU"
    if seed is not None:
        scene.cycles.seed = seed
    scene.render.image_settings.file_format = "OPEN_EXR" if str(path).endswith("exr") else "PNG"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return image_pixels(path)
