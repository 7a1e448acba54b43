"""Engine exports read back, presets on the CLI, and render-farm readiness."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from pixels import image_pixels  # noqa: E402

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core import export, presets  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.core.splat import splat_weights  # noqa: E402
from chance_island_addon.core.terrain import TerrainParams, generate_terrain  # noqa: E402
from chance_island_addon.scene import collections, selfcontained  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "render.py")
RENDER = ("--engine", "cycles", "--samples", "2", "--resolution", "96x54")


def run_cli(*args, cwd=ROOT):
    return subprocess.run(
        [sys.executable, SCRIPT, *args], capture_output=True, text=True, timeout=300, cwd=cwd
    )


def blender_pixels(path: str) -> np.ndarray:
    """Pixels as Blender reads the file (rows bottom-up), Non-Color, float."""
    return image_pixels(path, non_color=True)


def test_panel_exports_every_format_and_they_read_back(clean_scene, tmp_path):
    api.generate_island(clean_scene, IslandParams.from_values({"terrain": {"size": 48}}))
    heights, slope, info = api.island_heights(clean_scene)
    assert heights.shape == (48, 48)
    step = float(heights.max() - heights.min()) / 65535
    for ext in ("png", "r16", "exr"):
        path = str(tmp_path / f"height.{ext}")
        result = bpy.ops.chance_island.export_heightmap(filepath=path, size_mode="SAME")
        assert result == {"FINISHED"}
        side = json.loads(open(path + ".json").read())
        assert side["min_height_m"] == pytest.approx(float(heights.min()), abs=1e-4)
        assert side["max_height_m"] == pytest.approx(float(heights.max()), abs=1e-4)
        assert (side["width"], side["extent_m"], side["seed"]) == (48, 1000.0, 1)
        if ext == "r16":
            values = np.frombuffer(open(path, "rb").read(), dtype="<u2").reshape(48, 48)
            metres = side["min_height_m"] + values / 65535 * (
                side["max_height_m"] - side["min_height_m"]
            )
            np.testing.assert_allclose(metres[::-1], heights, atol=step)
        elif ext == "png":
            px = blender_pixels(path)[..., 0]  # Blender: bottom row first, 0..1
            metres = side["min_height_m"] + px * (side["max_height_m"] - side["min_height_m"])
            np.testing.assert_allclose(metres, heights, atol=2 * step)
        else:
            px = blender_pixels(path)
            assert bpy.data.images.load(path, check_existing=False).is_float
            np.testing.assert_array_equal(px[..., 0], heights)  # exact 32-bit float metres

    splat = str(tmp_path / "splat.png")
    assert bpy.ops.chance_island.export_splat(filepath=splat, size_mode="UNITY") == {"FINISHED"}
    px = blender_pixels(splat)
    assert px.shape == (65, 65, 4)  # next 2^n+1 of 48
    # Sand only on the beach, as the material: the coast distance and beach width the
    # terrain object carries (what the panel's export reads back).
    maps = generate_terrain(TerrainParams(size=48))
    np.testing.assert_array_equal(maps.heights, heights)
    # Rock and snow from the land cover the terrain carries, as the material has them.
    me = collections.find_object(clean_scene, "terrain").data
    rock = np.empty(len(me.vertices), dtype=np.float32)
    me.attributes["rock"].data.foreach_get("value", rock)
    snow = np.empty(len(me.vertices), dtype=np.float32)
    me.attributes["snow"].data.foreach_get("value", snow)
    weights = splat_weights(
        heights,
        slope,
        coast_distance=maps.coast_distance,
        beach_width=maps.params.beach_width,
        rock_cover=rock.reshape(heights.shape),
        snow_cover=snow.reshape(heights.shape),
    )
    expected = export.resample(weights, 65)
    np.testing.assert_allclose(px, expected, atol=1 / 255 + 1e-6)
    # The beach rule matters here: height alone would give more sand.
    assert (weights[..., 0] < splat_weights(heights, slope)[..., 0] - 0.1).any()


def test_export_without_island_is_refused(clean_scene, tmp_path):
    assert not bpy.ops.chance_island.export_heightmap.poll()
    with pytest.raises(ValueError, match="no island"):
        api.export_heightmap(clean_scene, str(tmp_path / "h.png"))


def test_cli_preset_and_engine_exports(tmp_path):
    hm, splat = tmp_path / "h.r16", tmp_path / "s.png"
    proc = run_cli(
        "--preset", "archipelago", "--size", "64", "--seed", "3", "--lagoon", "0.1",
        "--no-render", "--export-heightmap", str(hm), "--export-splat", str(splat),
        "--export-size", "unity",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    # The preset's values, with explicit flags winning over it.
    terrain = presets.apply_preset(TerrainParams(size=64, seed=3), "Archipelago")
    import dataclasses

    terrain = dataclasses.replace(terrain, lagoon=0.1)
    maps = generate_terrain(terrain)
    expected = export.resample(maps.heights, 65)
    side = json.loads((tmp_path / "h.r16.json").read_text())
    assert (side["width"], side["source_size"], side["format"]) == (65, 64, "r16")
    values = np.frombuffer(hm.read_bytes(), dtype="<u2").reshape(65, 65)[::-1]
    lo, hi = side["min_height_m"], side["max_height_m"]
    np.testing.assert_allclose(lo + values / 65535 * (hi - lo), expected, atol=(hi - lo) / 65535)
    rgba = export.read_png(splat.read_bytes())[::-1] / 255.0
    from chance_island_addon.core.landcover import CoverParams, land_cover
    from chance_island_addon.core.rivers import RiverParams, river_maps

    r = river_maps(maps.heights, maps.flow, maps.cell_size, RiverParams())
    cover = land_cover(
        maps.heights, maps.slope, maps.cell_size, CoverParams(), r.channel | r.lake, maps.flow
    )
    weights = splat_weights(
        maps.heights,
        maps.slope,
        coast_distance=maps.coast_distance,
        beach_width=maps.params.beach_width,
        rock_cover=cover.rock,
        snow_cover=cover.snow,
    )
    weights = export.resample(weights, 65)
    np.testing.assert_allclose(rgba, weights, atol=0.5 / 255 + 1e-6)


def test_help_lists_presets_and_exports():
    proc = run_cli("--help")
    assert proc.returncode == 0
    for word in (*presets.preset_names(), "--export-splat", ".r16", ".exr", "--export-size"):
        assert word in proc.stdout


def test_export_of_non_finite_heights_is_refused_and_writes_nothing(
    clean_scene, small_island, tmp_path
):
    small_island(size=32)
    me = collections.find_object(clean_scene, "terrain").data
    heights = np.empty(len(me.vertices), dtype=np.float32)
    me.attributes["height"].data.foreach_get("value", heights)
    for bad in (np.nan, np.inf):
        heights[17] = bad
        me.attributes["height"].data.foreach_set("value", heights)
        for ext in ("png", "exr"):
            with pytest.raises(RuntimeError, match="non-finite values .*nothing was written"):
                bpy.ops.chance_island.export_heightmap(
                    filepath=str(tmp_path / f"h.{ext}"), size_mode="SAME"
                )
        with pytest.raises(RuntimeError, match="heights hold 1 non-finite"):
            bpy.ops.chance_island.export_splat(filepath=str(tmp_path / "s.png"))
    assert list(tmp_path.iterdir()) == []


def _bat_dependencies(blend) -> list[str]:
    """What Blender Asset Tracer (``bat list``, as farm packers use it) lists for ``blend``."""
    # With pip's bpy BAT runs in this Python, and reads its arguments after "--".
    proc = subprocess.run(
        [sys.executable, "-c", "import blender_asset_tracer as b; b.main_cli()", "--", "list"]
        + ["--flat", str(blend)],
        capture_output=True, text=True, timeout=120, cwd=str(blend.parent),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    # Blender's own log lines ("00:00.022  blend | Read blend ...") are not BAT's listing.
    log = re.compile(r"^\d+:\d\d\.\d+\s")
    lines = (line.strip() for line in proc.stdout.splitlines())
    listed = [line for line in lines if line and not log.match(line)]
    assert blend.name in listed, proc.stdout  # BAT read the file
    return [p for p in listed if p != blend.name]


def test_saved_island_has_no_external_dependency_for_bat(small_island, tmp_path):
    """The saved island packs alone: no path outside it (the Ocean modifiers' cache)."""
    if sys.version_info[:2] != (3, 13) or importlib.util.find_spec("blender_asset_tracer") is None:
        pytest.skip("blender-asset-tracer is not installed (it needs Python 3.13)")
    small_island(size=32)
    # As the command line saves a new island (no remap), and as File > Save does.
    for remap in (False, True):
        blend = tmp_path / f"remap_{remap}" / "island.blend"
        blend.parent.mkdir()
        bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True, relative_remap=remap)
        assert _bat_dependencies(blend) == [], remap


def test_saved_island_has_nothing_python_dependent(clean_scene):
    api.generate_island(clean_scene, IslandParams.from_values({"terrain": {"size": 32}}))
    assert selfcontained.problems(clean_scene) == []
    # The checker itself notices what would break a farm render.
    img = bpy.data.images.new("CI Probe", 4, 4)
    img.pixels.foreach_set(np.ones(64, dtype=np.float32))
    img.use_fake_user = True
    ob = next(o for o in clean_scene.objects if o.get("ci_role") == "terrain")
    fc = ob.driver_add("location", 0)
    fc.driver.expression = "__import__('os').getpid() * 0"
    found = selfcontained.problems(clean_scene)
    assert any("CI Probe" in p for p in found) and any("needs Python" in p for p in found)
    ob.driver_remove("location", 0)
    selfcontained.pack_island_images(clean_scene)
    assert selfcontained.problems(clean_scene) == []


FRESH_RENDER = textwrap.dedent(
    """
    import sys, bpy
    frame, blend, out = sys.argv[-3:]
    bpy.ops.wm.open_mainfile(filepath=blend)
    assert not hasattr(bpy.types, "CHANCE_ISLAND_OT_generate"), "add-on must not be loaded"
    assert not any("chance_island" in m for m in sys.modules), "add-on must not be imported"
    scene = bpy.context.scene
    scene.frame_set(int(frame))
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)
    """
)


def test_farm_render_without_addon_and_stable_hashes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    blend = a / "island.blend"
    proc = run_cli(
        "--size", "64", "--seed", "21", *RENDER, "--render-frame", "2..3",
        "--render-output", str(a / "frame_####.png"), "--save-blend", str(blend),
        "--export-heightmap", str(a / "h.r16"),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    # Another process, another chunk of the same animation (a farm worker).
    proc = run_cli(
        "--size", "64", "--seed", "21", *RENDER, "--render-frame", "3..3",
        "--render-output", str(b / "frame_####.png"), "--export-heightmap", str(b / "h.r16"),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr

    def sha(path):
        return hashlib.sha256(path.read_bytes()).hexdigest()

    def pixel_sha(path):
        # The pixels, not the file: Cycles writes its render times into PNG metadata.
        return hashlib.sha256(blender_pixels(str(path)).tobytes()).hexdigest()

    assert sha(a / "h.r16") == sha(b / "h.r16")
    assert pixel_sha(a / "frame_0003.png") == pixel_sha(b / "frame_0003.png")

    # The saved .blend in a fresh process with no add-on: the same pixels.
    fresh = tmp_path / "fresh.png"
    script = tmp_path / "fresh.py"
    script.write_text(FRESH_RENDER)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run(
        [sys.executable, str(script), "3", str(blend), str(fresh)],
        capture_output=True, text=True, timeout=300, cwd=str(tmp_path), env=env,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    reference = blender_pixels(str(a / "frame_0003.png"))
    scene_frame = blender_pixels(str(fresh))
    assert scene_frame.shape == reference.shape
    assert np.abs(scene_frame - reference).max() <= 1 / 255 + 1e-6
    # Not trivially equal: the island is in the picture.
    assert reference[..., :3].std() > 0.02
