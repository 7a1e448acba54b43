"""Relief and erosion (core/terrain/relief.py, erosion.py, measures.py): properties, no bpy.

The measured statistics are those of DESIGN.md §3b; the bounds are what real land shows
(a hilly real DEM: median slope ~15°, a few % flatter than 2°, gentle shores, valleys
that drain to the sea), not golden pictures.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from terrain_maps import maps

from chance_island_addon.core.terrain import TerrainMaps, TerrainParams
from chance_island_addon.core.terrain.erosion import (
    fill_depressions,
    flow_accumulation,
    flow_tree,
    thermal_erosion,
)
from chance_island_addon.core.terrain.measures import measure_relief, slope_degrees
from chance_island_addon.core.terrain.relief import shore_profile


def measures(**kw):
    m = maps(**kw)
    return measure_relief(m.heights, m.cell_size)


# --- the statistics of real land --------------------------------------------------


@pytest.mark.parametrize(("size", "seed"), [(256, 1), (256, 4), (512, 2), (512, 3), (384, 5)])
def test_default_relief_reads_as_real_land(size: int, seed: int) -> None:
    r = measures(size=size, seed=seed)
    assert 5.0 <= r.slope_median <= 30.0
    assert r.slope_p95 < 60.0, "no needles"
    assert r.flat_fraction < 0.15, "not a slab"
    assert r.coast_slope_median < 15.0, "gentle shores"
    assert r.coast_steep_fraction < 0.25, "cliffs on some headlands only"
    assert r.depression_fraction < 0.03, "valleys drain to the sea"
    assert 0.08 < r.hypsometric_integral < 0.6


def test_measures_of_simple_surfaces() -> None:
    n = 64
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    ramp = 1.0 + xx * np.float32(math.tan(math.radians(10.0)))  # a 10° plane, all land
    r = measure_relief(ramp, 1.0)
    assert r.slope_median == pytest.approx(10.0, abs=0.01)
    assert r.flat_fraction == 0.0 and r.depression_fraction == 0.0
    assert r.hypsometric_integral == pytest.approx(0.5, abs=0.01)
    # A bowl: everything inside its rim is a closed depression.
    bowl = 10.0 + np.hypot(yy - 32, xx - 32).astype(np.float32)
    bowl[bowl > 30.0] = 30.0
    bowl[28:37, 28:37] = 5.0
    r = measure_relief(bowl, 1.0)
    assert r.depression_fraction > 0.25  # inside r < 20 of a 64² map
    assert math.isnan(r.coast_slope_median)  # all land: no coast
    assert slope_degrees(ramp, 1.0).shape == ramp.shape


def _dem() -> tuple[np.ndarray, float, float]:
    path = os.environ.get("CI_DEM_NPZ")
    if not path:
        mpl_cbook = pytest.importorskip(
            "matplotlib.cbook",
            reason="matplotlib (requirements-dev.txt) is not installed: no real DEM to compare",
        )
        path = mpl_cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)
    data = np.load(path)
    # 3 arc-second cells at latitude 36.6°: metres per degree of latitude and longitude.
    dy = float(data["dy"]) * 111_320.0
    dx = float(data["dx"]) * 111_320.0 * math.cos(math.radians(36.6))
    return data["elevation"].astype(np.float32), dx, dy


def test_default_relief_is_comparable_to_a_real_dem() -> None:
    dem, dx, dy = _dem()
    real = measure_relief(dem, dx, dy, land=np.ones(dem.shape, dtype=bool))
    ours = [measures(size=512, seed=s) for s in (1, 2, 3)]
    median = float(np.median([r.slope_median for r in ours]))
    flat = float(np.median([r.flat_fraction for r in ours]))
    # Same family: median slopes within a factor of two, flat land of the same order.
    assert 0.5 * real.slope_median <= median <= 2.0 * real.slope_median
    assert flat <= max(3.0 * real.flat_fraction, 0.05)


# --- shores, shelf and cliffs ---------------------------------------------------------


@pytest.mark.parametrize("beach_slope", [3.0, 9.0])
def test_beach_slope_is_the_parameter(beach_slope: float) -> None:
    m = maps(size=512, seed=2, cliffs=0.0, beach_slope=beach_slope, beach_width=30.0)
    s = slope_degrees(m.heights, m.cell_size)
    d = m.coast_distance
    beach = (d > 2.0 * m.cell_size) & (d < 10.0)
    assert beach.sum() > 200
    assert float(np.median(s[beach])) == pytest.approx(beach_slope, abs=2.0)


def test_shelf_falls_to_the_open_sea_depth() -> None:
    m = maps(size=256, seed=3, shelf_width=120.0, sea_depth=30.0)
    h, d = m.heights, m.coast_distance
    open_sea = d < -150.0
    assert float(np.median(h[open_sea])) == pytest.approx(-30.0, rel=0.05)
    near = (d < -5.0) & (d > -20.0)
    assert -10.0 < float(np.median(h[near])) < 0.0, "a shelf, not a wall"


def test_cliffs_only_where_the_parameter_puts_them() -> None:
    none = measures(size=256, seed=1, cliffs=0.0)
    many = measures(size=256, seed=1, cliffs=0.5, cliff_height=20.0)
    assert none.coast_steep_fraction < 0.03
    assert many.coast_steep_fraction > none.coast_steep_fraction + 0.1


def test_shore_profile_shape() -> None:
    p = TerrainParams(beach_width=20.0, beach_slope=5.0, sea_depth=40.0, shelf_width=150.0)
    d = np.array([-1000.0, -150.0, -1.0, 0.5, 1.0, 10.0, 200.0], dtype=np.float32)
    h = shore_profile(d, np.zeros_like(d), p)
    assert h[0] == pytest.approx(-40.0, rel=1e-3)
    assert h[1] == pytest.approx(-40.0, rel=0.03)  # the shelf edge is crossed at shelf_width
    k = math.tan(math.radians(5.0))
    assert h[2] == pytest.approx(-k, rel=0.05) and h[4] == pytest.approx(k, rel=0.05)
    assert h[5] > h[4] > h[3] > 0.0 > h[2]
    assert h[6] == pytest.approx(k * 20.0, rel=1e-3)  # the ramp levels off at the top
    cliff = shore_profile(d, np.ones_like(d), p)
    assert cliff[6] == pytest.approx(k * 20.0 + p.cliff_height, rel=1e-3)


# --- erosion --------------------------------------------------------------------------


def _incision(m: TerrainMaps, where: np.ndarray) -> float:
    """Median depth of ``where`` cells below the mean of the 9x9 cells around them."""
    from chance_island_addon.core.terrain.grid import box_sum

    around = box_sum(m.heights, 4) / 81.0
    return float(np.median((around - m.heights)[where]))


def test_erosion_cuts_valleys_and_lays_down_sediment() -> None:
    raw = maps(size=256, seed=1, erosion_strength=0.0, thermal_iterations=0)
    cut = maps(size=256, seed=1)
    land = (raw.heights > 0) & (cut.heights > 0) & (cut.coast_distance > 40.0)
    channels = land & (cut.flow > np.percentile(cut.flow[land], 93))
    # The channels lie in valleys: well below their surroundings, far more than before.
    assert _incision(cut, channels) > 0.5
    assert _incision(cut, channels) > 2.0 * max(_incision(raw, channels), 0.05)
    assert float(cut.sediment.max()) > 0.5
    assert (cut.sediment >= 0).all() and (raw.sediment == 0).all()
    # Drainage: channels carry the water of much of the island.
    assert float(cut.flow.max()) > math.log10(0.01 * land.sum() * cut.cell_size**2)


def test_more_erosion_cuts_deeper() -> None:
    weak = maps(size=256, seed=2, erosion_strength=0.3)
    strong = maps(size=256, seed=2, erosion_strength=3.0)
    land = (weak.heights > 0) & (strong.heights > 0)
    assert strong.heights[land].mean() < weak.heights[land].mean()


def test_talus_angle_bounds_the_slopes() -> None:
    r30 = measures(size=256, seed=4, talus_angle=25.0)
    r45 = measures(size=256, seed=4, talus_angle=45.0)
    assert r30.slope_p95 < r45.slope_p95
    assert r30.slope_p95 < 40.0


def test_valleys_do_not_depend_on_the_size() -> None:
    # Erosion runs on fixed coarse grids: the drainage network of a 256² and a 512² map
    # of one seed is the same (compared at 256²).
    a = maps(size=256, seed=6)
    b = maps(size=512, seed=6)
    fb = b.flow.reshape(256, 2, 256, 2).mean(axis=(1, 3))
    hb = b.heights.reshape(256, 2, 256, 2).mean(axis=(1, 3))
    land = (a.heights > 0) & (hb > 0)
    assert np.corrcoef(a.flow[land], fb[land])[0, 1] > 0.9
    assert np.corrcoef(a.heights[land], hb[land])[0, 1] > 0.98


def test_fill_depressions_fills_a_bowl_to_its_rim() -> None:
    h = np.full((9, 9), 5.0, dtype=np.float32)
    h[0, :] = 0.0  # the sea along one edge
    h[3:6, 3:6] = 1.0  # a pit
    outlet = h == 0.0
    w = fill_depressions(h, outlet, eps=0.0)
    np.testing.assert_array_equal(w[3:6, 3:6], 5.0)
    assert (w >= h).all() and (w[outlet] == h[outlet]).all()
    # With a drainage slope every cell has a strictly lower neighbour or is an outlet.
    w = fill_depressions(h, outlet, eps=1e-3)
    tree = flow_tree(w, outlet)
    inner = ~outlet.ravel()
    assert (tree.receiver[inner] != np.arange(81)[inner]).all()
    assert (w.ravel()[tree.receiver[inner]] < w.ravel()[inner]).all()


def test_flow_accumulation_equals_a_plain_loop() -> None:
    rng = np.random.default_rng(3)
    h = rng.random((23, 19)).astype(np.float32) + np.linspace(0, 3, 19, dtype=np.float32)
    outlet = np.zeros(h.shape, dtype=bool)
    outlet[:, 0] = True
    w = fill_depressions(h, outlet, eps=1e-3)
    tree = flow_tree(w, outlet)
    weight = rng.random(h.shape).astype(np.float32)
    fast = flow_accumulation(tree, weight).ravel()
    slow = np.zeros(h.size)
    for i in range(h.size):  # follow every cell to its outlet
        j = i
        while True:
            slow[j] += weight.ravel()[i]
            if tree.receiver[j] == j:
                break
            j = tree.receiver[j]
    np.testing.assert_allclose(fast, slow, rtol=1e-5)
    assert fast.max() > 10 * weight.max()  # water converges: the test means something


def test_thermal_erosion_holds_the_talus_angle() -> None:
    n = 48
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    spike = np.maximum(0.0, 40.0 - 4.0 * np.hypot(yy - 24, xx - 24)).astype(np.float32)
    land = np.ones(spike.shape, dtype=bool)
    out = thermal_erosion(spike, land, 1.0, 30.0, 8)
    s = slope_degrees(out, 1.0)
    # Creep rounds the cone; what it leaves steeper than talus + 5° collapses.
    assert s.max() < 38.0 < slope_degrees(spike, 1.0).max()
    assert out.max() < spike.max()
