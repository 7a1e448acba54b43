"""Example files for the tutorial (docs/tutorial.md): a real DEM as a GeoTIFF, a hillshade.

    .venv/bin/python scripts/dem_example.py /tmp/jacksboro.tif
    .venv/bin/python scripts/dem_example.py --hillshade out/landscape.png docs/gallery/x.png

The first writes matplotlib's Jacksboro fault DEM (3 arc-second cells, 236-1076 m) as a
GeoTIFF with its pixel size and tie point, what ``--heightmap-file`` reads. The second
draws a hillshade (light from the north-west at 45°, heights as they are) of a 16-bit
heightmap export, north up, using
the metres and cell size of its JSON sidecar.
"""

from __future__ import annotations

import json
import math
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from chance_island_addon.core import dem, export  # noqa: E402


def write_jacksboro(path: str) -> None:
    """matplotlib's Jacksboro DEM as a geographic GeoTIFF (north row first)."""
    from matplotlib import cbook

    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    elevation = data["elevation"].astype(np.float32)
    # The sample's ymin is its north edge (its rows run north to south).
    tie = (0.0, 0.0, 0.0, float(data["xmin"]), float(data["ymin"]), 0.0)
    scale = (float(data["dx"]), float(data["dy"]), 0.0)
    with open(path, "wb") as f:
        f.write(dem.geotiff_bytes(elevation, scale, tie))
    print(f"dem_example: {path} ({elevation.shape[1]}x{elevation.shape[0]}, 3 arc-seconds)")


def hillshade(png: str, out: str) -> None:
    """An 8-bit hillshade of a 16-bit heightmap export and its sidecar."""
    with open(png, "rb") as f:
        codes = export.read_png(f.read()).astype(np.float64)
    with open(f"{png}.json", encoding="utf-8") as f:
        info = json.load(f)
    low, high = info["min_height_m"], info["max_height_m"]
    # The file's first row is the north edge: rows turned to run south to north (+Y).
    h = (low + codes / info.get("value_max", 65535) * (high - low))[::-1]
    cell = info["cell_size_m"]
    gy, gx = np.gradient(h, cell)
    az, alt = math.radians(315.0), math.radians(45.0)
    slope = np.arctan(np.hypot(gx, gy))
    aspect = np.arctan2(-gx, gy)
    shade = np.sin(alt) * np.cos(slope) + np.cos(alt) * np.sin(slope) * np.cos(az - aspect)
    grey = np.clip(np.rint(np.clip(shade, 0, 1) * 255), 0, 255).astype(np.uint8)[::-1]
    sea = h[::-1] <= 0
    rgba = np.stack([grey, grey, grey, np.full_like(grey, 255)], axis=-1)
    rgba[sea] = (40, 70, 110, 255)
    with open(out, "wb") as f:
        f.write(export.png_rgba8_bytes(np.ascontiguousarray(rgba)))
    print(f"dem_example: {out}")


def main(argv: list[str]) -> int:
    """Run the command line."""
    if len(argv) == 3 and argv[0] == "--hillshade":
        hillshade(argv[1], argv[2])
        return 0
    if len(argv) == 1:
        write_jacksboro(argv[0])
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
