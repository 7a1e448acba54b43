"""Make a saved .blend render the same without the add-on (render farms, other machines).

A Chance Island scene must not need our Python at render time: images are packed into
the file, drivers are simple expressions (Blender evaluates those without Python), and
no handler of ours is needed. :func:`problems` lists what would break that promise.
"""

from __future__ import annotations

import bpy

from . import collections

_OUR_MODULE = __name__.rsplit(".", 2)[0]  # the add-on's package, however it is installed


def pack_island_images(scene: bpy.types.Scene) -> int:
    """Pack every image of ours (``CI `` prefix) that a reopened file could not restore.

    Generated images whose pixels were written by code, and images loaded from disk, are
    packed; plain generated images (colour grids, blank) rebuild themselves on load.

    Returns
    -------
    int
        How many images were packed.
    """
    packed = 0
    for img in bpy.data.images:
        if not img.name.startswith(collections.PREFIX) or img.packed_file is not None:
            continue
        if img.source == "GENERATED" and not img.is_dirty:
            continue
        if img.source in {"GENERATED", "FILE", "TILED"} and img.has_data:
            img.pack()
            packed += 1
    return packed


def problems(scene: bpy.types.Scene, include_handlers: bool = False) -> list[str]:
    """What would make a saved copy of ``scene`` render differently without the add-on.

    ``include_handlers`` also lists the app handlers this add-on has registered: they do
    not travel with a .blend, so a scene that depends on one renders differently on a farm
    (whether it depends on one is up to the handler; the fresh-process render test checks).

    Returns
    -------
    list of str
        One line per problem: an image neither packed nor rebuildable, a driver that needs
        Python, a handler from this add-on, an external library file. Empty when the file
        is self-contained.
    """
    out = []
    for img in bpy.data.images:
        if img.packed_file is not None or img.users == 0:
            continue
        if img.source == "GENERATED" and not img.is_dirty:
            continue
        if img.source in {"VIEWER", "MOVIE", "SEQUENCE"} and img.type in {
            "RENDER_RESULT",
            "COMPOSITING",
        }:
            continue
        if img.type in {"RENDER_RESULT", "COMPOSITING"}:
            continue
        out.append(f"image {img.name!r} is not packed ({img.source.lower()})")
    for ident in ("objects", "materials", "node_groups", "worlds", "scenes", "lights", "cameras"):
        for data in getattr(bpy.data, ident):
            for path, driver in _drivers(data):
                if driver.type == "SCRIPTED" and not driver.is_simple_expression:
                    out.append(f"driver {data.name!r} {path} needs Python: {driver.expression!r}")
    for name in dir(bpy.app.handlers) if include_handlers else ():
        handlers = getattr(bpy.app.handlers, name)
        if not isinstance(handlers, list):
            continue
        for fn in handlers:
            if getattr(fn, "__module__", "").startswith(_OUR_MODULE):
                out.append(f"handler {name}: {fn.__module__}.{fn.__name__}")
    for lib in bpy.data.libraries:
        out.append(f"library {lib.filepath!r} is linked, not appended")
    return out


def _drivers(data: bpy.types.ID):
    owners = [data]
    tree = getattr(data, "node_tree", None)
    if tree is not None:
        owners.append(tree)
    key = getattr(getattr(data, "data", None), "shape_keys", None)
    if key is not None:
        owners.append(key)
    for owner in owners:
        anim = getattr(owner, "animation_data", None)
        if anim is None:
            continue
        for fc in anim.drivers:
            yield fc.data_path, fc.driver
