"""The island in Blender: operator, mesh, data hygiene, undo, settings, registration."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.scene import terrain_mesh  # noqa: E402

ATTRIBUTES = ("height", "slope", "land", "mountain", "coast_distance")


def data_counts() -> dict[str, int]:
    kinds = (
        "objects",
        "meshes",
        "materials",
        "lights",
        "cameras",
        "collections",
        "worlds",
        "images",
        "node_groups",
        "actions",
    )
    return {k: len(getattr(bpy.data, k)) for k in kinds}


def terrain_object(scene):
    return next(ob for ob in scene.objects if ob.get("ci_role") == "terrain")


def test_operator_builds_terrain_with_attributes(clean_scene):
    assert bpy.ops.chance_island.generate(size=48, seed=5) == {"FINISHED"}
    ob = terrain_object(clean_scene)
    me = ob.data
    assert len(me.vertices) == 48 * 48
    assert len(me.polygons) == 47 * 47
    for name in ATTRIBUTES:
        attr = me.attributes[name]
        assert (attr.domain, attr.data_type) == ("POINT", "FLOAT")
    assert me.uv_layers.active is not None and me.uv_layers.active.name == "UVMap"
    assert "sharp_face" not in me.attributes  # smooth shaded
    assert all(p.use_smooth for p in me.polygons[:10])
    # The mesh's heights are the heightmap the API computes for the same settings.
    z = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.attributes["position"].data.foreach_get("vector", z)
    params = IslandParams.from_values({"terrain": {"size": 48, "seed": 5}})
    from chance_island_addon.core.terrain import generate_terrain

    maps = generate_terrain(params.terrain)
    expected = maps.heights.reshape(-1)
    np.testing.assert_array_equal(z[2::3], expected)
    # Every attribute is its map, vertex for vertex (row-major like the heights).
    for name, field in (
        ("height", "heights"),
        ("slope", "slope"),
        ("land", "land"),
        ("mountain", "mountain"),
        ("coast_distance", "coast_distance"),
    ):
        values = np.empty(len(me.vertices), dtype=np.float32)
        me.attributes[name].data.foreach_get("value", values)
        want = np.asarray(getattr(maps, field), dtype=np.float32).reshape(-1)
        assert np.ptp(want) > 0, field  # a map that varies, so a mix-up shows
        np.testing.assert_array_equal(values, want, err_msg=name)
    assert clean_scene.camera is not None


def test_fast_mesh_matches_reference_build_and_validates(clean_scene):
    n = 9
    rng = np.random.default_rng(3)
    heights = rng.normal(size=(n, n)).astype(np.float32)
    fast = terrain_mesh.build_grid_mesh("fast", n)
    terrain_mesh.write_heights(fast, heights, 80.0)
    assert fast.validate(verbose=False) is False

    # Slow, obviously right reference: from_pydata with quads listed by hand.
    axis = np.linspace(-40.0, 40.0, n)
    verts = [(axis[ix], axis[iy], float(heights[iy, ix])) for iy in range(n) for ix in range(n)]
    faces = [
        (iy * n + ix, iy * n + ix + 1, (iy + 1) * n + ix + 1, (iy + 1) * n + ix)
        for iy in range(n - 1)
        for ix in range(n - 1)
    ]
    ref = bpy.data.meshes.new("ref")
    ref.from_pydata(verts, [], faces, shade_flat=False)

    def coords(me):
        out = np.empty(len(me.vertices) * 3, dtype=np.float32)
        me.attributes["position"].data.foreach_get("vector", out)
        return out

    np.testing.assert_allclose(coords(fast), coords(ref), atol=1e-5)
    assert [tuple(p.vertices) for p in fast.polygons] == [tuple(p.vertices) for p in ref.polygons]
    assert {tuple(sorted(e.vertices)) for e in fast.edges} == {
        tuple(sorted(e.vertices)) for e in ref.edges
    }
    edge_index = {frozenset(e.vertices): e.index for e in fast.edges}
    for poly in fast.polygons:
        ring = list(poly.vertices)
        for k, li in enumerate(poly.loop_indices):
            expected = edge_index[frozenset((ring[k], ring[(k + 1) % 4]))]
            assert fast.loops[li].edge_index == expected
    # Every corner's UV is its vertex's grid position over (n - 1).
    uv = np.empty(len(fast.loops) * 2, dtype=np.float32)
    fast.attributes["UVMap"].data.foreach_get("vector", uv)
    corner_vert = np.empty(len(fast.loops), dtype=np.int32)
    fast.attributes[".corner_vert"].data.foreach_get("value", corner_vert)
    expected = np.stack([corner_vert % n, corner_vert // n], axis=-1) / (n - 1)
    np.testing.assert_allclose(uv.reshape(-1, 2), expected, atol=1e-6)


def test_regenerating_twenty_times_leaks_nothing_and_spares_user_data(clean_scene):
    user_mesh = bpy.data.meshes.new("UserMesh")
    user = bpy.data.objects.new("UserObject", user_mesh)
    clean_scene.collection.objects.link(user)
    user.location = (1.0, 2.0, 3.0)
    bpy.ops.chance_island.generate(size=32, seed=0)
    before = data_counts()
    for seed in range(1, 21):
        # Erosion is numpy on fixed grids: not what leaks would come from.
        bpy.ops.chance_island.generate(size=32 + 8 * (seed % 3), seed=seed, erosion_iterations=0)
    assert data_counts() == before
    assert bpy.data.objects.get("UserObject") is user
    assert tuple(user.location) == (1.0, 2.0, 3.0)
    assert user.data is user_mesh


def test_regenerating_same_size_reuses_topology(clean_scene):
    bpy.ops.chance_island.generate(size=40, seed=1)
    me = terrain_object(clean_scene).data
    name = me.name
    bpy.ops.chance_island.generate(size=40, seed=2)
    assert terrain_object(clean_scene).data.name == name
    bpy.ops.chance_island.generate(size=41, seed=2)
    assert len(terrain_object(clean_scene).data.vertices) == 41 * 41


def test_a_grid_prepared_ahead_becomes_the_terrain_and_leaves_no_spare(clean_scene):
    # The command line makes the terrain's grid while its worker computes the heightmap;
    # the build makes the sea's grid (another size) first and must not lose that one.
    terrain_mesh.prepare_grid(40)  # a size no build asks for: replaced by the next one
    terrain_mesh.prepare_grid(48)
    spare = next(me for me in bpy.data.meshes if me.name == terrain_mesh.SPARE_NAME)
    uid = spare.session_uid
    assert len(spare.vertices) == 48 * 48
    api.generate_island(clean_scene, IslandParams.from_values({"terrain": {"size": 48}}))
    me = terrain_object(clean_scene).data
    assert me.session_uid == uid and me.name == "CI Terrain"
    assert not [m.name for m in bpy.data.meshes if m.users == 0]


def test_remove_island_leaves_no_orphans(clean_scene):
    before = data_counts()
    bpy.ops.chance_island.generate(size=32, seed=4)
    api.remove_island(clean_scene)
    after = data_counts()
    # The world we add to an empty scene stays: removing it would leave the scene without one.
    assert {k: v for k, v in after.items() if k != "worlds"} == {
        k: v for k, v in before.items() if k != "worlds"
    }


def test_undo_and_redo_generate(clean_scene):
    user = bpy.data.objects.new("Keep", None)
    clean_scene.collection.objects.link(user)
    bpy.ops.ed.undo_push(message="before island")
    # Positional (context, undo=True) makes the call push its undo step like a UI click.
    bpy.ops.chance_island.generate("EXEC_DEFAULT", True, size=32, seed=8)
    assert any(ob.get("ci_role") == "terrain" for ob in bpy.context.scene.objects)
    bpy.ops.ed.undo()
    scene = bpy.context.scene
    assert not any(ob.get("ci_role") == "terrain" for ob in scene.objects)
    assert "Keep" in scene.objects
    bpy.ops.ed.redo()
    scene = bpy.context.scene
    assert len(terrain_object(scene).data.vertices) == 32 * 32
    assert "Keep" in scene.objects


def test_operator_remembers_settings_and_they_survive_save(clean_scene, tmp_path):
    bpy.ops.chance_island.generate(size=36, seed=1234, land_seeds=5)
    settings = clean_scene.chance_island.terrain
    assert (settings.size, settings.seed, settings.land_seeds) == (36, 1234, 5)
    path = str(tmp_path / "island.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=path)
    settings = bpy.context.scene.chance_island.terrain
    assert (settings.size, settings.seed, settings.land_seeds) == (36, 1234, 5)
    # Running again without arguments uses the remembered settings.
    bpy.ops.chance_island.generate()
    assert len(terrain_object(bpy.context.scene).data.vertices) == 36 * 36


def test_bad_parameter_is_an_error_report(clean_scene, monkeypatch):
    def refuse(params, progress=None):
        raise ValueError("TerrainParams.size = 8192: needs 99 GB, the machine has 24 GB")

    monkeypatch.setattr(api, "generate_terrain", refuse)
    with pytest.raises(RuntimeError, match="Chance Island: TerrainParams.size = 8192"):
        bpy.ops.chance_island.generate(size=64, seed=1)
    assert not any(ob.get("ci_role") == "terrain" for ob in clean_scene.objects)


def test_failed_generation_keeps_previous_island(clean_scene, monkeypatch):
    bpy.ops.chance_island.generate(size=32, seed=1)
    before = np.empty(32 * 32 * 3, dtype=np.float32)
    terrain_object(clean_scene).data.attributes["position"].data.foreach_get("vector", before)

    def explode(params, progress=None):
        raise ValueError("TerrainParams.land_seeds = 999: too many")

    monkeypatch.setattr(api, "generate_terrain", explode)
    with pytest.raises(RuntimeError):
        bpy.ops.chance_island.generate(seed=2)
    after = np.empty_like(before)
    terrain_object(clean_scene).data.attributes["position"].data.foreach_get("vector", after)
    np.testing.assert_array_equal(before, after)


def test_progress_is_reported_in_order(clean_scene):
    seen = []
    params = IslandParams.from_values({"terrain": {"size": 32, "seed": 2}})
    api.generate_island(clean_scene, params, progress=lambda f, s: seen.append((f, s)))
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions)
    assert fractions[-1] == 1.0 and len(seen) >= 3
    assert all(isinstance(s, str) and s for _, s in seen)


def test_randomize_seed_changes_seed(clean_scene):
    seeds = set()
    for _ in range(3):
        bpy.ops.chance_island.randomize_seed()
        seeds.add(clean_scene.chance_island.terrain.seed)
    assert len(seeds) > 1


class _Recorder:
    def __init__(self, log):
        self.log = log
        self.use_property_split = False
        self.use_property_decorate = False

    def prop(self, data, name, **kw):
        self.log.append(("prop", name))

    def operator(self, idname, **kw):
        self.log.append(("operator", idname))

    def row(self, **kw):
        return self

    column = box = row


def test_panel_draws_settings_and_generate_button(clean_scene):
    log = []
    fake = type("Fake", (), {"layout": _Recorder(log)})()
    bpy.types.CHANCE_ISLAND_PT_generate.draw(fake, bpy.context)
    assert ("operator", "chance_island.generate") in log
    assert ("operator", "chance_island.randomize_seed") in log
    assert ("prop", "seed") in log and ("prop", "size") in log
    panel = bpy.types.CHANCE_ISLAND_PT_generate
    assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == (
        "VIEW_3D",
        "UI",
        "Chance Island",
    )
    assert panel.bl_label == "Generate Island"
    sub_log = []
    fake = type("Fake", (), {"layout": _Recorder(sub_log)})()
    bpy.types.CHANCE_ISLAND_PT_terrain.draw(fake, bpy.context)
    assert ("prop", "land_passes") in sub_log


def test_operator_supports_undo_and_adjust_last_operation(addon):
    op = bpy.types.CHANCE_ISLAND_OT_generate
    assert {"REGISTER", "UNDO"} <= set(op.bl_options)
    props = bpy.ops.chance_island.generate.get_rna_type().properties
    for name in ("size", "seed", "land_seeds", "smooth_passes"):
        assert name in props


def test_register_unregister_register(addon):
    addon.unregister()
    try:
        assert not hasattr(bpy.types, "CHANCE_ISLAND_OT_generate")
        assert not hasattr(bpy.types, "CHANCE_ISLAND_PT_generate")
        assert not hasattr(bpy.types, "CHANCE_ISLAND_PG_settings")
        assert not hasattr(bpy.types.Scene, "chance_island")
        leftovers = [name for name in dir(bpy.types) if name.startswith("CHANCE_ISLAND_")]
        assert leftovers == []
    finally:
        addon.register()
    assert hasattr(bpy.types, "CHANCE_ISLAND_OT_generate")
    assert hasattr(bpy.types.Scene, "chance_island")


def island_pose(scene) -> dict[str, tuple]:
    scene.view_layers[0].update()
    return {
        ob["ci_role"]: tuple(round(v, 4) for row in ob.matrix_world for v in row)
        for ob in scene.objects
        if ob.get("ci_role")
    }


def test_same_seed_same_scene_on_first_and_later_generations(clean_scene):
    bpy.ops.chance_island.generate(size=48, seed=5)
    first = island_pose(clean_scene)
    bpy.ops.chance_island.generate(size=48, seed=6)
    bpy.ops.chance_island.generate(size=48, seed=5)
    assert island_pose(clean_scene) == first
    assert len(first) >= 5
