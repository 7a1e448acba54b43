"""Read a heightmap file for :mod:`.core.dem`: 16-bit PNG, EXR, TIFF/GeoTIFF, RAW/.r16.

Images go through the OpenImageIO module that ships with Blender (:func:`.compat.
openimageio`): no dependency of our own, and the same reader on every supported version.
A GeoTIFF's pixel size (ModelPixelScale, parsed by :func:`.core.dem.geotiff_tags`)
gives the cell size, in metres, or in degrees for a geographic DEM (then converted at
the map's latitude, from its ModelTiepoint); its GDAL_NODATA value marks holes, which
are refused.
A JSON sidecar beside the file (``<file>.json``, what our own heightmap export writes)
gives the metres of an integer image's codes and the cell size, so an exported island
comes back at its own scale.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os

import bpy
import numpy as np

from . import compat
from .core import dem
from .core.export import HeightMapping
from .core.island import IslandParams
from .core.terrain import TerrainMaps

__all__ = ["HeightmapFile", "imported_island", "read_heightmap"]

_METRES_PER_DEGREE = 111_320.0
_RAW_EXTENSIONS = (".raw", ".r16")


@dataclasses.dataclass(frozen=True)
class HeightmapFile:
    """The samples of a heightmap file and what the file says about them."""

    values: np.ndarray
    """Float64 ``(rows, columns)``, the first row the image's top (north)."""
    integer_bits: int | None
    """Bits per sample of an integer image; None for floats."""
    cell_x: float | None = None
    """Metres between columns, when the file says (a GeoTIFF)."""
    cell_y: float | None = None
    """Metres between rows, when the file says."""


def _geotiff(path: str, rows: int) -> tuple[float | None, float | None, str | None]:
    """Cell sizes in metres (x, y) and the nodata value of a GeoTIFF; Nones elsewhere."""
    if not path.lower().endswith((".tif", ".tiff")):
        return None, None, None
    with open(path, "rb") as f:
        tags = dem.geotiff_tags(f.read())
    nodata = tags.get("nodata") or None
    scale = tags.get("pixel_scale")
    if not scale or len(scale) < 2 or not (scale[0] > 0 and scale[1] > 0):
        return None, None, nodata
    sx, sy = float(scale[0]), float(scale[1])
    if max(sx, sy) < 0.01:
        # Cells this small are degrees (a geographic DEM, e.g. 3 arc-seconds), not metres.
        tie = tags.get("tiepoint")
        top = float(tie[4]) if tie and len(tie) >= 6 else 0.0
        lat = math.radians(top - 0.5 * sy * (rows - 1))
        return sx * _METRES_PER_DEGREE * math.cos(lat), sy * _METRES_PER_DEGREE, nodata
    return sx, sy, nodata


def read_heightmap(path: str) -> HeightmapFile:
    """Read one heightmap file.

    Raises
    ------
    ValueError
        The file cannot be read, is 8-bit (256 levels make terraces: export 16 bits),
        or holds channels that differ (a heightmap is one channel).
    """
    if not os.path.isfile(path):
        why = "is a folder" if os.path.isdir(path) else "does not exist"
        raise ValueError(f"heightmap file {path!r} {why}")
    if path.lower().endswith(_RAW_EXTENSIONS):
        with open(path, "rb") as f:
            return _with_sidecar(path, HeightmapFile(dem.read_raw16(f.read()), 16))
    oiio = compat.openimageio()
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise ValueError(f"heightmap file {path!r} cannot be read: {oiio.geterror()}")
    try:
        spec = inp.spec()
        base = spec.format.basetype
        integer = {oiio.UINT8: 8, oiio.UINT16: 16, oiio.INT16: 16, oiio.UINT32: 32}
        if base in (oiio.UINT8, oiio.INT8):
            raise ValueError(
                f"heightmap file {path!r} is 8-bit: 256 levels give terraces, export it "
                "with 16 bits (PNG, RAW) or as floats (EXR, TIFF)"
            )
        values = inp.read_image(0, 0, 0, spec.nchannels, "float" if base not in integer else base)
        if values is None:
            raise ValueError(f"heightmap file {path!r} cannot be read: {inp.geterror()}")
        cell_x, cell_y, nodata = _geotiff(path, spec.height)
    finally:
        inp.close()
    values = np.asarray(values, dtype=np.float64).reshape(spec.height, spec.width, -1)
    colour = values[:, :, : min(3, values.shape[2])]
    if colour.shape[2] > 1 and np.any(colour != colour[:, :, :1]):
        raise ValueError(
            f"heightmap file {path!r} has {values.shape[2]} channels that differ: a "
            "heightmap is one grey channel"
        )
    values = np.array(values[:, :, 0])
    if base == oiio.INT16:
        values += 32768.0  # signed codes: the lowest is the bottom of the range
    if nodata not in (None, ""):
        try:
            values[values == float(nodata)] = np.nan
        except ValueError:
            pass
    bits = integer.get(base)
    return _with_sidecar(path, HeightmapFile(values, bits, cell_x, cell_y))


def _with_sidecar(path: str, data: HeightmapFile) -> HeightmapFile:
    """``data`` in metres and with its cell size where a JSON sidecar says them."""
    try:
        with open(f"{path}.json", encoding="utf-8") as f:
            info = json.load(f)
        low, high = float(info["min_height_m"]), float(info["max_height_m"])
    except (OSError, ValueError, KeyError, TypeError):
        return data
    values = data.values
    if data.integer_bits is not None:
        try:
            v_max = int(info["value_max"])
        except (KeyError, TypeError, ValueError):
            return data
        values = HeightMapping(low, high, v_max).to_metres(values)
    cell = info.get("cell_size_m")
    cell = float(cell) if isinstance(cell, (int, float)) and cell > 0 else None
    return HeightmapFile(values, None, cell or data.cell_x, cell or data.cell_y)


def imported_island(params: IslandParams) -> tuple[IslandParams, TerrainMaps]:
    """The island's settings and terrain maps with the relief read from its heightmap file.

    The terrain's ``size``, ``extent`` and ``height_scale`` become the file's, so each
    builder sees the imported land's scale; the other settings are kept.

    Raises
    ------
    ValueError
        A file that cannot be read or dressed (the message says why); nothing is built.
    """
    source = params.heightmap
    data = read_heightmap(bpy.path.abspath(source.file))  # "//dem.png": beside the .blend
    dem.check_values(data.values, f"heightmap file {source.file!r}")
    heights = dem.heights_in_metres(data.values, data.integer_bits, source, params.terrain)
    if source.cell_size > 0.0:
        cell = source.cell_size
    elif data.cell_x is not None and data.cell_y is not None:
        heights, cell = dem.square_cells(heights, data.cell_x, data.cell_y)
    else:
        cell = params.terrain.extent / (max(heights.shape) - 1)
    # Image rows run top (north) down; the island's rows run along +Y (north up).
    maps = dem.dress_heightmap(np.ascontiguousarray(heights[::-1]), cell, params.terrain)
    parts = dict(params.parts)
    parts["terrain"] = maps.params
    return IslandParams(parts), maps
