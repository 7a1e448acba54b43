"""Make the asset library's previews (chance_island_addon/asset_previews/*.png).

Each is a square crop of a picture in docs/ that shows the asset at work, scaled to
128 × 128 (what the Asset Browser shows). Run with the project's environment:

    .venv/bin/python scripts/asset_previews.py
"""

from __future__ import annotations

import os
import sys

import bpy
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from chance_island_addon.core.export import png_rgba8_bytes  # noqa: E402

SIZE = 128
# spec → (picture, crop centre as fractions of width and height from the top left, crop
# side as a fraction of the picture's height)
CROPS = {
    "ci_water": ("docs/gallery/noon.jpg", (0.22, 0.78), 0.4),
    "ci_terrain": ("docs/gallery/coast_closeup.jpg", (0.42, 0.3), 0.5),
    "ci_sea_waves": ("docs/sea/low.jpg", (0.2, 0.82), 0.34),
    "ci_bloom": ("docs/effects/bloom.jpg", (0.5, 0.5), 0.9),
}


def preview(path: str, centre: tuple[float, float], side: float) -> np.ndarray:
    """A ``SIZE`` × ``SIZE`` RGBA crop of ``path``, first row on top, as uint8."""
    image = bpy.data.images.load(path)
    w, h = image.size
    px = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(px)
    bpy.data.images.remove(image)
    rgba = px.reshape(h, w, 4)[::-1]  # Blender's rows run bottom up
    s = int(side * h)
    cx, cy = int(centre[0] * w), int(centre[1] * h)
    x0 = min(max(cx - s // 2, 0), w - s)
    y0 = min(max(cy - s // 2, 0), h - s)
    crop = rgba[y0 : y0 + s, x0 : x0 + s]
    # Box filter down to SIZE (a crop side that SIZE divides is cropped to a multiple).
    f = s // SIZE
    crop = crop[: f * SIZE, : f * SIZE].reshape(SIZE, f, SIZE, f, 4).mean(axis=(1, 3))
    return np.clip(np.rint(crop * 255.0), 0, 255).astype(np.uint8)


def main() -> None:
    out = os.path.join(ROOT, "chance_island_addon", "asset_previews")
    os.makedirs(out, exist_ok=True)
    for spec, (picture, centre, side) in CROPS.items():
        pixels = preview(os.path.join(ROOT, picture), centre, side)
        pixels[..., 3] = 255
        with open(os.path.join(out, f"{spec}.png"), "wb") as f:
            f.write(png_rgba8_bytes(np.ascontiguousarray(pixels)))
        print(f"asset_previews: {spec}.png from {picture}")


if __name__ == "__main__":
    main()
