"""Post effects, rain and minimap: tiny Cycles renders read back as pixels.

Each effect is rendered off and on; the "on" image is compared with the numpy
reference of ``core.effects`` applied to the "off" image (the unprocessed pixels), or
with the property that defines the effect. Renders are written as 32-bit EXR, so the
pixels are the compositor's linear values (no 8-bit rounding, no view transform).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from islands import small_island  # noqa: E402
from pixels import image_pixels  # noqa: E402

from chance_island_addon import api, compat  # noqa: E402
from chance_island_addon.core import effects as fx  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.core.post import EFFECT_TOGGLES, inset_layout  # noqa: E402
from chance_island_addon.scene import collections, compositor  # noqa: E402
from chance_island_addon.ui import props  # noqa: E402

BACKGROUND = (0.2, 0.3, 0.5)


def _emission(name, colour, strength=1.0):
    mat = bpy.data.materials.new(name)
    nt = mat.node_tree
    nt.nodes.clear()
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (*colour, 1.0)
    em.inputs["Strength"].default_value = strength
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(em.outputs[0], out.inputs["Surface"])
    return mat


def _plane(scene, name, location, size, mat):
    me = bpy.data.meshes.new(name)
    sx, sy = (size, size) if np.isscalar(size) else size
    sx, sy = sx / 2, sy / 2
    me.from_pydata([(-sx, -sy, 0), (sx, -sy, 0), (sx, sy, 0), (-sx, sy, 0)], [], [(0, 1, 2, 3)])
    me.materials.append(mat)
    ob = bpy.data.objects.new(name, me)
    ob.location = location
    scene.collection.objects.link(ob)
    return ob


def _cycles(scene, samples=1):
    scene.render.engine = "CYCLES"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.device = "CPU"
    scene.cycles.seed = 1
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"


def render(scene, path) -> np.ndarray:
    """Render the scene's current frame to ``path`` and return its RGBA pixels (H, W, 4)."""
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True, scene=scene.name)
    px = image_pixels(path)
    os.remove(path)
    return px.astype(float)


@pytest.fixture
def flat_scene(clean_scene):
    """Emission-only scene seen from above: background, two squares, a hot spot."""
    scene = clean_scene
    _cycles(scene)
    cam_data = bpy.data.cameras.new("TestCam")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = 8.0  # 64 px over 8 units: 8 px per unit
    cam = bpy.data.objects.new("TestCam", cam_data)
    cam.location = (0.0, 0.0, 10.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    _plane(scene, "Back", (0, 0, -1), 40.0, _emission("Back", BACKGROUND))
    _plane(scene, "Red", (-1.5, 0.0, 0.0), 2.0, _emission("Red", (0.9, 0.2, 0.1)))
    _plane(scene, "Green", (1.2, 0.8, 0.0), (1.5, 1.0), _emission("Green", (0.1, 0.8, 0.2)))
    _plane(scene, "Hot", (2.6, -2.0, 0.1), 0.5, _emission("Hot", (1.0, 1.0, 1.0), 20.0))
    return scene


def set_effects(scene, **values):
    """Set effect settings (all toggles off unless named) and rebuild the chain."""
    group = scene.chance_island.effects
    for name in EFFECT_TOGGLES:
        setattr(group, name, False)
    for key, value in values.items():
        setattr(group, key, value)
    compositor.build_compositor(scene)


def test_all_effects_off_is_the_plain_render(flat_scene, tmp_path):
    scene = flat_scene
    set_effects(scene)
    chained = render(scene, tmp_path / "chain.exr")
    scene.render.use_compositing = False
    raw = render(scene, tmp_path / "raw.exr")
    np.testing.assert_allclose(chained, raw, atol=1e-6)
    assert raw[..., :3].max() > 10.0  # the hot spot is HDR: EXR keeps it


@pytest.mark.parametrize("weights", ["BT601", "BT709"])
def test_greyscale_matches_luma_formula(flat_scene, tmp_path, weights):
    scene = flat_scene
    set_effects(scene)
    base = render(scene, tmp_path / "off.exr")
    set_effects(scene, greyscale=True, grey_weights=weights)
    grey = render(scene, tmp_path / "on.exr")
    assert np.abs(grey[..., 0] - grey[..., 1]).max() < 1e-5
    assert np.abs(grey[..., 1] - grey[..., 2]).max() < 1e-5
    np.testing.assert_allclose(grey[..., :3], fx.greyscale(base, weights)[..., :3], atol=1e-4)
    assert np.abs(grey - base).max() > 0.1  # it did something


def test_sepia_is_greyscale_plus_offset_clamped(flat_scene, tmp_path):
    scene = flat_scene
    set_effects(scene)
    base = render(scene, tmp_path / "off.exr")
    for gamma in (2.2, 1.0):  # the default, and the seed's literal form in linear light
        set_effects(scene, sepia=True, sepia_gamma=gamma)
        out = render(scene, tmp_path / "on.exr")
        np.testing.assert_allclose(out[..., :3], fx.sepia(base, gamma=gamma)[..., :3], atol=1e-4)
        assert out[..., :3].max() <= 1.0 and out[..., 2].min() >= 0.0
    # In gamma 2.2 the shadows stay dark: the seed's offset no longer lifts black to brown.
    assert fx.sepia(np.zeros((1, 1, 3)), gamma=2.2)[0, 0, 0] < 0.1


def test_bloom_brightens_next_to_hot_spot_and_leaves_dark_areas(flat_scene, tmp_path):
    scene = flat_scene
    set_effects(scene)
    base = render(scene, tmp_path / "off.exr")
    # The seed's bloom: grey bright pass, one blur of 6 px (of the 48 px height).
    seed = {"bloom_style": "seed", "bloom_cutoff": 1.0, "bloom_size": 6.0 / 48}
    set_effects(scene, bloom=True, bloom_strength=1.0, **seed)
    out = render(scene, tmp_path / "on.exr")
    hot = base[..., :3].max(axis=-1) > 1.0
    ys, xs = np.nonzero(hot)
    cy, cx = ys.mean(), xs.mean()
    yy, xx = np.mgrid[: base.shape[0], : base.shape[1]]
    dist = np.hypot(yy - cy, xx - cx)
    ring = (~hot) & (dist > 3) & (dist < 5)
    far = dist > 20
    gain = (out - base)[..., :3].mean(axis=-1)
    assert ring.any() and gain[ring].min() > 0.05
    assert np.abs(out - base)[far][:, :3].max() < 1e-4
    # The reference kernel's glow, within the differences of the blur kernels.
    ref = fx.bloom(base, cutoff=1.0, radius=6)
    assert abs(gain[ring].mean() - (ref - base)[ring][:, :3].mean()) < 0.25 * gain[ring].mean()


@pytest.mark.parametrize("style", ["soft", "seed"])
def test_bloom_strength_scales_the_glow_over_its_whole_range(flat_scene, tmp_path, style):
    scene = flat_scene
    set_effects(scene)
    base = render(scene, tmp_path / "off.exr")
    glow = {}
    for strength in (0.5, 1.0, 1.9, 8.0):
        set_effects(scene, bloom=True, bloom_style=style, bloom_strength=strength)
        glow[strength] = (render(scene, tmp_path / f"{strength}.exr") - base)[..., :3]
    assert glow[1.0].max() > 0.05
    lit = glow[1.0] > 1e-3
    for strength in (0.5, 1.9, 8.0):
        np.testing.assert_allclose(glow[strength][lit], strength * glow[1.0][lit], rtol=1e-3)


def test_blur_lowers_local_variance_and_keeps_mean(flat_scene, tmp_path):
    scene = flat_scene
    set_effects(scene)
    base = render(scene, tmp_path / "off.exr")
    set_effects(scene, blur=True, blur_range=4.0)
    out = render(scene, tmp_path / "on.exr")

    def local_var(img):
        rgb = img[:, :40, :3]  # left of the HDR spot, which would dominate
        box = np.full(7, 1.0 / 7.0)
        mean = fx.separable_blur(rgb, box)
        return (fx.separable_blur(rgb * rgb, box) - mean * mean).mean()

    assert local_var(out) < 0.7 * local_var(base)
    np.testing.assert_allclose(out[..., :3].mean(), base[..., :3].mean(), rtol=0.02)
    # Close to the reference: a horizontal then a vertical Gaussian pass, sigma = range/3.
    ref = fx.separable_blur(base, fx.gaussian_weights(4))
    change = np.abs(out - base)[:, :40, :3].mean()
    assert np.abs(out - ref)[:, :40, :3].mean() < 0.25 * change


def test_edges_black_on_flat_regions_bright_on_edges(flat_scene, tmp_path):
    scene = flat_scene
    set_effects(scene)
    base = render(scene, tmp_path / "off.exr")
    set_effects(scene, edges=True, edge_style="seed", edge_range=1, edge_threshold=0.05)
    out = render(scene, tmp_path / "on.exr")
    ref = fx.edge_detect(base, 1, 0.05)
    # The seed's operator, clamped to 1 (the hot spot's edges reach 19 in linear light).
    np.testing.assert_allclose(out[..., :3], np.minimum(ref[..., :3], 1.0), atol=1e-4)
    # The red square spans columns 12..28 (x -2.5..-0.5) and rows 16..32.
    assert out[24, 20, :3].max() == 0.0  # inside the square
    assert out[5, 5, :3].max() == 0.0  # background
    assert out[24, 11:14, 0].max() > 0.06  # its left edge: |0.4 - 0.333|


def test_cel_draws_black_outlines_over_the_image(flat_scene, tmp_path):
    scene = flat_scene
    set_effects(scene)
    base = render(scene, tmp_path / "off.exr")
    set_effects(scene, cel=True, cel_bands=0, edge_style="seed", edge_range=1, edge_threshold=0.05)
    out = render(scene, tmp_path / "on.exr")
    ref = fx.cel_shade(base, fx.edge_detect(base, 1, 0.05))
    np.testing.assert_allclose(out[..., :3], ref[..., :3], atol=1e-4)
    outline = out[..., :3].max(axis=-1) == 0.0
    assert outline.sum() > 50 and outline[24, 11:14].any()
    np.testing.assert_allclose(out[24, 20], base[24, 20], atol=1e-5)  # interior kept


def test_cel_toon_bands_quantise_colours(flat_scene, tmp_path):
    scene = flat_scene
    set_effects(scene, cel=True, cel_bands=3)
    out = render(scene, tmp_path / "on.exr")
    interior = out[4:12, 4:12, :3]  # background, no edges
    # The brightest channel goes to the nearest level (k / 3)^2.2 in gamma 2.2, hue kept.
    v = max(BACKGROUND)
    level = (round(v ** (1 / 2.2) * 3) / 3) ** 2.2
    np.testing.assert_allclose(interior - np.array(BACKGROUND) * level / v, 0.0, atol=1e-4)


def _moving_square(scene):
    mover = _plane(scene, "Mover", (-3.0, -2.0, 0.2), 1.0, _emission("White", (1, 1, 1)))
    for frame, x in ((1, -3.0), (5, 1.0)):
        mover.location.x = x
        mover.keyframe_insert("location", index=0, frame=frame)
    # Linear motion: one unit (8 px) per frame.
    from bpy_extras import anim_utils

    ad = mover.animation_data
    bag = anim_utils.action_get_channelbag_for_slot(ad.action, ad.action_slot)
    for key in bag.fcurves[0].keyframe_points:
        key.interpolation = "LINEAR"
    return mover


def test_trail_is_weighted_sum_of_earlier_frames(flat_scene, tmp_path):
    scene = flat_scene
    _moving_square(scene)
    set_effects(scene, motion_blur="off")
    raw = {}
    for f in (1, 2, 3, 4):
        scene.frame_set(f)
        raw[f] = render(scene, tmp_path / f"raw{f}.exr")
    scene["ci_trail_dir"] = str(tmp_path / "history")
    set_effects(scene, motion_blur="trail", trail_length=3)
    compositor.clear_trail_history(scene)
    trail = {}
    for f in (1, 2, 3, 4):
        scene.frame_set(f)
        api.prepare_frame(scene)
        trail[f] = render(scene, tmp_path / f"trail{f}.exr")
    np.testing.assert_allclose(trail[1], raw[1], atol=1e-5)  # no history: itself
    np.testing.assert_allclose(trail[2], fx.trail_blend([raw[2], raw[1]]), atol=1e-4)
    np.testing.assert_allclose(trail[4], fx.trail_blend([raw[4], raw[3], raw[2]]), atol=1e-4)
    assert np.abs(trail[4] - raw[4]).max() > 0.2  # the trail is visible
    # Brightness is kept: the weights are normalised.
    np.testing.assert_allclose(trail[4][..., :3].mean(), raw[4][..., :3].mean(), rtol=0.02)


def test_shutter_motion_blur_smears_moving_object(flat_scene, tmp_path):
    scene = flat_scene
    scene.cycles.samples = 16  # one sample per pixel would pick one moment, not smear
    _moving_square(scene)
    scene.frame_set(3)
    set_effects(scene, motion_blur="off")
    sharp = render(scene, tmp_path / "sharp.exr")
    set_effects(scene, motion_blur="shutter", shutter=1.0)
    assert scene.render.use_motion_blur
    blurred = render(scene, tmp_path / "blur.exr")
    row = slice(4, 12)  # the mover's rows (y = -2.5..-1.5)

    def partial(img):
        v = img[row, :, 0]
        return int(((v > 0.3) & (v < 0.95)).sum())

    assert partial(blurred) > partial(sharp) + 20


# ------------------------------------------------------------------ island scenes


def _island(scene, res=(64, 48), **parts):
    _cycles(scene, samples=2)
    scene.render.resolution_x, scene.render.resolution_y = res
    return small_island(scene, size=48, frame_start=False, **parts).params


def _rain_layer_image(scene, tmp_path):
    """Render once with a File Output node on the rain layer: (main result, rain layer)."""
    tree = compat.scene_compositor_tree(scene)
    rl = tree.nodes["Rain Layer"]
    out = tree.nodes.new("CompositorNodeOutputFile")
    out.directory = str(tmp_path) + os.sep
    out.file_name = "rainlayer"
    out.format.media_type = "IMAGE"
    out.format.file_format = "OPEN_EXR"
    out.format.color_depth = "32"
    out.file_output_items.new("RGBA", "Image")
    tree.links.new(rl.outputs["Image"], out.inputs["Image"])
    result = render(scene, tmp_path / "on.exr")
    path = next(str(tmp_path / p) for p in os.listdir(tmp_path) if p.startswith("rainlayer"))
    return result, image_pixels(path).reshape(result.shape)[..., :3].mean(axis=-1)


RAIN = {
    "intensity": 1.0,
    "max_drops": 3000,
    "radius": 6.0,
    "drop_width": 0.08,
    "drop_length": 1.0,
    # Clear weather: these tests compare the compositing with the dry render exactly (the
    # rainy weather, overcast and wet, is tested in test_weather_night.py).
    "overcast": 0.0,
    "wetness": 0.0,
}


def test_rain_changes_only_rainy_pixels_and_moves_content_up(clean_scene, tmp_path):
    scene = clean_scene
    _island(scene, rain={**RAIN, "enabled": False})
    tree = compat.scene_compositor_tree(scene)
    assert "Rain Layer" not in tree.nodes and not compositor.rain_scene.rain_layer(scene).use
    dry = render(scene, tmp_path / "dry.exr")
    rain = scene.chance_island.rain
    rain.shift, rain.darken = 0.1, 0.0
    rain.enabled = True  # live: rebuilds the chain
    assert compositor.rain_scene.rain_layer(scene).use
    wet, r = _rain_layer_image(scene, tmp_path)
    dry_px = r < 1e-6
    assert 0.02 < (r > 0.2).mean() < 0.9  # drops are there, not everywhere
    # No rain: untouched, to float32 precision (values reach 1.4 here).
    np.testing.assert_allclose(wet[dry_px], dry[dry_px], rtol=1e-5, atol=1e-6)
    changed = np.abs(wet - dry)[..., :3].max(axis=-1) > 1e-3
    assert changed[~dry_px].mean() > 0.2
    up = fx.rain_displace(dry, r, shift=0.1, darken=0.0)
    down = fx.rain_displace(dry, r, shift=-0.1, darken=0.0)
    err_up = np.abs(wet - up)[~dry_px].mean()
    assert err_up < 0.5 * np.abs(wet - down)[~dry_px].mean()
    assert err_up < 0.5 * np.abs(wet - dry)[~dry_px].mean()


def test_rain_darkens_and_plain_mode_does_not_distort(clean_scene, tmp_path):
    scene = clean_scene
    _island(scene, rain={**RAIN, "enabled": True, "shift": 0.0, "darken": 0.5})
    dark, r = _rain_layer_image(scene, tmp_path / "a")
    scene.chance_island.rain.enabled = False
    dry = render(scene, tmp_path / "dry.exr")
    np.testing.assert_allclose(
        dark[..., :3], fx.rain_displace(dry, r, shift=0.0, darken=0.5)[..., :3], atol=1e-4
    )
    scene.chance_island.rain.mode = "plain"
    scene.chance_island.rain.enabled = True
    plain, r2 = _rain_layer_image(scene, tmp_path / "b")
    from chance_island_addon.core.rain import rain_plain

    np.testing.assert_allclose(plain[..., :3], rain_plain(dry, r2)[..., :3], atol=1e-4)


def _inset_box(scene, size, corner):
    w, h = scene.render.resolution_x, scene.render.resolution_y
    ox, oy = inset_layout(size, corner)
    cx, cy = (0.5 + ox) * w, (0.5 + oy) * h
    iw, ih = size * w, size * h
    cols = slice(int(np.ceil(cx - iw / 2)) + 1, int(cx + iw / 2) - 1)
    rows = slice(int(np.ceil(cy - ih / 2)) + 1, int(cy + ih / 2) - 1)
    return rows, cols, ih


def test_minimap_shows_island_from_above_and_follows_camera(clean_scene, tmp_path):
    scene = clean_scene
    size = 0.45
    # A high sun: land and sea differ clearly from above (golden hour is dark and low).
    noon = {"time_of_day": 12.0, "animate": False}
    params = _island(scene, res=(160, 120), minimap={"enabled": False, "size": size}, sky=noon)
    plain = render(scene, tmp_path / "plain.exr")
    cam = scene.camera
    start = cam.location.copy()
    extent = params.terrain.extent
    cam.location = (0.0, -0.2 * extent, start.z)
    cam.keyframe_insert("location", frame=1)
    cam.location = (0.2 * extent, -0.2 * extent, start.z)
    cam.keyframe_insert("location", frame=10)
    scene.frame_set(1)
    plain = render(scene, tmp_path / "plain.exr")
    scene.chance_island.minimap.enabled = True
    with_map = render(scene, tmp_path / "map.exr")

    rows, cols, ih = _inset_box(scene, size, "TOP_RIGHT")
    inside = np.zeros(plain.shape[:2], bool)
    inside[rows.start - 3 : rows.stop + 3, cols.start - 3 : cols.stop + 3] = True
    diff = np.abs(with_map - plain)[..., :3].max(axis=-1)
    np.testing.assert_allclose(with_map[~inside], plain[~inside], atol=1e-6)
    assert diff[rows, cols].mean() > 0.05

    # Land in the inset where the heightmap has land (top view, +y up, north up).
    inset = np.minimum(with_map[rows, cols, :3], 1.0)
    # Water is where blue leads (deep or shallow); the land's forest can be as dark as
    # the sea from above, so a distance from the sea's colour does not tell them apart.
    land_px = inset[..., 2] <= np.maximum(inset[..., 0], inset[..., 1])
    from chance_island_addon.core.terrain import generate_terrain

    heights = generate_terrain(params.terrain).heights
    n = heights.shape[0]
    iy, ix = np.mgrid[rows, cols]
    # Pixel centre -> world metres: the inset spans the map's extent vertically.
    wy = (iy + 0.5 - (rows.start + rows.stop) / 2) / ih * extent
    wx = (ix + 0.5 - (cols.start + cols.stop) / 2) / ih * extent
    gx = np.clip(((wx + extent / 2) / extent * n).astype(int), 0, n - 1)
    gy = np.clip(((wy + extent / 2) / extent * n).astype(int), 0, n - 1)
    land_map = heights[gy, gx] > 0
    red = (inset[..., 0] > 0.8) & (inset[..., 1] < 0.2) & (inset[..., 2] < 0.2)
    agree = (land_px == land_map)[~red].mean()
    # 0.98 measured; the inset shifted by two pixels gives 0.95, by four 0.91.
    assert land_map.mean() > 0.05 and agree > 0.96, agree

    def marker_x(img):
        ins = img[rows, cols, :3]
        m = (ins[..., 0] > 0.8) & (ins[..., 1] < 0.2) & (ins[..., 2] < 0.2)
        assert m.sum() > 0
        return np.nonzero(m)[1].mean()

    x1 = marker_x(with_map)
    scene.frame_set(10)
    x10 = marker_x(render(scene, tmp_path / "map10.exr"))
    assert x10 - x1 == pytest.approx(0.2 * ih, abs=2.0)


def test_effects_settings_regenerate_cleanly(clean_scene):
    scene = clean_scene
    _island(
        scene,
        rain={"enabled": True},
        minimap={"enabled": True},
        effects={"bloom": True, "sepia": True, "motion_blur": "trail"},
    )
    counts = {k: len(getattr(bpy.data, k)) for k in ("node_groups", "scenes", "objects")}
    for seed in (4, 5):
        bpy.ops.chance_island.generate(size=32, seed=seed)
    assert {k: len(getattr(bpy.data, k)) for k in counts} == counts
    api.remove_island(scene)
    assert len(bpy.data.scenes) == 1 and len(scene.view_layers) == 1
    assert not [g for g in bpy.data.node_groups if g.name.startswith("CI ")]


# ------------------------------------------- the look of bloom, edges and cel (480x270)

LOOK_W, LOOK_H = 480, 270


def _grow(mask: np.ndarray, r: int) -> np.ndarray:
    """``mask`` dilated by ``r`` pixels (a square)."""
    out = mask.copy()
    p = np.pad(mask, r)
    h, w = mask.shape
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out |= p[r + dy : r + dy + h, r + dx : r + dx + w]
    return out


@pytest.fixture(scope="module")
def look(addon, tmp_path_factory):
    """The default island at 480x270 rendered plain, with bloom, edges and cel.

    Returns a dict of the linear renders (H, W, 4) and the object index of each pixel
    (land = the terrain and its plants share one index; see scene/compositor.py).
    """
    tmp = tmp_path_factory.mktemp("look")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.render.resolution_percentage = 100
    scene.render.dither_intensity = 0.0
    compat.set_anisotropic_filtering(scene, "FILTER_0")
    params = IslandParams.from_values({})
    props.write_params(scene, params)
    api.generate_island(scene, params)
    # The island's own render settings (Cycles on the CPU, denoised, as the command line
    # renders), at 4 samples.
    from chance_island_addon.scene.render_engine import apply_render

    apply_render(scene, params.render)
    scene.cycles.samples = 4
    scene.cycles.seed = 1
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.resolution_x, scene.render.resolution_y = LOOK_W, LOOK_H
    out = {}
    set_effects(scene, edges=True)
    tree = compat.scene_compositor_tree(scene)
    writer = tree.nodes.new("CompositorNodeOutputFile")
    writer.directory = str(tmp) + os.sep
    writer.file_name = "index"
    writer.format.media_type = "IMAGE"
    writer.format.file_format = "OPEN_EXR"
    writer.format.color_depth = "32"
    writer.file_output_items.new("FLOAT", "Index")
    tree.links.new(tree.nodes["Scene"].outputs["Object Index"], writer.inputs["Index"])
    out["edges"] = render(scene, tmp / "edges.exr")
    path = next(str(tmp / p) for p in os.listdir(tmp) if p.startswith("index"))
    out["index"] = np.round(image_pixels(path, non_color=True)[..., 0]).astype(int)
    for name in ("cel", "bloom"):
        set_effects(scene, **{name: True})
        out[name] = render(scene, tmp / f"{name}.exr")
    set_effects(scene)
    out["plain"] = render(scene, tmp / "plain.exr")
    roles = {"land": "terrain", "sea": "sea"}
    for key, role in roles.items():
        out[key] = collections.find_object(scene, role).pass_index
    out["hierarchy"] = bpy.data.objects["CI Ring 1 Sphere 1"].pass_index
    out["effects"] = compositor.read_part(scene, "effects")
    return out


def _silhouette(look) -> np.ndarray:
    """Land pixels next to a pixel of anything else (the island against sea and sky)."""
    land = look["index"] == look["land"]
    return land & _grow(~land, 1)


def _open(look, key, margin=3) -> np.ndarray:
    """Pixels of part ``key`` at least ``margin`` pixels from any other part."""
    part = look["index"] == look[key]
    return part & ~_grow(~part, margin)


def test_bloom_glows_smoothly_around_its_sources(look):
    plain, bloom = look["plain"][..., :3], look["bloom"][..., :3]
    added = (bloom - plain).max(axis=-1)
    assert added.min() > -1e-4 and added.max() > 0.1  # it adds light, and some
    cutoff = look["effects"].bloom_cutoff
    sources = _grow(plain.max(axis=-1) > cutoff, 2)
    step_x = np.abs(np.diff(added, axis=1))[~(sources[:, 1:] | sources[:, :-1])]
    step_y = np.abs(np.diff(added, axis=0))[~(sources[1:] | sources[:-1])]
    # No hard-edged shapes: the glow falls off smoothly away from what glows.
    assert np.percentile(np.concatenate([step_x, step_y]), 99.9) <= 0.06
    # A glow, not a wash over the frame.
    assert (added > 0.1).mean() <= 0.03
    # Around the hierarchy's lit lamps (by day the gimbal's spheres glow at 5 %: not
    # bloom sources; the lighthouse lamp and the orbiting light's bulb are).
    spheres = (look["index"] == look["hierarchy"]) & (plain.max(axis=-1) > cutoff)
    assert spheres.sum() > 0
    around = _grow(spheres, 6) & (look["index"] != look["hierarchy"])
    sky = (look["index"] == 0) & ~_grow(spheres, 40)
    assert added[around].mean() > 5 * added[sky].mean() + 0.01


def test_edges_outline_the_island_and_not_the_sea(look):
    edge = look["edges"][..., :3].max(axis=-1) > 0.1
    sil = _silhouette(look)
    assert sil.sum() > 300
    assert _grow(edge, 2)[sil].mean() >= 0.7
    sea = _open(look, "sea")
    assert sea.sum() > 10000 and edge[sea].mean() <= 0.03


def test_cel_outlines_the_island_in_toon_bands_and_keeps_sky_and_sea(look):
    plain, cel = look["plain"][..., :3], look["cel"][..., :3]
    black = cel.max(axis=-1) < 0.02
    sil = _silhouette(look)
    assert _grow(black, 2)[sil].mean() >= 0.7
    # Toon bands: the land's brightest channel sits on the levels (k / N)^2.2.
    n = look["effects"].cel_bands
    levels = (np.arange(1, n + 1) / n) ** 2.2
    from chance_island_addon import nodes

    spec = nodes.get_spec("CI Cel Shade")["interface"]
    ink_from = next(item["default"] for item in spec if item["name"] == "Ink Threshold")
    # Pixels the outlines leave alone (the edge effect's value is the cel's ink source).
    uninked = look["edges"][..., :3].max(axis=-1) < ink_from
    land = _open(look, "land", 1) & uninked & (plain.max(axis=-1) <= 1.0)
    v = cel[land].max(axis=-1)
    on_level = np.abs(v[:, None] - levels[None]).min(axis=1) < 2e-3
    assert land.sum() > 1000 and on_level.mean() > 0.8
    used = {int(k) for k in np.abs(v[on_level, None] - levels[None]).argmin(axis=1)}
    assert 2 <= len(used) <= n
    # Sky and sea away from outlines: no speckle of ink.
    for key in ("sea",):
        part = _open(look, key)
        assert (black & part & (plain.max(axis=-1) > 0.02)).sum() <= 0.01 * part.sum()
    sky = (look["index"] == 0) & ~_grow(look["index"] != 0, 3)
    assert (black & sky & (plain.max(axis=-1) > 0.02)).sum() <= 0.01 * sky.sum()
