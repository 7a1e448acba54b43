"""Engine exports in core: every format written, read back and compared."""

from __future__ import annotations

import json

import numpy as np
import pytest

from chance_island_addon.core import export
from chance_island_addon.core.splat import CHANNELS, SplatThresholds, splat_weights
from chance_island_addon.core.terrain import TerrainParams, generate_terrain


@pytest.fixture(scope="module")
def maps():
    return generate_terrain(TerrainParams(size=65, seed=3))


def test_format_from_extension():
    assert export.heightmap_format("a/b.PNG") == "png16"
    assert export.heightmap_format("x.r16") == "r16"
    assert export.heightmap_format("x.raw") == "r16"
    assert export.heightmap_format("x.exr") == "exr32"
    with pytest.raises(ValueError, match="unknown heightmap extension '.tif'"):
        export.heightmap_format("x.tif")
    with pytest.raises(ValueError, match="unknown heightmap extension ''"):
        export.heightmap_format("folder.d/name")


def test_r16_round_trip_little_endian(maps):
    data, mapping = export.heightmap_r16(maps.heights)
    assert len(data) == 65 * 65 * 2
    values = export.read_r16(data, 65)
    # First row in the file is the north edge (the last row of the [iy, ix] array).
    back = mapping.to_metres(values)[::-1]
    step = (mapping.high - mapping.low) / 65535
    assert np.abs(back - maps.heights).max() <= step / 2 + 1e-6
    # Little-endian: the highest cell is stored as ff ff, the lowest as 00 00.
    top = int(np.argmax(values))
    assert data[2 * top : 2 * top + 2] == b"\xff\xff"
    assert int.from_bytes(data[2 * top : 2 * top + 2], "little") == 65535


def test_exr_round_trip_is_exact(maps):
    data = export.heightmap_exr(maps.heights)
    channels = export.read_exr(data)
    assert list(channels) == ["Y"]
    np.testing.assert_array_equal(channels["Y"][::-1], maps.heights)


def test_exr_several_channels_sorted():
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    data = export.exr_bytes({"R": a, "G": a * 2, "B": -a})
    back = export.read_exr(data)
    assert list(back) == ["B", "G", "R"]
    np.testing.assert_array_equal(back["G"], a * 2)
    np.testing.assert_array_equal(back["B"], -a)


def test_png16_round_trip(maps):
    data, mapping = export.heightmap_png16(maps.heights)
    values = export.read_png(data)
    back = mapping.to_metres(values)[::-1]
    assert np.abs(back - maps.heights).max() <= (mapping.high - mapping.low) / 65535


def test_unity_sizes_and_resampling(maps):
    assert [export.unity_size(n) for n in (2, 3, 65, 100, 256, 513)] == [
        2,
        3,
        65,
        129,
        257,
        513,
    ]
    same = export.resample(maps.heights, 65)
    np.testing.assert_array_equal(same, maps.heights)
    up = export.resample(maps.heights, 129)
    assert up.shape == (129, 129)
    # Doubling the sample spacing: every other sample is an original one.
    np.testing.assert_allclose(up[::2, ::2], maps.heights, atol=1e-4)
    # Midpoints are the mean of their neighbours (bilinear).
    np.testing.assert_allclose(
        up[0, 1::2], (maps.heights[0, :-1] + maps.heights[0, 1:]) / 2, atol=1e-4
    )
    w = export.resample(np.ones((65, 65, 4), dtype=np.float32), 33)
    assert w.shape == (33, 33, 4)
    with pytest.raises(ValueError, match="at least 2"):
        export.resample(maps.heights, 1)


def test_sidecar_names_range_size_extent_seed(maps):
    data, mapping = export.heightmap_r16(maps.heights)
    info = export.sidecar(
        maps.heights, "r16", extent=1000.0, seed=3, source_size=65, mapping=mapping
    )
    info = json.loads(json.dumps(info))
    assert info["width"] == info["height"] == 65
    assert info["min_height_m"] == pytest.approx(float(maps.heights.min()))
    assert info["max_height_m"] == pytest.approx(float(maps.heights.max()))
    assert info["extent_m"] == 1000.0 and info["seed"] == 3
    assert info["byte_order"] == "little-endian"


def test_splat_weights_sum_to_one_and_follow_thresholds(maps):
    w = splat_weights(maps.heights, maps.slope)
    assert w.shape == (65, 65, 4) and w.dtype == np.float32
    np.testing.assert_allclose(w.sum(axis=-1), 1.0, atol=1e-5)
    assert (w >= 0).all()
    sand, grass, rock, snow = (CHANNELS.index(k) for k in ("sand", "grass", "rock", "snow"))
    # Under water only sand and rock (steep sea floor) occur.
    water = maps.heights <= 0
    np.testing.assert_allclose(w[water, sand] + w[water, rock], 1.0, atol=1e-5)

    th = SplatThresholds()
    peak = 100.0
    # Synthetic probes: flat beach, flat meadow, steep cliff, flat summit, very steep summit.
    heights = np.array([[0.5, 30.0, 30.0, 90.0, 90.0]])
    slope = np.array([[0.0, 0.0, th.rock_slope_high + 1, 0.0, th.rock_slope_high + 1]])
    probe = splat_weights(heights, slope, peak)[0]
    assert probe[0, sand] == pytest.approx(1.0)
    assert probe[1, grass] == pytest.approx(1.0)
    assert probe[2, rock] == pytest.approx(1.0)
    assert probe[3, snow] == pytest.approx(1.0)
    # Steep summits keep less snow, as in the material: snow * (1 - 0.6 rock).
    assert probe[4, snow] == pytest.approx(1.0 - th.snow_rock_cut)
    assert probe[4, rock] == pytest.approx(th.snow_rock_cut)


def test_splat_thresholds_are_the_terrain_materials():
    import json
    import os

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    with open(os.path.join(root, "node_groups", "ci_terrain.json")) as fh:
        nodes = json.load(fh)["nodes"]

    def bounds(key):
        return nodes[key]["inputs"]["From Min"], nodes[key]["inputs"]["From Max"]

    th = SplatThresholds()
    assert bounds("grass_f") == (th.grass_low_m, th.grass_high_m)
    assert bounds("beach_f") == (th.beach_low, th.beach_high)
    assert bounds("rock_f") == (th.rock_cover_low, th.rock_cover_high)
    assert bounds("snow_f") == (th.snow_cover_low, th.snow_cover_high)
    assert nodes["snow"]["props"]["attribute_name"] == "snow"  # the land cover's


def test_splat_png_round_trip(maps):
    w = splat_weights(maps.heights, maps.slope)
    rgba = export.read_png(export.splat_png(w))
    assert rgba.shape == (65, 65, 4) and rgba.dtype == np.uint8
    np.testing.assert_allclose(rgba[::-1] / 255.0, w, atol=0.5 / 255 + 1e-6)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("ext", [".png", ".r16", ".exr"])
def test_non_finite_heights_are_refused_and_nothing_is_written(maps, tmp_path, bad, ext):
    heights = maps.heights.copy()
    heights[10, 20] = bad
    path = tmp_path / f"island{ext}"
    with pytest.raises(ValueError, match=r"1 non-finite values .*nothing was written"):
        export.export_heightmap_files(str(path), heights, extent=1000.0, seed=3)
    assert list(tmp_path.iterdir()) == []
    slope = np.zeros_like(heights)
    with pytest.raises(ValueError, match="heights hold 1 non-finite"):
        export.export_splat_file(str(tmp_path / "splat.png"), heights, slope)
    slope[3, 4] = bad
    with pytest.raises(ValueError, match="slopes hold 1 non-finite"):
        export.export_splat_file(str(tmp_path / "splat.png"), maps.heights, slope)
    assert list(tmp_path.iterdir()) == []


def test_sidecar_is_strict_json(maps, tmp_path):
    """What is written parses with a parser that rejects NaN; a NaN in it raises instead."""
    files, info = export.export_heightmap_files(
        str(tmp_path / "h.png"), maps.heights, extent=1000.0, seed=3
    )

    def strict(token):
        raise AssertionError(f"{token} in the sidecar")

    assert json.loads(open(files[1]).read(), parse_constant=strict) == info
    with pytest.raises(ValueError, match="not JSON compliant"):
        export.sidecar_json(dict(info, extent_m=float("nan")))


def test_a_unity_terrain_holds_at_most_4097_samples_a_side():
    from chance_island_addon.core import engines

    assert engines.unity_terrain_size(4097) == 4097
    assert engines.unity_terrain_size(1000) == 1025
    with pytest.raises(ValueError, match="8193 samples a side, more than a Unity terrain's 4097"):
        engines.unity_terrain_size(4098)
