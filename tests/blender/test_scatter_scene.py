"""Scattered vegetation and rocks in Blender: evaluated instances, stand-ins, tints, a render."""

from __future__ import annotations

import os
from collections import Counter

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from pixels import render_cycles  # noqa: E402

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core import scatter as core_scatter  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.scene import collections  # noqa: E402
from chance_island_addon.scene import scatter as scatter_scene  # noqa: E402

NOON = {"time_of_day": 12.0, "animate": False}
NO_HIERARCHY = {"enabled": False, "orbit_light": False, "lighthouse": False}


def _build(scene, **scatter):
    values = {
        "terrain": {"size": 96, "seed": 1},
        "sky": dict(NOON),
        "hierarchy": dict(NO_HIERARCHY),
        "scatter": scatter,
    }
    api.generate_island(scene, IslandParams.from_values(values))
    return next(ob for ob in scene.objects if ob.get("ci_role") == "scatter")


def _points(ob):
    me = ob.data
    n = len(me.vertices)
    pos = np.empty(n * 3, np.float32)
    me.attributes["position"].data.foreach_get("vector", pos)
    out = {"position": pos.reshape(n, 3)}
    for name in ("kind", "reach", "scale"):
        a = np.empty(n, np.int32 if name == "kind" else np.float32)
        me.attributes[name].data.foreach_get("value", a)
        out[name] = a
    return out


def _instances(ob):
    """(prototype object name, world position, uniform scale) of every evaluated instance."""
    dg = bpy.context.evaluated_depsgraph_get()
    names, pos, scale = [], [], []
    for inst in dg.object_instances:
        if inst.is_instance and inst.parent is not None and inst.parent.name == ob.name:
            m = np.array(inst.matrix_world)
            names.append(inst.object.name)
            pos.append(m[:3, 3])
            scale.append(np.linalg.norm(m[:3, 2]))
    return names, np.array(pos), np.array(scale)


@pytest.fixture(scope="module")
def island(addon):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    ob = _build(scene)
    yield scene, ob
    bpy.ops.wm.read_homefile(use_empty=True)


def _kind_of(name: str) -> tuple[str, bool]:
    """Kind and stand-in flag of a prototype object, from its name."""
    label = name.removeprefix(scatter_scene.PREFIX + "Scatter ")
    kind, tail = label.rsplit(" ", 1)
    return kind.lower(), tail == "Far"


def test_evaluated_instances_by_kind_and_stand_ins_far_away(island):
    scene, ob = island
    pts = _points(ob)
    names, pos, scale = _instances(ob)
    assert len(names) == len(pts["kind"]) > 500
    # Every written point became one instance of its own kind, at its place and size.
    order = np.lexsort(pos.T)
    written = np.lexsort(pts["position"].T)
    np.testing.assert_allclose(pos[order], pts["position"][written], atol=1e-3)
    np.testing.assert_allclose(scale[order], pts["scale"][written], rtol=1e-4)
    kinds = [_kind_of(n) for n in names]
    by_kind = Counter(k for k, _ in kinds)
    expected = Counter(core_scatter.KINDS[k] for k in pts["kind"])
    assert by_kind == expected and set(by_kind) == set(core_scatter.KINDS)
    assert np.array([core_scatter.KINDS.index(k) for k, _ in kinds])[order].tolist() == (
        pts["kind"][written].tolist()
    )
    # Stand-ins exactly where the camera is farther than the point's reach.
    cam = np.array(scene.camera.matrix_world.translation)
    far = np.array([f for _, f in kinds])[order]
    dist = np.linalg.norm(pts["position"][written] - cam, axis=1)
    np.testing.assert_array_equal(far, dist > pts["reach"][written])
    assert far.any() and (~far).any()
    # At the default camera, trees are drawn in full, grass tufts by their stand-ins.
    full_names = {n for n, (k, f) in zip(names, kinds, strict=True) if not f}
    assert {"Palm", "Broadleaf", "Conifer"} <= {n.rsplit(" ", 2)[-2] for n in full_names}
    assert all(f for k, f in kinds if k == "grass")
    # Variants are all used; nothing stands in the sea.
    assert len(full_names) >= 9
    assert pos[:, 2].min() > 0.5


def test_evaluated_instances_follow_the_masks(island):
    scene, ob = island
    names, pos, _ = _instances(ob)
    kinds = np.array([_kind_of(n)[0] for n in names])
    maps = scatter_scene.maps_from_terrain(scene)
    xy = pos[:, :2].astype(float)
    coast = core_scatter.sample_grid(maps, maps.coast_distance, xy)
    ground = core_scatter.sample_grid(maps, maps.heights, xy)
    beach = ob["ci_beach_width"]  # what the build used
    assert coast[kinds == "palm"].max() < 2.5 * beach < np.median(coast)
    assert ground[kinds == "conifer"].mean() > ground[kinds == "broadleaf"].mean() + 10.0
    clearance = ob["ci_clearance"]
    assert ground.min() > clearance and pos[:, 2].min() > clearance  # nothing in the sea


def test_moving_the_camera_close_swaps_stand_ins_for_full_plants(island):
    scene, ob = island
    pts = _points(ob)
    grass = pts["position"][pts["kind"] == core_scatter.KINDS.index("grass")]
    target = grass[len(grass) // 2]
    cam = scene.camera
    saved = cam.matrix_world.copy()
    try:
        cam.location = (float(target[0]), float(target[1] - 20.0), float(target[2] + 15.0))
        bpy.context.view_layer.update()
        names, pos, _ = _instances(ob)
        near = np.linalg.norm(pos - np.array(cam.location), axis=1) < 60.0
        near_kinds = [_kind_of(n) for n, m in zip(names, near, strict=True) if m]
        assert any(k == "grass" and not f for k, f in near_kinds)
    finally:
        cam.matrix_world = saved
        bpy.context.view_layer.update()


def _proto(scene, name):
    return collections.find_object(scene, scatter_scene.PROTO_ROLES[name])


def test_prototype_meshes_are_valid_and_carry_leaf_shades(island):
    scene, ob = island
    for name in scatter_scene.PROTO_NAMES:
        me = _proto(scene, name).data
        n = len(me.vertices)
        assert not me.validate(verbose=False), name  # nothing to fix in the attribute writes
        leaf = np.empty(n, np.float32)
        me.attributes[scatter_scene.LEAF_ATTRIBUTE].data.foreach_get("value", leaf)
        if name.split()[0] in ("Broadleaf", "Conifer", "Palm") and "Far" not in name:
            assert len(np.unique(leaf)) > 8 and len(me.polygons) > 500, name


def _render(scene, path) -> np.ndarray:
    scene.render.resolution_x, scene.render.resolution_y = 160, 90
    return render_cycles(scene, path, samples=4, seed=0)[..., :3]


def _magenta_trees(scene):
    """Trees only, every one's tint magenta, a colour nothing else in a noon scene has: the
    magenta pixels are the trees' foliage (the material reads the per-instance tint)."""
    ob = _build(scene, rocks=0.0, shrubs=0.0, grass=0.0)
    n = len(ob.data.vertices)
    magenta = np.tile(np.array([0.8, 0.0, 0.8, 1.0], np.float32), n)
    ob.data.attributes["ci_color"].data.foreach_set("color", magenta)
    ob.data.update()
    return ob


def _magenta(img: np.ndarray) -> np.ndarray:
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > g + 0.1) & (b > g + 0.1)


def test_trees_are_visible_and_tinted_per_instance(clean_scene, tmp_path):
    scene = clean_scene
    ob = _magenta_trees(scene)
    ob.update_tag()
    img = _render(scene, os.path.join(tmp_path, "trees.png"))
    trees = _magenta(img)
    assert trees.sum() > 0.01 * trees.size  # trees cover a visible part of the island
    # Switching the scatter off leaves nothing of it behind.
    api.generate_island(
        scene,
        IslandParams.from_values(
            {"terrain": {"size": 96, "seed": 1}, "scatter": {"enabled": False}}
        ),
    )
    assert not [m.name for m in bpy.data.materials if "Scatter" in m.name]
    assert not [o.name for o in bpy.data.objects if "Scatter" in o.name]
    assert not [g.name for g in bpy.data.node_groups if "Scatter" in g.name]


def test_foliage_is_shaded_per_leaf_cluster(clean_scene, tmp_path):
    # The same trees rendered twice: every leaf cluster's ci_leaf at 0 (the darkest
    # shade), then at 1 (the lightest): the foliage material must read it.
    scene = clean_scene
    ob = _magenta_trees(scene)
    means = []
    for value in (0.0, 1.0):
        for name in scatter_scene.PROTO_NAMES:
            me = _proto(scene, name).data
            attr = me.attributes[scatter_scene.LEAF_ATTRIBUTE]
            attr.data.foreach_set("value", np.full(len(me.vertices), value, np.float32))
            me.update()
        ob.update_tag()
        img = _render(scene, os.path.join(tmp_path, f"leaf{value}.png"))
        trees = _magenta(img)
        assert trees.sum() > 0.005 * trees.size
        means.append(float(img[trees].mean()))
    assert means[1] > 1.1 * means[0], means
