"""Build a new island beside the old one, then swap: a failure restores the previous island.

While a generation runs, the previous island stays in the scene but is set aside:

- its root collection loses the root marker (so :func:`collections.island_root` creates a
  fresh root and every builder writes new objects into it), and
- every data block named with our ``CI `` prefix is renamed out of the way, so builders that
  look their data up by name (``bpy.data.cameras.get("CI Camera")``) create new data
  instead of editing what the previous island uses.

:meth:`IslandTransaction.commit` deletes the previous island and every set-aside data
block nothing uses any more, and gives the rest their names back.
:meth:`IslandTransaction.rollback` deletes everything created since :meth:`begin`, restores
the names, the root marker and the scene settings (world, camera, frame range, render
settings ...) captured at the start. Builders must therefore find their own objects through
``scene/collections.py`` (never by scanning ``scene.objects``).
"""

from __future__ import annotations

from typing import Any

import bpy

from . import collections

PREVIOUS_KEY = "ci_previous_root"
ASIDE = " \u2022prev"  # appended to set-aside names; never produced by Blender itself


def id_collections() -> list[bpy.types.bpy_prop_collection]:
    """Every ``bpy.data`` collection of data blocks (see :func:`named_id_collections`)."""
    return [coll for _, coll in named_id_collections()]


def named_id_collections() -> list[tuple[str, bpy.types.bpy_prop_collection]]:
    """``(name, collection)`` of every ``bpy.data`` collection of data blocks.

    Objects, meshes, node groups ...: read from RNA, so kinds of data added by newer
    Blender versions are included; screens, window managers and workspaces (the UI,
    never ours) are left out.
    """
    out = []
    for prop in bpy.data.bl_rna.properties:
        if prop.type != "COLLECTION" or prop.identifier in _UI_DATA:
            continue
        fixed = getattr(prop, "fixed_type", None)
        cls = getattr(bpy.types, fixed.identifier, None) if fixed is not None else None
        if cls is None or not issubclass(cls, bpy.types.ID):
            continue
        out.append((prop.identifier, getattr(bpy.data, prop.identifier)))
    return out


_UI_DATA = {"screens", "window_managers", "workspaces"}


def all_ids() -> list[bpy.types.ID]:
    """Every data block of the file except the UI ones (see :func:`id_collections`)."""
    return [data for coll in id_collections() for data in coll]


# ---------------------------------------------------------------------------
# Scene settings snapshot (generic over RNA, so new settings are covered automatically)
# ---------------------------------------------------------------------------

_SCALAR = {"BOOLEAN", "INT", "FLOAT", "STRING", "ENUM"}
_NESTED = (
    "render",
    "eevee",
    "cycles",
    "view_settings",
    "display_settings",
    "render.image_settings",
)


def _struct_values(struct: Any) -> dict[str, Any]:
    values = {}
    for prop in struct.bl_rna.properties:
        name = prop.identifier
        if prop.is_readonly or name == "rna_type" or getattr(prop, "is_deprecated", False):
            continue
        try:
            if prop.type in _SCALAR:
                value = getattr(struct, name)
                if prop.type == "ENUM" and prop.is_enum_flag:
                    value = set(value)
                elif getattr(prop, "array_length", 0):
                    value = tuple(value)
                values[name] = value
            elif prop.type == "POINTER" and isinstance(getattr(struct, name), bpy.types.ID):
                values[name] = getattr(struct, name)
            elif prop.type == "POINTER" and getattr(struct, name) is None:
                values[name] = None
        except (AttributeError, TypeError, RuntimeError):
            continue
    return values


def _resolve(scene: bpy.types.Scene, path: str) -> Any:
    target: Any = scene
    for part in path.split("."):
        target = getattr(target, part, None)
        if target is None:
            return None
    return target


def snapshot_scene(scene: bpy.types.Scene) -> dict[str, dict[str, Any]]:
    """The scene's own settings and those of its render, EEVEE, Cycles and colour structs."""
    snap = {"": _struct_values(scene)}
    for path in _NESTED:
        struct = _resolve(scene, path)
        if struct is not None:
            snap[path] = _struct_values(struct)
    snap["view_layers"] = {"names": [vl.name for vl in scene.view_layers]}
    return snap


def restore_scene(scene: bpy.types.Scene, snap: dict[str, dict[str, Any]]) -> None:
    """Set back every setting of :func:`snapshot_scene` that changed; drop new view layers."""
    names = snap["view_layers"]["names"]
    for vl in list(scene.view_layers):
        if vl.name not in names and len(scene.view_layers) > 1:
            scene.view_layers.remove(vl)
    for path, values in snap.items():
        if path == "view_layers":
            continue
        struct = scene if path == "" else _resolve(scene, path)
        if struct is None:
            continue
        for name, value in values.items():
            try:
                current = getattr(struct, name)
                if isinstance(value, tuple):
                    current = tuple(current)
                elif isinstance(value, set):
                    current = set(current)
                if current != value:
                    setattr(struct, name, value)
            except (AttributeError, TypeError, ValueError, RuntimeError, ReferenceError):
                continue


def scene_fingerprint(scene: bpy.types.Scene) -> dict[str, Any]:
    """A comparable summary of a scene: settings, objects, transforms and data counts.

    Used by tests (and handy for debugging) to check that a failed or cancelled generation
    left the scene as it was.
    """
    snap = snapshot_scene(scene)
    flat = {}
    for path, values in snap.items():
        for name, value in values.items():
            flat[f"{path}.{name}"] = value.name if isinstance(value, bpy.types.ID) else value
    objects = {}
    for ob in scene.objects:
        objects[ob.name] = (
            ob.get(collections.ROLE_KEY),
            ob.data.name if ob.data is not None else None,
            tuple(round(v, 6) for row in ob.matrix_world for v in row),
            tuple(s.material.name if s.material else None for s in ob.material_slots),
            tuple(sorted(c.name for c in ob.users_collection)),
        )
    counts = {name: len(coll) for name, coll in named_id_collections()}
    names = {name: sorted(i.name for i in coll) for name, coll in named_id_collections()}
    return {"settings": flat, "objects": objects, "counts": counts, "names": names}


# ---------------------------------------------------------------------------
# The transaction
# ---------------------------------------------------------------------------


class IslandTransaction:
    """Keep the previous island of ``scene`` intact until the new one is complete.

    Use as ``begin()``, then run the builders, then ``commit()``; on any failure (or a
    cancel) call ``rollback()`` instead.
    """

    def __init__(self, scene: bpy.types.Scene) -> None:
        self.scene = scene
        self.old_root: bpy.types.Collection | None = None
        self.aside: list[tuple[bpy.types.ID, str]] = []
        self.before: set[int] = set()
        self.snapshot: dict[str, dict[str, Any]] = {}
        self.active = False

    def begin(self) -> None:
        """Set the previous island aside; from now on builders create a new island."""
        scene = self.scene
        self.snapshot = snapshot_scene(scene)
        self.before = {i.session_uid for i in all_ids()}
        self.old_root = collections.island_root(scene, create=False)
        if self.old_root is not None:
            del self.old_root[collections.ROOT_KEY]
            self.old_root[PREVIOUS_KEY] = True
        for coll in id_collections():
            for data in list(coll):
                name = data.name
                owned = name.startswith(collections.PREFIX) or data == self.old_root
                if owned and data.library is None and not isinstance(data, bpy.types.Scene):
                    self.aside.append((data, name))
                    data.name = (name[: 63 - len(ASIDE.encode())] + ASIDE)[:63]
        self.active = True

    def commit(self) -> None:
        """Delete the previous island and the set-aside data nothing uses any more."""
        if not self.active:
            return
        self.active = False
        if self.old_root is not None:
            _remove_tree(self.old_root)
        aside = [(data, name) for data, name in self.aside if _alive(data)]
        # Free unused set-aside data, repeatedly: freeing a material frees its node groups.
        changed = True
        while changed:
            changed = False
            for data, name in list(aside):
                if data.users == 0 and not data.use_fake_user:
                    _remove(data)
                    aside.remove((data, name))
                    changed = True
        # Still used (e.g. the user's world, or our material on a user's object): name back.
        for data, name in aside:
            data.name = name

    def rollback(self) -> None:
        """Delete everything created since :meth:`begin` and put the previous island back."""
        if not self.active:
            return
        self.active = False
        restore_scene(self.scene, self.snapshot)
        new = [i for i in all_ids() if i.session_uid not in self.before]
        new = [i for i in new if not isinstance(i, bpy.types.Scene | bpy.types.Screen)]
        if new:
            bpy.data.batch_remove(new)
        for data, name in self.aside:
            if _alive(data):
                data.name = name
        if self.old_root is not None and _alive(self.old_root):
            if PREVIOUS_KEY in self.old_root:
                del self.old_root[PREVIOUS_KEY]
            self.old_root[collections.ROOT_KEY] = True


def previous_object(scene: bpy.types.Scene, role: str) -> bpy.types.Object | None:
    """The set-aside previous island's object with ``role`` (a template to copy), or None."""
    for coll in scene.collection.children:
        if coll.get(PREVIOUS_KEY):
            for ob in coll.all_objects:
                if ob.get(collections.ROLE_KEY) == role:
                    return ob
    return None


def _alive(data: bpy.types.ID) -> bool:
    try:
        data.name  # noqa: B018  (raises ReferenceError once removed)
    except ReferenceError:
        return False
    return True


def _remove(data: bpy.types.ID) -> None:
    bpy.data.batch_remove([data])


def _remove_tree(root: bpy.types.Collection) -> None:
    objects = list(root.all_objects)
    datas = [ob.data for ob in objects if ob.data is not None]
    colls = list(collections._walk(root))
    bpy.data.batch_remove(objects + colls)
    # Data of our objects that was not named with the prefix is freed here too.
    for data in datas:
        if _alive(data) and data.users == 0 and not data.use_fake_user:
            _remove(data)
