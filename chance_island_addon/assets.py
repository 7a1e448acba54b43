"""The island's main node trees as an asset library, to drag into any scene.

CI Water (the sea's material), CI Terrain (the land's material), CI Sea Waves (the
sea's geometry nodes) and CI Bloom (the compositor's bloom) are built from their specs
(``node_groups/``) into one .blend, marked as assets with a catalog, a description and a
preview, and that folder is registered in the Preferences as the "Chance Island" asset
library. Built per Blender build and spec content (the node cache's key and each
spec's deep hash): a new version of either rebuilds the file, an unchanged one is
reused.

The trees are built in the open file and written out with ``bpy.data.libraries.write``
(there is no second, empty Main in Blender's Python API); whatever the build added is
removed again and marks on trees the file already had are cleared, so the user's file is
left as it was. During an add-on's registration ``bpy.data`` is out of reach, so the
library is built by a timer once Blender's UI runs (or by :func:`ensure_library`).
"""

from __future__ import annotations

import dataclasses
import json
import os

import bpy
import numpy as np

from . import node_cache, nodes

LIBRARY_NAME = "Chance Island"
"""The asset library's name in the Preferences and the Asset Browser."""
BLEND_NAME = "chance_island_assets.blend"
CATALOGS_NAME = "blender_assets.cats.txt"
STAMP_NAME = "stamp.json"
PREVIEW_DIR = os.path.join(os.path.dirname(__file__), "asset_previews")


@dataclasses.dataclass(frozen=True)
class AssetEntry:
    """One asset: the spec it is built from, where it is filed, what it is."""

    spec: str
    """The spec's name (``node_groups/*.json``)."""
    catalog: str
    catalog_id: str
    description: str

    @property
    def preview(self) -> str:
        """The shipped preview's file stem (``CI Sea Waves`` → ``ci_sea_waves``)."""
        return self.spec.lower().replace(" ", "_")


ASSETS = (
    AssetEntry(
        "CI Water",
        "Chance Island/Materials",
        "4d0c3a52-51f3-4c55-9d0e-3a1d7f52c101",
        "Sea water: depth colour, foam, whitecaps and the far waves' glints (reads the "
        "ci_ attributes CI Sea Waves writes)",
    ),
    AssetEntry(
        "CI Terrain",
        "Chance Island/Materials",
        "4d0c3a52-51f3-4c55-9d0e-3a1d7f52c101",
        "Land by height, slope and cover: sand, grass, forest floor, rock, scree and snow "
        "(reads the island mesh's height, slope and cover attributes)",
    ),
    AssetEntry(
        "CI Sea Waves",
        "Chance Island/Geometry Nodes",
        "7a5e0b8c-2b3f-4f7e-8b1a-1f8c6d2ea202",
        "Wind waves of two Ocean modifiers blended by depth, refracted swell and the "
        "whitecaps' crests, on any grid",
    ),
    AssetEntry(
        "CI Bloom",
        "Chance Island/Compositing",
        "9c2d4e6f-8a1b-4c3d-9e5f-2a4b6c8dc303",
        "Bloom: bright areas above a cutoff, blurred and added back (the seed's bloom)",
    ),
)
"""The library's assets."""


def library_dir() -> str:
    """The library's folder: the extension's user folder when installed, else a cache."""
    return node_cache.user_folder("assets", create=True)


def _stamp() -> dict:
    return {
        "key": node_cache.cache_key(),
        "specs": {a.spec: node_cache.deep_hash(nodes.get_spec(a.spec)) for a in ASSETS},
    }


def _catalogs() -> str:
    lines = [
        "# This is an Asset Catalog Definition file for Blender.",
        "# Written by Chance Island.",
        "",
        "VERSION 1",
        "",
    ]
    seen = {}
    for entry in ASSETS:
        seen.setdefault(entry.catalog_id, entry.catalog)
    for uid, path in seen.items():
        lines.append(f"{uid}:{path}:{path.replace('/', '-')}")
    return "\n".join(lines) + "\n"


def _preview_pixels(stem: str) -> tuple[tuple[int, int], np.ndarray] | None:
    """The shipped preview of an asset as float RGBA, bottom row first (Blender's order)."""
    from .core.export import read_png

    path = os.path.join(PREVIEW_DIR, f"{stem}.png")
    if not os.path.isfile(path):
        return None
    with open(path, "rb") as f:
        rgba = read_png(f.read())
    rows, cols = rgba.shape[:2]
    return (cols, rows), (rgba[::-1].astype(np.float32) / 255.0).ravel()


def _build(entry: AssetEntry) -> bpy.types.ID:
    spec = nodes.get_spec(entry.spec)
    if spec.get("target") == "material":
        return nodes.build_material(spec)
    return nodes.build_group(spec)


def _id_sets() -> dict[str, set]:
    return {kind: set(getattr(bpy.data, kind)) for kind in ("materials", "node_groups", "images")}


def ensure_library(force: bool = False) -> str:
    """Write the library's .blend and catalogs when missing or stale; return the folder.

    Parameters
    ----------
    force:
        Rebuild even when the stamp says the file is current.

    Returns
    -------
    str
        The library folder (what the Preferences entry points at).
    """
    folder = library_dir()
    os.makedirs(folder, exist_ok=True)
    blend = os.path.join(folder, BLEND_NAME)
    stamp_path = os.path.join(folder, STAMP_NAME)
    stamp = _stamp()
    if not force and os.path.isfile(blend):
        try:
            with open(stamp_path, encoding="utf-8") as f:
                if json.load(f) == stamp:
                    return folder
        except (OSError, ValueError):
            pass
    before = _id_sets()
    had_mark: dict[bpy.types.ID, bool] = {}
    built = []
    try:
        for entry in ASSETS:
            datablock = _build(entry)
            had_mark.setdefault(datablock, datablock.asset_data is not None)
            datablock.asset_mark()
            datablock.asset_data.catalog_id = entry.catalog_id
            datablock.asset_data.description = entry.description
            datablock.asset_data.author = "Chance Island"
            preview = _preview_pixels(entry.preview)
            if preview is not None:
                size, pixels = preview
                image = datablock.preview_ensure()
                image.image_size = size
                image.image_pixels_float.foreach_set(pixels)
            built.append(datablock)
        tmp = f"{blend}.partial.blend"
        bpy.data.libraries.write(tmp, set(built), fake_user=True, compress=True)
        os.replace(tmp, blend)
        with open(os.path.join(folder, CATALOGS_NAME), "w", encoding="utf-8") as f:
            f.write(_catalogs())
        with open(stamp_path, "w", encoding="utf-8") as f:
            json.dump(stamp, f, indent=2)
    finally:
        # Leave the open file as it was: marks cleared where they were not, new data gone.
        for datablock, marked in had_mark.items():
            if not marked and datablock.asset_data is not None:
                datablock.asset_clear()
        after = _id_sets()
        for kind, old in before.items():
            collection = getattr(bpy.data, kind)
            for datablock in after[kind] - old:
                collection.remove(datablock)
    return folder


def _find_library():
    folder = os.path.normpath(library_dir())
    for library in bpy.context.preferences.filepaths.asset_libraries:
        if os.path.normpath(bpy.path.abspath(library.path)) == folder:
            return library
    return None


def _build_later():
    try:
        ensure_library()
    except (OSError, RuntimeError, ValueError) as err:
        print(f"Chance Island: the asset library could not be written ({err})")
    return None  # run once


def register() -> None:
    """Register the library's folder in the Preferences and build it once the UI runs."""
    if _find_library() is None:
        folder = library_dir()
        os.makedirs(folder, exist_ok=True)
        bpy.context.preferences.filepaths.asset_libraries.new(name=LIBRARY_NAME, directory=folder)
    if not bpy.app.background and not bpy.app.timers.is_registered(_build_later):
        bpy.app.timers.register(_build_later, first_interval=1.0)


def unregister() -> None:
    """Remove the Preferences entry :func:`register` added (the folder stays, a cache)."""
    if bpy.app.timers.is_registered(_build_later):
        bpy.app.timers.unregister(_build_later)
    library = _find_library()
    if library is not None:
        bpy.context.preferences.filepaths.asset_libraries.remove(library)
