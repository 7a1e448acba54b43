"""Engine-ready exports read back: Unity tiles, Unreal sizes, Godot EXR, splat layers."""

from __future__ import annotations

import json

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from islands import QUIET  # noqa: E402

from chance_island_addon import api, compat, engine_export  # noqa: E402
from chance_island_addon.core import engines, export  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402

QUICK = {
    **QUIET,
    "water": {"enabled": False},
    "scatter": {"enabled": False},
}


@pytest.fixture(scope="module")
def island(addon):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    api.generate_island(scene, IslandParams.from_values({**QUICK, "terrain": {"size": 100}}))
    heights, _, info = api.island_heights(scene)
    yield scene, heights, info
    bpy.ops.wm.read_homefile(use_empty=True)


def _read(path: str) -> tuple[np.ndarray, object]:
    """Samples (first row on top) and the spec of an image, through OpenImageIO."""
    oiio = compat.openimageio()
    inp = oiio.ImageInput.open(path)
    assert inp is not None, oiio.geterror()
    spec = inp.spec()
    base = spec.format.basetype
    values = inp.read_image(0, 0, 0, spec.nchannels, "uint16" if base == oiio.UINT16 else "float")
    inp.close()
    return np.asarray(values), spec


def _r16(path: str, n: int) -> np.ndarray:
    return np.frombuffer(open(path, "rb").read(), dtype="<u2").reshape(n, n).astype(float)


def test_unity_splits_a_map_past_its_largest_terrain_into_tiles_sharing_edges(
    island, tmp_path, monkeypatch
):
    scene, heights, _ = island
    # A 100² island needs 129 samples a side; with a largest terrain of 65 that is 2 × 2.
    monkeypatch.setattr(engines, "UNITY_MAX", 65)
    path = str(tmp_path / "island.raw")
    files = api.export_heightmap(scene, path, engine="unity")
    side = json.loads(open(path + ".json").read())
    assert side["unity"]["heightmap_resolution"] == 65
    assert (side["unity"]["tiles_x"], side["unity"]["tiles_z"]) == (2, 2)
    names = sorted(side["tiles"])
    assert names == ["island_0_0.raw", "island_0_1.raw", "island_1_0.raw", "island_1_1.raw"]
    assert files[-1] == path + ".json" and len(files) == 5
    tile = {
        (x, z): _r16(str(tmp_path / f"island_{x}_{z}.raw"), 65) for x in (0, 1) for z in (0, 1)
    }
    # Shared edges: the east column of tile x=0 is the west column of x=1; north row of
    # z=0 (its last row: Unity's files run south first) is the south row of z=1.
    np.testing.assert_array_equal(tile[0, 0][:, -1], tile[1, 0][:, 0])
    np.testing.assert_array_equal(tile[0, 0][-1], tile[0, 1][0])
    np.testing.assert_array_equal(tile[1, 0][-1], tile[1, 1][0])
    # Together they are the island resampled to 129, south row first.
    low, high = side["min_height_m"], side["max_height_m"]
    whole = np.zeros((129, 129))
    for (x, z), t in tile.items():
        whole[z * 64 : z * 64 + 65, x * 64 : x * 64 + 65] = low + t / 65535 * (high - low)
    expected = export.resample(heights.astype(np.float32), 129)
    np.testing.assert_allclose(whole, expected, atol=(high - low) / 65535 * 1.01)
    width = side["unity"]["terrain_width_m"]
    assert width == pytest.approx(side["extent_m"] / 2)
    assert side["unity"]["terrain_height_m"] == pytest.approx(high - low)


def test_unity_without_tiles_and_its_limits(island, tmp_path):
    scene, heights, _ = island
    path = str(tmp_path / "one.r16")
    api.export_heightmap(scene, path, engine="unity")
    side = json.loads(open(path + ".json").read())
    assert "tiles" not in side and side["unity"]["heightmap_resolution"] == 129
    values = _r16(path, 129)
    metres = side["min_height_m"] + values / 65535 * (side["max_height_m"] - side["min_height_m"])
    step = (side["max_height_m"] - side["min_height_m"]) / 65535
    np.testing.assert_allclose(metres, export.resample(heights, 129), atol=1.01 * step)
    assert engines.engine_layout("unity", 8192) == engines.EngineLayout(
        "unity", 8192, 8193, 4097, 2, True
    )
    assert engines.engine_layout("unity", 4097).count == 1
    assert engines.engine_layout("unity", 20).size == 33
    with pytest.raises(ValueError, match="imports RAW"):
        api.export_heightmap(scene, str(tmp_path / "x.png"), engine="unity")


def test_unreal_takes_its_landscape_size_and_the_scale_rebuilds_the_heights(island, tmp_path):
    scene, heights, _ = island
    path = str(tmp_path / "landscape.png")
    api.export_heightmap(scene, path, engine="unreal")
    side = json.loads(open(path + ".json").read())
    unreal = side["unreal"]
    assert unreal["landscape_size"] == 127  # the smallest recommended size that holds 100
    codes, spec = _read(path)
    assert (spec.width, spec.height, spec.nchannels) == (127, 127, 1)
    # What Unreal builds: Z = location + (code - 32768) / 128 m * scale_z / 100.
    z = (
        unreal["location_z_cm"] / 100
        + (codes[..., 0] - 32768.0) / 128 * unreal["scale_z_percent"] / 100
    )
    expected = export.resample(heights, 127)[::-1]  # PNG: north row on top
    span = side["max_height_m"] - side["min_height_m"]
    np.testing.assert_allclose(z, expected, atol=span / 65535 * 2)
    assert unreal["scale_x_cm"] == pytest.approx(side["extent_m"] / 126 * 100)
    assert engines.engine_layout("unreal", 1500).size == 2017
    assert engines.engine_layout("unreal", 9000).size == 8129


def test_godot_and_plain_exr_are_one_compressed_channel(island, tmp_path):
    scene, heights, _ = island
    godot = str(tmp_path / "godot.exr")
    api.export_heightmap(scene, godot, engine="godot")
    values, spec = _read(godot)
    assert spec.nchannels == 1 and spec.format.basetype == compat.openimageio().HALF
    assert spec.getattribute("compression") == "zip"
    np.testing.assert_allclose(values[::-1, :, 0], heights, rtol=1e-3, atol=0.05)
    side = json.loads(open(godot + ".json").read())
    assert side["format"] == "exr16" and side["godot"]["map_size"] == 100
    plain = str(tmp_path / "plain.exr")
    api.export_heightmap(scene, plain)
    values, spec = _read(plain)
    assert spec.nchannels == 1 and spec.format.basetype == compat.openimageio().FLOAT
    assert list(spec.channelnames) == ["Y"] and spec.getattribute("compression") == "zip"
    np.testing.assert_array_equal(values[::-1, :, 0], heights)  # exact metres


def test_splat_layers_beside_the_rgba_map(island, tmp_path):
    scene, _, _ = island
    path = str(tmp_path / "splat.png")
    files = api.export_splat(scene, path)
    assert files == [path] + [str(tmp_path / f"splat_{k}.png") for k in engine_export.SPLAT_LAYERS]
    rgba = export.read_png(open(path, "rb").read())
    for index, layer_path in enumerate(files[1:]):
        layer, spec = _read(layer_path)
        assert spec.nchannels == 1
        np.testing.assert_allclose(np.rint(layer[..., 0] * 255), rgba[..., index])


def test_cli_engine_flag_writes_the_engines_export_and_refuses_other_formats(tmp_path):
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    script = os.path.join(root, "scripts", "render.py")

    def run(*args):
        return subprocess.run(
            [sys.executable, script, *args], capture_output=True, text=True, timeout=300
        )

    bad = run(
        "--no-render", "--export-engine", "unreal", "--export-heightmap", str(tmp_path / "h.exr")
    )
    assert bad.returncode == 2 and "Unreal imports 16-bit" in bad.stderr
    assert os.listdir(tmp_path) == []
    path = str(tmp_path / "h.raw")
    ok = run("--no-render", "--size", "48", "--export-engine", "unity", "--export-heightmap", path)
    assert ok.returncode == 0, ok.stderr
    side = json.loads(open(path + ".json").read())
    assert side["engine"] == "unity" and side["unity"]["heightmap_resolution"] == 65
    assert os.path.getsize(path) == 65 * 65 * 2
