"""Heightmap exports shaped for game engines: Unity tiles, Unreal sizes, Godot's hterrain.

Pure numpy and the standard library: the sizes, tiles, row orders and the numbers to type
into each engine's importer. The files themselves are written by ``engine_export``
(PNG/RAW encoded in :mod:`.export`, EXR through OpenImageIO).

- **Unity** (Terrain Tools' Toolbox, Import Heightmap): RAW 16-bit little-endian, each
  terrain ``2**k + 1`` samples a side from 33 to 4097 (``TerrainData.heightmapResolution``
  stops there). A larger map is split into tiles of 4097 that share their edge samples,
  named ``<name>_<x>_<z>`` (the tile's index along X, east, and Z, north): the names the
  Toolbox's Batch mode assigns to tiles by. Unity reads a RAW file's first row as the
  terrain's south edge (a north-up file imports mirrored), so rows are written south first.
- **Unreal** (Landscape, Import from File): a 16-bit PNG or RAW of one of the recommended
  landscape sizes (:data:`UNREAL_SIZES`, whole numbers of components); the map is
  resampled to the nearest one that holds it (8129 at most). Unreal spans its 16-bit
  range over 512 m at a Z scale of 100 %, centred on the actor, so the Z scale and the
  location to enter come with it.
- **Godot** (the hterrain plug-in's importer): a single-channel EXR of heights in metres
  (half floats), or RAW 16-bit with the range to enter; one sample per vertex, any size.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from .export import unity_size

__all__ = [
    "ENGINES",
    "UNITY_MAX",
    "UNITY_MIN",
    "UNREAL_SIZES",
    "EngineLayout",
    "check_format",
    "engine_layout",
    "engine_settings",
    "tile_path",
    "tiles",
    "unity_terrain_size",
]

ENGINES = ("unity", "unreal", "godot")
"""The engines an export can be shaped for."""
UNITY_MIN, UNITY_MAX = 33, 4097
"""Unity's smallest and largest terrain heightmap resolution."""
UNREAL_SIZES = (127, 253, 505, 1009, 2017, 4033, 8129)
"""Unreal's recommended landscape sizes (vertices a side), smallest first."""


@dataclasses.dataclass(frozen=True)
class EngineLayout:
    """How a map of ``source`` samples a side is exported for one engine."""

    engine: str
    source: int
    """Samples a side of the island's heightmap."""
    size: int
    """Samples a side of the whole exported map (resampled from ``source``)."""
    tile: int
    """Samples a side of one file (``size`` when one file holds the map)."""
    count: int
    """Files a side (1, or the tiles of a map larger than one file may hold)."""
    south_first: bool
    """Whether a file's first row is the south edge (Unity) rather than the north."""


def unity_terrain_size(n: int) -> int:
    """The Unity terrain resolution (``2**k + 1``) a map of ``n`` samples a side needs.

    Raises
    ------
    ValueError
        When that is more than one Unity terrain holds (:data:`UNITY_MAX`): the Unity
        engine's export splits such a map into tiles.
    """
    size = unity_size(n)
    if size > UNITY_MAX:
        raise ValueError(
            f"this island needs {size} samples a side, more than a Unity terrain's "
            f"{UNITY_MAX}: export it for the Unity engine, which splits it into tiles"
        )
    return size


def engine_layout(engine: str, source: int) -> EngineLayout:
    """The export layout of a ``source``-sample map for ``engine``.

    Raises
    ------
    ValueError
        An engine not in :data:`ENGINES`.
    """
    engine = engine.lower()
    if engine == "unity":
        size = max(UNITY_MIN, unity_size(source))
        if size <= UNITY_MAX:
            return EngineLayout(engine, source, size, size, 1, True)
        count = (size - 1) // (UNITY_MAX - 1)
        return EngineLayout(engine, source, size, UNITY_MAX, count, True)
    if engine == "unreal":
        size = next((s for s in UNREAL_SIZES if s >= source), UNREAL_SIZES[-1])
        return EngineLayout(engine, source, size, size, 1, False)
    if engine == "godot":
        return EngineLayout(engine, source, source, source, 1, False)
    raise ValueError(f"unknown engine {engine!r}: choose one of {', '.join(ENGINES)}")


def check_format(engine: str | None, fmt: str) -> None:
    """Refuse a heightmap format (``png16``, ``r16``, ``exr32``) the engine does not import.

    Raises
    ------
    ValueError
        Saying which formats the engine takes.
    """
    if engine == "unity" and fmt != "r16":
        raise ValueError("Unity's Terrain Toolbox imports RAW: use .raw or .r16")
    if engine == "unreal" and fmt == "exr32":
        raise ValueError("Unreal imports 16-bit heightmaps: use .png or .r16")


def tiles(layout: EngineLayout, values: np.ndarray) -> list[tuple[int, int, np.ndarray]]:
    """Split a map of ``layout.size`` samples a side into the layout's files.

    Parameters
    ----------
    layout:
        From :func:`engine_layout`.
    values:
        ``(size, size[, channels])`` indexed ``[iy, ix]`` (row 0 the south edge).

    Returns
    -------
    list of (int, int, numpy.ndarray)
        ``(x, z, block)`` for each file: ``x`` counts tiles east, ``z`` north; each block
        in its file's row order (north first unless ``layout.south_first``). Neighbouring
        tiles share their edge row or column.
    """
    if values.shape[:2] != (layout.size, layout.size):
        raise ValueError(f"expected a {layout.size}² map, got {values.shape[:2]}")
    step = layout.tile - 1
    out = []
    for z in range(layout.count):
        for x in range(layout.count):
            block = values[z * step : z * step + layout.tile, x * step : x * step + layout.tile]
            if not layout.south_first:
                block = block[::-1]
            out.append((x, z, np.ascontiguousarray(block)))
    return out


def tile_path(path: str, x: int, z: int, count: int) -> str:
    """File of tile ``(x, z)``: ``path`` itself for one tile, else ``<stem>_<x>_<z><ext>``."""
    if count == 1:
        return path
    stem, ext = os.path.splitext(path)
    return f"{stem}_{x}_{z}{ext}"


def engine_settings(
    layout: EngineLayout, extent: float, low: float, high: float, integer: bool
) -> dict:
    """What to enter in the engine's importer for this export (the sidecar's block).

    Parameters
    ----------
    layout:
        The export's layout.
    extent:
        Width of the whole map in metres.
    low, high:
        Metres of the lowest and the highest code (integer files) or sample.
    integer:
        Whether the files hold 16-bit codes (RAW, PNG) rather than metres (EXR).
    """
    cell = extent / (layout.size - 1)
    span = high - low
    if layout.engine == "unity":
        width = cell * (layout.tile - 1)
        return {
            "heightmap_resolution": layout.tile,
            "tiles_x": layout.count,
            "tiles_z": layout.count,
            "terrain_width_m": width,
            "terrain_length_m": width,
            "terrain_height_m": span,
            "terrain_position_y_m": low,
            "byte_order": "Windows (little-endian)",
            "tile_names": "<name>_<x>_<z>: x counts tiles east, z north (Toolbox Batch mode)",
            "row_order": "first row is the south edge (Unity's own)",
        }
    if layout.engine == "unreal":
        return {
            "landscape_size": layout.size,
            "scale_x_cm": cell * 100.0,
            "scale_y_cm": cell * 100.0,
            # 16-bit codes span 512 m at 100 %: this scale spans the map's range.
            "scale_z_percent": span * 100.0 / 512.0,
            "location_z_cm": (low + high) * 50.0,
            "row_order": "first row is the north edge",
        }
    info = {
        "map_size": layout.size,
        "cell_size_m": cell,
        "row_order": "first row is the north edge",
    }
    if integer:
        info.update(min_height_m=low, max_height_m=high)
    else:
        info["heights"] = "metres above sea level (half floats)"
    return info
