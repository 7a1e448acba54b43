"""Generation as a transaction: a failure or a cancel restores the previous island exactly.

Before the builders run, :class:`IslandTransaction` copies every data block the island
owns and the scene settings; the builders then edit the island in place as usual. On
success the copies are dropped; on failure the copies take the originals' place and
everything the builders created is deleted. Builders need to know nothing about it.
"""

from __future__ import annotations

from typing import Any

import bpy

from . import collections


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
            # Local transform and parent: matrix_world may be stale until a depsgraph update.
            tuple(round(v, 5) for row in ob.matrix_basis for v in row),
            ob.parent.name if ob.parent is not None else None,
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
    """Keep a restorable copy of the previous island while the builders rewrite it.

    Builders keep editing the island in place (objects keep their identity, so a user's
    constraints, parents or scripts that point at our camera survive a regeneration, and
    same-size meshes keep their topology). :meth:`begin` copies every data block the
    island owns (its objects and their data, and everything named with our ``CI `` prefix)
    and records the collection membership; :meth:`commit` drops the copies;
    :meth:`rollback` deletes what the builders created, puts the copies in place of the
    originals (``ID.user_remap``, so every reference follows), gives them their names back
    and restores the scene settings captured by :func:`snapshot_scene`.
    """

    def __init__(self, scene: bpy.types.Scene) -> None:
        self.scene = scene
        self.backups: list[tuple[bpy.types.ID, bpy.types.ID, str]] = []
        self.membership: list[tuple[bpy.types.Collection, list[str]]] = []
        self.before: set[int] = set()
        self.snapshot: dict[str, dict[str, Any]] = {}
        self.active = False

    def _owned(self) -> list[bpy.types.ID]:
        root = collections.island_root(self.scene, create=False)
        owned: dict[int, bpy.types.ID] = {}
        if root is not None:
            for ob in root.all_objects:
                owned[ob.session_uid] = ob
                if ob.data is not None:
                    owned[ob.data.session_uid] = ob.data
        for data in all_ids():
            if (
                data.name.startswith(collections.PREFIX)
                and data.library is None
                and not isinstance(data, bpy.types.Scene | bpy.types.Collection)
            ):
                owned[data.session_uid] = data
        return list(owned.values())

    def begin(self) -> None:
        """Copy the previous island; from now on the builders may change it freely."""
        scene = self.scene
        self.snapshot = snapshot_scene(scene)
        self.before = {i.session_uid for i in all_ids()}
        owned = self._owned()
        for data in owned:
            copy = data.copy()
            self.backups.append((data, copy, data.name))
        self.before |= {copy.session_uid for _, copy, _ in self.backups}
        root = collections.island_root(scene, create=False)
        if root is not None:
            for coll in collections._walk(root):
                self.membership.append((coll, [ob.name for ob in coll.objects]))
        self.active = True

    def commit(self) -> None:
        """Drop the copies, then free what the builders left without users."""
        if not self.active:
            return
        self.active = False
        copies = [copy for _, copy, _ in self.backups]
        originals = [orig for orig, _, _ in self.backups]
        if copies:
            bpy.data.batch_remove(copies)
        # A copy may have been the last user of data a builder replaced: free it now.
        changed = True
        while changed:
            changed = False
            for data in list(originals):
                if not _alive(data):
                    originals.remove(data)
                elif data.users == 0 and not data.use_fake_user:
                    originals.remove(data)
                    _remove(data)
                    changed = True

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
        for orig, copy, _ in self.backups:
            if _alive(orig):
                orig.user_remap(copy)
        alive = [orig for orig, _, _ in self.backups if _alive(orig)]
        if alive:
            bpy.data.batch_remove(alive)
        for _, copy, name in self.backups:
            copy.name = name
        # Objects a builder had removed come back into the collections they were in.
        for coll, names in self.membership:
            if not _alive(coll):
                continue
            for name in names:
                ob = bpy.data.objects.get(name)
                if ob is not None and name not in coll.objects:
                    coll.objects.link(ob)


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
