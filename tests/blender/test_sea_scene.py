"""The wind sea on the evaluated sea mesh: its spectrum, its height against the wind, and
the water's depth (shelf and lagoon), after the Ocean modifiers and CI Sea Waves."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from evaluated import sea_attributes  # noqa: E402
from islands import small_island  # noqa: E402

from chance_island_addon.core import water as core_water  # noqa: E402
from chance_island_addon.core.terrain import generate_terrain  # noqa: E402
from chance_island_addon.scene import collections  # noqa: E402
from chance_island_addon.scene import water as water_scene  # noqa: E402

PATCH = 400.0


def island(scene, terrain=None, **water):
    return small_island(scene, frame_start=False, terrain=terrain or {}, water=water).params


def sea_state(scene, frame):
    """Evaluated sea vertices at ``frame``: positions and the CI attributes, by name."""
    names = ("position", "ci_rest", "ci_depth", "ci_shelter", "ci_wave_gain", "ci_spacing")
    return sea_attributes(scene, frame, names)


def patch_heights(scene, params, frame, centre, open_sea=True):
    """Sea heights on a regular ``PATCH`` m square about ``centre`` (x, y), resampled from
    the sea grid's vertices (a tensor grid: separable interpolation) at its spacing there."""
    s = sea_state(scene, frame)
    n = params.water.resolution
    axis = water_scene.sea_axis(n, params.terrain.extent).astype(float)
    z = s["position"][:, 2].reshape(n, n)  # [iy, ix]
    inside = np.abs(axis - centre[0]) <= PATCH / 2
    spacing = float(np.diff(axis[inside]).max())
    m = int(PATCH / spacing)
    gx = centre[0] + (np.arange(m) - m / 2) * (PATCH / m)
    gy = centre[1] + (np.arange(m) - m / 2) * (PATCH / m)
    rows = np.array([np.interp(gx, axis, z[i]) for i in range(n)])  # [iy, m]
    grid = np.array([np.interp(gy, axis, rows[:, j]) for j in range(m)]).T  # [my, mx]
    if open_sea:
        # The patch must be open sea at full wave gain (else it measures the coast).
        gain = s["ci_wave_gain"].reshape(n, n)
        sel = np.ix_(np.abs(axis - centre[1]) <= PATCH / 2, inside)
        assert gain[sel].min() > 0.8, gain[sel].min()
    return grid


def patch_significant_height(scene, params, frame, centre) -> tuple[float, float]:
    """4 sigma of the sea's vertex heights on the ``PATCH`` m square about ``centre``
    (area-weighted: the grid's spacing grows outwards), and the rms wave gain there.

    The vertices, not a resampling: the Ocean modifiers evaluate the sea exactly there,
    and interpolating between them (``patch_heights``) removes a quarter of the variance
    of waves a few spacings long (Hs read 0.68-0.79 of the law through it, 0.96-1.11 at
    the vertices)."""
    s = sea_state(scene, frame)
    n = params.water.resolution
    axis = water_scene.sea_axis(n, params.terrain.extent).astype(float)
    cell = np.gradient(axis)  # the width each vertex stands for
    sx, sy = (np.abs(axis - c) <= PATCH / 2 for c in centre)
    z = s["position"][:, 2].reshape(n, n)[np.ix_(sy, sx)]  # [iy, ix]
    gain = s["ci_wave_gain"].reshape(n, n)[np.ix_(sy, sx)]
    w = np.outer(cell[sy], cell[sx])
    mean = np.average(z, weights=w)
    sigma = float(np.sqrt(np.average((z - mean) ** 2, weights=w)))
    return 4.0 * sigma, float(np.sqrt(np.average(gain**2, weights=w)))


def test_wind_sea_spectrum_is_spread_and_its_height_follows_the_wind(clean_scene):
    """A 400 m patch of open sea at two frames: no spectral bin holds more than 3 % of the
    height variance and 90 % of it needs at least 5 % of the bins (three sine trains:
    15 % and 2 %); 4 sigma follows the wind's significant height within 15 %: the law the
    sea is built for (``core.water.significant_height``), JONSWAP's fetch-limited growth
    ``g Hs / U^2 = 1.6e-3 sqrt(g F / U^2)`` at the default 100 km fetch (8 and 13 m/s),
    capped at the fully developed Pierson-Moskowitz ``Hs = 0.21 U^2 / g`` (5 m/s), times
    the patch's wave gain (0.97-0.99, open sea). The seed's sine sea alone (no wind)
    fails the spectrum check."""
    scene = clean_scene
    # A small map in a fine grid: the patch is open sea, 4+ vertices per wavelength.
    terrain = {"extent": 500.0}
    centre = (600.0, 0.0)
    params = island(scene, terrain, resolution=512)
    for frame in (1, 90):
        peak, spread = core_water.spectral_concentration(
            patch_heights(scene, params, frame, centre)
        )
        assert peak <= 0.03 and spread >= 0.05, (frame, peak, spread)
    heights = []
    water = scene.chance_island.water
    for wind in (5.0, 8.0, 13.0):
        water.wind_speed = wind  # live
        hs, gain = patch_significant_height(scene, params, 1, centre)
        assert gain > 0.9, (wind, gain)  # open sea: the law, not the coast's damping
        want = core_water.significant_height(wind, water.fetch, water.spectrum) * gain
        assert hs == pytest.approx(want, rel=0.15), (wind, hs, want)
        heights.append(hs)
    assert heights[0] < heights[1] < heights[2]
    # Broken: the seed's three sine trains at their old height, no wind sea.
    water.wind_speed = 0.0
    water.wave_height = 0.8
    z = patch_heights(scene, params, 1, centre, open_sea=False)
    peak, spread = core_water.spectral_concentration(z)
    assert peak > 0.03 or spread < 0.05, (peak, spread)


def _enclosed_water(h: np.ndarray) -> np.ndarray:
    """Water cells not connected to the map's border through water (a lagoon)."""
    water = h < 0.0
    reach = np.zeros_like(water)
    reach[0], reach[-1], reach[:, 0], reach[:, -1] = water[0], water[-1], water[:, 0], water[:, -1]
    while True:
        grown = reach.copy()
        grown[1:] |= reach[:-1]
        grown[:-1] |= reach[1:]
        grown[:, 1:] |= reach[:, :-1]
        grown[:, :-1] |= reach[:, 1:]
        grown &= water
        if np.array_equal(grown, reach):
            return water & ~reach
        reach = grown


def test_waves_are_lower_over_the_shelf_and_calm_in_the_lagoon(clean_scene):
    """Wave amplitude (RMS over four frames) on the shelf (2-10 m deep, not enclosed) is
    under 0.8 of the deep water's (over 30 m), and under 0.1 of it in an atoll's lagoon
    (water the land encloses), where the grid is fine enough for the waves (depths from
    the heightmap, not from the sea's own attributes)."""
    scene = clean_scene
    params = island(scene, {"lagoon": 0.5})
    h = generate_terrain(params.terrain).heights
    frames = [sea_state(scene, f) for f in (1, 30, 60, 90)]
    z = np.stack([f["position"][:, 2] for f in frames])
    rms = np.sqrt((z**2).mean(axis=0))
    s = frames[0]
    lam = core_water.peak_wavelength(params.water.wind_speed, params.water.fetch)
    fine = s["ci_spacing"] < lam / 5
    # The water over each vertex from the heightmap itself (nearest cell; off the map:
    # open sea), and the lagoon: water the land encloses.
    n, extent = h.shape[0], params.terrain.extent
    rest = s["ci_rest"]
    ix = np.round((rest[:, 0] + extent / 2) / extent * (n - 1)).astype(int)
    iy = np.round((rest[:, 1] + extent / 2) / extent * (n - 1)).astype(int)
    on_map = (ix >= 0) & (ix < n) & (iy >= 0) & (iy < n)
    depth = np.full(on_map.shape, np.inf)
    depth[on_map] = -h[iy[on_map], ix[on_map]]
    enclosed = np.zeros_like(on_map)
    enclosed[on_map] = _enclosed_water(h)[iy[on_map], ix[on_map]]
    lagoon = fine & enclosed & (depth > 0.3)
    deep = fine & (depth > 30.0)
    shelf = fine & (depth > 2.0) & (depth < 10.0) & ~enclosed
    assert lagoon.sum() > 10 and deep.sum() > 100 and shelf.sum() > 50
    deep_rms = rms[deep].mean()
    assert deep_rms > 0.2  # the open sea moves
    assert rms[shelf].mean() < 0.8 * deep_rms, (rms[shelf].mean(), deep_rms)
    assert rms[lagoon].mean() < 0.1 * deep_rms, (rms[lagoon].mean(), deep_rms)


def _demodulated(scene, sea, n, omega, periods=4, count=16):
    """The sea heights' complex amplitude at the angular frequency ``omega`` (rad/s): a
    Hann-windowed sum of ``count`` evaluated frames over ``periods`` periods, ``[iy, ix]``
    on the grid. A wave ``a sin(phi(x) - omega t)`` gives ``a e^(i phi)`` times a
    constant, whatever its wavelength or direction."""
    fps = scene.render.fps / scene.render.fps_base
    period = 2.0 * np.pi / omega
    z = np.zeros(n * n, complex)
    for i in range(count):
        frame = 1 + int(round(i * periods * period * fps / count))
        scene.frame_set(frame)
        ev = sea.evaluated_get(bpy.context.evaluated_depsgraph_get())
        me = ev.to_mesh()
        pos = np.empty(n * n * 3, np.float32)
        me.attributes["position"].data.foreach_get("vector", pos)
        ev.to_mesh_clear()
        weight = np.sin(np.pi * (i + 0.5) / count) ** 2
        z += weight * pos[2::3] * np.exp(1j * omega * frame / fps)
    return z.reshape(n, n)


def _wave_vectors(z, axis):
    """Local wavenumber vectors (kx, ky) of a complex field on the tensor grid, from the
    phase differences to both neighbours along each axis (exact for a plane wave at any
    grid spacing, where a finite difference of the field is not)."""
    kx, ky = np.zeros(z.shape), np.zeros(z.shape)
    step = np.diff(axis)
    fx = np.angle(z[:, 1:] * np.conj(z[:, :-1]))
    fy = np.angle(z[1:, :] * np.conj(z[:-1, :]))
    kx[:, 1:-1] = (fx[:, 1:] + fx[:, :-1]) / (step[1:] + step[:-1])[None, :]
    ky[1:-1, :] = (fy[1:] + fy[:-1]) / (step[1:] + step[:-1])[:, None]
    return kx, ky


def test_waves_shorten_and_turn_along_the_depth_contours_near_the_shore(clean_scene):
    """Over shoaling water the swell that takes over from the Ocean's sea near the coast
    keeps its frequency and shortens (omega^2 = g k tanh(k h)) and its crests turn
    towards the depth contours (refraction). Measured on the evaluated sea at the swell's
    frequency (the Ocean's own waves, which cannot refract, are switched off: what is
    measured is what the depth does to the waves): near the shore (0.5-4 m deep) the
    waves are at least 1.2x the wavenumber of those in 10-16 m of water (1.37 measured),
    and their crests lie closer to the contours (the share of the wave's slope across
    the contours: 0.55) than the crests of the deeper water would there (0.46), by 0.05.
    The same sea with the swell's phase a plane wave (no dispersion, no refraction)
    fails both (1.00; 0.46 against 0.46)."""
    scene = clean_scene
    params = island(scene)
    h = generate_terrain(params.terrain).heights
    sea = collections.find_object(scene, "sea")
    for name in water_scene.OCEANS:
        sea.modifiers[name].show_viewport = False
    n, extent = params.water.resolution, params.terrain.extent
    axis = water_scene.sea_axis(n, extent).astype(float)
    lam = max(
        core_water.peak_wavelength(params.water.wind_speed, params.water.fetch),
        min(w[1] for w in core_water.WAVES),
    )
    k0 = 2.0 * np.pi / lam
    omega = np.sqrt(core_water.GRAVITY * k0)
    # Depth and its gradient from the heightmap (nearest cell), not the sea's attributes.
    m = h.shape[0]
    xx, yy = np.meshgrid(axis, axis)
    ix = np.round((xx + extent / 2) / extent * (m - 1)).astype(int)
    iy = np.round((yy + extent / 2) / extent * (m - 1)).astype(int)
    on_map = (ix >= 0) & (ix < m) & (iy >= 0) & (iy < m)
    ix, iy = np.clip(ix, 0, m - 1), np.clip(iy, 0, m - 1)
    depth = np.where(on_map, -h[iy, ix], np.inf)
    cells = np.linspace(-extent / 2, extent / 2, m)
    gy, gx = np.gradient(-h, cells, cells)
    gx, gy = gx[iy, ix], gy[iy, ix]
    norm = np.hypot(gx, gy) + 1e-12
    ux, uy = gx / norm, gy / norm
    near = on_map & (depth > 0.5) & (depth < 4.0) & ~_enclosed_water(h)[iy, ix]
    deeper = on_map & (depth > 10.0) & (depth < 16.0)
    assert near.sum() > 300 and deeper.sum() > 300

    def measure():
        z = _demodulated(scene, sea, n, omega)
        kx, ky = _wave_vectors(z, axis)
        k = np.hypot(kx, ky)
        weight = np.abs(z) ** 2
        mean = lambda v, sel: float((v * weight)[sel].sum() / weight[sel].sum())  # noqa: E731
        ratio = mean(k, near) / mean(k, deeper)
        across = ((kx * ux + ky * uy) / np.maximum(k, 1e-12)) ** 2
        # The deeper water's wave direction (principal axis of its wave vectors).
        tensor = np.array(
            [
                [mean(kx * kx, deeper), mean(kx * ky, deeper)],
                [mean(kx * ky, deeper), mean(ky * ky, deeper)],
            ]
        )
        d = np.linalg.eigh(tensor)[1][:, 1]
        reference = (d[0] * ux + d[1] * uy) ** 2
        return ratio, float(across[near].mean()), float(reference[near].mean())

    ratio, across, reference = measure()
    assert ratio >= 1.2, ratio  # 1.37 measured
    assert across >= reference + 0.05, (across, reference)  # 0.55 against 0.46
    # Broken: the swell's phase a plane wave along the wind.
    me = sea.data
    wind = np.radians(params.water.wind_direction)
    plane = k0 * (np.cos(wind) * xx + np.sin(wind) * yy)
    me.attributes["ci_phase"].data.foreach_set("value", plane.astype(np.float32).ravel())
    me.update()
    ratio, across, reference = measure()
    assert ratio < 1.2 and across < reference + 0.05, (ratio, across, reference)


def test_the_packed_depth_image_holds_the_islands_depths_and_follows_a_new_island(
    clean_scene, tmp_path
):

    def expected(params, shape):
        """The image the terrain mesh in the scene calls for, made without ``images``: the
        pixel at (u, v) = (x, y) / extent + 1/2 of a vertex holds its depth (row 0 south)."""
        ob = collections.find_object(clean_scene, "terrain")
        me = ob.data
        co = np.empty(len(me.vertices) * 3, np.float32)
        me.vertices.foreach_get("co", co)
        xy = co.reshape(-1, 3)[:, :2] * np.asarray(ob.matrix_world.to_scale())[:2]
        height = np.empty(len(me.vertices), np.float32)
        me.attributes["height"].data.foreach_get("value", height)
        rows, cols = shape
        extent = params.terrain.extent
        col = np.rint((xy[:, 0] / extent + 0.5) * (cols - 1)).astype(int)
        row = np.rint((xy[:, 1] / extent + 0.5) * (rows - 1)).astype(int)
        depth = np.full(shape, np.nan, np.float32)
        depth[row, col] = np.sqrt(np.clip(-height / 100.0, 0.0, 1.0))
        assert not np.isnan(depth).any()  # one vertex for every pixel
        levels = np.floor(depth * 255 + 0.5) / 255
        rgba = np.ones(shape + (4,), np.float32)
        rgba[..., :3] = levels[..., None]
        return rgba.ravel()

    def depth_node_image():
        sea = collections.find_object(clean_scene, water_scene.ROLE)
        return sea.data.materials[0].node_tree.nodes["depth_img"].image

    for seed in (3, 4):  # the second island replaces the first's image where it is used
        params = island(clean_scene, {"seed": seed})
        img = bpy.data.images[f"{collections.PREFIX}Sea Depth"]
        assert img.packed_file is not None and depth_node_image() == img
        assert sum(i.name.startswith(img.name) for i in bpy.data.images) == 1
        pixels = np.empty(len(img.pixels), np.float32)
        img.pixels.foreach_get(pixels)
        assert img.size[:] == (64, 64)  # one pixel a cell of the 64-cell islands
        np.testing.assert_allclose(pixels, expected(params, (64, 64)), atol=1e-6)
        assert np.ptp(pixels) > 0.5  # shallows and deep water
    # The saved file carries it: the same pixels without the add-on's help.
    path = str(tmp_path / "depth.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
    bpy.ops.wm.open_mainfile(filepath=path)
    img = bpy.data.images[f"{collections.PREFIX}Sea Depth"]
    again = np.empty(len(img.pixels), np.float32)
    img.pixels.foreach_get(again)
    np.testing.assert_array_equal(again, pixels)
