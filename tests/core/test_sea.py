"""The wind sea's numbers (core.water) and where the gimbal stands (core.gimbal)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from chance_island_addon.core import gimbal, staging, terrain
from chance_island_addon.core import water as w


def test_wave_height_and_length_grow_with_the_wind():
    winds = [2.0, 5.0, 8.0, 12.0, 20.0]
    for spectrum, *_ in w.SPECTRA:
        hs = [w.significant_height(u, 100.0, spectrum) for u in winds]
        lam = [w.peak_wavelength(u, 100.0, spectrum) for u in winds]
        assert np.all(np.diff(hs) > 0) and np.all(np.diff(lam) > 0), spectrum
    # Fully developed sea: Hs = 0.21 U^2 / g (8.6 m at 20 m/s), peak 0.877 g / U.
    assert w.significant_height(20.0, 1.0, "PIERSON_MOSKOWITZ") == pytest.approx(8.563, rel=1e-3)
    assert w.peak_wavelength(10.0, 1.0, "PIERSON_MOSKOWITZ") == pytest.approx(83.27, rel=1e-3)
    # A short fetch gives a lower, shorter sea; a long one is capped by the developed sea.
    assert w.significant_height(10.0, 10.0) < w.significant_height(10.0, 100.0)
    assert w.significant_height(10.0, 1e6) == w.significant_height(10.0, 1.0, "PHILLIPS")
    assert w.significant_height(0.0, 100.0) == 0.0
    assert w.significant_height(8.0, 100.0) == pytest.approx(1.292, rel=1e-3)  # the default


def test_ocean_tiles_do_not_share_a_short_period():
    tiles = w.ocean_tiles(8.0, 100.0)
    a, b = (t["spatial_size"] for t in tiles)
    assert a != b and math.lcm(a, b) > 20 * max(a, b)
    assert sum(t["share"] for t in tiles) == pytest.approx(1.0)
    assert tiles[0]["turn"] != tiles[1]["turn"]


def test_whitecaps_cover_what_the_wind_says():
    assert w.whitecap_coverage(0.0, 1.0) == 0.0
    assert w.whitecap_coverage(8.0, 1.0) < w.whitecap_coverage(15.0, 1.0) < 0.3
    # Gaussian heights: the share above the threshold is the coverage.
    rng = np.random.default_rng(1)
    z = rng.normal(0.0, 0.5, 400_000)  # Hs = 2 m
    lace = rng.normal(0.0, 1.0, z.size)  # the material's noise, in sigmas
    for cov in (0.005, 0.04, 0.2):
        thr, per_sigma = w.whitecap_threshold(cov, 2.0)
        assert per_sigma == pytest.approx(2.0)  # 1 / sigma
        # White where the crest plus the lace is over the threshold, in sigmas.
        white = (z - thr) * per_sigma + w.CAP_NOISE * lace > 0.0
        assert white.mean() == pytest.approx(cov, rel=0.05)
        assert (z > thr).mean() < cov  # the lace spreads the caps: the crest alone is fewer
        bare, _ = w.whitecap_threshold(cov, 2.0, noise=0.0)
        assert (z > bare).mean() == pytest.approx(cov, rel=0.05)
    # Golden: 7.3 % at 18 m/s over Hs 5.82 m: 1.45 sigma, x sqrt(1 + 0.35^2).
    thr, per_sigma = w.whitecap_threshold(w.whitecap_coverage(18.0, 1.0), 5.82)
    assert thr == pytest.approx(2.236, abs=0.01) and per_sigma == pytest.approx(4 / 5.82)
    thr, per_sigma = w.whitecap_threshold(0.0, 2.0)  # none: far below any crest
    assert thr > 1e5 and per_sigma == 1.0


def test_spectral_concentration_tells_sine_trains_from_a_wind_sea():
    x = np.arange(64) * 6.0
    xx, yy = np.meshgrid(x, x)
    sines = sum(
        s * np.sin(2 * np.pi / length * (np.cos(a) * xx + np.sin(a) * yy))
        for a, length, s in ((0.3, 96.0, 0.6), (-0.6, 64.0, 0.3), (1.9, 48.0, 0.15))
    )
    peak, spread = w.spectral_concentration(sines)
    assert peak > 0.1 and spread < 0.03
    noise = np.random.default_rng(0).normal(size=(64, 64))
    peak, spread = w.spectral_concentration(noise)
    assert peak < 0.01 and spread > 0.5
    assert w.spectral_concentration(np.zeros((8, 8))) == (1.0, 0.0)


def _atoll(n=96, extent=960.0):
    """A ring reef (awash, 0.5 m deep) round a 12 m deep lagoon, in a 40 m deep sea, and
    a beach shelving into the open sea on one side."""
    c = (np.arange(n) + 0.5) * extent / n - extent / 2
    xx, yy = np.meshgrid(c, c)
    r = np.hypot(xx, yy)
    h = np.full((n, n), -40.0)
    h[r < 300] = -0.5  # reef flat, 60 m wide
    h[r < 240] = -12.0  # lagoon
    beach = (xx > 330) & (np.abs(yy) < 60)
    h[beach] = np.clip(-(xx[beach] - 420) * 0.2, -40.0, 3.0)
    return h, extent


def test_shelter_is_low_in_a_lagoon_and_high_on_the_open_sea_and_its_beaches():
    h, extent = _atoll()
    axis = np.linspace(-700.0, 700.0, 141).astype(np.float32)
    info = w.sea_vertex_maps(h, extent, axis)
    xx, yy = np.meshgrid(axis, axis)
    r = np.hypot(xx, yy).ravel()
    lagoon = r < 200
    open_sea = (r > 360) & (r < 450) & (np.abs(yy.ravel()) > 120)
    assert info["shelter"][lagoon].max() < 0.05
    assert info["shelter"][open_sea].min() > 0.95
    assert info["depth"][lagoon].mean() == pytest.approx(12.0, abs=0.5)
    # The beach's shallows (0-2 m deep, facing the open sea) stay exposed: waves break there.
    shallows = (info["depth"] > 0.2) & (info["depth"] < 2.0) & (xx.ravel() > 400)
    assert shallows.any() and info["shelter"][shallows].mean() > 0.5
    # Beyond the map: its border's depth and deeper, fully open.
    outside = (np.abs(xx.ravel()) > 600) & (np.abs(yy.ravel()) > 120)
    assert np.all(info["depth"][outside] >= 40.0 + 0.1 * (600 - 480) - 1e-3)
    assert np.all(info["shelter"][outside] > 0.99)
    assert info["spacing"].min() == pytest.approx(10.0, rel=1e-3)
    # Towards the grid's border every wave fades, smoothly (no step a camera would see).
    edge = info["edge"].reshape(141, 141)[70]
    assert edge[70] == 1.0 and edge[0] == 0.0
    assert np.all(np.diff(edge[:71]) >= 0.0) and np.abs(np.diff(edge)).max() < 0.1


def test_project_puts_the_look_point_in_the_middle():
    pos = np.array([0.0, -100.0, 0.0])
    rot = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # looks along +Y
    x, y, d = gimbal.project(np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 10.0]]), pos, rot, 1.0, 0.5)
    assert x[0] == pytest.approx(0) and y[0] == pytest.approx(0) and d[0] == pytest.approx(100)
    assert x[1] == pytest.approx(0.1 / math.tan(0.5)) and y[1] == pytest.approx(
        0.1 / math.tan(0.25)
    )


def test_gimbal_site_is_on_the_land_in_front_of_the_skyline():
    maps = terrain.generate_terrain(terrain.TerrainParams(size=64, seed=3))
    b = staging.island_bounds(maps)
    fov_x, fov_y = 0.95, 0.56
    f = staging.frame_island(b, fov_x, fov_y, 15.0, 0.0)
    p = gimbal.HierarchyParams()
    reach = gimbal.gimbal_reach(gimbal.gimbal_nodes(p, b, maps))
    site = gimbal.gimbal_site(maps, b, reach, f.position, f.rotation, fov_x, fov_y)
    assert site is not None
    cx, cy, _ = gimbal.project(np.array([site]), f.position, f.rotation, fov_x, fov_y)
    assert -0.9 < cy[0] < 0.9 and abs(abs(cx[0]) - 1 / 3) < 0.25
    # It stands on land (its footprint's highest ground under it) ...
    n, cell = maps.heights.shape[0], maps.cell_size
    ix = int(round((site[0] + maps.params.extent / 2) / cell))
    iy = int(round((site[1] + maps.params.extent / 2) / cell))
    assert maps.land[iy, ix] > 0.5 and site[2] >= maps.heights[iy, ix] + reach
    # ... and the island rises behind its top: some land projects above the gimbal's top.
    iy_l, ix_l = np.nonzero(maps.land > 0.5)
    pts = np.stack(
        [
            ix_l * cell - maps.params.extent / 2,
            iy_l * cell - maps.params.extent / 2,
            maps.heights[iy_l, ix_l],
        ],
        -1,
    )
    lx, ly, _ = gimbal.project(pts, f.position, f.rotation, fov_x, fov_y)
    column = np.abs(lx - cx[0]) < 0.02
    assert ly[column].max() > cy[0]
    # Keeping away from a point (the lighthouse) moves it.
    other = gimbal.gimbal_site(maps, b, reach, f.position, f.rotation, fov_x, fov_y, site[:2])
    assert other is None or math.dist(other[:2], site[:2]) > 2 * reach
    assert n == 64


def test_waves_keep_their_frequency_and_shorten_in_shallow_water():
    k0 = 2 * math.pi / 52.0
    depth = np.array([1000.0, 20.0, 5.0, 1.0])
    k = w.local_wavenumber(depth, k0)
    # k tanh(k h) = k0 holds, deep water is deep, shallow water is sqrt(g h) fast.
    np.testing.assert_allclose(k * np.tanh(k * depth), k0, rtol=1e-6)
    assert k[0] == pytest.approx(k0) and np.all(np.diff(k) > 0)
    omega = math.sqrt(w.GRAVITY * k0)
    assert omega / k[3] == pytest.approx(math.sqrt(w.GRAVITY * 1.0), rel=0.05)
    np.testing.assert_allclose(k, [0.120830, 0.122634, 0.172942, 0.354764], rtol=1e-5)


def test_refracted_phase_is_a_plane_wave_in_deep_water_and_turns_over_a_slope():
    x = np.arange(64) * 10.0
    k0 = 2 * math.pi / 60.0
    a = math.radians(30.0)
    deep = w.refracted_phase(np.full((64, 64), 500.0), x, x, k0, a)
    plane = k0 * (math.cos(a) * x[None, :] + math.sin(a) * x[:, None])
    np.testing.assert_allclose(deep, plane, atol=1e-6)
    # A beach shoaling along +x (depth 30 m to 1 m): waves coming in at 60 deg from its
    # normal shorten and turn towards it (Snell: sin(theta) k is constant along y).
    a = math.radians(60.0)
    slope = np.repeat(np.linspace(30.0, 1.0, 64)[None, :], 64, axis=0)
    phi = w.refracted_phase(slope, x, x, k0, a)
    gy, gx = np.gradient(phi, x, x)
    k = w.local_wavenumber(slope, k0)
    mid = slice(20, 44)
    np.testing.assert_allclose(np.hypot(gx, gy)[mid, 4:-4], k[mid, 4:-4], rtol=0.05)
    np.testing.assert_allclose(gy[28:44, 4:40], k0 * math.sin(a), rtol=0.05)  # Snell
    turn = np.degrees(np.arctan2(gy, gx))[32]
    assert turn[2] > 55.0 and turn[-3] < 25.0  # from 60 deg offshore to < 25 at 1 m
    # Land blocks: its cells keep the plane wave's phase, the water behind is reached.
    wall = np.full((64, 64), 40.0)
    wall[20:44, 30:34] = 0.0
    phi = w.refracted_phase(wall, x, x, k0, 0.0)
    assert np.all(np.isfinite(phi)) and phi[32, 40] > k0 * x[40] + 0.1  # wrapped: later


def test_sea_phase_fills_the_window_and_fades_out():
    h, extent = _atoll()
    axis = np.linspace(-1500.0, 1500.0, 151).astype(np.float32)
    info = w.sea_vertex_maps(h, extent, axis)
    phase, window = w.sea_phase(info["depth"], axis, extent, 60.0, 0.0)
    window = window.reshape(151, 151)
    assert window[75, 75] == 1.0 and window[0, 0] == 0.0 and window[75, 0] == 0.0
    # Outside the window the plane wave; over the deep sea inside it, the same wave.
    k0 = 2 * math.pi / 60.0
    phase = phase.reshape(151, 151)
    assert phase[75, 0] == pytest.approx(k0 * axis[0], rel=1e-5)
    inside = np.abs(axis) < 0.5 * w.SWELL_WINDOW * extent
    assert np.isfinite(phase).all() and np.abs(np.diff(phase[75, inside])).max() < 2.0


def test_wave_gains_follow_depth_shelter_and_grid():
    depth = np.array([100.0, 100.0, 100.0, 4.0, 0.5, 4.0, 0.0])
    shelter = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    spacing = np.array([5.0, 5.0, 16.0, 5.0, 5.0, 5.0, 5.0])
    edge = np.array([1.0, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0])
    window = np.ones(7)
    k = 2 * math.pi / 52.0
    g = w.wave_gains(depth, shelter, spacing, edge, window, k, 1.3)
    # Deep open water at full gain; the grid's edge and a coarse grid fade it.
    assert g["gain"][0] == pytest.approx(1.0, abs=1e-4) and g["gain"][1] == pytest.approx(
        0.5, abs=1e-4
    )
    # 3.25 vertices per wavelength: between full (4) and none (2.5), linear in spacing.
    assert g["gain"][2] == pytest.approx(0.61538, rel=1e-4) == g["fade"][2]
    # Shallow water: shoaling tanh(k d / 2), at most 0.78 d / Hs; calm where sheltered.
    assert g["gain"][3] == pytest.approx(math.tanh(k * 2.0), rel=1e-5)
    assert g["gain"][4] == pytest.approx(min(math.tanh(k * 0.25), 0.78 * 0.5 / 1.3), rel=1e-5)
    assert g["gain"][5] == 0.0 and g["gain"][6] == 0.0
    # The swell is all of the waves in shallow water, none in deep; surf only near shore.
    assert g["swell"][0] == 0.0 and g["swell"][3] == 1.0
    # The surf zone: shallower than 0.1 peak wavelengths (5.2 m; 1.6 Hs + 0.3 m is
    # 2.38 m), all of it from 0.4 of that, on the open sea's side.
    assert g["surf"][0] == g["surf"][5] == 0.0 and g["surf"][4] == 1.0
    assert g["surf"][3] == pytest.approx(0.33, abs=1e-3)
    assert w.wave_gains(depth, shelter, spacing, edge, window, k, 0.0)["surf"].max() == 0.0


def test_far_waves_match_the_grid_and_fade_before_a_pixel_aliases_them():
    """The far bump: as long as the peak wave (its noise's first octave), drifting along
    the wind at the peak's phase speed, as steep as the grid's waves where they start to
    fade (more octaves drawn on a finer grid: steeper), gone before a pixel spans half a
    wavelength; a calm sea has none."""
    hs, lam = w.significant_height(18.0, 400.0), w.peak_wavelength(18.0, 400.0)
    far = w.far_waves(hs, lam, math.radians(30.0), 20.8)
    assert far["size"][0] * w.FAR_NOISE_UNITS == pytest.approx(lam)
    assert far["size"][1] == pytest.approx(w.FAR_CREST * far["size"][0])
    speed = math.hypot(*far["velocity"])
    assert speed == pytest.approx(math.sqrt(9.81 * lam / (2 * math.pi)))
    assert math.degrees(math.atan2(far["velocity"][1], far["velocity"][0])) == pytest.approx(30.0)
    slope = far["distance"] * w.FAR_NOISE_SLOPE / far["size"][0]
    # Golden: 0.47 Hs k_p (the cap) at 18 m/s over 400 km.
    assert slope == pytest.approx(0.0760, abs=5e-4)
    default = w.far_waves(w.significant_height(8.0, 100.0), w.peak_wavelength(8.0, 100.0), 0, 20.8)
    slope8 = default["distance"] * w.FAR_NOISE_SLOPE / default["size"][0]
    assert slope8 == pytest.approx(0.0238, abs=5e-4)  # 0.154 Hs k_p: 2.5 vertices a wave
    finer = w.far_waves(w.significant_height(8.0, 100.0), w.peak_wavelength(8.0, 100.0), 0, 10.0)
    assert finer["distance"] > default["distance"]
    lo, hi = far["resolved"]
    assert lo < hi and hi * w.PIXEL_ANGLE < 0.5 * lam
    assert w.far_waves(0.0, lam, 0.0, 20.8)["distance"] == 0.0
    for bad in ({"wavelength": 0.0}, {"spacing": -1.0}):
        args = {"height": hs, "wavelength": lam, "direction": 0.0, "spacing": 20.8, **bad}
        with pytest.raises(ValueError, match=next(iter(bad))):
            w.far_waves(**args)


def test_sea_grid_is_the_sea_builders_maps_in_one_call():
    # What the sea's builder writes on its mesh, step by step, and what the command line's
    # worker computes at once for it: the same arrays.
    h, extent = _atoll()
    params = w.WaterParams(resolution=64, wind_speed=12.0, wind_direction=30.0)
    coast = np.where(h > 0, 10.0, -10.0)
    grid = w.sea_grid(h, coast, extent, params)
    axis = w.sea_axis(64, extent)
    assert axis[0] == -w.SEA_SCALE * extent and np.all(np.diff(axis) > 0)
    info = w.sea_vertex_maps(h, extent, axis, coast)
    lam, hs = w.sea_wave(params)
    assert hs == w.significant_height(12.0, params.fetch, params.spectrum)
    assert lam == max(w.peak_wavelength(12.0, params.fetch), min(x[1] for x in w.WAVES))
    phase, window = w.sea_phase(info["depth"], axis, extent, lam, math.radians(30.0))
    gains = w.wave_gains(
        info["depth"],
        info["shelter"],
        info["spacing"],
        info["edge"],
        window,
        2 * math.pi / lam,
        hs,
    )
    steps = {**info, "phase": phase, "window": window, **gains}
    del steps["shore"]
    assert sorted(grid) == sorted(steps)
    for name, values in steps.items():
        assert grid[name].dtype == np.float32 and grid[name].shape == (64 * 64,), name
        np.testing.assert_array_equal(grid[name], values, err_msg=name)
    # The wind's direction turns the swell's phase.
    turned = w.sea_grid(
        h, coast, extent, w.WaterParams(resolution=64, wind_speed=12.0, wind_direction=120.0)
    )
    assert not np.array_equal(turned["phase"], grid["phase"])
    # A calm sea is drawn for the shortest detail wave, with no surf.
    calm = w.sea_grid(h, coast, extent, w.WaterParams(resolution=64, wind_speed=0.0))
    assert w.sea_wave(w.WaterParams(wind_speed=0.0)) == (min(x[1] for x in w.WAVES), 0.0)
    assert calm["surf"].max() == 0.0
