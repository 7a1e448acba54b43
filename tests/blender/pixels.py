"""Reading rendered images back as pixels, for the tests that look at renders."""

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
