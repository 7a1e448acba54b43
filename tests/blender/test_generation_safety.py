"""Nothing lost: failed, cancelled and undone generations; leaks; unregistering."""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.scene import transaction  # noqa: E402
from chance_island_addon.ui import operators  # noqa: E402


def params(**terrain):
    return IslandParams.from_values({"terrain": {"size": 32, **terrain}})


def fingerprint(scene):
    fp = transaction.scene_fingerprint(scene)
    ob = next(o for o in scene.objects if o.get("ci_role") == "terrain")
    pos = np.empty(len(ob.data.vertices) * 3, dtype=np.float32)
    ob.data.attributes["position"].data.foreach_get("vector", pos)
    fp["terrain_positions"] = pos.tobytes()
    return fp


def with_user_data(scene):
    user = bpy.data.objects.new("UserObject", bpy.data.meshes.new("UserMesh"))
    scene.collection.objects.link(user)
    user.location = (1, 2, 3)
    return user


def failing_step(scene, p, maps):
    # Half-way: it creates data and changes scene settings before failing.
    ob = bpy.data.objects.new("CI Half Built", bpy.data.meshes.new("CI Half Built"))
    from chance_island_addon.scene import collections

    collections.part_collection(scene, "Broken").objects.link(ob)
    scene.frame_end = 999
    scene.world = bpy.data.worlds.new("CI Broken World")
    raise RuntimeError("disk on fire")


@pytest.mark.parametrize("position", ["first", "last"])
def test_failing_build_step_restores_previous_island(clean_scene, monkeypatch, position):
    with_user_data(clean_scene)
    api.generate_island(clean_scene, params(seed=1))
    before = fingerprint(clean_scene)
    steps = list(api.BUILD_STEPS)
    steps.insert(0 if position == "first" else len(steps), ("broken step", failing_step))
    monkeypatch.setattr(api, "BUILD_STEPS", steps)
    with pytest.raises(api.GenerationError, match="building broken step failed.*disk on fire"):
        api.generate_island(clean_scene, params(seed=2, size=40))
    after = fingerprint(clean_scene)
    assert after == before


def test_failing_step_through_operator_is_an_error_report(clean_scene, monkeypatch):
    bpy.ops.chance_island.generate(size=32, seed=3)
    before = fingerprint(clean_scene)
    monkeypatch.setattr(api, "BUILD_STEPS", [*api.BUILD_STEPS, ("broken step", failing_step)])
    with pytest.raises(RuntimeError, match="Chance Island: building broken step failed"):
        bpy.ops.chance_island.generate(seed=4)
    assert fingerprint(clean_scene) == before


def test_first_generation_failing_leaves_empty_scene(clean_scene, monkeypatch):
    before = transaction.scene_fingerprint(clean_scene)
    monkeypatch.setattr(api, "BUILD_STEPS", [("broken step", failing_step)])
    with pytest.raises(api.GenerationError):
        api.generate_island(clean_scene, params())
    assert transaction.scene_fingerprint(clean_scene) == before


def test_stages_can_be_stopped_between_any_two(clean_scene):
    api.generate_island(clean_scene, params(seed=5))
    total = len(list(api.IslandBuild(bpy.context.scene, params(seed=6)).stages()))
    api.generate_island(clean_scene, params(seed=5))
    before = fingerprint(clean_scene)
    for stop_at in range(total):
        build = api.IslandBuild(clean_scene, params(seed=6, size=48))
        stages = build.stages()
        for _ in range(stop_at + 1):
            next(stages)
        stages.close()
        assert build.report is None
        assert fingerprint(clean_scene) == before, f"stopped after stage {stop_at}"


def test_threaded_heightmap_cancel_keeps_previous_island(clean_scene):
    api.generate_island(clean_scene, params(seed=7))
    before = fingerprint(clean_scene)
    # Big enough that the worker is still busy when Esc arrives.
    runner = operators.GenerateRunner(clean_scene, params(seed=8, size=1024))
    assert runner.handle("TIMER") == "RUNNING_MODAL"
    assert runner.handle("MOUSEMOVE") == "PASS_THROUGH"
    assert runner.handle("ESC") == "CANCELLED"
    assert runner.build.report is None
    assert fingerprint(clean_scene) == before


def test_modal_runner_finishes_with_same_island_as_execute(clean_scene):
    runner = operators.GenerateRunner(clean_scene, params(seed=9, size=64))
    seen = []
    result = "RUNNING_MODAL"
    # Timer events as Blender sends them (the worker thread needs time between them); the
    # deadline only stops a hung run, it measures nothing.
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        time.sleep(0.005)
        result = runner.handle("TIMER")
        seen.append((runner.fraction, runner.stage))
        if result != "RUNNING_MODAL":
            break
    assert result == "FINISHED", runner.error
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    modal = fingerprint(clean_scene)["terrain_positions"]
    api.generate_island(clean_scene, params(seed=9, size=64))
    assert fingerprint(clean_scene)["terrain_positions"] == modal


def test_panel_shows_progress_while_running(clean_scene):
    log = []

    class Layout:
        def __getattr__(self, name):
            def record(*args, **kw):
                log.append((name, kw.get("text", args[0] if args else None)))
                return self

            return record

    runner = operators.GenerateRunner(clean_scene, params(seed=1, size=1024))
    runner.handle("TIMER")
    operators.RUNNING.runner = runner
    try:
        bpy.types.CHANCE_ISLAND_PT_generate.draw(
            type("P", (), {"layout": Layout()})(), bpy.context
        )
        draw_status = type("S", (), {"layout": Layout()})()
        operators.draw_status_progress(draw_status, bpy.context)
    finally:
        operators.RUNNING.runner = None
        runner.cancel()
    names = [n for n, _ in log]
    assert names.count("progress") == 2  # panel and status bar
    assert ("operator", "chance_island.generate") not in log  # the bar replaces the button
    assert any(n == "label" and "Esc" in str(t) for n, t in log)


def test_undo_after_generate_restores_scene_exactly(clean_scene):
    with_user_data(clean_scene)
    bpy.ops.chance_island.generate("EXEC_DEFAULT", True, size=32, seed=1)
    bpy.ops.ed.undo_push(message="after first island")
    before = fingerprint(bpy.context.scene)
    bpy.ops.chance_island.generate("EXEC_DEFAULT", True, size=40, seed=2)
    assert fingerprint(bpy.context.scene) != before
    bpy.ops.ed.undo()
    assert fingerprint(bpy.context.scene) == before


def rss_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_regenerating_fifty_times_keeps_memory_and_data_flat(clean_scene):
    # Culling and erosion (numpy on fixed grids) cost most of a small generation and are
    # not what this test is about: Blender data that leaks or piles up.
    fast = {"camera_culling": False, "erosion_iterations": 0}
    for seed in range(5):  # warm up caches and allocator pools
        bpy.ops.chance_island.generate(size=96, seed=seed, **fast)
    counts = transaction.scene_fingerprint(clean_scene)["counts"]
    rss = rss_bytes()
    for seed in range(50):
        bpy.ops.chance_island.generate(size=96 + 8 * (seed % 2), seed=seed, **fast)
    assert transaction.scene_fingerprint(clean_scene)["counts"] == counts
    # One leaked 96² island is about 1 MB of mesh data; 50 of them would show.
    grown = rss_bytes() - rss
    assert grown < 24 * 2**20, f"memory grew by {grown / 2**20:.1f} MiB over 50 generations"


def test_regenerating_keeps_object_identity_and_no_copies_remain(clean_scene):
    bpy.ops.chance_island.generate(size=40, seed=1)
    terrain = next(o for o in clean_scene.objects if o.get("ci_role") == "terrain")
    mesh = terrain.data
    counts = transaction.scene_fingerprint(clean_scene)["counts"]
    bpy.ops.chance_island.generate(size=40, seed=2)
    # The same objects and mesh, edited in place (references held elsewhere stay valid).
    assert next(o for o in clean_scene.objects if o.get("ci_role") == "terrain") == terrain
    assert terrain.data == mesh
    assert transaction.scene_fingerprint(clean_scene)["counts"] == counts


def test_a_pending_heightmap_is_asked_for_after_the_parts_that_need_none(clean_scene):
    # The command line's worker process computes the heightmap while Blender starts; the
    # build makes the sky, the materials and the scatter prototypes meanwhile, and asks
    # for the maps only then. The island is the one built from the same maps given.
    from chance_island_addon.core.terrain import generate_terrain

    p = params(seed=11, size=48)
    maps = generate_terrain(p.terrain)
    seen = {}

    def source():
        seen["materials"] = set(bpy.data.materials.keys())
        seen["objects"] = {o.get("ci_role") for o in clean_scene.objects}
        seen["world"] = clean_scene.world.name if clean_scene.world else None
        return maps

    report = api.generate_island(clean_scene, p, maps=source)
    assert report.maps is maps
    assert {"CI Terrain", "CI Water", "CI River", "CI Scatter Foliage"} <= seen["materials"]
    assert {"sun", "scatter", "scatter_palm_1"} <= seen["objects"]
    assert "terrain" not in seen["objects"]
    assert seen["world"] == "CI Sky"
    built = fingerprint(clean_scene)
    api.generate_island(clean_scene, params(seed=12, size=40))
    api.generate_island(clean_scene, p, maps=maps)
    assert fingerprint(clean_scene) == built


def test_a_pending_heightmap_that_is_not_there_is_computed_or_its_error_keeps_the_island(
    clean_scene,
):
    p = params(seed=13, size=40)
    api.generate_island(clean_scene, p, maps=lambda: None)  # the worker died: made here
    computed = fingerprint(clean_scene)
    api.generate_island(clean_scene, p)
    assert fingerprint(clean_scene) == computed

    def broken():
        raise ValueError("size too large for this machine")

    with pytest.raises(ValueError, match="too large"):
        api.generate_island(clean_scene, params(seed=14, size=48), maps=broken)
    assert fingerprint(clean_scene) == computed


def test_rivers_still_being_computed_are_waited_for_or_computed_here(clean_scene):
    # The command line's worker sends the heightmap first and its rivers and land cover
    # after: the build asks for them when the terrain mesh needs them (None: made here).
    from chance_island_addon.core.landcover import waters_and_cover
    from chance_island_addon.core.terrain import generate_terrain
    from chance_island_addon.scene import rivers

    p = params(seed=15, size=48)
    api.generate_island(clean_scene, p)
    expected = fingerprint(clean_scene)
    for computed_elsewhere in (True, False):
        maps = generate_terrain(p.terrain)
        asked, written = [], []

        def waters(maps=maps, computed_elsewhere=computed_elsewhere, asked=asked, written=written):
            asked.append({o.get("ci_role") for o in clean_scene.objects})
            # The terrain mesh's own heightmap attributes are written already, its land
            # cover not yet (it is still being computed elsewhere meanwhile).
            grids = [m for m in bpy.data.meshes if len(m.vertices) == 48 * 48]
            written.append(
                [(("sediment" in m.attributes), ("forest" in m.attributes)) for m in grids]
            )
            if computed_elsewhere:
                return waters_and_cover(maps, p.rivers, p.cover)
            return None

        def source(maps=maps):
            rivers.prime(maps, p, waters)
            return maps

        api.remove_island(clean_scene)
        api.generate_island(clean_scene, p, maps=source)
        assert len(asked) == 1
        # Asked for once the parts that need only the heightmap stand, before the mesh.
        assert {"sea", "camera", "lighthouse"} <= asked[0] and "terrain" not in asked[0]
        assert written == [[(True, False)]]
        assert fingerprint(clean_scene) == expected


def _sea_and_scatter(scene) -> dict[str, bytes]:
    """The sea grid's per-vertex maps and the scatter points, as bytes by name."""
    out = {}
    for role, names in (
        ("sea", ("ci_depth", "ci_shelter", "ci_phase", "ci_window", "ci_wave_gain", "ci_surf")),
        ("scatter", ("position", "scale", "rotation")),
    ):
        me = next(o for o in scene.objects if o.get("ci_role") == role).data
        for name in names:
            attr = me.attributes[name]
            width = 3 if attr.data_type == "FLOAT_VECTOR" else 1
            values = np.empty(len(me.vertices) * width, np.float32)
            attr.data.foreach_get("vector" if width == 3 else "value", values)
            out[f"{role} {name}"] = values.tobytes()
    return out


def test_sea_grid_and_scatter_points_from_elsewhere_are_used_or_computed_here(clean_scene):
    # The command line's worker also computes the sea grid's maps and the scatter points
    # (numpy only): the build takes each when it needs it (None: made here), and never
    # one primed for other settings.
    from chance_island_addon.core import water as core_water
    from chance_island_addon.core.island import IslandParams
    from chance_island_addon.core.landcover import cover_layers, waters_and_cover
    from chance_island_addon.core.scatter import scatter_points
    from chance_island_addon.core.terrain import generate_terrain
    from chance_island_addon.scene import rivers, scatter, water

    p = params(seed=15, size=48)
    api.generate_island(clean_scene, p)
    expected = _sea_and_scatter(clean_scene)
    assert len(set(expected.values())) == len(expected)  # none empty or alike
    other = IslandParams.from_values(
        {
            "terrain": {"size": 48, "seed": 15},
            "water": {"wind_speed": 14.0},
            "scatter": {"seed": 7},
        }
    )
    for case in ("elsewhere", "marked", "none", "other settings"):
        maps = generate_terrain(p.terrain)
        waters = waters_and_cover(maps, p.rivers, p.cover)
        made = other if case == "other settings" else p
        asked = []

        def roles():
            return {o.get("ci_role") for o in clean_scene.objects}

        def sea(maps=maps, case=case, made=made, asked=asked):
            asked.append(("sea", roles()))
            if case == "none":
                return None
            grid = core_water.sea_grid(
                maps.heights, maps.coast_distance, maps.params.extent, made.water
            )
            if case == "marked":  # what is handed over is what the sea shows
                grid["phase"] = grid["phase"] + np.float32(0.25)
            return grid

        def points(maps=maps, case=case, made=made, asked=asked, waters=waters):
            asked.append(("scatter", roles()))
            if case == "none":
                return None
            terrain = made.terrain
            pts = scatter_points(
                maps, made.scatter, terrain.seed, terrain.beach_width, cover=cover_layers(*waters)
            )
            if case == "marked":
                pts = dataclasses.replace(pts, scale=pts.scale * np.float32(1.5))
            return pts

        def source(maps=maps, made=made, waters=waters):
            rivers.prime(maps, p, waters)
            water.prime(maps, made.water, sea)
            scatter.prime(maps, made, points)
            return maps

        api.remove_island(clean_scene)
        api.generate_island(clean_scene, p, maps=source)
        if case == "other settings":
            assert asked == []  # made for another wind and another scatter seed: not taken
        else:
            assert [k for k, _ in asked] == ["sea", "scatter"]
            # Asked for when their step comes: the sea first, the points after the terrain.
            assert "sea" not in asked[0][1] and "terrain" in asked[1][1]
        got = _sea_and_scatter(clean_scene)
        if case == "marked":
            # A result taken and then made again would look like ``expected``.
            for key, (shift, factor) in {
                "sea ci_phase": (0.25, 1.0),
                "scatter scale": (0.0, 1.5),
            }.items():
                want = np.frombuffer(expected[key], np.float32) * factor + shift
                np.testing.assert_allclose(np.frombuffer(got.pop(key), np.float32), want)
            got = {**got, "sea ci_phase": expected["sea ci_phase"]}
            got["scatter scale"] = expected["scatter scale"]
        assert got == expected, case
