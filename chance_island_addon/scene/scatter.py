"""Scattered trees, shrubs, grass and rocks: numpy points, frustum-culled, instanced by GN.

The points (``core.scatter.scatter_points``) are culled against the camera's frusta
over the rendered frames (``scene/culling.py``) *before* they are written, so props
the camera never sees are never generated. What is written is a vertex-only mesh with
point attributes (see :func:`write_points`); the ``CI Scatter Instances``
geometry-nodes group puts a prototype on each point: one of a few variants of its kind
near the camera, the kind's low-poly stand-in beyond ``standin_distance`` plant sizes.
"""

from __future__ import annotations

import weakref
import zlib
from collections.abc import Callable

import bpy
import numpy as np

from .. import compat, nodes
from ..core import plants
from ..core import scatter as core_scatter
from ..core.island import IslandParams
from ..core.terrain import TerrainMaps, TerrainParams
from . import collections
from . import rivers as rivers_scene
from .collections import PREFIX
from .handoff import Handoff
from .materials import named_material

PART = "Scatter"
ROLE = "scatter"
GROUP = "CI Scatter Instances"
PROTO_NAMES = [
    f"{kind.title()} {v + 1}" for kind in core_scatter.KINDS for v in range(core_scatter.VARIANTS)
] + [f"{kind.title()} Far" for kind in core_scatter.KINDS]
"""Prototype objects in instancing order (see ``core.scatter.prototype_index``); the
names are the ``CI Scatter Instances`` group's object inputs."""
PROTO_ROLES = {name: "scatter_" + name.lower().replace(" ", "_") for name in PROTO_NAMES}
MATERIALS = {
    "rock": (f"{PREFIX}Scatter Rock", "CI Scatter Rock"),
    "bark": (f"{PREFIX}Scatter Bark", "CI Scatter Bark"),
    "foliage": (f"{PREFIX}Scatter Foliage", "CI Scatter Foliage"),
}
FLOAT_KEYS = (
    "density", "rocks", "shrubs", "palms", "broadleaf", "conifers", "grass",
    "standin_distance", "clearance",
)  # fmt: skip
SETTINGS_KEYS = (*FLOAT_KEYS, "seed")
LEGACY_ROLES = ("scatter_rock", "scatter_bush")
"""Prototype roles of earlier versions (one rock, one bush), removed on rebuild."""


LEAF_ATTRIBUTE = "ci_leaf"
"""Point attribute of the prototypes: one random shade per leaf cluster (the foliage
material reads it), see :attr:`..core.plants.Prototype.shade`."""


def _prototype_mesh(name: str, proto: plants.Prototype, mats: list) -> bpy.types.Mesh:
    """A smooth-shaded triangle mesh with one material slot per entry of ``mats``.

    Written through the attribute arrays (``position``, ``.corner_vert``), not
    ``from_pydata``'s Python lists (BLENDER5.md §10): the trees have thousands of faces.
    """
    me = bpy.data.meshes.get(name)
    if me is None:
        me = bpy.data.meshes.new(name)
    else:
        me.clear_geometry()
    n_faces = len(proto.faces)
    me.vertices.add(len(proto.verts))
    me.loops.add(3 * n_faces)
    me.polygons.add(n_faces)
    me.attributes["position"].data.foreach_set(
        "vector", np.ascontiguousarray(proto.verts, np.float32).ravel()
    )
    me.attributes[".corner_vert"].data.foreach_set(
        "value", np.ascontiguousarray(proto.faces, np.int32).ravel()
    )
    me.polygons.foreach_set("loop_start", np.arange(0, 3 * n_faces, 3, dtype=np.int32))
    me.update(calc_edges=True)
    leaf = me.attributes.get(LEAF_ATTRIBUTE) or me.attributes.new(LEAF_ATTRIBUTE, "FLOAT", "POINT")
    leaf.data.foreach_set("value", np.ascontiguousarray(proto.shade, np.float32))
    me.materials.clear()
    for mat in mats:
        me.materials.append(mat)
    me.polygons.foreach_set("material_index", np.minimum(proto.slots, len(mats) - 1))
    me.update()
    return me


def _prototype(
    scene: bpy.types.Scene, index: int, materials: dict, seed: int = 0
) -> bpy.types.Object:
    """Prototype object ``index`` of :data:`PROTO_NAMES` (hidden: only instances render).

    ``materials`` maps the keys of :data:`MATERIALS` to the materials built for this build;
    ``seed`` draws the plants' shapes (:func:`..core.plants.prototype`).
    """
    n_full = len(core_scatter.KINDS) * core_scatter.VARIANTS
    standin = index >= n_full
    k = index - n_full if standin else index // core_scatter.VARIANTS
    kind = core_scatter.KINDS[k]
    variant = 0 if standin else index % core_scatter.VARIANTS
    proto = plants.prototype(kind, variant, standin, seed)
    mats = [materials["rock"]] if kind == "rock" else [materials["bark"], materials["foliage"]]
    name = f"{PREFIX}Scatter {PROTO_NAMES[index]}"
    me = _prototype_mesh(name, proto, mats)
    ob = collections.ensure_object(scene, PART, PROTO_ROLES[PROTO_NAMES[index]], name, me)
    ob.hide_render = True
    ob.hide_viewport = False
    ob.location = (0.0, 0.0, 0.0)
    ob.display_type = "BOUNDS"
    return ob


def build_scatter(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> None:
    """Create the scatter object (all points; culling trims them later) or remove it.

    The settings used are stored on the object, so :func:`write_points` can
    regenerate the same candidates when the rendered frames change. The same as
    :func:`build_scatter_objects` then :func:`place_scatter`.
    """
    build_scatter_objects(scene, params)
    place_scatter(scene, params, maps)


def build_scatter_objects(scene: bpy.types.Scene, params: IslandParams) -> None:
    """The scatter object, its settings, modifier and prototypes, still without points.

    Needs no heightmap (an island build makes them while it is computed); removes the
    scatter when it is off. :func:`place_scatter` adds the points.
    """
    p = params.scatter
    if not p.enabled:
        remove_scatter(scene)
        return
    _remove_roles(scene, LEGACY_ROLES)
    me = bpy.data.meshes.get(f"{PREFIX}Scatter Points") or bpy.data.meshes.new(
        f"{PREFIX}Scatter Points"
    )
    ob = collections.ensure_object(scene, PART, ROLE, f"{PREFIX}Scatter", me)
    for key in FLOAT_KEYS:
        ob[f"ci_{key}"] = float(getattr(p, key))
    ob["ci_scatter_seed"] = int(p.seed)
    ob["ci_seed"] = int(params.terrain.seed)
    ob["ci_beach_width"] = float(params.terrain.beach_width)
    group = nodes.build_group(GROUP)
    mod = ob.modifiers.get("CI Scatter") or ob.modifiers.new("CI Scatter", "NODES")
    mod.node_group = group
    items = group.interface.items_tree
    materials = {key: named_material(*MATERIALS[key]) for key in MATERIALS}
    shapes = core_scatter.prototype_seed(int(params.terrain.seed), int(p.seed))
    for i, name in enumerate(PROTO_NAMES):
        ob_i = _prototype(scene, i, materials, shapes)
        compat.set_modifier_input(mod, items[name].identifier, ob_i)


def place_scatter(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> None:
    """Write the scatter points of ``maps`` into the object of :func:`build_scatter_objects`."""
    if not params.scatter.enabled:
        return
    ob = collections.find_object(scene, ROLE)
    if ob is None:
        build_scatter_objects(scene, params)
        ob = collections.find_object(scene, ROLE)
    write_points(ob, candidates(scene, maps))


def settings(ob: bpy.types.Object) -> core_scatter.ScatterParams:
    """The scatter settings stored on the scatter object by :func:`build_scatter`."""
    values = {k: float(ob[f"ci_{k}"]) for k in FLOAT_KEYS if f"ci_{k}" in ob}
    values["seed"] = int(ob.get("ci_scatter_seed", 0))
    return core_scatter.ScatterParams(**values)


def candidates(
    scene: bpy.types.Scene, maps: TerrainMaps | None = None
) -> core_scatter.ScatterPoints:
    """All scatter points before culling, from the settings stored on the scatter object.

    Without ``maps`` the terrain is read back from the terrain mesh's point attributes
    (``height``, ``slope``, ``land``, ``coast_distance``, ``flow``, ``sediment``), so
    re-culling for other frames needs no regeneration.
    """
    ob = collections.find_object(scene, ROLE)
    given = maps is not None
    if maps is None:
        maps = maps_from_terrain(scene)
    beach = float(ob.get("ci_beach_width", maps.params.beach_width))
    params, seed = settings(ob), int(ob["ci_seed"])
    # Culling asks again right after the build (and on every re-cull): the points depend
    # only on these settings and the terrain's maps, so reuse them while both are unchanged.
    # The build's own land cover (what it just wrote on the terrain mesh, the same
    # float32 values) when it is at hand; else read back from the mesh.
    cover = rivers_scene.built_cover(maps) if given else None
    if cover is None:
        cover = cover_from_terrain(scene)
    key = (params, seed, beach, maps.params.size, maps.params.extent, _maps_digest(maps))
    key += _cover_digest(cover)
    cached = _CANDIDATES.get(ob.as_pointer())
    if cached is not None and cached[0] == key:
        return cached[1]
    pts = _GIVEN.take(maps, (params, seed, beach)) if given else None
    if pts is None:
        pts = core_scatter.scatter_points(maps, params, seed, beach, cover=cover)
    _CANDIDATES.clear()  # one island at a time: keep no stale point sets alive
    _CANDIDATES[ob.as_pointer()] = (key, pts)
    return pts


_GIVEN = Handoff()
"""The points offered by :func:`prime`, for (scatter settings, seed, beach width)."""


def prime(
    maps: TerrainMaps,
    params: IslandParams,
    result: core_scatter.ScatterPoints | Callable[[], core_scatter.ScatterPoints | None],
) -> None:
    """Hand the next :func:`place_scatter` of ``maps`` its points computed elsewhere.

    The command line's worker process computes them (numpy only) while this process
    builds the terrain mesh.

    Parameters
    ----------
    maps:
        The terrain they were computed from (the build must use this very object).
    params:
        The island's settings: the points are :func:`~..core.scatter.scatter_points` of
        ``maps`` with ``params.scatter``, the terrain's seed and beach width, and the
        land cover of :func:`~..core.landcover.waters_and_cover` for ``params``.
    result:
        The points, or a function returning them once they are there (called when the
        scatter is placed; None: computed here).
    """
    key = (params.scatter, int(params.terrain.seed), float(params.terrain.beach_width))
    _GIVEN.offer(maps, key, result)


_CANDIDATES: dict[int, tuple[tuple, core_scatter.ScatterPoints]] = {}
"""Scatter object pointer → (inputs key, the points :func:`candidates` made from them)."""


def _maps_digest(maps: TerrainMaps) -> tuple[int, ...]:
    """CRC-32 of every map the scatter reads (float32 bytes; None for a missing map)."""
    if _DIGEST and _DIGEST[0]() is maps:  # the build's maps, asked again by its culling
        return _DIGEST[1]
    out = []
    for values in (
        maps.heights,
        maps.slope,
        maps.land,
        maps.coast_distance,
        maps.flow,
        maps.sediment,
    ):
        if values is None:
            out.append(-1)
        else:
            out.append(zlib.crc32(np.ascontiguousarray(values, dtype=np.float32).data))
    _DIGEST[:] = [weakref.ref(maps), tuple(out)]
    return _DIGEST[1]


_DIGEST: list = []
"""A weak reference to the last maps digested, and their digest (one island at a time)."""


def _cover_digest(cover: dict[str, np.ndarray]) -> tuple[int, ...]:
    """CRC-32 of each land-cover map (the build's own arrays are digested once)."""
    held = _COVER_DIGEST
    if (
        held
        and len(held[0]) == len(cover)
        and all(ref() is v for ref, v in zip(held[0], cover.values(), strict=True))
    ):
        return held[1]
    digest = tuple(zlib.crc32(np.ascontiguousarray(v).data) for v in cover.values())
    _COVER_DIGEST[:] = [[weakref.ref(v) for v in cover.values()], digest]
    return digest


_COVER_DIGEST: list = []
"""Weak references to the last land-cover maps digested, and their digest."""


def cover_from_terrain(scene: bpy.types.Scene) -> dict[str, np.ndarray]:
    """Land cover and wet ground the terrain mesh carries (``scene/rivers.py``), by name."""
    terrain = collections.find_object(scene, "terrain")
    out: dict[str, np.ndarray] = {}
    if terrain is None or terrain.data is None:
        return out
    me = terrain.data
    n = int(round(len(me.vertices) ** 0.5))
    for name in ("forest", "rock", "scree", "wet"):
        if name in me.attributes:
            buf = np.empty(n * n, dtype=np.float32)
            me.attributes[name].data.foreach_get("value", buf)
            out[name] = buf.reshape(n, n)
    return out


def maps_from_terrain(scene: bpy.types.Scene) -> TerrainMaps:
    """The terrain maps the scatter needs, read back from the terrain object."""
    terrain = collections.find_object(scene, "terrain")
    me = terrain.data
    n = int(round(len(me.vertices) ** 0.5))
    arrays = {}
    for name in ("height", "slope", "land", "mountain", "coast_distance", "flow", "sediment"):
        if name not in me.attributes:
            arrays[name] = None
            continue
        buf = np.empty(n * n, dtype=np.float32)
        me.attributes[name].data.foreach_get("value", buf)
        arrays[name] = buf.reshape(n, n)
    tp = TerrainParams(size=n, extent=float(terrain["ci_extent"]))
    return TerrainMaps(
        params=tp,
        heights=arrays["height"],
        slope=arrays["slope"],
        land=arrays["land"],
        mountain=arrays["mountain"],
        coast_distance=arrays["coast_distance"],
        flow=arrays["flow"],
        sediment=arrays["sediment"],
    )


def write_points(ob: bpy.types.Object, pts: core_scatter.ScatterPoints) -> None:
    """Replace the scatter mesh's points with ``pts`` (vertices plus attributes).

    Point attributes: ``kind``, ``proto`` and ``standin`` (prototype indices),
    ``reach`` (metres from the camera within which the full prototype is drawn),
    ``rotation``, ``scale`` and ``ci_color`` (the tint the materials read).
    """
    me = ob.data
    me.clear_geometry()
    n = len(pts)
    me.vertices.add(n)
    if n:
        me.attributes["position"].data.foreach_set("vector", pts.positions.ravel())
    ratio = float(ob.get("ci_standin_distance", 150.0))
    colour = np.column_stack([pts.colour, np.ones(n, np.float32)])
    for name, dtype, values, field in (
        ("kind", "INT", pts.kind, "value"),
        ("proto", "INT", core_scatter.prototype_index(pts.kind, pts.variant), "value"),
        ("standin", "INT", core_scatter.standin_index(pts.kind), "value"),
        ("reach", "FLOAT", (2.0 * ratio * pts.scale).astype(np.float32), "value"),
        ("rotation", "FLOAT_VECTOR", pts.rotation, "vector"),
        ("scale", "FLOAT", pts.scale, "value"),
        ("ci_color", "FLOAT_COLOR", colour.astype(np.float32), "color"),
    ):
        attr = me.attributes.get(name) or me.attributes.new(name, dtype, "POINT")
        if n:
            attr.data.foreach_set(field, np.ascontiguousarray(values).ravel())
    me.update()
    ob["ci_instances"] = n
    ob.update_tag()


def _remove_roles(scene: bpy.types.Scene, roles) -> None:
    for role in roles:
        ob = collections.find_object(scene, role)
        if ob is None:
            continue
        data = ob.data
        bpy.data.objects.remove(ob)
        collections.free_if_unused(data)


def remove_scatter(scene: bpy.types.Scene) -> None:
    """Remove the scatter object, its prototypes and their data."""
    _remove_roles(scene, (ROLE, *PROTO_ROLES.values(), *LEGACY_ROLES))
    for name, _ in MATERIALS.values():
        collections.free_if_unused(bpy.data.materials.get(name))
    collections.free_if_unused(bpy.data.materials.get(f"{PREFIX}Scatter Bush"))
    group = bpy.data.node_groups.get(GROUP)
    if group is not None and group.users == 0:
        bpy.data.node_groups.remove(group)
