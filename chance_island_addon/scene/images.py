"""Images the look packs into the .blend: tileable normal maps and the sea-depth map.

The pixels come from :mod:`..core.normalmap` and the heightmap (pure numpy); the images
are packed so a saved file renders the same without the add-on.
"""

from __future__ import annotations

import zlib

import bpy
import numpy as np

from .. import node_cache
from ..core import normalmap
from ..core.export import png_rgba8_bytes
from ..core.terrain import TerrainMaps
from .collections import PREFIX

STAMP = "ci_image_stamp"
DEPTH_RANGE = 100.0
"""Metres of water depth the depth image encodes (as ``sqrt(depth / range)``)."""

# name → (size, octaves, strength, base frequency, random seed)
NORMAL_MAPS = {
    f"{PREFIX}Terrain Normal": (256, 6, 2.0, 4, 11),
    f"{PREFIX}Water Normal A": (256, 5, 1.2, 4, 23),
    f"{PREFIX}Water Normal B": (256, 5, 1.2, 8, 37),
}


def _is_current(img: bpy.types.Image | None, stamp: str) -> bool:
    """Whether ``img`` is packed and was made from ``stamp``."""
    return img is not None and img.get(STAMP) == stamp and img.packed_file is not None


def _packed_image(name: str, pixels: np.ndarray, stamp: str) -> bpy.types.Image:
    """The packed 8-bit PNG image ``name`` of RGBA ``pixels`` (0–1, Blender's row order).

    The PNG is encoded here (``core.export``): Blender's own ``pack()`` of a generated
    image took 0.05 s for a 256² one, most of a fresh sea's image work. The pixels are
    what Blender's pack stores (``round(255 v)``). A stale image is replaced by the new one
    wherever it is used.
    """
    h, w = pixels.shape[:2]
    img = bpy.data.images.get(name)
    if _is_current(img, stamp):
        return img
    levels = np.floor(np.clip(np.asarray(pixels, np.float32), 0.0, 1.0) * 255.0 + 0.5)
    png = png_rgba8_bytes(np.ascontiguousarray(levels.astype(np.uint8)[::-1]))  # top row first
    new = bpy.data.images.new(f"{name} new", w, h, alpha=False, float_buffer=False)
    new.source = "FILE"
    new.pack(data=png, data_len=len(png))
    new.buffers_free()  # the blank generated buffer: the packed PNG is read when used
    new.colorspace_settings.name = "Non-Color"
    new[STAMP] = stamp
    if img is not None:
        img.user_remap(new)
        bpy.data.images.remove(img)
    new.name = name
    return new


def ensure_normal_maps() -> list[bpy.types.Image]:
    """Make (or reuse) the packed normal-map images of :data:`NORMAL_MAPS`."""
    out = []
    for name, (size, octaves, strength, freq, seed) in NORMAL_MAPS.items():
        stamp = f"normal {size} {octaves} {strength} {freq} {seed}"
        img = bpy.data.images.get(name)
        if _is_current(img, stamp):
            out.append(img)
            continue
        if img is None:
            # The same pixels on every island: appended from the node cache when there.
            img = node_cache.load_image(stamp, name)
            if _is_current(img, stamp):
                out.append(img)
                continue
        rgba = normalmap.normal_map_rgba(
            size, octaves, strength, np.random.default_rng(seed), base_frequency=freq
        )
        packed = _packed_image(name, rgba, stamp)
        if img is None:  # made here, not repacked in place: the cache may keep it
            node_cache.store_image(packed, stamp)
        out.append(packed)
    return out


def depth_pixels(maps: TerrainMaps, max_size: int = 256) -> np.ndarray:
    """RGBA pixels of the sea depth over the map: ``sqrt(clip(-height / 100 m, 0, 1))``.

    Row 0 is the map's south edge (Blender's bottom row), like the heightmap's ``[iy, ix]``.
    """
    step = max(1, int(np.ceil(maps.params.size / max_size)))
    h = maps.heights[::step, ::step]
    v = np.sqrt(np.clip(-h / DEPTH_RANGE, 0.0, 1.0)).astype(np.float32)
    rgba = np.empty(v.shape + (4,), np.float32)
    rgba[..., :3] = v[..., None]
    rgba[..., 3] = 1.0
    return rgba


def ensure_depth_image(maps: TerrainMaps) -> bpy.types.Image:
    """The packed sea-depth image of this island (rebuilt when the island changes)."""
    rgba = depth_pixels(maps)
    stamp = f"depth {rgba.shape[0]} {zlib.crc32(rgba.tobytes())}"
    return _packed_image(f"{PREFIX}Sea Depth", rgba, stamp)
