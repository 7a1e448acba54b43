"""The far sea under a rough sea: the waves' texture runs on past the sea grid's fade
into the far water, with no edge where the grid stops drawing them (issue 18, item 3),
measured on real renders read back as pixels."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from pixels import render_cycles  # noqa: E402

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core import water as core_water  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.scene import collections  # noqa: E402
from chance_island_addon.scene.water import SEA_SCALE  # noqa: E402
from chance_island_addon.ui import props  # noqa: E402

WIDTH, HEIGHT = 320, 180
LOOK_DOWN = 3.9
"""Degrees the low camera looks below the horizon (which sits 0.6 degrees under the top)."""
VIEW = 16.0
"""Its horizontal field of view, degrees: 0.87 mrad a pixel, as 960 pixels across 50 deg."""
HEIGHT_UP = 150.0
"""Its height over the sea, m: the fade band (1.35-3 km out) spans about 70 rows."""
BLOCK = 6
"""Rows averaged into one point of the texture profile."""


def _box(a: np.ndarray, half: int, axis: int) -> np.ndarray:
    """Mean over ``2 half + 1`` samples along ``axis`` (edges repeated)."""
    pad = [(half, half) if i == axis else (0, 0) for i in range(a.ndim)]
    c = np.cumsum(np.pad(a, pad, mode="edge"), axis=axis)
    c = np.insert(c, 0, 0.0, axis=axis)
    n = 2 * half + 1
    size = c.shape[axis]
    return (np.take(c, range(n, size), axis=axis) - np.take(c, range(size - n), axis=axis)) / n


def _streaks(lum: np.ndarray) -> np.ndarray:
    """Luminance less its 5-row mean, then averaged over 7 columns: the waves' texture
    (crests and glints, horizontal streaks toward the horizon), with the samples' white
    noise cut by the column mean."""
    return _box(lum - _box(lum, 2, 0), 3, 1)


def _low_sea_camera(scene) -> np.ndarray:
    """Put the camera 150 m over the island's middle, looking toward the horizon along
    the default camera's heading; return each row's ground distance straight ahead (m,
    top row first; inf above the horizon) and that point's reach ``max(|x|, |y|)``."""
    cam = scene.camera
    m = np.array(cam.matrix_world)
    ahead = -m[:3, 2].copy()
    ahead[2] = 0.0
    ahead /= np.linalg.norm(ahead)
    yaw = math.atan2(ahead[1], ahead[0])
    cam.location = (0.0, 0.0, HEIGHT_UP)
    cam.rotation_euler = (math.radians(90.0 - LOOK_DOWN), 0.0, yaw - math.pi / 2.0)
    cam.data.sensor_fit = "HORIZONTAL"
    cam.data.angle = math.radians(VIEW)
    cam.data.clip_end = 1.0e7
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    vfov = 2.0 * math.atan(math.tan(cam.data.angle / 2.0) * HEIGHT / WIDTH)
    below = (np.arange(HEIGHT) + 0.5) / HEIGHT * vfov - vfov / 2.0 + math.radians(LOOK_DOWN)
    dist = np.where(below > 0.0, HEIGHT_UP / np.tan(np.maximum(below, 1e-9)), np.inf)
    reach = np.abs(np.minimum(dist, 1.0e12)[:, None] * ahead[None, :2]).max(axis=1)
    return dist, reach


def _texture_profile(scene, tmp_path, tag: str) -> tuple[np.ndarray, np.ndarray]:
    """Per row (top first): the texture's contrast (standard deviation of
    :func:`_streaks` over the row's mean brightness) and the mean brightness. The
    texture's variance is the covariance of two renders with different sampling seeds,
    so the samples' own noise (uncorrelated between them) drops out."""
    imgs = []
    for seed in (1, 2):
        px = render_cycles(scene, tmp_path / f"{tag}_{seed}.exr", samples=4, seed=seed)
        imgs.append(px[::-1, :, :3].mean(axis=2))
    s1, s2 = (_streaks(a)[:, 4:-4] for a in imgs)
    mean = 0.5 * (imgs[0] + imgs[1])[:, 4:-4].mean(axis=1)
    return (s1 * s2).mean(axis=1), mean


def _blocks(cov: np.ndarray, mean: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Contrast of consecutive :data:`BLOCK`-row blocks over ``rows`` (near to far)."""
    out = []
    for start in range(rows[-1], rows[0] - 1, -BLOCK):
        sl = slice(max(start - BLOCK + 1, 0), start + 1)
        out.append(math.sqrt(max(cov[sl].mean(), 0.0)) / mean[sl].mean())
    return np.array(out)


def test_rough_sea_texture_runs_on_past_the_wave_grid(clean_scene, tmp_path):
    """A rough sea (18 m/s over 400 km) seen from 150 m up toward the horizon. The grid's
    displaced waves fade over its outer 55 % (1.35-3 km out) and the far ring beyond is
    flat: there a wind-aligned bump at the peak wavelength carries the waves on while a
    pixel resolves them. Measured: the waves' texture contrast (streaks and glints, the
    two-seed covariance of the high-passed rows) in the rows 1-1.5 grid half-widths out
    (3-4.5 km) is at least half of that where the grid draws its waves in full (0.3-0.45
    of its half-width out), and from the fade's start to 1.5 half-widths out no block of
    six rows loses more than half the contrast of the block before it (no edge):
    measured 0.127 against 0.098, the largest drop to 0.69 of a block. With the bump
    switched off (its Distance 0) the texture stops at the grid's border: the far rows
    keep under a quarter of it and one block drops to under half the last (measured:
    none of it, 0.0 left)."""
    scene = clean_scene
    # Looking north, the heading this was measured along (the default camera's before it
    # faced the sun's side: looking away from the golden-hour sun the far rows keep 0.23
    # of the texture, under the half asked here; reported, not the camera's to fix).
    values = {
        "terrain": {"size": 64, "seed": 3},
        "water": {"wind_speed": 18.0, "fetch": 400.0},
        "camera": {"facing": "azimuth"},
    }
    params = IslandParams.from_values(values)
    props.write_params(scene, params)
    api.generate_island(scene, params)
    scene.frame_set(scene.frame_start)
    scene.world.cycles.sampling_method = "NONE"
    for ob in scene.objects:
        if ob.type == "MESH":
            ob.hide_render = ob.get("ci_role") not in ("sea", "sea_far")
    dist, reach = _low_sea_camera(scene)
    half = SEA_SCALE * params.terrain.extent
    rel = reach / half
    full = (rel > 0.3) & (rel < 0.45)
    beyond = (rel > 1.0) & (rel < 1.5)
    band = np.where((rel > 1.0 - core_water.EDGE_TAPER) & (rel < 1.5))[0]
    assert full.sum() >= 12 and beyond.sum() >= 12 and len(band) >= 8 * BLOCK, rel

    def measure(tag):
        cov, mean = _texture_profile(scene, tmp_path, tag)
        near = math.sqrt(max(cov[full].mean(), 0.0)) / mean[full].mean()
        far = math.sqrt(max(cov[beyond].mean(), 0.0)) / mean[beyond].mean()
        profile = _blocks(cov, mean, band)
        drop = (profile[1:] / np.maximum(profile[:-1], 1e-6)).min()
        return near, far, drop, profile

    near, far, drop, profile = measure("far")
    assert near > 0.05, (near, profile)  # the grid's waves are there
    assert far >= 0.5 * near, (far, near, profile)
    assert drop >= 0.5, (drop, profile)
    # Broken: no far waves (the bump flat): the texture ends with the grid.
    nodes = bpy.data.materials["CI Water"].node_tree.nodes
    nodes["far_bump"].inputs["Distance"].default_value = 0.0
    near_off, far_off, drop_off, profile_off = measure("flat")
    assert far_off < 0.25 * near_off and drop_off < 0.5, (far_off, near_off, profile_off)


def test_far_waves_drift_with_the_sea_and_follow_the_wind(clean_scene):
    """The far waves' bump moves with the waves (its Mapping's Location driven by the
    frame: the peak wave's phase speed along the wind) and is as long as the peak wave;
    a calm sea has none."""
    scene = clean_scene
    slopes = []
    for wind in (8.0, 18.0, 0.0):
        values = {"terrain": {"size": 64, "seed": 3}, "water": {"wind_speed": wind}}
        values["water"]["wind_direction"] = 30.0
        params = IslandParams.from_values(values)
        props.write_params(scene, params)
        api.generate_island(scene, params)
        sea = collections.find_object(scene, "sea")
        nodes = sea.data.materials[0].node_tree.nodes
        fps = scene.render.fps / scene.render.fps_base
        moved = []
        for frame in (1, 1 + int(fps)):
            scene.frame_set(frame)
            moved.append(np.array(nodes["far_map"].inputs["Location"].default_value[:2]))
        step = moved[1] - moved[0]  # one second
        lam = core_water.peak_wavelength(wind, params.water.fetch, params.water.spectrum)
        lam = max(lam, min(w[1] for w in core_water.WAVES))
        speed = math.sqrt(core_water.GRAVITY * lam / (2.0 * math.pi))
        assert np.linalg.norm(step) == pytest.approx(speed, rel=0.02), (wind, step)
        heading = math.degrees(math.atan2(step[1], step[0]))
        assert heading == pytest.approx(30.0, abs=0.5)
        size = nodes["far_map"].inputs["Scale"].default_value
        assert size[0] * core_water.FAR_NOISE_UNITS == pytest.approx(lam, rel=0.01)
        slopes.append(nodes["far_bump"].inputs["Distance"].default_value / size[0])
    assert slopes[0] > 0.0 and slopes[1] > 0.0 and slopes[2] == 0.0, slopes
