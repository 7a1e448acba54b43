"""Placement from the terrain (camera framing, coast flight, gimbal, loops) and scatter, no bpy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from chance_island_addon.core import gimbal, plants, scatter, staging
from chance_island_addon.core.frustum import Frustum, aabbs_in_any, spheres_in_any
from chance_island_addon.core.terrain import TerrainParams, generate_terrain


@pytest.fixture(scope="module")
def maps():
    return generate_terrain(TerrainParams(size=96, seed=4))


def _bbox_corners(b: staging.IslandBounds) -> np.ndarray:
    hx, hy = b.half
    return np.array(
        [
            [b.centre[0] + sx * hx, b.centre[1] + sy * hy, z]
            for sx in (-1, 1)
            for sy in (-1, 1)
            for z in (0.0, b.top)
        ]
    )


def _frustum(fr: staging.Framing, fov_y: float, aspect: float, scale: float = 1.0) -> Frustum:
    d = fr.distance
    return Frustum.from_camera(
        fr.position, fr.look, fr.rotation[:, 1], fov_y * scale, aspect, d / 100, d * 10
    )


FOV_X = math.radians(54.4)
ASPECT = 16 / 9
FOV_Y = 2 * math.atan(math.tan(FOV_X / 2) / ASPECT)


@pytest.mark.parametrize("extent", [200.0, 1000.0, 5000.0])
@pytest.mark.parametrize(
    "elevation,azimuth", [(14.0, 0.0), (8.0, 45.0), (30.0, 0.0), (55.0, 120.0), (12.0, -90.0)]
)
def test_frame_island_fits_the_land_box_at_any_size(extent, elevation, azimuth):
    m = generate_terrain(TerrainParams(size=64, seed=2, extent=extent, height_scale=extent / 8))
    b = staging.island_bounds(m)
    fr = staging.frame_island(b, FOV_X, FOV_Y, elevation, azimuth, fill=0.9)
    corners = _bbox_corners(b)
    assert _frustum(fr, FOV_Y, ASPECT).contains_points(corners).all()
    # Tight: a slightly narrower lens would cut a corner (the distance is the smallest).
    assert not _frustum(fr, FOV_Y, ASPECT, 0.85).contains_points(corners).all()
    # Elevation as asked (seen from the pivot), and a level camera (no roll).
    d = fr.position - fr.pivot
    assert math.degrees(math.asin(d[2] / np.linalg.norm(d))) == pytest.approx(elevation)
    assert abs(fr.rotation[2, 0]) < 1e-9  # the right axis is horizontal


def _horizon_row(fr: staging.Framing, fov_y: float) -> float:
    """Fraction of the height from the top where a far horizontal ray lands (camera maths)."""
    right, up, look = fr.rotation[:, 0], fr.rotation[:, 1], fr.look
    horizontal = np.array([look[0], look[1], 0.0]) / np.hypot(look[0], look[1])
    far = fr.position + 1e7 * horizontal  # a point on the horizon straight ahead
    rel = far - fr.position
    y = (rel @ up) / (rel @ look) / math.tan(fov_y / 2)
    assert abs(rel @ right) < 1e-6 * np.linalg.norm(rel)
    return (1.0 - y) / 2.0


@pytest.mark.parametrize("orbit", [False, True])
@pytest.mark.parametrize("seed,extent", [(1, 1000.0), (5, 3000.0), (9, 400.0)])
def test_default_camera_shows_the_island_under_the_sky(seed, extent, orbit):
    """Sky 15-60 % of the frame above the horizon, the whole island below it, any size."""
    m = generate_terrain(TerrainParams(size=96, seed=seed, extent=extent))
    b = staging.island_bounds(m)
    p = staging.CameraParams()
    fr = staging.frame_island(b, FOV_X, FOV_Y, p.elevation, p.azimuth, sky=p.sky, orbit=orbit)
    sky = _horizon_row(fr, FOV_Y)
    assert sky == pytest.approx(staging.sky_fraction(fr.pitch, FOV_Y))
    assert 0.15 <= sky <= 0.6
    assert sky <= p.sky + 1e-9  # a tall island may pitch the camera down, never up
    if not orbit and seed == 1:
        assert sky == pytest.approx(p.sky, abs=1e-9)  # the horizon where it was asked
    corners = _bbox_corners(b)
    if orbit:
        # Every heading of the orbit (the rig turns the camera about the pivot).
        for turn in np.linspace(0, 2 * np.pi, 12, endpoint=False):
            c, s = math.cos(turn), math.sin(turn)
            rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
            pos = fr.pivot + rz @ (fr.position - fr.pivot)
            turned = staging.Framing(pos, rz @ fr.rotation, fr.pivot, fr.distance, fr.pitch)
            assert _frustum(turned, FOV_Y, ASPECT).contains_points(corners).all()
    else:
        assert _frustum(fr, FOV_Y, ASPECT).contains_points(corners).all()
    # The land's box stays below the horizon's row except its peaks' tops (a landscape).
    low = corners[corners[:, 2] == 0.0]
    rel = low - fr.position
    rows = (1 - (rel @ fr.rotation[:, 1]) / (rel @ fr.look) / math.tan(FOV_Y / 2)) / 2
    assert (rows > sky).all()


def test_high_elevation_looks_down_and_sky_setting_moves_the_horizon():
    m = generate_terrain(TerrainParams(size=64, seed=2))
    b = staging.island_bounds(m)
    high = staging.frame_island(b, FOV_X, FOV_Y, 60.0, 0.0)
    assert high.pitch > math.radians(40)  # no horizon can hold the island: look down
    a = staging.frame_island(b, FOV_X, FOV_Y, 10.0, 0.0, sky=0.2)
    c = staging.frame_island(b, FOV_X, FOV_Y, 10.0, 0.0, sky=0.45)
    assert _horizon_row(a, FOV_Y) == pytest.approx(0.2)
    assert _horizon_row(c, FOV_Y) == pytest.approx(0.45)


def test_framing_scales_with_the_map(maps):
    # Every length parameter three times as large: the same island, three times the size.
    big = generate_terrain(
        TerrainParams(
            size=96,
            seed=4,
            extent=3000.0,
            height_scale=360.0,
            beach_width=60.0,
            cliff_height=30.0,
            shelf_width=450.0,
            sea_depth=120.0,
        )
    )
    args = (math.radians(50), math.radians(30), 30.0, 0.0)
    d1 = staging.frame_island(staging.island_bounds(maps), *args).distance
    d3 = staging.frame_island(staging.island_bounds(big), *args).distance
    assert d3 == pytest.approx(3.0 * d1, rel=1e-6)


def test_look_rotation_is_a_blender_camera_basis():
    pos, target = np.array([10.0, -50.0, 30.0]), np.array([0.0, 0.0, 5.0])
    r = staging.look_rotation(pos, target)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    look = (target - pos) / np.linalg.norm(target - pos)
    np.testing.assert_allclose(-r[:, 2], look)  # camera looks along local -Z
    assert r[2, 1] > 0  # local +Y is up-ish
    assert abs(r[2, 0]) < 1e-12  # no roll: right stays horizontal


def test_coast_path_stays_out_at_sea_and_closes(maps):
    b = staging.island_bounds(maps)
    pos, targets = staging.coast_path(maps, b, 96, offset=0.05, altitude=0.1)
    land = scatter.sample_grid(maps, maps.land, pos[:, :2])
    assert (land < 0.01).all()
    # Counter-clockwise once round the centre.
    ang = np.unwrap(np.arctan2(pos[:, 1] - b.centre[1], pos[:, 0] - b.centre[0]))
    assert np.all(np.diff(ang) > 0)
    assert ang[-1] - ang[0] == pytest.approx(2 * np.pi * 95 / 96, abs=1e-9)
    np.testing.assert_allclose(pos[:, 2], 0.1 * b.radius)
    # Each target is ahead of the camera and nearer the centre.
    assert np.all(
        np.linalg.norm(targets[:, :2] - b.centre[:2], axis=1)
        < np.linalg.norm(pos[:, :2] - b.centre[:2], axis=1)
    )


def test_coast_radii_never_inside_the_coast(maps):
    b = staging.island_bounds(maps)
    radii = staging.coast_radii(maps, b, bins=72)
    iy, ix = np.nonzero(maps.land > 0.5)
    xy = staging.cell_positions(maps, iy, ix) - b.centre[:2]
    k = np.round(np.mod(np.arctan2(xy[:, 1], xy[:, 0]), 2 * np.pi) / (2 * np.pi) * 72) % 72
    assert np.all(np.hypot(xy[:, 0], xy[:, 1]) <= radii[k.astype(int)] + 1e-6)


def test_channels_loop_and_match_their_expression(maps):
    b = staging.island_bounds(maps)
    nodes = gimbal.gimbal_nodes(gimbal.HierarchyParams(rings=4), b, maps)
    channels = [c for n in nodes for c in n.channels]
    assert channels
    fs, fe = 1, 240
    for c in channels:
        for frame in (1, 17, 240, 241):
            env = {"frame": frame, "fs": fs, "fe": fe, "pi": math.pi, "sin": math.sin}
            got = eval(c.expression(), env)  # noqa: S307 - our own expression
            assert got == pytest.approx(float(c.value(staging.loop_phase(frame, fs, fe))))
        start, after = c.value(0.0), c.value(1.0)
        if c.wave == "linear":
            assert math.remainder(after - start, 2 * math.pi) == pytest.approx(0, abs=1e-9)
        else:
            assert after == pytest.approx(start)


def test_gimbal_uses_all_three_axes_and_sits_above_the_peaks(maps):
    b = staging.island_bounds(maps)
    p = gimbal.HierarchyParams()
    nodes = gimbal.gimbal_nodes(p, b, maps)
    rings = [n for n in nodes if n.kind == "ring"]
    assert len(rings) == 3
    assert {c.index for n in rings for c in n.channels} == {0, 1, 2}
    # Each ring is the child of the previous one.
    assert [n.parent for n in rings] == ["Gimbal", "Ring 1", "Ring 2"]
    root = nodes[0]
    assert root.location[2] - rings[0].radius > maps.heights.max()
    assert rings[0].radius == pytest.approx(p.size * b.radius)
    spheres = [n for n in nodes if n.kind == "sphere"]
    assert len(spheres) == 7 and all(c.path == "scale" for n in spheres for c in n.channels)


def test_lighthouse_on_the_coast_facing_the_camera(maps):
    b = staging.island_bounds(maps)
    toward = b.centre + np.array([0.0, -5000.0, 0.0])
    pos, out = gimbal.lighthouse_site(maps, b, toward)
    assert pos[1] < b.centre[1]  # the southern shore, towards the camera
    assert scatter.sample_grid(maps, maps.land, pos[None, :2])[0] > 0.5
    assert np.linalg.norm(out) == pytest.approx(1.0)


def test_scatter_is_deterministic_masked_and_scales_with_density(maps):
    p = scatter.ScatterParams(density=2.0)
    a = scatter.scatter_points(maps, p, 7)
    b = scatter.scatter_points(maps, p, 7)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert len(a) > 100 and set(np.unique(a.kind)) == set(range(len(scatter.KINDS)))
    # Only on land, set into the terrain surface (by at most the instance's size).
    assert (scatter.sample_grid(maps, maps.land, a.positions[:, :2]) > 0.99).all()
    ground = scatter.sample_grid(maps, maps.heights, a.positions[:, :2])
    assert np.all(a.positions[:, 2] <= ground) and np.all(a.positions[:, 2] > ground - a.scale)
    # Rocks on steep or high ground or by the shore; vegetation below the high ground.
    top = maps.heights.max()
    slope = scatter.sample_grid(maps, maps.slope, a.positions[:, :2])
    coast = scatter.sample_grid(maps, maps.coast_distance, a.positions[:, :2])
    rocks = a.kind == 0
    beach = maps.params.beach_width
    assert np.all(
        (slope[rocks] > np.tan(np.radians(22)))
        | (ground[rocks] > 0.55 * top)
        | (coast[rocks] < 1.5 * beach)
    )
    assert np.all(ground[a.kind == scatter.KINDS.index("bush")] < 0.7 * top)
    half = scatter.scatter_points(maps, scatter.ScatterParams(density=1.0), 7)
    assert len(half) / len(a) == pytest.approx(0.5, rel=0.15)
    assert len(scatter.scatter_points(maps, scatter.ScatterParams(density=0.0), 7)) == 0


def test_prototype_meshes_fit_the_unit_sphere():
    for kind in scatter.KINDS:
        for variant in range(scatter.VARIANTS):
            for standin in (False, True):
                m = plants.prototype(kind, variant, standin)
                assert np.linalg.norm(m.verts, axis=1).max() == pytest.approx(1.0)
                assert m.faces.min() >= 0 and m.faces.max() < len(m.verts)
                assert len(m.slots) == len(m.faces)


def _random_frustum(rng) -> Frustum:
    pos = rng.normal(size=3) * 10
    return Frustum.from_camera(pos, rng.normal(size=3), [0, 0, 1], 0.8, 1.5, 0.5, 40.0)


def test_spheres_in_any_is_the_union_over_frames():
    rng = np.random.default_rng(3)
    frusta = [_random_frustum(rng) for _ in range(5)]
    c = rng.normal(size=(3000, 3)) * 25
    r = rng.random(3000) * 2
    expected = np.zeros(3000, bool)
    for f in frusta:
        expected |= f.intersects_spheres(c, r)
    got = spheres_in_any(frusta, c, r, chunk=700)
    np.testing.assert_array_equal(got, expected)
    assert 0 < got.sum() < 3000


def test_aabbs_in_any_per_frame_boxes():
    rng = np.random.default_rng(4)
    frusta = [_random_frustum(rng) for _ in range(3)]
    lo = rng.normal(size=(3, 50, 3)) * 20
    hi = lo + rng.random((3, 50, 3)) * 3
    expected = np.zeros(50, bool)
    for i, f in enumerate(frusta):
        expected |= f.intersects_aabbs(lo[i], hi[i])
    np.testing.assert_array_equal(aabbs_in_any(frusta, lo, hi), expected)


def test_expanded_frustum_moves_every_plane_out_by_the_margin():
    f = Frustum.from_camera([0, 0, 0], [0, 1, 0], [0, 0, 1], 0.9, 1.6, 1.0, 100.0)
    g = f.expanded(2.5)
    rng = np.random.default_rng(5)
    p = rng.normal(size=(500, 3)) * 50
    np.testing.assert_allclose(g.signed_distances(p), f.signed_distances(p) + 2.5)
    with pytest.raises(ValueError, match="margin"):
        f.expanded(-1.0)


def test_camera_params_validate():
    with pytest.raises(ValueError, match="move"):
        staging.CameraParams(move="dolly")
    with pytest.raises(ValueError, match="elevation"):
        staging.CameraParams(elevation=90.0)
    with pytest.raises(ValueError, match="rings"):
        gimbal.HierarchyParams(rings=2)
    with pytest.raises(ValueError, match="density"):
        scatter.ScatterParams(density=-1.0)


@pytest.mark.parametrize("azimuth", [0.0, 75.0, 200.0])
def test_frame_land_holds_every_land_point_under_the_horizon(maps, azimuth):
    """The still shot: every land point inside the frame and below the horizon, the
    horizon where ``sky`` puts it, and tighter than the box-fitted framing."""
    b = staging.island_bounds(maps)
    pts = staging.land_points(maps, b)
    fr = staging.frame_land(pts, b, FOV_X, FOV_Y, 14.0, azimuth, sky=0.3)
    x, y, depth = gimbal.project(pts, fr.position, fr.rotation, FOV_X, FOV_Y)
    assert (depth > 0).all() and (np.abs(x) <= 0.96 + 1e-6).all()
    horizon = math.tan(fr.pitch) / math.tan(FOV_Y / 2)
    assert (y < horizon).all() and (y >= -0.96 - 1e-6).all()
    assert staging.sky_fraction(fr.pitch, FOV_Y) == pytest.approx(0.3, abs=1e-6)
    # The land fills the width (within a few per cent at one side or the other).
    assert max(x.max(), -x.min()) > 0.9
    old = staging.frame_island(b, FOV_X, FOV_Y, 14.0, azimuth, sky=0.3)
    fit = staging.frame_share(pts, fr, FOV_X, FOV_Y)
    # 1.28-1.4x the box-fitted framing's share on this island.
    assert fit > 1.25 * staging.frame_share(pts, old, FOV_X, FOV_Y)


@pytest.mark.parametrize("hour", [7.0, 12.0, 18.4, 23.0])
def test_facing_the_sun_puts_it_behind_the_camera(maps, hour):
    """With Facing Sun Behind the camera stands on the sun's side (the moon's by night):
    the island-to-camera direction within ``sun_angle`` of the light's."""
    from chance_island_addon.core import sky

    sky_p = sky.SkyParams(time_of_day=hour)
    cam = staging.CameraParams()
    b = staging.island_bounds(maps)
    pts = staging.land_points(maps, b)
    fr, az = staging.frame_land_facing_sun(pts, b, FOV_X, FOV_Y, cam, sky_p)
    light = sky.sun_vector(hour, sky_p.latitude, sky_p.sun_heading)
    if light[2] < 0:
        light = -light
    # The azimuth turns 0.2-1 sun_angle from the light's side: light over a shoulder
    # (straight from behind it is flat and shows no relief).
    turn = abs((az - staging.sun_side_azimuth(sky_p) + 180.0) % 360.0 - 180.0)
    assert 0.2 * cam.sun_angle - 1e-6 <= turn <= cam.sun_angle + 1e-6
    # Where the camera stands (shifted across its view to fit the land): the sun's side.
    out = fr.position[:2] - b.centre[:2]
    cos = light[:2] @ out / (np.linalg.norm(light[:2]) * np.linalg.norm(out))
    assert cos >= math.cos(math.radians(cam.sun_angle + 15.0)), cos
    fixed = staging.CameraParams(facing="azimuth", azimuth=33.0)
    assert staging.shot_azimuth(fixed, sky_p) == 33.0


def test_camera_targets_parse_and_resolve(maps):
    assert staging.parse_target(" Centre ") == "centre"
    assert staging.parse_target("peak") == "peak"
    assert staging.parse_target("1, -2.5, 30") == (1.0, -2.5, 30.0)
    for bad in ("summit", "1,2", "1,2,nan", ""):
        with pytest.raises(ValueError, match="target"):
            staging.CameraParams(target=bad)
    peak = staging.target_point("peak", maps)
    assert peak[2] == pytest.approx(maps.heights.max())
    assert staging.target_point("centre", maps) is None


def test_explicit_azimuth_sets_the_facing():
    from chance_island_addon.core.island import IslandParams

    assert IslandParams.from_values({}).camera.facing == "sun"
    assert IslandParams.from_values({"camera": {"azimuth": 10.0}}).camera.facing == "azimuth"
    both = {"camera": {"azimuth": 10.0, "facing": "sun"}}
    assert IslandParams.from_values(both).camera.facing == "sun"
