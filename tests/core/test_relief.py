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

from chance_island_addon.core.terrain import TerrainMaps, TerrainParams, generate_terrain
from chance_island_addon.core.terrain.erosion import (
    fill_depressions,
    incise,
    integrate_steady_state,
    thermal_erosion,
)
from chance_island_addon.core.terrain.flow import accumulate, basins, receivers, route
from chance_island_addon.core.terrain.grid import box_sum
from chance_island_addon.core.terrain.measures import (
    contour_sinuosity,
    measure_carving,
    measure_facets,
    measure_relief,
    psd_slope,
    slope_degrees,
    tpi,
)
from chance_island_addon.core.terrain.relief import shore_profile


def measures(**kw):
    m = maps(**kw)
    return measure_relief(m.heights, m.cell_size)


# --- the statistics of real land --------------------------------------------------


@pytest.mark.parametrize(("size", "seed"), [(256, 1), (256, 4), (512, 2), (512, 3), (384, 5)])
def test_default_relief_reads_as_real_land(size: int, seed: int) -> None:
    r = measures(size=size, seed=seed)
    # Carved, not the uplift's smooth skeleton: no 5x5 planes over the steep upland and a
    # rough spectrum (erosion off: planar share 0.14-0.74, PSD beta 4.1-4.3).
    m = maps(size=size, seed=seed)
    assert measure_facets(m.heights, m.cell_size).planar_share <= 0.06
    assert measure_carving(m.heights).psd_beta <= 3.6
    assert 5.0 <= r.slope_median <= 30.0
    assert r.slope_p95 < 60.0, "no needles"
    assert r.flat_fraction < 0.15, "not a slab"
    assert r.coast_slope_median < 15.0, "gentle shores"
    assert r.coast_steep_fraction < 0.25, "cliffs on some headlands only"
    assert r.depression_fraction < 0.03, "valleys drain to the sea"
    assert 0.08 < r.hypsometric_integral < 0.6


# --- how carved the uplands are (valleys, channels, contours, roughness) ----------------

# Maps carved at their own resolution, one per size (the 1024² map takes about a second).
CARVED: dict[int, TerrainMaps] = {}
CARVING_SEEDS = {512: 2, 1024: 2}


def _carved(size: int) -> TerrainMaps:
    if size not in CARVED:
        CARVED[size] = generate_terrain(TerrainParams(size=size, seed=CARVING_SEEDS[size]))
    return CARVED[size]


@pytest.fixture(scope="module", autouse=True)
def _carved_maps():
    for size in CARVING_SEEDS:
        _carved(size)
    yield
    CARVED.clear()


@pytest.mark.parametrize("size", sorted(CARVING_SEEDS))
def test_uplands_are_carved_by_valleys(size: int) -> None:
    m = CARVED[size]
    c = measure_carving(m.heights)
    # matplotlib's real DEM: 0.39 / 0.43 / PSD beta 3.0; fastscapelib on this island
    # 0.33 / 0.37 (issue figures). A smooth cone or tent gives 0.0-0.2 / 0.0-0.2 / >4.
    assert c.valley_fraction >= 0.3
    assert c.channel_concavity >= 0.3
    assert c.sinuosity >= 1.5
    assert 2.2 <= c.psd_beta <= 3.4
    r = measure_relief(m.heights, m.cell_size)
    assert 5.0 <= r.slope_median <= 30.0 and r.slope_p95 < 60.0
    assert r.coast_slope_median < 15.0 and r.coast_steep_fraction < 0.25
    assert r.depression_fraction < 0.01, "valleys drain to the sea"


def test_the_erosion_is_what_carves_them() -> None:
    # The same island without erosion is the uplift's smooth skeleton: barely carved.
    flat = measure_carving(maps(size=512, seed=2, erosion_strength=0.0).heights)
    carved = measure_carving(CARVED[512].heights)
    assert carved.channel_concavity > flat.channel_concavity + 0.1
    assert carved.psd_beta < flat.psd_beta - 0.3


def test_carving_measures_of_simple_surfaces() -> None:
    n = 128
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    r = np.hypot(yy - 64, xx - 64)
    cone = np.maximum(60.0 - r, 0.0).astype(np.float32)
    c = measure_carving(cone)
    assert c.valley_fraction < 0.02 and abs(c.channel_concavity) < 0.05
    assert c.sinuosity == pytest.approx(1.0, abs=0.08)  # a round contour
    # A star-shaped contour: five lobes around the circle.
    theta = np.arctan2(yy - 64, xx - 64)
    star = np.maximum(60.0 - r * (1.0 + 0.5 * np.cos(5 * theta)), 0.0).astype(np.float32)
    assert contour_sinuosity(star, star > 0) > 1.2
    # tpi: positive in a valley, negative on a ridge, 0 on a plane.
    v = np.abs(xx - 64)
    t = tpi(v, 5)
    assert t[64, 64] > 0.3 and tpi(-v, 5)[64, 64] < -0.3 and abs(tpi(xx, 5)[64, 30]) < 1e-6
    # White noise is flat in the spectrum (beta ~ 0), a smooth surface steep.
    noise = np.random.default_rng(0).random((n, n)).astype(np.float32) + 1.0
    assert abs(psd_slope(noise, np.ones((n, n), dtype=bool))) < 0.5
    assert psd_slope(cone + 1.0, np.ones((n, n), dtype=bool)) > 3.0


def test_carving_measures_of_the_real_dem() -> None:
    dem, _, _ = _dem()
    c = measure_carving(dem - dem.min() + 1.0, np.ones(dem.shape, dtype=bool))
    assert c.valley_fraction == pytest.approx(0.39, abs=0.01)
    assert c.channel_concavity == pytest.approx(0.43, abs=0.01)
    assert c.psd_beta == pytest.approx(3.0, abs=0.1)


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
    # And no more planar faces than the real land has (3.5x its 1.7 %; erosion off: 14-74 %).
    ones = np.ones(dem.shape, dtype=bool)
    real_planar = measure_facets(dem, dx, dy, land=ones).planar_share
    planar = []
    for s in (1, 2, 3):
        m = maps(size=512, seed=s)
        planar.append(measure_facets(m.heights, m.cell_size).planar_share)
    assert float(np.median(planar)) <= 3.5 * real_planar


# --- hillslopes: curved, not planes at one angle (issue 25) ---------------------------


def test_facet_measures_of_the_real_dem() -> None:
    dem, dx, dy = _dem()
    f = measure_facets(dem, dx, dy, land=np.ones(dem.shape, dtype=bool))
    assert f.slope_mode == 19.5
    assert f.talus_share == pytest.approx(0.158, abs=0.003)
    assert f.planar_share == pytest.approx(0.0166, abs=0.001)
    assert f.slope_p50 == pytest.approx(15.57, abs=0.05)


def test_facet_measures_of_simple_surfaces() -> None:
    n = 64
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    ramp = 1.0 + xx * np.float32(math.tan(math.radians(30.3)))  # one plane at 30.3°
    f = measure_facets(ramp, 1.0)
    # Every upland window is the plane but those the map's edge cuts (edges repeated).
    assert f.slope_mode == 30.5 and f.talus_share == 1.0 and f.planar_share > 0.9
    assert f.slope_p50 == pytest.approx(30.3, abs=0.01)
    # The same plane roughened at the cell scale: no window is a plane any more.
    rough = ramp + 0.5 * np.random.default_rng(1).random((n, n)).astype(np.float32)
    assert measure_facets(rough, 1.0).planar_share < 0.05
    # A dome: slopes spread over many angles, its windows curved but smooth.
    dome = np.maximum(40.0 - 0.02 * ((yy - 32) ** 2 + (xx - 32) ** 2), 0.0) + 1.0
    fd = measure_facets(dome.astype(np.float32), 1.0)
    assert fd.talus_share < 0.25


@pytest.mark.parametrize(("size", "seed"), [(256, 1), (512, 2), (1024, 2)])
def test_hillslopes_are_not_planes_at_one_angle(size: int, seed: int) -> None:
    # Issue 25. With the old hard talus cap these maps gave talus shares 0.18 / 0.26 /
    # 0.38 and planar shares 0.13 / 0.06 / 0.08 (real DEM 0.16 / 0.017), and at 256² (the
    # steady state alone) valley fraction 0.29 and PSD beta 3.86: the faces stood at the
    # cap (mode 35.5° at 256², 36° talus; 44.5-45.5° above, the cap stretched).
    m = CARVED[size] if size in CARVED else maps(size=size, seed=seed)
    assert m.params.seed == seed
    f = measure_facets(m.heights, m.cell_size)
    assert f.talus_share <= 0.18, f
    assert f.planar_share <= 0.06, f
    # No spike at one angle, and issue 25's 36° at every size: the heights are raised to
    # the height scale partly by a broad dome rather than all by a stretch that made the
    # top faces up to 2k - 1 times steeper (with that stretch: mode / median 35.5° /
    # 36.2°, 43.5° / 42.3°, 45.5° / 45.1°; now 29.5° / 30.4°, 35.5° / 34.9°,
    # 35.5° / 35.7°).
    assert f.slope_mode <= 36.0, f
    assert f.slope_p50 <= 36.0, f
    # Carved at every size, 256² included (it used to be the steady state alone).
    c = measure_carving(m.heights)
    assert c.valley_fraction >= 0.3 and c.channel_concavity >= 0.3, c
    assert 2.2 <= c.psd_beta <= 3.4, c


def test_the_dome_raises_the_top_without_steepening_the_faces() -> None:
    # Issue 25: the top is raised towards height_scale partly by a broad dome, not all by
    # stretching the heights (which makes the upper faces up to 2k - 1 times steeper). A
    # cone 1000 m across, 120 m high, ridged with faces of up to ~35°, raised by 40 m: the
    # dome is 1 at the top (the peak rises by exactly 40 m) and 0 on the beach, and it
    # steepens the upper half's median face by under a third of what the same raise by
    # the stretch does (measured: 1.7° against 9.6°; a dome in proportion to the heights
    # instead: 7.4°).
    from chance_island_addon.core.terrain.derived import coast_distance, slope
    from chance_island_addon.core.terrain.generate import dome

    n, extent, top, lift = 256, 1000.0, 120.0, 40.0
    cell = extent / (n - 1)
    yy, xx = (np.mgrid[0:n, 0:n] - (n - 1) / 2.0) * cell
    r = np.hypot(yy, xx)
    h = (top * (1.0 - r / 400.0) + 6.0 * np.sin(xx / 9.0) * np.cos(yy / 7.0)).astype(np.float32)
    land = r < 400.0
    h[~land] = -1.0
    dist = coast_distance(land, cell)
    g = dome(h, dist - np.float32(15.0), extent)
    assert g.dtype == np.float32 and 0.0 <= g.min() and g.max() <= 1.0
    assert (g[dist < 15.0] == 0.0).all(), "the beach keeps its slope"
    raised = h + np.float32(lift) * g
    peak = float(h.max())
    assert float(raised.max()) == pytest.approx(peak + lift, abs=1e-3)
    stretched = h + np.float32(lift / peak) * np.maximum(h, 0.0) ** 2 / np.float32(peak)
    up = land & (h > 0.5 * peak)

    def median_deg(z: np.ndarray) -> float:
        return float(np.degrees(np.arctan(np.median(slope(z, cell)[up]))))

    by_dome = median_deg(raised) - median_deg(h)
    by_stretch = median_deg(stretched) - median_deg(h)
    assert by_stretch > 3.0 and by_dome < by_stretch / 3.0, (by_dome, by_stretch)


def test_hillslope_law_is_convex_then_steepens_without_reaching_the_critical_slope() -> None:
    from chance_island_addon.core.terrain.erosion import hillslope_slope

    beta = np.geomspace(1e-3, 1e3, 61)
    r = hillslope_slope(beta)
    assert (np.diff(r) > 0).all() and (r < 1.0).all()
    np.testing.assert_allclose(r[:5], beta[:5], rtol=1e-5)  # linear creep at the divide
    assert r[30] == pytest.approx((math.sqrt(5.0) - 1.0) / 2.0)  # beta = 1
    np.testing.assert_allclose(beta * (1 - r * r), r, rtol=1e-9)  # Roering's balance
    # On a tree: a 1-D hillslope draining away from its divide is convex (slope grows
    # with the distance) and stays below S_c even where stream power would not hold it.
    n = 64
    h = np.tile(np.arange(n, dtype=np.float32), (4, 1))
    outlet = np.zeros(h.shape, dtype=bool)
    outlet[:, 0] = True
    stack = route(h, outlet)
    area = accumulate(stack, np.ones(h.shape, dtype=np.float32))
    up = np.full(h.shape, 100.0, dtype=np.float32)
    z = integrate_steady_state(
        stack, np.zeros(h.shape, np.float32), up, area, 1.0, 1.0, 0.7, hill_length=8.0
    )
    s = np.diff(z[1])[::-1]  # slope from the divide downhill
    assert (np.diff(s) >= -1e-6).all() and s.max() < 0.7 and s.max() > 0.6
    assert s[0] < 0.2 * 0.7  # gentle at the divide: under a fifth of S_c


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
    # The strongest rock stands up to 10° (and its joints a few more) above the talus
    # angle, so the steepest 5 % of a 25° island reach about 41° (38.1° with ±7°).
    assert r30.slope_p95 < 41.5


def _main_valleys(m: TerrainMaps, share: float = 0.01) -> np.ndarray:
    """Cells draining at least ``share`` of the land."""
    land_area = float((m.heights > 0).sum()) * m.cell_size**2
    return (m.heights > 0) & (m.flow > math.log10(share * land_area))


def test_valleys_do_not_depend_on_the_size() -> None:
    # The coarse levels carve the large valleys; finer maps only add gullies. Compared
    # at 256²: heights alike once each map's own gullies are averaged out (3x3 cells of
    # 256², 12 m: the finest level cuts gullies of its own cell size into the talus
    # faces, so cell by cell the maps differ more: r = 0.971 and 0.966), and the main
    # valleys of the 256² map run where the finer maps have theirs (within two cells).
    a = maps(size=256, seed=CARVING_SEEDS[1024])
    land = a.heights > 0
    main = _main_valleys(a)
    assert main.sum() > 100
    for b in (maps(size=512, seed=CARVING_SEEDS[1024]), CARVED[1024]):
        f = b.params.size // 256
        hb = b.heights.reshape(256, f, 256, f).mean(axis=(1, 3))
        both = land & (hb > 0)
        sa, sb = box_sum(a.heights, 1), box_sum(hb.astype(np.float32), 1)
        # (0.966 / 0.971 before 256² was carved too; now its own gullies: 0.956-0.97.)
        assert np.corrcoef(sa[both], sb[both])[0, 1] > 0.95
        theirs = _main_valleys(b, 0.005).reshape(256, f, 256, f).any(axis=(1, 3))
        near = box_sum(theirs.astype(np.float32), 2) > 0
        assert near[main].mean() > 0.8


def _priority_flood(h: np.ndarray, outlet: np.ndarray) -> np.ndarray:
    """Reference fill: Barnes et al.'s priority flood with a heap, 8-neighbours."""
    import heapq

    ny, nx = h.shape
    w = h.astype(np.float64).copy()
    done = outlet.copy()
    heap = [(float(w[y, x]), y, x) for y, x in zip(*np.nonzero(outlet), strict=True)]
    heapq.heapify(heap)
    while heap:
        z, y, x = heapq.heappop(heap)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                yy, xx = y + dy, x + dx
                if 0 <= yy < ny and 0 <= xx < nx and not done[yy, xx]:
                    done[yy, xx] = True
                    w[yy, xx] = max(w[yy, xx], z)
                    heapq.heappush(heap, (float(w[yy, xx]), yy, xx))
    return w.astype(np.float32)


def test_fill_depressions_fills_a_bowl_to_its_rim() -> None:
    h = np.full((9, 9), 5.0, dtype=np.float32)
    h[0, :] = 0.0  # the sea along one edge
    h[3:6, 3:6] = 1.0  # a pit
    outlet = h == 0.0
    w = fill_depressions(h, outlet)
    np.testing.assert_array_equal(w[3:6, 3:6], 5.0)
    assert (w >= h).all() and (w[outlet] == h[outlet]).all()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_basin_spanning_tree_fill_equals_a_priority_flood(seed: int) -> None:
    # Rough noise on a dome: hundreds of pits, basins inside basins.
    rng = np.random.default_rng(seed)
    n = 48
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    h = 20.0 - 0.3 * np.hypot(yy - 24, xx - 24) + 6.0 * rng.random((n, n)).astype(np.float32)
    outlet = np.zeros((n, n), dtype=bool)
    outlet[0] = outlet[-1] = outlet[:, 0] = outlet[:, -1] = True
    rec, _ = receivers(h, outlet)
    assert ((rec == np.arange(n * n)) & ~outlet.ravel()).sum() > 50  # many pits
    np.testing.assert_array_equal(fill_depressions(h, outlet), _priority_flood(h, outlet))


def test_sinks_drain_over_their_lowest_pass() -> None:
    # Two pits in a plateau; the left one spills over a low notch to the sea on the left,
    # the right one into the left basin (its pass there is lower than to the right sea).
    h = np.full((7, 13), 9.0, dtype=np.float32)
    h[:, 0] = h[:, -1] = 0.0
    h[1:6, 2:5] = 2.0  # left pit
    h[1:6, 7:11] = 1.0  # right pit, deeper
    h[3, 1] = 3.0  # the left pit's notch to the sea
    h[3, 5:7] = 4.0  # the notch between the pits
    outlet = h == 0.0
    stack = route(h, outlet)
    root = basins(stack.receiver)
    assert outlet.ravel()[root].all(), "every cell reaches the sea"
    # Water from the right pit passes the notch between the pits, then the left notch.
    path, c = [], 3 * 13 + 9
    while stack.receiver[c] != c:
        path.append(c)
        c = stack.receiver[c]
    assert {3 * 13 + 5, 3 * 13 + 6} <= set(path) and 3 * 13 + 1 in path
    assert c == 3 * 13 + 0
    # Every step is to an 8-neighbour, and the stack puts receivers first.
    ys, xs = np.divmod(np.arange(h.size), 13)
    r = stack.receiver
    assert (np.abs(ys - ys[r]) <= 1).all() and (np.abs(xs - xs[r]) <= 1).all()
    pos = np.empty(h.size, dtype=np.int64)
    pos[stack.order] = np.arange(h.size)
    inner = r != np.arange(h.size)
    assert (pos[r[inner]] < pos[np.flatnonzero(inner)]).all()


def test_flow_accumulation_equals_a_plain_loop() -> None:
    rng = np.random.default_rng(3)
    h = rng.random((23, 19)).astype(np.float32) + np.linspace(0, 3, 19, dtype=np.float32)
    outlet = np.zeros(h.shape, dtype=bool)
    outlet[:, 0] = True
    stack = route(h, outlet)
    weight = rng.random(h.shape).astype(np.float32)
    fast = accumulate(stack, weight).ravel()
    slow = np.zeros(h.size)
    for i in range(h.size):  # follow every cell to its outlet
        j = i
        while True:
            slow[j] += weight.ravel()[i]
            if stack.receiver[j] == j:
                break
            j = stack.receiver[j]
    np.testing.assert_allclose(fast, slow, rtol=1e-5)
    assert fast.max() > 10 * weight.max()  # water converges: the test means something


def test_jittered_receivers_spread_flow_on_a_plane() -> None:
    # On a plane tilted between two D8 directions every cell's steepest neighbour is the
    # same: plain D8 sends all water down one direction (straight streaks); the jitter
    # picks between the two nearly-equal directions.
    n = 32
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    h = 0.5 * xx + 0.2 * yy  # between E-W and the diagonal
    outlet = np.zeros((n, n), dtype=bool)
    outlet[:, 0] = outlet[0, :] = True
    plain, _ = receivers(h, outlet)
    jit = np.random.default_rng(0).integers(0, 256, (n, n), dtype=np.uint8)
    mixed, _ = receivers(h, outlet, jit)
    inner = ~outlet.ravel()
    assert len(np.unique((plain - np.arange(n * n))[inner])) == 1
    assert len(np.unique((mixed - np.arange(n * n))[inner])) == 2


def test_incision_cuts_gullies_keeps_crests_and_makes_no_pits() -> None:
    # A rough face falling to the sea along one edge: one implicit stream-power step.
    rng = np.random.default_rng(5)
    n = 40
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    h = 0.7 * xx + 0.5 * rng.random((n, n)).astype(np.float32)
    outlet = np.zeros((n, n), dtype=bool)
    outlet[:, 0] = True
    h[outlet] = 0.0
    stack = route(h, outlet)
    area = accumulate(stack, np.ones((n, n), dtype=np.float32))
    cut = incise(h, stack, area, gully_area=4.0, head_area=20.0)
    small = (area <= 20.0) & ~outlet
    assert small.sum() > 500 and (area > 100.0).sum() > 20
    np.testing.assert_array_equal(cut[small], h[small])  # crests and spurs stay
    big = area > 100.0
    assert float(np.median((h - cut)[big])) > 2.0  # the channels sink
    # Nothing ends below its receiver: the step makes no pits.
    r = stack.receiver
    assert (cut.ravel() >= cut.ravel()[r] - 1e-4).all()
    # Only the allowed cells cut.
    none = incise(h, stack, area, 4.0, 20.0, np.zeros((n, n), dtype=np.float32))
    np.testing.assert_array_equal(none, h)


def test_hillslope_cap_makes_channels_concave() -> None:
    # With a high uplift every cell of the steady state sits at the talus slope (a
    # plane); the hillslope cap makes channels draining more than A_h gentler.
    n = 48
    h = np.tile(np.arange(n, dtype=np.float32), (n, 1))
    outlet = np.zeros((n, n), dtype=bool)
    outlet[:, 0] = True
    stack = route(h, outlet)
    area = accumulate(stack, np.ones((n, n), dtype=np.float32))
    base = np.zeros((n, n), dtype=np.float32)
    up = np.full((n, n), 100.0, dtype=np.float32)
    plane = integrate_steady_state(stack, base, up, area, 1.0, 1.0, 0.7)
    capped = integrate_steady_state(stack, base, up, area, 1.0, 1.0, 0.7, hill_area=4.0)
    np.testing.assert_allclose(plane[:, 1:], np.tile(0.7 * np.arange(1, n), (n, 1)), rtol=1e-5)
    assert (capped <= plane + 1e-5).all() and capped[:, -1].max() < 0.5 * plane[:, -1].min()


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


# --- the Volcanic preset: a stratovolcano --------------------------------------------


def _stratovolcano_measures(h: np.ndarray, cell: float) -> dict[str, float]:
    """The cone's crater, flank slopes, radial concavity and gullies, measured on ``h``.

    The vent is the centroid of the ground above 60 % of the top; the rim is the radius
    where the azimuthal mean height peaks. Flanks are land outside the rim (plus two
    cells): the upper flanks between 50 and 90 % of the rim height, the lower between
    15 and 40 %. Concavity is the mean height of the azimuthal profile under the chord
    from the rim to where the profile falls to 10 % (a fraction of the rim height).
    Gullies: the height around circles at mid-flank (30-60 % of the rim height) with the
    cone's own asymmetry (angular harmonics below 8) removed; their amplitude, and the
    correlation of that residual between two radii 15 % apart (radial gullies line up).
    """
    n = h.shape[0]
    land = h > 0
    yy, xx = np.indices(h.shape)
    hi = h > 0.6 * h.max()
    # The vent: the centroid of the crater's closed bowl (the ground above 60 % of the
    # top is lopsided where the coast is nearer on one side).
    from chance_island_addon.core.terrain.flow import outlets

    bowl = hi & (fill_depressions(h, outlets(~land)) - h > 0.01 * h.max())
    cy, cx = (
        (yy[bowl].mean(), xx[bowl].mean()) if bowl.sum() > 20 else (yy[hi].mean(), xx[hi].mean())
    )
    r = np.hypot(yy - cy, xx - cx) * cell
    s = slope_degrees(h, cell)
    k = (r / cell).astype(int)
    count = np.bincount(k[land], minlength=k.max() + 1)
    prof = np.bincount(k[land], h[land], minlength=k.max() + 1) / np.maximum(count, 1)
    ri = int(np.argmax(prof))
    rim_r, rim_h = ri * cell, float(prof[ri])
    foot = ri + int(np.argmax(prof[ri:] < 0.1 * rim_h))
    chord = np.linspace(rim_h, prof[foot], foot - ri + 1)
    outside = land & (r > rim_r + 2 * cell)
    upper = outside & (h > 0.5 * rim_h) & (h < 0.9 * rim_h)
    lower = outside & (h > 0.15 * rim_h) & (h < 0.4 * rim_h)
    wall = (r > 0.75 * rim_r) & (r < 0.95 * rim_r)
    mid = outside & (h > 0.3 * rim_h) & (h < 0.6 * rim_h)
    r1 = float(np.median(r[mid]))
    ang = np.linspace(-np.pi, np.pi, 1024, endpoint=False)

    def around(radius: float) -> np.ndarray:
        py = np.clip(np.round(cy + radius / cell * np.sin(ang)).astype(int), 0, n - 1)
        px = np.clip(np.round(cx + radius / cell * np.cos(ang)).astype(int), 0, n - 1)
        f = np.fft.rfft(h[py, px].astype(np.float64))
        f[:8] = 0.0
        return np.fft.irfft(f, ang.size)

    a1, a2 = around(r1), around(1.15 * r1)
    # The rim around the crater: the crest of every ray (its highest cell between half
    # and 1.6 times the rim radius), in 36 sectors of the azimuth (wide enough to hold
    # a rim cell at 256²).
    sector = ((np.arctan2(yy - cy, xx - cx) + np.pi) / (2 * np.pi) * 36).astype(int) % 36
    ring = land & (r > 0.5 * rim_r) & (r < 1.6 * rim_r)
    crest = np.full(36, -np.inf)
    np.maximum.at(crest, sector[ring], h[ring])
    crest_r = np.full(36, np.nan)
    for i in range(36):
        sel = ring & (sector == i)
        if sel.any():
            crest_r[i] = r[sel][np.argmax(h[sel])]
    seen = np.isfinite(crest)
    crest, crest_r = crest[seen], crest_r[seen]
    floor = float(h[r < 0.5 * rim_r].min())
    med = float(np.median(crest))
    low = float(crest.min())
    return {
        "breach": (med - low) / (med - floor),
        "breach_width": float((crest < med - 0.5 * (med - low)).mean()),
        "rim_wander": float(crest_r.std() / rim_r),
        "rim_r": rim_r,
        "rim_h": rim_h,
        "depth": rim_h - float(h[r < 0.5 * rim_r].min()),
        "wall": float(np.median(s[wall])),
        "upper": float(np.median(s[upper])),
        "lower": float(np.median(s[lower])),
        "concavity": float(np.mean(chord - prof[ri : foot + 1])) / rim_h,
        "gullies": float(a1.std()) / rim_h,
        "radial": float(np.corrcoef(a1, a2)[0, 1]),
    }


@pytest.mark.parametrize(("size", "seed"), [(256, 1), (256, 3), (512, 1)])
def test_volcanic_reads_as_a_stratovolcano(size: int, seed: int) -> None:
    from chance_island_addon.core.presets import apply_preset
    from chance_island_addon.core.staging import CameraParams

    m = generate_terrain(apply_preset(TerrainParams(size=size, seed=seed), "Volcanic"))
    v = _stratovolcano_measures(m.heights, m.params.extent / (size - 1))
    # Upper flanks at a stratovolcano's 25-35°, the lower flanks clearly gentler
    # (concave: the slope falls with the distance from the rim).
    assert 25.0 <= v["upper"] <= 35.0, v
    assert v["upper"] - v["lower"] >= 5.0, v
    assert v["concavity"] >= 0.05, v
    # A crater with a sharp rim: steep inner walls, deep for its width, and from the
    # default camera's elevation its far inner wall shows over a quarter of the cone's
    # height (the near rim hides what lies below 2 r tan(elevation)).
    elevation = math.radians(CameraParams().elevation)
    assert v["wall"] >= 32.0, v
    assert v["depth"] >= 0.3 * v["rim_r"], v
    assert min(v["depth"], 2.0 * v["rim_r"] * math.tan(elevation)) >= 0.25 * v["rim_h"], v
    # Radial gullies: a few % of the cone's height around the mid-flank, lined up along
    # the fall line.
    assert v["gullies"] >= 0.03, v
    assert v["radial"] >= 0.5, v
    # An irregular rim breached on one side (issue 25; the round rim before: breach
    # 0.02-0.12, wander 0.01-0.05; now 0.58-0.63 and 0.07-0.09): its lowest sector well
    # below the rest, in one narrow notch, and the crest's radius wandering.
    assert v["breach"] >= 0.3, v
    assert v["breach_width"] <= 0.2, v
    assert v["rim_wander"] >= 0.06, v
