"""Write heightmaps and splat layers for engines: EXR through OpenImageIO, tiles, sidecars.

The layouts and the numbers for each importer come from :mod:`.core.engines`; 16-bit PNG
and RAW are encoded by :mod:`.core.export`. EXR files go through the OpenImageIO module
that ships with Blender (:func:`.compat.openimageio`): one channel (``Y``), half or full
floats, zip-compressed, which is what Godot's hterrain and other tools read, instead of
a hand-written uncompressed encoder.
"""

from __future__ import annotations

import os

import numpy as np

from . import compat
from .core import engines
from .core import export as core_export

__all__ = ["export_heightmap", "export_splat_layers", "write_exr"]

SPLAT_LAYERS = ("sand", "grass", "rock", "snow")
"""The splat map's channels, in order (R, G, B, A)."""


def _write_channel(path: str, rows: np.ndarray, pixel: str, **attributes) -> None:
    """Write one channel ``Y`` (first row on top) through OpenImageIO, format by extension.

    Written to a temporary file of the same extension first and moved into place: never a
    partial ``path``. ``attributes`` go to the image's spec (``compression="zip"``).
    """
    oiio = compat.openimageio()
    h, w = rows.shape
    spec = oiio.ImageSpec(w, h, 1, pixel)
    spec.channelnames = ("Y",)
    for name, value in attributes.items():
        spec.attribute(name, value)
    tmp = f"{path}.partial{os.path.splitext(path)[1]}"
    out = oiio.ImageOutput.create(tmp)
    if out is None or not out.open(tmp, spec):
        raise OSError(f"cannot write {path!r}: {oiio.geterror()}")
    try:
        dtype = np.uint8 if pixel == "uint8" else np.float32
        ok = out.write_image(np.ascontiguousarray(rows, dtype=dtype)[:, :, None])
    finally:
        out.close()
    if not ok:
        os.remove(tmp)
        raise OSError(f"cannot write {path!r}: {oiio.geterror()}")
    os.replace(tmp, path)


def write_exr(path: str, rows: np.ndarray, half: bool = False) -> None:
    """Write one channel ``Y`` of floats (first row on top) as a zip-compressed EXR."""
    _write_channel(path, rows, "half" if half else "float", compression="zip")


def export_heightmap(
    path: str,
    heights: np.ndarray,
    *,
    extent: float,
    seed: int,
    size: int | None = None,
    engine: str | None = None,
) -> tuple[list[str], dict]:
    """Write a heightmap (format from the extension, layout from the engine) and a sidecar.

    Parameters
    ----------
    path:
        ``.png`` (16-bit), ``.r16``/``.raw`` (16-bit little-endian) or ``.exr`` (floats:
        32-bit, or half for Godot). With an engine whose layout splits the map, each tile
        goes to ``<stem>_<x>_<z><ext>`` and ``path`` names the set (its sidecar).
    heights:
        Metres above sea level, indexed ``[iy, ix]``.
    extent, seed:
        Written to the sidecar.
    size:
        Samples per side (bilinear resampling); None keeps the island's (or takes the
        engine's size).
    engine:
        ``unity``, ``unreal``, ``godot`` or None (the plain export).

    Returns
    -------
    (list of str, dict)
        The files written (the sidecar last), and the sidecar's content.

    Raises
    ------
    ValueError
        A format the engine does not import, or heights that are not finite.
    """
    fmt = core_export.heightmap_format(path)
    core_export.check_finite("heights", heights)
    if engine is None and fmt != "exr32":
        return core_export.export_heightmap_files(
            path, heights, extent=extent, seed=seed, size=size
        )
    source = heights.shape[0]
    if engine is None:  # a plain EXR: one file of the asked size, north row on top
        n = int(size or source)
        layout = engines.EngineLayout("plain", source, n, n, 1, False)
    else:
        layout = engines.engine_layout(engine, source)
    try:
        engines.check_format(engine, fmt)
    except ValueError as err:
        raise ValueError(f"{path!r}: {err}") from None
    if layout.size != source:
        heights = core_export.resample(heights.astype(np.float32), layout.size)
    integer = fmt != "exr32"
    if integer:
        values, mapping = core_export.quantize_heights(heights)  # one mapping for all tiles
        low, high = mapping.low, mapping.high
    else:
        values, mapping = heights.astype(np.float32), None
        low, high = float(heights.min()), float(heights.max())
    files = []
    try:
        for x, z, block in engines.tiles(layout, values):
            file = engines.tile_path(path, x, z, layout.count)
            if fmt == "png16":
                core_export.write_file_atomically(file, core_export.png16_bytes(block))
            elif fmt == "r16":
                core_export.write_file_atomically(file, core_export.r16_bytes(block))
            else:
                write_exr(file, block, half=engine == "godot")
            files.append(file)
        info = core_export.sidecar(
            heights, fmt, extent=extent, seed=seed, source_size=source, mapping=mapping
        )
        if engine == "godot" and not integer:
            info["format"] = "exr16"
        if engine is not None:
            info["engine"] = engine
            info[engine] = engines.engine_settings(layout, extent, low, high, integer)
            info["row_order"] = info[engine]["row_order"]
        if layout.count > 1:
            info["tiles"] = [os.path.basename(f) for f in files]
        side = core_export.sidecar_path(path)
        core_export.write_file_atomically(side, core_export.sidecar_json(info))
        files.append(side)
    except BaseException:
        for file in files:  # never leave half of an export behind
            if os.path.exists(file):
                os.remove(file)
        raise
    return files, info


def export_splat_layers(path: str, weights: np.ndarray) -> list[str]:
    """Write each splat channel as its own 8-bit grey PNG beside the RGBA splat map.

    Engines that take one weight map per terrain layer (Unity's and Unreal's layer
    imports) read these: ``<stem>_sand.png``, ``_grass``, ``_rock``, ``_snow``, north row
    on top like the RGBA map.

    Returns
    -------
    list of str
        The files written.
    """
    stem, _ = os.path.splitext(path)
    files = []
    for index, layer in enumerate(SPLAT_LAYERS):
        file = f"{stem}_{layer}.png"
        rows = np.clip(np.rint(weights[::-1, :, index] * 255.0), 0, 255)
        _write_channel(file, rows.astype(np.uint8), "uint8")
        files.append(file)
    return files
