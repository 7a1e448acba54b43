"""Live preview: partial rebuilds equal full regenerations; the Auto Update toggle."""

from __future__ import annotations

import hashlib
import math

import bpy
import numpy as np
import pytest

from chance_island_addon import api, compat
from chance_island_addon.core.island import IslandParams
from chance_island_addon.scene import collections
from chance_island_addon.ui import props

SIZE = 64

# Buffer layout of each attribute type: (foreach_get property, values per element, dtype).
_LAYOUT = {
    "FLOAT": ("value", 1, np.float32),
    "INT": ("value", 1, np.int32),
    "INT8": ("value", 1, np.int32),
    "BOOLEAN": ("value", 1, bool),
    "FLOAT2": ("vector", 2, np.float32),
    "INT32_2D": ("value", 2, np.int32),
    "FLOAT_VECTOR": ("vector", 3, np.float32),
    "FLOAT_COLOR": ("color", 4, np.float32),
    "BYTE_COLOR": ("color", 4, np.float32),
    "QUATERNION": ("value", 4, np.float32),
    "FLOAT4X4": ("value", 16, np.float32),
}


def _digest(values: np.ndarray) -> str:
    return hashlib.sha1(np.ascontiguousarray(values).tobytes()).hexdigest()[:16]


def _mesh(me: bpy.types.Mesh) -> dict:
    out = {"counts": (len(me.vertices), len(me.edges), len(me.polygons))}
    for attr in me.attributes:
        if attr.name.startswith("."):
            continue
        prop, width, dtype = _LAYOUT.get(attr.data_type, (None, 0, None))
        if prop is None:
            out[attr.name] = (attr.domain, attr.data_type, len(attr.data))
            continue
        values = np.empty(len(attr.data) * width, dtype=dtype)
        attr.data.foreach_get(prop, values)
        out[attr.name] = (attr.domain, attr.data_type, _digest(values))
    out["materials"] = tuple(m.name if m else None for m in me.materials)
    return out


def _value(v):
    if isinstance(v, bpy.types.ID):
        return v.name
    if hasattr(v, "to_list"):  # an ID property array (float32 or float64 storage)
        return _value(v.to_list())
    if hasattr(v, "__len__") and not isinstance(v, str):
        try:
            return tuple(_value(x) for x in v)
        except TypeError:
            return repr(v)
    return v


_SKIP = {"rna_type", "session_uid", "users"}
"""Per-session identity, not content."""


def _rna(struct) -> dict:
    out = {}
    for prop in struct.bl_rna.properties:
        if prop.identifier in _SKIP or prop.type == "COLLECTION" or prop.is_deprecated:
            continue
        if prop.type == "POINTER" and not isinstance(
            getattr(struct, prop.identifier), bpy.types.ID
        ):
            continue
        try:
            out[prop.identifier] = _value(getattr(struct, prop.identifier))
        except (AttributeError, TypeError):
            continue
    return out


def _inputs(mod) -> dict:
    if mod.type != "NODES" or mod.node_group is None:
        return {}
    return {
        item.name: _value(compat.get_modifier_input(mod, item.identifier))
        for item in mod.node_group.interface.items_tree
        if getattr(item, "in_out", None) == "INPUT" and item.socket_type != "NodeSocketGeometry"
    }


def _role(ob) -> str:
    return str(ob.get(collections.ROLE_KEY, ob.name))


def island_fingerprint(scene: bpy.types.Scene) -> dict:
    """Every island object by role: transform, parent, custom properties, modifier
    settings and inputs, light and camera settings, mesh attributes (hashed)."""
    root = collections.island_root(scene, create=False)
    out = {}
    for ob in root.all_objects:
        entry = {
            "matrix": tuple(v for row in ob.matrix_basis for v in row),
            "parent": _role(ob.parent) if ob.parent else None,
            "hide": (ob.hide_render, ob.hide_viewport),
            "props": {k: _value(ob[k]) for k in ob.keys() if not k.startswith("_")},
            "modifiers": [(m.name, m.type, _rna(m), _inputs(m)) for m in ob.modifiers],
            "materials": tuple(s.material.name if s.material else None for s in ob.material_slots),
        }
        if isinstance(ob.data, bpy.types.Mesh):
            entry["mesh"] = _mesh(ob.data)
        elif ob.data is not None:
            entry["data"] = _rna(ob.data)
        out[_role(ob)] = entry
    out["scene"] = {
        k: _value(scene[k]) for k in scene.keys() if k.startswith("ci_") and k != api.BUILD_KEY
    }
    out["frames"] = (scene.frame_start, scene.frame_end)
    return out


def _params(**parts) -> IslandParams:
    values = {"terrain": {"size": SIZE, "seed": 3}}
    for part, fields in parts.items():
        values.setdefault(part, {}).update(fields)
    return IslandParams.from_values(values)


def _fresh_scene():
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene


def _diff(a, b, path: str = "") -> list[str]:
    """Paths of the leaves where ``a`` and ``b`` differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for key in sorted(set(a) | set(b), key=str):
            if a.get(key) != b.get(key):
                out += _diff(a.get(key), b.get(key), f"{path}.{key}")
        return out
    if isinstance(a, list | tuple) and isinstance(b, list | tuple) and len(a) == len(b):
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            if x != y
            for d in _diff(x, y, f"{path}[{i}]")
        ]
    if isinstance(a, float | int) and isinstance(b, float | int):
        # Values kept as float32 by one path and float64 by the other (ID property
        # arrays, socket values) are the same value.
        if math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-7):
            return []
    return [f"{path}: {str(a)[:80]} != {str(b)[:80]}"]


CHANGES = [
    ("terrain", {"height_scale": 90.0}),
    ("terrain", {"seed": 5}),
    ("scatter", {"density": 0.5, "seed": 2}),
    ("water", {"resolution": 128}),
    ("cover", {"rock_slope": 30.0}),
    ("rivers", {"width": 14.0}),
    ("camera", {"elevation": 25.0, "azimuth": 40.0}),
    ("hierarchy", {"rings": 4, "lighthouse": False}),
    # Switching a part off removes its objects; the others that read them follow.
    ("water", {"enabled": False}),
    ("scatter", {"enabled": False}),
    ("rivers", {"enabled": False}),
    ("hierarchy", {"enabled": False}),
]


@pytest.mark.parametrize(
    ("part", "change"), CHANGES, ids=[f"{p}-{next(iter(c))}" for p, c in CHANGES]
)
def test_partial_rebuild_equals_full_generation(addon, part, change):
    _check_partial(part, _params(), _params(**{part: change}))


@pytest.mark.parametrize("part", ["water", "scatter", "rivers", "hierarchy"])
def test_switching_a_part_on_equals_full_generation(addon, part):
    _check_partial(part, _params(**{part: {"enabled": False}}), _params())


def _check_partial(part: str, before: IslandParams, after: IslandParams) -> None:
    scene = _fresh_scene()
    first = api.generate_island(scene, before)
    report = api.update_island(scene, after)
    partial = island_fingerprint(scene)
    ran = set(report.timings)
    scene = _fresh_scene()
    api.generate_island(scene, after)
    full = island_fingerprint(scene)
    assert _diff(partial, full) == [], f"{part} change: partial rebuild ran {sorted(ran)}"
    # Only what depends on the change ran (the heightmap only for a terrain change).
    assert (report.maps is first.maps) == (part != "terrain")
    if part in {"scatter", "water", "camera", "hierarchy"}:
        assert "terrain mesh" not in ran


def test_stages_of_each_part():
    assert "scatter" in api.stages_for({"scatter"})
    assert "terrain mesh" not in api.stages_for({"scatter"})
    assert api.stages_for({"water"}) >= {"water", "lighting"}
    assert "scatter" not in api.stages_for({"water"})
    assert api.stages_for({"terrain"}) >= {"heightmap", "terrain mesh", "scatter", "water"}
    assert api.stages_for(set()) == api.ALWAYS_STEPS
    # One setting: only what reads it (the prototypes read the terrain's seed, not its height).
    assert "scatter prototypes" not in api.stages_for({"terrain.height_scale"})
    assert "scatter prototypes" in api.stages_for({"terrain.seed"})
    assert "scatter prototypes" in api.stages_for({"terrain"})


def _scatter_points(scene) -> str:
    ob = collections.find_object(scene, "scatter")
    return _mesh(ob.data)["position"][2]


def test_auto_update_rebuilds_once_after_the_edits(addon):
    from chance_island_addon.ui import auto_update, operators

    scene = _fresh_scene()
    props.write_params(scene, _params())
    api.generate_island(scene, props.read_params(scene))
    before = _scatter_points(scene)
    scene.chance_island.auto_update = True
    group = scene.chance_island.scatter
    for density in (0.9, 0.7, 0.5):  # a burst of edits (a dragged slider)
        group.density = density
        # Never rebuilt inside the property's update callback: only scheduled.
        assert _scatter_points(scene) == before
    assert auto_update.pending() == [scene.name]
    assert bpy.app.timers.is_registered(auto_update._tick)
    # Not while a generation runs.
    operators.RUNNING.runner = object()
    try:
        auto_update.flush()
        assert _scatter_points(scene) == before
    finally:
        operators.RUNNING.runner = None
    # Not before the edits are DELAY seconds old (a clock read from the last edit: a
    # loaded machine may take longer than DELAY to get here).
    edited = auto_update._pending[scene.name]
    assert auto_update.run_due(edited + 0.5 * auto_update.DELAY) is not None
    assert _scatter_points(scene) == before
    auto_update.flush()  # what the timer does once the edits stop
    assert auto_update.pending() == []
    partial = island_fingerprint(scene)
    assert partial["scatter"]["mesh"]["position"][2] != before
    auto_update.cancel()
    scene = _fresh_scene()  # the same settings, as the panel holds them (float32)
    props.write_params(scene, _params(scatter={"density": 0.5}))
    api.generate_island(scene, props.read_params(scene))
    assert _diff(partial, island_fingerprint(scene)) == []


def test_auto_update_off_schedules_nothing(addon):
    from chance_island_addon.ui import auto_update

    scene = _fresh_scene()
    api.generate_island(scene, _params())
    assert not scene.chance_island.auto_update  # off by default, as A.N.T.'s
    scene.chance_island.scatter.density = 0.5
    assert auto_update.pending() == []


def _chain(tree) -> dict:
    out = {}
    for node in tree.nodes:
        values = {}
        for socket in node.inputs:
            if hasattr(socket, "default_value"):
                values[socket.identifier] = _value(socket.default_value)
        out[node.name] = (node.bl_idname, values)
    out["links"] = sorted(
        (
            link.from_node.name,
            link.from_socket.identifier,
            link.to_node.name,
            link.to_socket.identifier,
        )
        for link in tree.links
    )
    return out


def test_effect_value_updates_its_node_without_rebuilding_the_chain(addon):
    from chance_island_addon.scene import compositor

    scene = _fresh_scene()
    api.generate_island(scene, _params())
    effects = scene.chance_island.effects
    effects.bloom = True  # a toggle: the chain is rebuilt with a Bloom node
    tree = compositor.our_tree(scene)
    node = tree.nodes["Bloom"]
    pointers = {n.name: n.as_pointer() for n in tree.nodes}
    effects.bloom_strength = 0.37
    # The same nodes (none made anew), the new value in the bloom node's input ...
    assert {n.name: n.as_pointer() for n in tree.nodes} == pointers
    assert abs(node.inputs["Strength"].default_value - 0.37) < 1e-6
    # ... and the chain a rebuild from the same settings makes.
    live = _chain(tree)
    compositor.build_compositor(scene)
    assert _chain(compositor.our_tree(scene)) == live


def test_a_loaded_island_gets_a_full_generation(addon, tmp_path):
    scene = _fresh_scene()
    first = api.generate_island(scene, _params())
    assert api.last_build(scene) is not None
    path = str(tmp_path / "island.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    scene = bpy.context.scene
    # The heightmap of the island in this file is not in memory: computed again.
    api._BUILDS.clear()  # a new Blender session
    assert api.last_build(scene) is None
    report = api.update_island(scene, _params(scatter={"density": 0.5}))
    assert report.maps is not first.maps
    assert np.array_equal(report.maps.heights, first.maps.heights)
    partial = island_fingerprint(scene)
    scene = _fresh_scene()
    api.generate_island(scene, _params(scatter={"density": 0.5}))
    assert _diff(partial, island_fingerprint(scene)) == []


def test_panel_has_auto_update_beside_generate(addon):
    log: list = []

    class Row:
        def prop(self, data, name, **kw):
            log.append(("prop", name, data))

        def operator(self, idname, **kw):
            log.append(("operator", idname, None))

        def row(self, **kw):
            log.append(("row", None, None))
            return self

    scene = _fresh_scene()
    fake = type("Fake", (), {"layout": Row()})()
    bpy.types.CHANCE_ISLAND_PT_generate.draw(fake, bpy.context)
    names = [name for _, name, _ in log]
    at = names.index("chance_island.generate")
    assert names[at + 1] == "auto_update" and log[at + 1][2] == scene.chance_island
    # A scene setting: saved with the .blend.
    assert "auto_update" in type(scene.chance_island).bl_rna.properties


def test_an_undo_onto_an_edit_before_its_rebuild_schedules_it(addon):
    from chance_island_addon.ui import auto_update

    scene = _fresh_scene()
    props.write_params(scene, _params())
    api.generate_island(scene, props.read_params(scene))
    scene.chance_island.auto_update = True
    assert auto_update._after_undo in bpy.app.handlers.redo_post
    # What a redo onto the edit's own undo step leaves: the new value, the old island.
    scene.chance_island.auto_update = False
    scene.chance_island.scatter.density = 0.5
    scene.chance_island.auto_update = True
    assert auto_update.pending() == []
    auto_update._after_undo(scene)
    assert auto_update.pending() == [scene.name]
    auto_update.flush()
    assert auto_update.pending() == []
    # An undo onto a consistent state: checked, nothing rebuilt.
    before = _scatter_points(scene)
    assert auto_update.rebuild(scene) is False  # the settings are the island's
    other = _fresh_scene()
    props.write_params(other, _params(scatter={"density": 0.5}))
    api.generate_island(other, props.read_params(other))
    assert before == _scatter_points(other)
