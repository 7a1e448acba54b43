"""A real heightmap dressed as the island: the terrain maps of a file's heights.

The generator grows its own relief (:func:`.terrain.generate_terrain`); this module turns
heights read from a file (a DEM, a heightmap painted elsewhere) into the same
:class:`~.terrain.TerrainMaps`, so the shelf, rivers, land cover, scatter, sea and sky
follow the imported land exactly as they follow a generated one. Reading the file is
not done here (``core`` is numpy and the standard library only): ``heightmap_io`` reads
PNG, EXR and TIFF through OpenImageIO and hands the values over; RAW/.r16 is parsed
here by :func:`read_raw16`.

How the file's values become metres (:func:`heights_in_metres`):

- integer images (16-bit PNG, RAW/.r16, integer TIFF) span ``height_range`` metres from
  their lowest to their highest code (0 and 65535 for 16 bits), or the terrain's
  ``height_scale`` when ``height_range`` is 0;
- float images (EXR, float TIFF, a GeoTIFF DEM) hold metres;

then times ``vertical_scale``, less ``sea_level``: water covers every cell at or below
the sea level, as in a generated island.
"""

from __future__ import annotations

import dataclasses
import math
import struct

import numpy as np

from .export import read_r16
from .params import field_specs, param, validate_fields
from .terrain import TerrainMaps, TerrainParams
from .terrain.derived import coast_distance, slope
from .terrain.flow import accumulate, outlets, route

__all__ = [
    "MAX_SIDE",
    "MIN_SIDE",
    "HeightmapParams",
    "check_values",
    "dress_heightmap",
    "geotiff_bytes",
    "geotiff_tags",
    "heights_in_metres",
    "read_raw16",
    "square_cells",
]

MIN_SIDE = 16
"""Fewest samples per side of an imported heightmap (the terrain's smallest size)."""
MAX_SIDE = next(s.maximum for f, s in field_specs(TerrainParams) if f.name == "size")
"""Most samples per side of an imported heightmap (the terrain's largest size)."""


@dataclasses.dataclass(frozen=True)
class HeightmapParams:
    """Where the island's relief comes from: grown by the generator, or read from a file."""

    file: str = param(
        "",
        "Heightmap File",
        "A heightmap to dress as the island (16-bit PNG, EXR, RAW/.r16 or GeoTIFF); "
        "empty grows one from the seed",
        subtype="FILE_PATH",
    )
    height_range: float = param(
        0.0,
        "Height Range",
        "Metres from the lowest to the highest code of an integer image (16-bit PNG, "
        "RAW); 0 uses the terrain's Height Scale. Float images (EXR, TIFF DEMs) hold metres",
        unit="LENGTH",
        minimum=0.0,
        maximum=20000.0,
    )
    vertical_scale: float = param(
        1.0,
        "Vertical Scale",
        "Factor on the file's heights (exaggerate or flatten the relief)",
        minimum=0.01,
        maximum=100.0,
    )
    sea_level: float = param(
        0.0,
        "Sea Level",
        "Height (after the vertical scale) where the sea stands: land is above it",
        unit="LENGTH",
        minimum=-20000.0,
        maximum=20000.0,
    )
    cell_size: float = param(
        0.0,
        "Cell Size",
        "Metres between neighbouring samples; 0 takes the GeoTIFF's pixel size, or the "
        "terrain's Extent over the file's samples",
        unit="LENGTH",
        minimum=0.0,
        maximum=10000.0,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


def read_raw16(data: bytes) -> np.ndarray:
    """The samples of a RAW/.r16 heightmap: square, 16-bit unsigned, little-endian.

    Raises
    ------
    ValueError
        When the byte count is not that of a square of 16-bit samples.
    """
    n = math.isqrt(len(data) // 2)
    if len(data) % 2 or n * n * 2 != len(data) or n == 0:
        raise ValueError(
            f"a RAW heightmap of {len(data)} bytes is not a square of 16-bit samples "
            "(n × n × 2 bytes)"
        )
    return read_r16(data, n).astype(np.float64)


_GEOTIFF_TAGS = {33550: "pixel_scale", 33922: "tiepoint", 42113: "nodata"}
_TIFF_TYPES = {2: ("s", 1), 3: ("H", 2), 4: ("I", 4), 11: ("f", 4), 12: ("d", 8)}


def geotiff_tags(data: bytes) -> dict:
    """The GeoTIFF tags of a TIFF file's first image that place its samples.

    OpenImageIO reads the samples but (in the builds Blender ships) not these tags, so
    they are parsed here from the file's first directory: ``pixel_scale`` (ModelPixelScale,
    33550: the cell size in x, y, z), ``tiepoint`` (ModelTiepoint, 33922: a sample and its
    place) and ``nodata`` (GDAL_NODATA, 42113: the value of a hole, as text).

    Parameters
    ----------
    data:
        The file's bytes (or at least up to the end of its first directory's values).

    Returns
    -------
    dict
        The tags found (none for a file that is not a classic TIFF).
    """
    if len(data) < 8 or data[:2] not in (b"II", b"MM"):
        return {}
    order = "<" if data[:2] == b"II" else ">"
    magic, ifd = struct.unpack_from(order + "HI", data, 2)
    if magic != 42 or ifd + 2 > len(data):
        return {}
    (count,) = struct.unpack_from(order + "H", data, ifd)
    tags = {}
    for i in range(count):
        entry = ifd + 2 + 12 * i
        if entry + 12 > len(data):
            break
        tag, kind, n = struct.unpack_from(order + "HHI", data, entry)
        if tag not in _GEOTIFF_TAGS or kind not in _TIFF_TYPES:
            continue
        code, width = _TIFF_TYPES[kind]
        where = entry + 8
        if n * width > 4:
            (where,) = struct.unpack_from(order + "I", data, where)
        if where + n * width > len(data):
            continue
        if kind == 2:
            value = data[where : where + n].split(b"\0", 1)[0].decode("ascii", "replace").strip()
        else:
            value = struct.unpack_from(f"{order}{n}{code}", data, where)
        tags[_GEOTIFF_TAGS[tag]] = value
    return tags


def geotiff_bytes(
    values: np.ndarray,
    pixel_scale: tuple[float, float, float],
    tiepoint: tuple[float, ...],
    nodata: float | None = None,
    geographic: bool = True,
) -> bytes:
    """A little-endian float32 GeoTIFF, one strip, with the tags a DEM places itself by.

    The inverse of :func:`geotiff_tags`: ModelPixelScale (33550), ModelTiepoint (33922), a
    GeoKeyDirectory (34735) naming the model type (2 geographic, 1 projected) and, when
    given, GDAL_NODATA (42113). The first row is the north edge, as in every GeoTIFF.
    """
    a = np.ascontiguousarray(values, dtype="<f4")
    rows, cols = a.shape
    data = a.tobytes()
    offset = 8 + len(data)
    entries: list[tuple[int, int, int, bytes]] = []
    blobs: list[bytes] = []

    def add(tag: int, kind: int, count: int, payload: bytes) -> None:
        nonlocal offset
        if len(payload) <= 4:
            entries.append((tag, kind, count, payload.ljust(4, b"\0")))
            return
        entries.append((tag, kind, count, struct.pack("<I", offset)))
        payload += b"\0" * (len(payload) & 1)  # values start on a word boundary
        blobs.append(payload)
        offset += len(payload)

    add(256, 4, 1, struct.pack("<I", cols))
    add(257, 4, 1, struct.pack("<I", rows))
    add(258, 3, 1, struct.pack("<H", 32))  # bits per sample
    add(259, 3, 1, struct.pack("<H", 1))  # no compression
    add(262, 3, 1, struct.pack("<H", 1))  # black is zero
    add(273, 4, 1, struct.pack("<I", 8))  # the strip starts after the header
    add(277, 3, 1, struct.pack("<H", 1))
    add(278, 4, 1, struct.pack("<I", rows))
    add(279, 4, 1, struct.pack("<I", len(data)))
    add(339, 3, 1, struct.pack("<H", 3))  # IEEE floats
    add(33550, 12, 3, struct.pack("<3d", *pixel_scale))
    add(33922, 12, 6, struct.pack("<6d", *tiepoint))
    add(34735, 3, 8, struct.pack("<8H", 1, 1, 0, 1, 1024, 0, 1, 2 if geographic else 1))
    if nodata is not None:
        text = f"{nodata:g}".encode() + b"\0"
        add(42113, 2, len(text), text)
    ifd = struct.pack("<H", len(entries))
    for tag, kind, count, value in entries:
        ifd += struct.pack("<HHI", tag, kind, count) + value
    ifd += struct.pack("<I", 0)
    return b"II" + struct.pack("<HI", 42, offset) + data + b"".join(blobs) + ifd


def check_values(values: np.ndarray, what: str = "the heightmap") -> None:
    """Refuse a heightmap that cannot be dressed, with a message that says why.

    Raises
    ------
    ValueError
        Not one channel of 2-D samples, a side under :data:`MIN_SIDE` or over
        :data:`MAX_SIDE`, or cells without a value (NaN, ±inf: nodata holes).
    """
    if values.ndim != 2:
        raise ValueError(f"{what} must be one channel of 2-D samples, got shape {values.shape}")
    ny, nx = values.shape
    if min(ny, nx) < MIN_SIDE:
        raise ValueError(f"{what} is {nx} × {ny} samples: at least {MIN_SIDE} per side")
    if max(ny, nx) > MAX_SIDE:
        raise ValueError(
            f"{what} is {nx} × {ny} samples: at most {MAX_SIDE} per side (resample it first)"
        )
    holes = int(values.size - np.count_nonzero(np.isfinite(values)))
    if holes:
        raise ValueError(
            f"{what} has {holes} cells without a value (nodata, NaN or infinite): fill them first"
        )


def heights_in_metres(
    values: np.ndarray,
    integer_bits: int | None,
    params: HeightmapParams,
    terrain: TerrainParams,
) -> np.ndarray:
    """Metres above the sea level of a file's samples (the module docstring's rules).

    Parameters
    ----------
    values:
        The file's samples as read (codes of an integer image, or floats).
    integer_bits:
        Bits per sample of an integer image (8, 16 ...); None for a float image.
    params:
        Height range, vertical scale and sea level.
    terrain:
        Its ``height_scale`` is the range of an integer image when ``height_range`` is 0.

    Returns
    -------
    numpy.ndarray
        Float64, the shape of ``values``.
    """
    h = np.asarray(values, dtype=np.float64)
    if integer_bits is not None:
        span = params.height_range or terrain.height_scale
        h = h * (span / float((1 << integer_bits) - 1))
    return h * params.vertical_scale - params.sea_level


def square_cells(heights: np.ndarray, dx: float, dy: float) -> tuple[np.ndarray, float]:
    """Resample the columns so cells are square (``dy`` metres), linearly.

    The columns are sampled every ``dy`` metres from the west edge, as far as the map
    reaches (the east edge may lose less than a cell).

    A geographic DEM's cells are narrower east-west than north-south away from the
    equator; the island's grid has one cell size.
    """
    if math.isclose(dx, dy, rel_tol=1e-3):
        return heights, dy
    ny, nx = heights.shape
    m = max(2, int(math.floor(dx * (nx - 1) / dy + 1e-6)) + 1)
    x = np.minimum(np.arange(m) * (dy / dx), nx - 1.0)
    i0 = np.minimum(np.floor(x).astype(np.int64), nx - 2)
    t = x - i0
    out = heights[:, i0] * (1.0 - t) + heights[:, i0 + 1] * t
    return out, dy


def dress_heightmap(heights: np.ndarray, cell: float, terrain: TerrainParams) -> TerrainMaps:
    """The terrain maps of real heights: what the generator derives, from the file's land.

    A non-square map is centred on a square one, the added cells sea floor at the
    terrain's ``sea_depth`` (never above the map's own lowest sea floor); a map with land
    on its edge gets a margin of open water all round (4 % of its side), and the map's
    outermost cells are always water. The maps'
    parameters are ``terrain``'s with ``size``, ``extent`` and ``height_scale`` taken
    from the heights, so every builder sees the imported land's scale.

    Parameters
    ----------
    heights:
        Metres above sea level (water at and below 0), checked by :func:`check_values`.
    cell:
        Metres between neighbouring samples.
    terrain:
        The island's terrain settings (``seed``, ``sea_depth``, ``beach_width`` ...).

    Raises
    ------
    ValueError
        A heightmap :func:`check_values` refuses, or a size the terrain cannot take.
    """
    check_values(heights)
    if not (math.isfinite(cell) and cell > 0.0):
        raise ValueError(f"the heightmap's cell size must be positive metres, got {cell!r}")
    ny, nx = heights.shape
    n = max(ny, nx)
    border = np.concatenate([heights[0], heights[-1], heights[:, 0], heights[:, -1]])
    if (border > 0.0).any():
        # Land on the file's edge: a margin of open water all round (as a generated island
        # has), so the sea, which reads the map's edge outwards, meets water there.
        n = min(n + 2 * max(2, round(0.04 * n)), MAX_SIDE)
    floor = min(-terrain.sea_depth, float(heights.min()))
    h = np.full((n, n), floor, dtype=np.float32)
    oy, ox = (n - ny) // 2, (n - nx) // 2
    h[oy : oy + ny, ox : ox + nx] = heights
    for edge in (h[0], h[-1], h[:, 0], h[:, -1]):  # the outermost cells: water
        edge[edge > 0.0] = np.float32(floor)
    peak = float(h.max())
    try:
        params = dataclasses.replace(
            terrain,
            size=n,
            extent=cell * (n - 1),
            height_scale=min(max(peak, 1.0), 10000.0),
            sea_level=0.0,
        )
    except ValueError as err:
        raise ValueError(f"the heightmap does not fit the terrain: {err}") from None
    land = h > 0.0
    dist = coast_distance(land, cell)
    np.clip(dist, -2.0 * params.extent, 2.0 * params.extent, out=dist)
    stack = route(h, outlets(~land))
    area = accumulate(stack, np.full(h.shape, cell * cell, dtype=np.float32))
    flow = np.log10(np.maximum(area, 1e-6)).astype(np.float32)
    # "How mountainous": the generator's share of height from ranges; for real land, the
    # height over the upper two thirds of the peak (lowland 0, summits 1).
    rise = np.clip((h - np.float32(peak / 3.0)) / np.float32(max(2.0 * peak / 3.0, 1e-6)), 0, 1)
    mountain = np.where(land, rise * rise * (3.0 - 2.0 * rise), 0.0).astype(np.float32)
    return TerrainMaps(
        params=params,
        heights=h,
        slope=slope(h, cell),
        land=land.astype(np.float32),
        mountain=mountain,
        coast_distance=dist.astype(np.float32, copy=False),
        flow=flow,
        sediment=np.zeros(h.shape, dtype=np.float32),
    )
