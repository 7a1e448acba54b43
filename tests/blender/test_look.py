"""The island's look, measured on real renders and evaluated geometry.

Sky and day-night cycle (EEVEE: the look depends on it), terrain and water materials and
the Phong / Gouraud models against the numpy reference (Cycles: the same node trees, far
cheaper on this CPU-only machine).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from evaluated import sea_attributes  # noqa: E402
from islands import small_island  # noqa: E402
from pixels import image_pixels  # noqa: E402

from chance_island_addon import api, nodes  # noqa: E402
from chance_island_addon.core import lighting as ref  # noqa: E402
from chance_island_addon.core import sky as core_sky  # noqa: E402
from chance_island_addon.core.water import wave_height_at  # noqa: E402
from chance_island_addon.scene import collections, lighting  # noqa: E402


def island(scene, **parts):
    return small_island(scene, **parts).params


def render(scene, path, engine="CYCLES", exr=False, samples=1):
    scene.render.engine = "BLENDER_EEVEE" if engine == "EEVEE" else "CYCLES"
    scene.eevee.taa_render_samples = samples
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.filter_width = 0.01  # one ray through the pixel centre
    scene.render.filter_size = 0.0  # EEVEE: no film filter either
    scene.render.image_settings.file_format = "OPEN_EXR" if exr else "PNG"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return image_pixels(path)


# ------------------------------------------------------------------------- sky


def test_drivers_move_sun_and_sky_together_over_the_day(clean_scene):
    params = island(clean_scene, sky={"time_of_day": 6.0, "day_length": 96})
    sky_p = params.sky
    sun = collections.find_object(clean_scene, "sun")
    moon = collections.find_object(clean_scene, "moon")
    sky_node = clean_scene.world.node_tree.nodes["sky"]
    drivers = [fc.driver for fc in sun.animation_data.drivers]
    drivers += [fc.driver for fc in clean_scene.world.node_tree.animation_data.drivers]
    assert drivers and all(d.is_simple_expression and d.is_valid for d in drivers)
    for frame in (1, 13, 30, 49, 70, 90):
        clean_scene.frame_set(frame)
        t = core_sky.time_at_frame(sky_p, frame, clean_scene.frame_start)
        el = float(core_sky.sun_elevation(t, sky_p.latitude))
        direction = core_sky.sun_vector(t, sky_p.latitude, sky_p.sun_heading)
        # The sun light shines along -Z: its +Z axis points at the sun.
        z_axis = np.array(sun.matrix_world.col[2][:3])
        np.testing.assert_allclose(z_axis, direction, atol=1e-4)
        np.testing.assert_allclose(np.array(moon.matrix_world.col[2][:3]), -direction, atol=1e-4)
        assert sky_node.sun_elevation == pytest.approx(el, abs=1e-4)
        az = float(core_sky.sun_azimuth(t, sky_p.latitude, sky_p.sun_heading))
        assert math.cos(sky_node.sun_rotation - az) == pytest.approx(1.0, abs=1e-6)
        assert sun.data.energy == pytest.approx(core_sky.sun_strength(el, sky_p.sun_strength))
        if el < 0:
            assert sun.data.energy == 0.0  # below the horizon: no direct sunlight
            assert moon.data.energy > 0.0


def test_sky_is_brightest_towards_the_sun(clean_scene, tmp_path):
    """Sky Texture and sun light agree on where the sun is: look towards it, then away."""
    from mathutils import Vector

    island(clean_scene, sky={"time_of_day": 18.0, "animate": False})
    for ob in list(clean_scene.objects):
        ob.hide_render = ob.get("ci_role") != "camera"
    cam = clean_scene.camera
    cam.data.type = "PERSP"
    cam.location = (0, 0, 0)
    clean_scene.render.resolution_x, clean_scene.render.resolution_y = 16, 16
    sun = collections.find_object(clean_scene, "sun")
    d = np.array(sun.matrix_world.col[2][:3])
    mean = {}
    for name, sign in (("towards", 1.0), ("away", -1.0)):
        look = Vector((sign * d[0], sign * d[1], 0.12)).normalized()
        cam.rotation_euler = look.to_track_quat("-Z", "Y").to_euler()
        mean[name] = render(clean_scene, tmp_path / f"{name}.exr", exr=True)[..., :3].mean()
    assert mean["towards"] > 1.5 * mean["away"], mean


def test_noon_sunset_midnight_renders(clean_scene, tmp_path):
    # The gimbal's orbit light and lighthouse (another part) would light the night.
    island(clean_scene, sky={"animate": False}, hierarchy={"enabled": False})
    clean_scene.eevee.use_shadows = False
    sky = clean_scene.chance_island.sky
    means = {}
    for name, hour in (("noon", 12.0), ("sunset", 18.4), ("midnight", 0.0)):
        sky.time_of_day = hour  # live: rewrites the drivers, no regeneration
        clean_scene.frame_set(clean_scene.frame_start)
        px = render(clean_scene, tmp_path / f"{name}.png", engine="EEVEE")
        means[name] = px[..., :3].reshape(-1, 3).mean(axis=0)
    noon, sunset, midnight = means["noon"], means["sunset"], means["midnight"]
    # The frame holds the sky now (30 % of it), and the night sky is a deliberate dark blue:
    # night is still far darker than noon, and blue.
    assert noon.mean() > 4.0 * midnight.mean(), means
    assert midnight[2] > 1.5 * midnight[0], means
    assert sunset[0] / sunset[2] > 1.15 * noon[0] / noon[2], means
    assert midnight.mean() > 0.002  # moon and stars: not pitch black


# ---------------------------------------------------------------------- terrain


def _top_down(scene, size=96):
    """Orthographic camera straight down on the whole map; returns (camera, extent)."""
    terrain = collections.find_object(scene, "terrain")
    extent = terrain["ci_extent"]
    cam = scene.camera
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = extent
    cam.location = (0, 0, 500)
    cam.rotation_euler = (0, 0, 0)
    cam.data.clip_end = 2000
    scene.render.resolution_x = scene.render.resolution_y = size
    for ob in scene.objects:
        ob.hide_render = ob.get("ci_role") not in ("terrain", "sun", "camera")
    return extent


def _cells(maps_heights, size, mask):
    """Pixel (row, col) of heightmap cells where ``mask`` holds, for a top-down render."""
    n = maps_heights.shape[0]
    iy, ix = np.nonzero(mask)
    rows = np.clip(np.round(iy / (n - 1) * (size - 1)).astype(int), 0, size - 1)
    cols = np.clip(np.round(ix / (n - 1) * (size - 1)).astype(int), 0, size - 1)
    return rows, cols


def test_terrain_bands_by_height_and_slope(clean_scene, tmp_path):
    # 128², seed 2, with bare rock from 30° and the snowline at 80 % of the peak (a
    # tropical island's defaults have neither): enough bare rock below the snow to
    # measure; at 64² (16 m cells) the carved relief has almost none.
    from chance_island_addon.core.terrain import TerrainParams, generate_terrain

    maps = generate_terrain(TerrainParams(size=128, seed=2))
    params = island(
        clean_scene,
        terrain={"size": 128, "seed": 2},
        sky={"time_of_day": 12.0, "animate": False},
        cover={"rock_slope": 30.0, "snowline": 0.8 * float(maps.heights.max())},
    )
    assert generate_terrain(params.terrain).heights.max() == maps.heights.max()
    size = 96
    _top_down(clean_scene, size)
    px = render(clean_scene, tmp_path / "top.exr", exr=True)[..., :3]
    h, slope, top = maps.heights, maps.slope, maps.heights.max()
    interior = np.zeros_like(h, bool)
    interior[2:-2, 2:-2] = True
    # Rock is where the land cover puts it (steep faces and crests, not gullies): read the
    # cover the material reads, the terrain mesh's `rock` attribute.
    me = collections.find_object(clean_scene, "terrain").data
    rock_cover = np.empty(h.size, np.float32)
    me.attributes["rock"].data.foreach_get("value", rock_cover)
    rock_cover = rock_cover.reshape(h.shape)
    groups = {
        "snow": interior & (h > 0.88 * top) & (slope < 0.8),
        "grass": interior & (h > 8) & (h < 0.4 * top) & (slope < 0.3),
        "sand": interior & (h > 0.05) & (h < 0.9) & (slope < 1.0),
        "rock": interior & (h < 0.75 * top) & (rock_cover > 0.9),
    }
    colour = {}
    for name, mask in groups.items():
        rows, cols = _cells(h, size, mask)
        assert rows.size >= 1, f"no {name} cells in this island"
        colour[name] = px[rows, cols].mean(axis=0)
    snow, grass, rock = (colour[k] for k in ("snow", "grass", "rock"))
    assert snow.min() > 1.5 * grass.max(), colour  # white peaks
    assert grass[1] > grass[0] and grass[1] > grass[2], colour  # green
    # The beach is a few pixels of this small map, too few for a 1-sample lit render (its
    # noise decides): read the material's own colour there, unlit, instead.
    nt = collections.find_object(clean_scene, "terrain").data.materials[0].node_tree
    base = nt.nodes["bsdf"].inputs["Base Color"].links[0].from_socket
    emission = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(base, emission.inputs["Color"])
    nt.links.new(emission.outputs[0], nt.nodes["output"].inputs["Surface"])
    albedo = render(clean_scene, tmp_path / "albedo.exr", exr=True)[..., :3]
    sand = albedo[_cells(h, size, groups["sand"])].mean(axis=0)
    grass_albedo = albedo[_cells(h, size, groups["grass"])].mean(axis=0)
    assert sand[0] > sand[2] * 1.15 and sand.mean() > grass_albedo.mean(), (sand, grass_albedo)
    # Rock is not grass: dark basalt or weathered red-brown, part overgrown with ferns.
    assert rock[1] / rock[0] < 0.7 * grass[1] / grass[0], colour


def test_terrain_normal_map_is_visible(clean_scene, tmp_path):
    island(clean_scene, sky={"time_of_day": 10.0, "animate": False})
    _top_down(clean_scene, 64)
    nt = collections.find_object(clean_scene, "terrain").data.materials[0].node_tree
    with_map = render(clean_scene, tmp_path / "a.exr", exr=True)[..., :3]
    nt.nodes["normal_map"].inputs["Strength"].default_value = 0.0
    without = render(clean_scene, tmp_path / "b.exr", exr=True)[..., :3]
    land = without.sum(axis=-1) > 0.05
    diff = np.abs(with_map - without).sum(axis=-1)[land]
    assert diff.mean() > 0.02, diff.mean()


# ------------------------------------------------------------------------ water


def test_surface_detail_adds_close_up_relief_on_rock(clean_scene, tmp_path):
    # Bare rock from 25°: the steepest cell of this small island is rock (by default a
    # forest holds its slopes).
    params = island(
        clean_scene, sky={"time_of_day": 10.0, "animate": False}, cover={"rock_slope": 25.0}
    )
    from chance_island_addon.core.terrain import generate_terrain

    maps = generate_terrain(params.terrain)
    extent = _top_down(clean_scene, 48)
    n = maps.heights.shape[0]
    iy, ix = np.unravel_index(np.argmax(maps.slope), maps.slope.shape)
    cam = clean_scene.camera
    cam.data.ortho_scale = 30.0  # a 30 m patch of the steepest rock: 0.6 m per pixel
    step = extent / (n - 1)
    cam.location = (-extent / 2 + ix * step, -extent / 2 + iy * step, 500.0)

    def high_pass_energy(detail):
        clean_scene.chance_island.lighting.surface_detail = detail  # live
        img = render(clean_scene, tmp_path / f"d{detail}.exr", exr=True, samples=16)
        img = img[..., :3].mean(axis=-1)
        blur = sum(np.roll(np.roll(img, dy, 0), dx, 1) for dy in (-1, 0, 1) for dx in (-1, 0, 1))
        return (img - blur / 9.0)[2:-2, 2:-2].std() / img.mean()

    plain, detailed = high_pass_energy(0.0), high_pass_energy(1.0)
    # Same samples and seed: the noise is the same in both, the detail is not (1.75x
    # measured on 5.2.4).
    assert detailed > 1.4 * plain, (detailed, plain)


def test_surface_detail_gives_the_ground_a_micro_relief(clean_scene, tmp_path):
    """Forested ground is not plastic-smooth close up: over a 120 m patch of a gentle
    slope (1.9 m per pixel) the shading normal of CI Terrain Detail turns with its 5 and
    17 m relief with Surface Detail on, away from the normal with it off (the mesh's,
    with the tiled normal map). The normal is rendered as an emission (world X, Y, Z as
    colour) and read back in blocks of 3x3 pixels."""
    params = island(clean_scene, sky={"time_of_day": 10.0, "animate": False})
    from chance_island_addon.core.terrain import generate_terrain

    maps = generate_terrain(params.terrain)
    extent = _top_down(clean_scene, 64)
    n = maps.heights.shape[0]
    deg = np.degrees(np.arctan(maps.slope))
    ground = (deg > 8) & (deg < 20) & (maps.heights > 0.3 * maps.heights.max())
    iy, ix = np.argwhere(ground)[0]
    cam = clean_scene.camera
    cam.data.ortho_scale = 120.0
    step = extent / (n - 1)
    cam.location = (-extent / 2 + ix * step, -extent / 2 + iy * step, 500.0)
    nt = collections.find_object(clean_scene, "terrain").data.materials[0].node_tree
    emission = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(nt.nodes["detail"].outputs["Normal"], emission.inputs["Color"])
    nt.links.new(emission.outputs[0], nt.nodes["output"].inputs["Surface"])

    def normals(detail):
        clean_scene.chance_island.lighting.surface_detail = detail  # live
        img = render(clean_scene, tmp_path / f"g{detail}.exr", exr=True, samples=4)
        return img[:63, :63, :2].reshape(21, 3, 21, 3, 2).mean(axis=(1, 3))

    # How far the relief turns the normal from the mesh's (and the normal map's), in 6 m
    # blocks: the relief's scales, not the grain's, which the blocks average out.
    turn = np.linalg.norm(normals(1.0) - normals(0.0), axis=-1)
    # 0.047 measured on 5.2.4; 0.014 with the relief off (the grain alone).
    assert np.median(turn) > 0.03, np.median(turn)  # about 2 degrees and more


def _sea_positions(scene, frame):
    return sea_attributes(scene, frame, ("position", "ci_uv_a", "ci_rest", "ci_wave_gain"))


def test_waves_move_and_match_reference(clean_scene):
    # No wind: the sea is the seed's sine detail alone, at the wave gain of each vertex.
    params = island(clean_scene, water={"resolution": 256, "wave_height": 1.5, "wind_speed": 0.0})
    fps = clean_scene.render.fps / clean_scene.render.fps_base
    s1 = _sea_positions(clean_scene, 1)
    s2 = _sea_positions(clean_scene, 25)
    for frame, s in ((1, s1), (25, s2)):
        rest = s["ci_rest"]
        expected = s["ci_wave_gain"] * wave_height_at(
            rest[:, 0], rest[:, 1], frame / fps, params.water.wave_height, params.water.wave_speed
        )
        np.testing.assert_allclose(s["position"][:, 2], expected, atol=2e-3)
    assert (s1["ci_wave_gain"] > 0.9).sum() > 20  # the open sea moves at full height
    moving = s1["ci_wave_gain"] > 0.9
    assert np.abs(s2["position"][moving, 2] - s1["position"][moving, 2]).mean() > 0.1
    assert np.abs(s2["ci_uv_a"] - s1["ci_uv_a"]).max() > 0.01  # the normal maps scroll
    clean_scene.chance_island.water.wave_height = 0.0  # live
    s3 = _sea_positions(clean_scene, 25)
    assert np.abs(s3["position"][:, 2]).max() < 1e-6


def _sea_from_above(scene, size, **water):
    """The test island at 11 h with still waves, only the sea rendered, seen from above.

    Returns the map's extent and its heightmap (``[iy, ix]``, for :func:`_cells`).
    """
    from chance_island_addon.core.terrain import generate_terrain

    params = island(
        scene,
        sky={"time_of_day": 11.0, "animate": False},
        water={"resolution": 64, "wave_height": 0.0, "wind_speed": 0.0, **water},
    )
    extent = _top_down(scene, size)
    for ob in scene.objects:
        ob.hide_render = ob.get("ci_role") not in ("sea", "sun", "camera")
    return extent, generate_terrain(params.terrain).heights


def test_water_ripples_scroll_and_depth_colours(clean_scene, tmp_path):
    extent, h = _sea_from_above(clean_scene, 64)
    a = render(clean_scene, tmp_path / "w1.exr", exr=True)[..., :3]
    clean_scene.frame_set(40)
    b = render(clean_scene, tmp_path / "w2.exr", exr=True)[..., :3]
    # The two normal maps scrolled: the reflection changes by a few per cent of its
    # brightness (relative: the sky's strength sets how bright the reflection is).
    assert np.abs(a - b).mean() > 0.02 * a.mean(), (np.abs(a - b).mean(), a.mean())
    # Depth colour: water over the shelf next to the coast is greener than the open sea.
    rows, cols = _cells(h, 64, (h < -0.3) & (h > -2.0))
    deep_r, deep_c = _cells(h, 64, h < -30.0)  # beyond the shelf (open sea: -40 m)
    assert rows.size and deep_r.size
    shallow, deep = a[rows, cols].mean(axis=0), a[deep_r, deep_c].mean(axis=0)
    assert shallow[1] / shallow[2] > 1.3 * deep[1] / deep[2], (shallow, deep)
    assert extent > 0
    clean_scene.chance_island.water.normal_strength = 0.0  # live: ripples off
    clean_scene.frame_set(1)
    c = render(clean_scene, tmp_path / "w3.exr", exr=True)[..., :3]
    clean_scene.frame_set(40)
    d = render(clean_scene, tmp_path / "w4.exr", exr=True)[..., :3]
    assert np.abs(c - d).mean() < 0.2 * np.abs(a - b).mean()


def test_shore_foam_whitens_the_waterline_and_drifts(clean_scene, tmp_path):
    # Fast ripples: the lace drifts several of its cells in 40 frames.
    _, heights = _sea_from_above(clean_scene, 64, normal_strength=0.0, ripple_speed=8.0)
    band = _cells(heights, 64, (heights < -0.05) & (heights > -0.6))
    deep = _cells(heights, 64, heights < -30.0)
    assert band[0].size > 10 and deep[0].size
    water = clean_scene.chance_island.water
    assert water.foam > 0.0  # on by default
    foam = render(clean_scene, tmp_path / "f1.exr", exr=True)[..., :3]
    clean_scene.frame_set(40)
    later = render(clean_scene, tmp_path / "f2.exr", exr=True)[..., :3]
    water.foam = 0.0  # live
    clean_scene.frame_set(1)
    plain = render(clean_scene, tmp_path / "f0.exr", exr=True)[..., :3]

    def whiteness(img, cells):
        # The weakest channel: high only where all three are (white foam, not blue sea).
        return img[cells].min(axis=-1).mean()

    assert whiteness(foam, band) > 1.5 * whiteness(plain, band), (
        whiteness(foam, band),
        whiteness(plain, band),
    )
    # Open sea keeps its colour.
    np.testing.assert_allclose(foam[deep].mean(axis=0), plain[deep].mean(axis=0), rtol=0.05)
    # The lace drifts with the ripples: the band changes between frames, the open sea not.
    changed = np.abs(foam[band] - later[band]).max(axis=-1) > 0.05 * foam[band].max(axis=-1)
    assert changed.mean() > 0.25, changed.mean()
    assert np.abs(foam[deep] - later[deep]).mean() < 0.01 * foam[deep].mean()


def test_sea_depth_colour_shows_no_texel_lattice(clean_scene, tmp_path):
    """Close up, the depth colour is smooth across the depth image's texels.

    Linear sampling has a kink at every texel centre: its second difference spikes
    there, which EEVEE shows as a grid of lines on the shallow sea.
    """
    extent, heights = _sea_from_above(clean_scene, 128, normal_strength=0.0, foam=0.0)
    n = heights.shape[0]  # the depth image has one texel per cell here
    texel = extent / n
    # Eight texels across, centred on a texel corner of the shallow shelf.
    iy, ix = np.argwhere((heights < -1.0) & (heights > -6.0))[0]
    cam = clean_scene.camera
    cam.data.ortho_scale = 8 * texel
    # Texel k of the image spans [k, k + 1] * texel from the map's corner.
    cam.location = (-extent / 2 + ix * texel, -extent / 2 + iy * texel, 500.0)

    # The water colour alone, as emission: a glossy render at one sample is too noisy.
    mat = collections.find_object(clean_scene, "sea").data.materials[0]
    shipped_interpolation = mat.node_tree.nodes["depth_img"].interpolation
    nt = mat.node_tree
    emit = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(nt.nodes["foam_mix"].outputs["Result"], emit.inputs["Color"])
    nt.links.new(emit.outputs["Emission"], nt.nodes["output"].inputs["Surface"])

    def lattice(interpolation):
        nt.nodes["depth_img"].interpolation = interpolation
        img = render(clean_scene, tmp_path / f"{interpolation}.exr", exr=True)[..., 1]
        d2 = np.abs(np.diff(img, 2, axis=1)).mean(axis=0)  # per column, second difference
        px = img.shape[1] / 8  # pixels per texel
        # d2[i] is centred on pixel i + 1 (centre x = i + 1.5 pixels); linear sampling
        # kinks at texel centres, half a texel off the camera's texel corner.
        t = (np.arange(d2.size) + 1.5) / px - 0.5
        at_kink = np.abs(t - np.round(t)) * px < 1.0
        return d2[at_kink].mean() / max(d2[~at_kink].mean(), 1e-9)

    shipped = lattice(shipped_interpolation)
    linear = lattice("Linear")
    assert linear > 3.0, linear  # the measure sees the lattice
    assert shipped < 2.0, (shipped, linear)


# --------------------------------------------------------------------- lighting


def _coarse_scene(scene):
    """A 3x3-quad triangulated plane, a sun, a close point light and a spot, a camera."""
    n = 4
    axis = np.linspace(-1.0, 1.0, n)
    verts = [(x, y, 0.0) for y in axis for x in axis]
    faces = []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i
            faces += [(a, b, c), (a, c, d)]
    me = bpy.data.meshes.new("coarse")
    me.from_pydata(verts, [], faces, shade_flat=False)
    ob = bpy.data.objects.new("coarse", me)
    scene.collection.objects.link(ob)

    def light(kind, energy, colour, location, rotation=(0, 0, 0)):
        data = bpy.data.lights.new(kind, kind)
        data.energy, data.color = energy, colour
        lob = bpy.data.objects.new(kind, data)
        lob.location, lob.rotation_euler = location, rotation
        scene.collection.objects.link(lob)
        return lob

    sun = light("SUN", 1.5, (1.0, 0.9, 0.8), (0, 0, 5), (0.6, 0.0, 0.8))
    point = light("POINT", 60.0, (1.0, 0.8, 0.6), (0.23, -0.17, 0.35))
    spot = light("SPOT", 400.0, (0.6, 0.8, 1.0), (-0.3, 0.5, 1.2), (0.2, 0.1, 0.0))
    spot.data.spot_size, spot.data.spot_blend = math.radians(50), 0.2
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    cam.location = (0.1, 0.05, 3.0)
    cam.data.lens, cam.data.sensor_width = 50.0, 36.0
    scene.collection.objects.link(cam)
    scene.camera = cam
    group = nodes.build_group(lighting.GROUP)
    lighting.attach(ob, group, sun, point, spot)
    lighting.set_phong_constants(ob, 0.05, 0.8, 30.0)
    mat = bpy.data.materials.new("phong")
    nt = mat.node_tree
    nt.nodes.clear()
    shading = nt.nodes.new("ShaderNodeGroup")
    shading.node_tree = nodes.build_group("CI Shading Models")
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    bsdf = nt.nodes.new("ShaderNodeBsdfDiffuse")
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    shading.inputs["Colour"].default_value = (0.7, 0.6, 0.5, 1.0)
    nt.links.new(geo.outputs["Normal"], shading.inputs["Normal"])
    nt.links.new(bsdf.outputs[0], shading.inputs["PBR"])
    nt.links.new(shading.outputs[0], out.inputs["Surface"])
    me.materials.append(mat)
    scene.render.resolution_x = scene.render.resolution_y = 48
    scene.view_settings.view_transform = "Standard"
    scene.world = None
    return ob, sun, point, spot, cam


def _reference(scene, ob, sun, point, spot, cam, model):
    """numpy Blinn-Phong (core.lighting) at every pixel centre of the plane."""
    from chance_island_addon.core.shading import light_scale

    dg = bpy.context.evaluated_depsgraph_get()
    scene.frame_set(scene.frame_current)
    size = scene.render.resolution_x
    half = cam.data.sensor_width / (2 * cam.data.lens) * cam.location.z
    t = (np.arange(size) + 0.5) / size * 2 - 1
    xs = cam.location.x + t * half
    ys = cam.location.y + t * half
    px, py = np.meshgrid(xs, ys)  # rows from the bottom, like Blender's pixels
    pts = np.stack([px, py, np.zeros_like(px)], axis=-1)

    def col(light, kind):
        ev = light.evaluated_get(dg)
        return tuple(np.array(ev.data.color) * ev.data.energy * light_scale(kind))

    lights = [
        ref.Light(
            "SUN",
            col(sun, "SUN"),
            1.0,
            tuple(-np.array(sun.matrix_world.col[2][:3])),
            ambient=(0.05, 0.05, 0.05),
        ),
        ref.Light(
            "POINT",
            col(point, "POINT"),
            1.0,
            position=tuple(point.location),
            attenuation=(0, 0, 1),
        ),
        ref.Light(
            "SPOT",
            col(spot, "SPOT"),
            1.0,
            tuple(-np.array(spot.matrix_world.col[2][:3])),
            tuple(spot.location),
            spot_angle=spot.data.spot_size,
            spot_blend=spot.data.spot_blend,
            attenuation=(0, 0, 1),
        ),
    ]
    material = ref.PhongMaterial((1.0, 1.0, 1.0), (0.8, 0.8, 0.8), 30.0)
    tex = np.array([0.7, 0.6, 0.5])
    eye = np.array(cam.location)
    inside = (np.abs(px) < 0.97) & (np.abs(py) < 0.97)
    if model == "PHONG":
        out = ref.shade(pts, np.array([0.0, 0.0, 1.0]), eye, material, lights, tex)
        return out, inside
    # Gouraud: equation 6 at the vertices, interpolated inside each triangle.
    me = ob.data
    v = np.array([vv.co[:] for vv in me.vertices])
    nrm = np.tile([0.0, 0.0, 1.0], (len(v), 1))
    n = 4
    step = 2.0 / (n - 1)
    i = np.clip(((px + 1) // step).astype(int), 0, n - 2)
    j = np.clip(((py + 1) // step).astype(int), 0, n - 2)
    fx, fy = (px + 1) / step - i, (py + 1) / step - j
    upper = fy > fx  # triangle (a, c, d) of the quad, else (a, b, c)
    a = j * n + i
    b, c, d = a + 1, a + n + 1, a + n
    tri = np.where(upper[..., None], np.stack([a, c, d], -1), np.stack([a, b, c], -1))
    w = np.where(
        upper[..., None],
        np.stack([1 - fy, fx, fy - fx], -1),
        np.stack([1 - fx, fx - fy, fy], -1),
    )
    faces = tri.reshape(-1, 3)
    out = ref.shade_gouraud(
        v, nrm, faces, np.arange(len(faces)), w.reshape(-1, 3), eye, material, lights, tex
    )
    return out.reshape(pts.shape), inside


@pytest.mark.parametrize("model", ["PHONG", "GOURAUD"])
def test_phong_and_gouraud_match_numpy_reference(clean_scene, tmp_path, model):
    ob, sun, point, spot, cam = _coarse_scene(clean_scene)
    lighting.set_shading_model(clean_scene, model)
    img = render(clean_scene, tmp_path / f"{model}.exr", exr=True)[..., :3]
    expected, inside = _reference(clean_scene, ob, sun, point, spot, cam, model)
    err = np.abs(img - expected)[inside]
    assert np.median(err) < 2e-3, np.median(err)
    assert np.percentile(err, 95) < 0.02 * expected[inside].max(), np.percentile(err, 95)


def test_phong_and_gouraud_highlights_differ(clean_scene, tmp_path):
    _coarse_scene(clean_scene)
    out = {}
    for model in ("PHONG", "GOURAUD", "PBR"):
        lighting.set_shading_model(clean_scene, model)  # live, same objects
        out[model] = render(clean_scene, tmp_path / f"{model}.exr", exr=True)[..., :3]
    phong, gouraud = out["PHONG"], out["GOURAUD"]
    # The point light's highlight falls inside a triangle: per pixel it is a sharp peak,
    # per vertex it is lost or smeared.
    assert phong.max() > 1.3 * gouraud.max()
    assert np.abs(phong - gouraud).mean() > 0.01
    assert np.abs(out["PBR"] - phong).mean() > 0.01


def test_shading_switch_is_live_from_the_settings(clean_scene, tmp_path):
    # The switch shades the terrain: no trees standing on it.
    island(clean_scene, sky={"time_of_day": 12.0, "animate": False}, scatter={"enabled": False})
    terrain = collections.find_object(clean_scene, "terrain")
    mesh, material = terrain.data, terrain.data.materials[0]
    lit = clean_scene.chance_island.lighting
    renders = {}
    for model in ("PBR", "PHONG", "GOURAUD"):
        lit.shading_model = model
        assert clean_scene["ci_shading"] == {"PBR": 0, "PHONG": 1, "GOURAUD": 2}[model]
        renders[model] = render(clean_scene, tmp_path / f"{model}.png")[..., :3]
    assert terrain.data is mesh and terrain.data.materials[0] is material  # not rebuilt
    # The renders are deterministic (same seed, same samples): a switch that did nothing
    # would give 0. The carved terrain of this 64² island has smaller highlights for the two
    # to differ in than the earlier tents (0.0017-0.0020 on seeds 1-3 at 64²-128²).
    assert np.abs(renders["PHONG"] - renders["GOURAUD"]).mean() > 0.001
    assert np.abs(renders["PBR"] - renders["PHONG"]).mean() > 0.01


def test_per_vertex_lighting_is_evaluated_only_for_the_models_that_read_it(clean_scene):
    island(clean_scene, sky={"animate": False}, scatter={"enabled": False})
    terrain = collections.find_object(clean_scene, "terrain")
    lit = clean_scene.chance_island.lighting
    seen = {}
    for model in ("GOURAUD", "PBR", "PHONG"):
        lit.shading_model = model
        mod = terrain.modifiers[lighting.MODIFIER]
        clean_scene.view_layers[0].update()
        evaluated = terrain.evaluated_get(clean_scene.view_layers[0].depsgraph).data
        seen[model] = ("ci_g_lit" in evaluated.attributes, mod.show_viewport, mod.show_render)
    assert seen == {
        "GOURAUD": (True, True, True),
        "PHONG": (True, True, True),
        "PBR": (False, False, False),  # off: PBR reads none of it
    }


def test_cli_look_flags():
    import importlib.util

    path = os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "render.py")
    spec = importlib.util.spec_from_file_location("ci_render_cli", path)
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    args = cli.build_parser().parse_args(
        ["--time-of-day", "7.5", "--day-length", "120", "--shading", "gouraud"]
    )
    params = cli.island_params(args)
    assert params.sky.time_of_day == 7.5 and params.sky.day_length == 120
    assert params.lighting.shading_model == "GOURAUD"


def test_phong_and_gouraud_change_the_default_scene(clean_scene, tmp_path):
    """The default scene (seed 4, 64², 10 h) at 128x72: switching Phong <-> Gouraud
    changes at least 5 % of the pixels (sea, land and plants are all lit by the chosen
    model), and under either the sea reflects the sky (it is brighter towards the
    horizon, where Fresnel grows, not one flat navy)."""
    island(
        clean_scene,
        terrain={"seed": 4},
        sky={"time_of_day": 10.0, "animate": False},
    )
    clean_scene.render.resolution_x, clean_scene.render.resolution_y = 128, 72
    lit = clean_scene.chance_island.lighting
    out = {}
    for model in ("PHONG", "GOURAUD"):
        lit.shading_model = model
        out[model] = render(clean_scene, tmp_path / f"{model}.png", samples=16)[::-1, :, :3]
    diff = np.abs(out["PHONG"] - out["GOURAUD"]).max(axis=2)
    changed = float((diff > 4.0 / 255.0).mean())
    assert changed >= 0.05, changed
    # The sea's rows: the bottom quarter (near sea) against the rows just under the
    # horizon (far sea, grazing view): the far sea reflects more sky.
    sea = collections.find_object(clean_scene, "sea")
    assert sea is not None
    for model, px in out.items():
        lum = px.mean(axis=2)
        near = np.median(lum[-8:])
        h = int(round(0.3 * lum.shape[0]))  # the default camera's horizon (sky = 0.3)
        far = np.median(lum[h + 2 : h + 6])
        assert far > 1.3 * near, (model, far, near)


def test_rain_darkens_and_roughens_the_sea(clean_scene, tmp_path):
    """At 11 h, 160x90, the rainy frame is clearly darker than the dry one (it was 0.86x
    with the rain's sky and land alone), most of all on the sea, whose glints blur."""
    island(clean_scene, sky={"time_of_day": 11.0, "animate": False})
    api.apply_look(clean_scene)  # as render.py: pixels as a viewer sees them
    clean_scene.render.resolution_x, clean_scene.render.resolution_y = 160, 90
    dry = render(clean_scene, tmp_path / "dry.png", samples=4)[::-1, :, :3]
    clean_scene.chance_island.rain.enabled = True  # live
    wet = render(clean_scene, tmp_path / "wet.png", samples=4)[::-1, :, :3]
    luma = np.array([0.2126, 0.7152, 0.0722])
    ratio = (wet @ luma).mean() / (dry @ luma).mean()
    assert ratio < 0.75, ratio
    sea = slice(int(0.75 * wet.shape[0]), None)  # the near sea, below the island
    sea_ratio = (wet[sea] @ luma).mean() / (dry[sea] @ luma).mean()
    assert sea_ratio < 0.7, sea_ratio
    mat = collections.find_object(clean_scene, "sea").active_material
    assert mat.node_tree.nodes["wet"].outputs[0].default_value > 0.5
