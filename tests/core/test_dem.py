"""A real heightmap dressed as the island (core.dem): values, checks, maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from chance_island_addon.core import dem
from chance_island_addon.core.terrain import TerrainParams
from chance_island_addon.core.terrain.flow import outlets


def _dome(ny: int, nx: int, peak: float = 80.0) -> np.ndarray:
    y, x = np.mgrid[0:ny, 0:nx].astype(float)
    r = np.hypot((y - ny / 2) / ny, (x - nx / 2) / nx)
    return peak * (1.0 - 2.5 * r) + 3.0 * np.sin(x / 3.0)


def test_raw16_is_square_little_endian_and_other_lengths_are_refused() -> None:
    codes = np.arange(16 * 16, dtype="<u2").reshape(16, 16) * 250
    values = dem.read_raw16(codes.tobytes())
    assert values.shape == (16, 16)
    np.testing.assert_array_equal(values, codes)
    with pytest.raises(ValueError, match="not a square of 16-bit samples"):
        dem.read_raw16(codes.tobytes()[:-2])
    with pytest.raises(ValueError, match="not a square"):
        dem.read_raw16(b"\x00" * 3)


def test_holes_sizes_and_shapes_that_cannot_be_dressed_are_refused() -> None:
    good = _dome(20, 24)
    dem.check_values(good)
    holed = good.copy()
    holed[3, 4] = np.nan
    holed[5, 6] = np.inf
    with pytest.raises(ValueError, match="2 cells without a value"):
        dem.check_values(holed)
    with pytest.raises(ValueError, match="at least 16"):
        dem.check_values(good[:10])
    with pytest.raises(ValueError, match="at most 8192"):
        dem.check_values(np.zeros((16, 8193)))
    with pytest.raises(ValueError, match="one channel"):
        dem.check_values(np.zeros((16, 16, 3)))
    with pytest.raises(ValueError, match="without a value"):
        dem.dress_heightmap(holed, 5.0, TerrainParams())


def test_integer_codes_span_the_height_range_and_floats_are_metres() -> None:
    codes = np.array([[0.0, 32767.5, 65535.0]])
    terrain = TerrainParams(height_scale=90.0)
    by_default = dem.heights_in_metres(codes, 16, dem.HeightmapParams(), terrain)
    np.testing.assert_allclose(by_default, [[0.0, 45.0, 90.0]])
    ranged = dem.HeightmapParams(height_range=300.0, vertical_scale=2.0, sea_level=100.0)
    np.testing.assert_allclose(
        dem.heights_in_metres(codes, 16, ranged, terrain), [[-100.0, 200.0, 500.0]]
    )
    metres = np.array([[-5.0, 12.5]])
    np.testing.assert_allclose(
        dem.heights_in_metres(metres, None, dem.HeightmapParams(sea_level=2.5), terrain),
        [[-7.5, 10.0]],
    )
    with pytest.raises(ValueError, match="HeightmapParams.vertical_scale"):
        dem.HeightmapParams(vertical_scale=float("nan"))


def test_dressed_maps_follow_the_heights_land_sea_scale_and_drainage() -> None:
    heights = _dome(40, 56)
    terrain = TerrainParams(seed=9, sea_depth=30.0)
    maps = dem.dress_heightmap(heights, 12.5, terrain)
    p = maps.params
    assert (p.size, p.seed) == (56, 9)
    assert p.extent == pytest.approx(12.5 * 55)
    assert p.height_scale == pytest.approx(float(heights.max()), rel=1e-6)
    # Centred on a square map: the file's rows in the middle, sea floor around them.
    np.testing.assert_allclose(maps.heights[8:48], heights, rtol=1e-6, atol=1e-4)
    floor = np.float32(min(-30.0, heights.min()))  # never above the file's own sea floor
    assert (maps.heights[:8] == floor).all() and (maps.heights[48:] == floor).all()
    np.testing.assert_array_equal(maps.land > 0, maps.heights > 0)
    assert ((maps.coast_distance > 0) == (maps.heights > 0)).all()
    land = maps.heights > 0
    assert maps.mountain[~land].max() == 0.0
    top = np.unravel_index(np.argmax(maps.heights), maps.heights.shape)
    assert maps.mountain[top] == pytest.approx(1.0)
    assert maps.slope.dtype == np.float32 and np.isfinite(maps.slope).all()


def test_dressed_drainage_gathers_a_valley_into_its_mouth() -> None:
    # A V-shaped valley falling to the sea at row 0: its floor drains the whole valley.
    y, x = np.mgrid[0:48, 0:33].astype(float)
    heights = 0.6 * y + 0.8 * np.abs(x - 16.0) - 2.0
    maps = dem.dress_heightmap(heights, 10.0, TerrainParams())
    area = 10.0 ** maps.flow.astype(np.float64) / 100.0  # in cells
    # Land on the file's edge: a margin of water all round (2 cells), the 33 columns in the
    # middle of the 52-wide square map.
    n = maps.params.size
    assert n == 48 + 2 * 2
    top = (n - 48) // 2
    floor = (n - 33) // 2 + 16
    assert maps.heights[top, floor] == pytest.approx(heights[0, 16])
    assert (maps.heights[[0, -1]] < 0).all() and (maps.heights[:, [0, -1]] < 0).all()
    land = maps.heights > 0
    mouth = area[:, floor][land[:, floor]]
    assert mouth.max() > 0.5 * land.sum()  # the valley floor gathers most of the land
    assert area.min() == pytest.approx(1.0, rel=1e-4)  # every cell drains itself
    assert outlets(~land)[0].all()


def test_square_cells_resample_the_columns_of_a_geographic_dem() -> None:
    heights = np.tile(np.linspace(0.0, 90.0, 31), (12, 1))
    out, cell = dem.square_cells(heights, 50.0, 100.0)
    assert out.shape == (12, 16)
    assert cell == pytest.approx(100.0)
    np.testing.assert_allclose(out[0], np.linspace(0.0, 90.0, 16))
    same, cell = dem.square_cells(heights, 100.0, 100.0)
    assert same is heights and cell == 100.0


def test_geotiff_tags_place_the_samples() -> None:
    values = np.zeros((16, 20), dtype=np.float32)
    data = dem.geotiff_bytes(values, (30.0, 25.0, 0.0), (0, 0, 0, 5e5, 4e6, 0), nodata=-9999)
    tags = dem.geotiff_tags(data)
    assert tags["pixel_scale"] == (30.0, 25.0, 0.0)
    assert tags["tiepoint"][3:5] == (5e5, 4e6)
    assert tags["nodata"] == "-9999"
    assert dem.geotiff_tags(b"\x89PNG\r\n\x1a\n" + bytes(32)) == {}
    assert "nodata" not in dem.geotiff_tags(dem.geotiff_bytes(values, (1, 1, 0), (0,) * 6))


def test_a_real_dem_dressed_keeps_its_relief() -> None:
    cbook = pytest.importorskip("matplotlib.cbook")
    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    elevation = data["elevation"].astype(np.float64)
    dy = float(data["dy"]) * 111_320.0
    dx = float(data["dx"]) * 111_320.0 * math.cos(math.radians(36.6))
    sea = float(np.percentile(elevation, 30.0))
    h = dem.heights_in_metres(elevation, None, dem.HeightmapParams(sea_level=sea), TerrainParams())
    h, cell = dem.square_cells(h, dx, dy)
    maps = dem.dress_heightmap(h, cell, TerrainParams())
    n = maps.params.size
    assert n == max(h.shape) + 2 * round(0.04 * max(h.shape))  # land on its edges: a margin
    assert maps.params.height_scale == pytest.approx(elevation.max() - sea, rel=2e-3)
    # 30 % of the DEM is under the sea level, and the padding rows are sea floor.
    land_share = float((maps.heights > 0).sum()) / h.size
    assert land_share == pytest.approx(0.70, abs=0.01)
