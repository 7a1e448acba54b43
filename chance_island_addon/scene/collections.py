"""The island's collection tree and the bookkeeping of the data we own.

Every object the add-on creates carries ``ci_role`` (what it is, e.g. ``"terrain"``) and
lives in a child collection of the island's root collection. Data blocks we create are
named with the ``CI `` prefix. This is what lets regeneration replace our own data and
never touch a user's other objects.
"""

from __future__ import annotations

import bpy

ROOT_NAME = "Chance Island"
PREFIX = "CI "
ROLE_KEY = "ci_role"
ROOT_KEY = "ci_island_root"

# Which bpy.data collection frees which kind of data block (order: subclasses first).
_DATA_COLLECTIONS = (
    (bpy.types.Object, "objects"),
    (bpy.types.Mesh, "meshes"),
    (bpy.types.Light, "lights"),
    (bpy.types.Camera, "cameras"),
    (bpy.types.Material, "materials"),
    (bpy.types.Curve, "curves"),
    (bpy.types.Image, "images"),
    (bpy.types.NodeTree, "node_groups"),
    (bpy.types.World, "worlds"),
    (bpy.types.PointCloud, "pointclouds"),
    (bpy.types.Action, "actions"),
)


def island_root(scene: bpy.types.Scene, create: bool = True) -> bpy.types.Collection | None:
    """Return the scene's island root collection, creating and linking it if asked.

    Parameters
    ----------
    scene:
        The scene that owns the island.
    create:
        Create the collection when the scene has none.

    Returns
    -------
    bpy.types.Collection or None
        The root collection, or None when there is none and ``create`` is False.
    """
    for coll in scene.collection.children:
        if coll.get(ROOT_KEY):
            return coll
    if not create:
        return None
    coll = bpy.data.collections.new(ROOT_NAME)
    coll[ROOT_KEY] = True
    scene.collection.children.link(coll)
    return coll


def part_collection(scene: bpy.types.Scene, part: str) -> bpy.types.Collection:
    """Return the child collection for one part of the island (e.g. ``"Terrain"``)."""
    root = island_root(scene)
    for coll in root.children:
        if coll.get("ci_part") == part:
            return coll
    coll = bpy.data.collections.new(f"{PREFIX}{part}")
    coll["ci_part"] = part
    root.children.link(coll)
    return coll


def find_object(scene: bpy.types.Scene, role: str) -> bpy.types.Object | None:
    """Return the island object with the given role, or None."""
    root = island_root(scene, create=False)
    if root is None:
        return None
    for ob in root.all_objects:
        if ob.get(ROLE_KEY) == role:
            return ob
    return None


def ensure_object(
    scene: bpy.types.Scene,
    part: str,
    role: str,
    name: str,
    data: bpy.types.ID | None,
) -> bpy.types.Object:
    """Return the object with ``role``, creating it (with ``data``) in the part's collection.

    An existing object keeps its data block unless ``data`` is a different one, in
    which case the old data is swapped out and freed when nothing else uses it.
    """
    ob = find_object(scene, role)
    if ob is None:
        ob = bpy.data.objects.new(name, data)
        ob[ROLE_KEY] = role
        part_collection(scene, part).objects.link(ob)
    elif data is not None and ob.data is not data:
        old = ob.data
        ob.data = data
        free_if_unused(old)
    return ob


def free_if_unused(data: bpy.types.ID | None) -> None:
    """Remove a data block when no user is left (so regeneration leaves no orphans)."""
    try:
        if data is None or data.users > 0:
            return
    except ReferenceError:  # shared data listed twice: already freed
        return
    for id_type, attr in _DATA_COLLECTIONS:
        if isinstance(data, id_type):
            getattr(bpy.data, attr).remove(data)
            return


def remove_island(scene: bpy.types.Scene) -> None:
    """Delete the island of ``scene``: its objects, their unused data and its collections.

    Nothing outside the island's collection tree is touched.
    """
    root = island_root(scene, create=False)
    if root is None:
        return
    datas = []
    helpers = []
    for ob in list(root.all_objects):
        # Objects in no collection that an island object keeps for itself (the terrain's
        # viewport copy): freed with it.
        helpers.extend(v for v in ob.values() if isinstance(v, bpy.types.Object))
        datas.append(ob.data)
        if ob.animation_data is not None:  # keyframed moves: free their actions too
            datas.append(ob.animation_data.action)
        datas.extend(m.node_group for m in ob.modifiers if m.type == "NODES")
        materials = [s.material for s in ob.material_slots if s.material]
        bpy.data.objects.remove(ob)
        datas.extend(materials)
    for helper in helpers:
        data = helper.data
        free_if_unused(helper)
        datas.append(data)
    for data in datas:
        free_if_unused(data)
    for coll in list(_walk(root)):
        bpy.data.collections.remove(coll)
    free_unused_prefixed()


def free_unused_prefixed() -> None:
    """Remove our node groups and images (``CI `` names) that nothing uses any more.

    Repeats until nothing changes: freeing a group can leave the groups inside it unused.
    Data of other names, or still in use (a user's material with our group), stays.
    """
    changed = True
    while changed:
        changed = False
        for coll in (bpy.data.node_groups, bpy.data.images):
            for data in list(coll):
                if data.name.startswith(PREFIX) and data.users == 0:
                    coll.remove(data)
                    changed = True


def _walk(coll: bpy.types.Collection):
    for child in coll.children:
        yield from _walk(child)
    yield coll
