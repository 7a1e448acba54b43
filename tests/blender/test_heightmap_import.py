"""A real heightmap dressed as the island: files read back, the whole build on real DEMs."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from islands import QUIET  # noqa: E402

from chance_island_addon import api, engine_export  # noqa: E402
from chance_island_addon.core import dem, export  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.scene import collections, terrain_mesh  # noqa: E402
from chance_island_addon.scene import scatter as scatter_scene  # noqa: E402

QUICK = QUIET


def _params(terrain=None, **heightmap) -> IslandParams:
    return IslandParams.from_values({**QUICK, "terrain": terrain or {}, "heightmap": heightmap})


def _mesh_heights(scene) -> np.ndarray:
    ob = collections.find_object(scene, "terrain")
    n = int(ob.data[terrain_mesh.GRID_KEY])
    h = np.empty(n * n, np.float32)
    ob.data.attributes["height"].data.foreach_get("value", h)
    return h.reshape(n, n)


def _jacksboro():
    cbook = pytest.importorskip("matplotlib.cbook")
    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    dy = float(data["dy"]) * 111_320.0
    dx = float(data["dx"]) * 111_320.0 * math.cos(math.radians(36.6))
    return data["elevation"].astype(np.float64), dx, dy


def test_an_exported_island_comes_back_as_the_same_relief(clean_scene, tmp_path):
    api.generate_island(clean_scene, _params({"size": 64, "seed": 3}))
    before = _mesh_heights(clean_scene)
    path = str(tmp_path / "island.png")
    api.export_heightmap(clean_scene, path)  # 16-bit PNG and its JSON sidecar
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    report = api.generate_island(scene, _params({"size": 200, "extent": 50.0}, file=path))
    after = _mesh_heights(scene)
    assert after.shape == before.shape  # the file's size, not the terrain setting's
    step = (before.max() - before.min()) / 65535.0
    assert np.abs(after - before).max() <= step
    assert report.maps.params.extent == pytest.approx(1000.0)  # from the sidecar's cells
    assert collections.find_object(scene, "sea") is not None


def test_a_real_dem_is_dressed_with_cover_scatter_and_sea(clean_scene, tmp_path):
    elevation, dx, dy = _jacksboro()
    # A 16-bit PNG of the DEM, its codes spanning the DEM's 236-1076 m, no sidecar.
    low, high = elevation.min(), elevation.max()
    codes = np.round((elevation - low) / (high - low) * 65535.0).astype(np.uint16)
    path = str(tmp_path / "jacksboro.png")
    with open(path, "wb") as f:
        f.write(export.png16_bytes(codes))
    sea = float(np.percentile(elevation, 40.0)) - low
    report = api.generate_island(
        clean_scene,
        _params(file=path, height_range=high - low, sea_level=sea, cell_size=dy),
    )
    maps = report.maps
    n = maps.params.size  # the DEM's land reaches its edges: 4 % of open water all round
    assert n == 403 + 2 * 16 and maps.params.extent == pytest.approx(dy * (n - 1))
    # The file's north row is the map's +Y edge: its rows run from the top down.
    rows = slice((n - 344) // 2, (n - 344) // 2 + 344)
    cols = slice((n - 403) // 2, (n - 403) // 2 + 403)
    expected = (elevation[::-1] - low - sea).astype(np.float32)
    step = (high - low) / 65535.0
    inner = np.s_[1:-1, 1:-1]  # the map's outermost cells are water
    np.testing.assert_allclose(maps.heights[rows, cols][inner], expected[inner], atol=step)
    assert (maps.heights[[0, -1]] < 0).all() and (maps.heights[:, [0, -1]] < 0).all()
    mesh = _mesh_heights(clean_scene)
    np.testing.assert_allclose(mesh, maps.heights, atol=1e-3)
    assert (mesh > 0).sum() == pytest.approx(0.6 * 344 * 403, rel=0.02)
    terrain = collections.find_object(clean_scene, "terrain")
    for name in ("forest", "rock", "flow"):
        assert name in terrain.data.attributes, name
    # Plants stand on the imported land, nowhere in its sea.
    ob = collections.find_object(clean_scene, "scatter")
    pos = np.empty(len(ob.data.vertices) * 3, np.float32)
    ob.data.attributes["position"].data.foreach_get("vector", pos)
    pos = pos.reshape(-1, 3)
    assert len(pos) > 1000
    ground = scatter_scene.core_scatter.sample_grid(maps, maps.heights, pos[:, :2].astype(float))
    assert ground.min() > 0.0
    assert collections.find_object(clean_scene, "sea") is not None


def test_a_topobathy_exr_keeps_its_own_sea(clean_scene, tmp_path):
    cbook = pytest.importorskip("matplotlib.cbook")
    topo = cbook.get_sample_data("topobathy.npz")["topo"].astype(np.float32)
    path = str(tmp_path / "topobathy.exr")
    engine_export.write_exr(path, topo)  # first row on top, as a DEM's
    report = api.generate_island(clean_scene, _params(file=path, cell_size=500.0))
    heights = report.maps.heights
    n = heights.shape[0]
    assert heights.shape == (n, n) and n >= 120
    rows = slice((n - 91) // 2, (n - 91) // 2 + 91)
    cols = slice((n - 120) // 2, (n - 120) // 2 + 120)
    # Its land reaches the file's edges: a margin of open water all round, every sample kept.
    assert n == 120 + 2 * 5
    np.testing.assert_allclose(heights[rows, cols], topo[::-1], atol=1e-3)
    assert (heights > 0).sum() == (topo > 0).sum()
    # 120 cells of 1 km: wider than the 100 km a terrain may be.
    bpy.ops.wm.read_homefile(use_empty=True)
    with pytest.raises(ValueError, match="does not fit the terrain: TerrainParams.extent"):
        api.generate_island(bpy.context.scene, _params(file=path, cell_size=1000.0))


def test_a_geotiff_gives_its_cell_size_and_its_holes_are_refused(clean_scene, tmp_path):
    elevation, _, _ = _jacksboro()
    patch = elevation[:64, :80].astype(np.float32)
    scale = (1 / 1200, 1 / 1200, 0.0)  # 3 arc-seconds
    tie = (0.0, 0.0, 0.0, -84.41, 36.73, 0.0)
    good = tmp_path / "good.tif"
    good.write_bytes(dem.geotiff_bytes(patch, scale, tie))
    sea = float(np.percentile(patch, 30.0))
    report = api.generate_island(clean_scene, _params(file=str(good), sea_level=sea))
    cell = report.maps.params.extent / (report.maps.params.size - 1)
    assert cell == pytest.approx(111_320.0 / 1200, rel=1e-3)  # rows: a degree of latitude
    side = report.maps.params.size  # columns resampled to square cells, and a margin
    assert side == 64 + 2 * max(2, round(0.04 * 64))
    holed = patch.copy()
    holed[10:12, 20:23] = -9999.0
    bad = tmp_path / "holes.tif"
    bad.write_bytes(dem.geotiff_bytes(holed, scale, tie, nodata=-9999))
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    with pytest.raises(ValueError, match="6 cells without a value"):
        api.generate_island(scene, _params(file=str(bad)))
    assert collections.find_object(scene, "terrain") is None  # nothing was built


def test_files_that_are_no_heightmap_get_a_clear_error_and_build_nothing(clean_scene, tmp_path):
    from chance_island_addon import compat

    oiio = compat.openimageio()
    eight = str(tmp_path / "eight.png")
    out = oiio.ImageOutput.create(eight)
    out.open(eight, oiio.ImageSpec(32, 32, 1, "uint8"))
    out.write_image(np.zeros((32, 32, 1), np.uint8))
    out.close()
    raw = tmp_path / "odd.r16"
    raw.write_bytes(b"\x00" * 1000)
    cases = {
        eight: "8-bit",
        str(raw): "not a square of 16-bit samples",
        str(tmp_path / "missing.exr"): "does not exist",
    }
    for path, message in cases.items():
        with pytest.raises(ValueError, match=message):
            api.generate_island(clean_scene, _params(file=path))
        assert collections.find_object(clean_scene, "terrain") is None
