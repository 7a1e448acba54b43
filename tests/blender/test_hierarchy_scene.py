"""Hierarchy, camera moves and frustum culling in Blender (seed 4.5, 4.6)."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from bpy_extras.object_utils import world_to_camera_view  # noqa: E402
from islands import small_island  # noqa: E402
from mathutils import Euler, Matrix, Vector  # noqa: E402
from pixels import render_cycles  # noqa: E402

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core import gimbal, staging  # noqa: E402
from chance_island_addon.core import hierarchy as ref  # noqa: E402
from chance_island_addon.core.frustum import Frustum, blender_fov_y  # noqa: E402
from chance_island_addon.core.terrain import generate_terrain  # noqa: E402
from chance_island_addon.scene import culling as culling_scene  # noqa: E402
from chance_island_addon.scene import scatter as scatter_scene  # noqa: E402

FRAMES = (1, 37, 120, 240)


def build(scene, **parts):
    params, report = small_island(scene, write=False, frame_start=False, **parts)
    return report, params


def obj(scene, role):
    return next(ob for ob in scene.objects if ob.get("ci_role") == role)


def local_matrix(ob) -> np.ndarray:
    """Blender's own loc/rot/scale as a matrix, built with mathutils (eq. 11/12, TRS)."""
    m = (
        Matrix.Translation(ob.location)
        @ Euler(ob.rotation_euler, "XYZ").to_matrix().to_4x4()
        @ Matrix.Diagonal((*ob.scale, 1.0))
    )
    return np.array(m)


def chain(ob):
    out = []
    while ob is not None:
        out.append(ob)
        ob = ob.parent
    return out[::-1]


def test_world_matrices_are_products_of_local_transforms(clean_scene):
    build(clean_scene)
    scene = clean_scene
    gimbal_obs = [ob for ob in scene.objects if str(ob.get("ci_role", "")).startswith("gimbal")]
    light = obj(scene, "orbit_light")
    assert len(gimbal_obs) >= 11
    deepest = max(gimbal_obs, key=lambda ob: len(chain(ob)))
    assert len(chain(deepest)) >= 5  # root, three rings, a sphere: a real hierarchy
    seen_matrices = set()
    for frame in FRAMES:
        scene.frame_set(frame)
        for ob in [*gimbal_obs, light]:
            nodes = chain(ob)
            # Equation 10: world = product of the parents' transforms x local. The chain
            # starts at the first object without a parent (the camera for the light).
            expected = np.eye(4)
            for node in nodes:
                expected = expected @ local_matrix(node)
            got = np.array(ob.matrix_world)
            np.testing.assert_allclose(got, expected, atol=1e-6 * max(1.0, abs(got).max()))
            # Equation 13: the normal matrix is the product of the nodes' normal matrices.
            normal = np.eye(3)
            for node in nodes:
                normal = normal @ ref.normal_matrix(local_matrix(node))
            want = np.linalg.inv(got[:3, :3].astype(float)).T
            np.testing.assert_allclose(normal, want, atol=1e-5 * abs(want).max())
        seen_matrices.add(np.array(deepest.matrix_world).round(3).tobytes())
    assert len(seen_matrices) == len(FRAMES)  # it moves


def test_gimbal_motion_is_the_core_channels(clean_scene):
    _, params = build(clean_scene)
    scene = clean_scene
    maps = generate_terrain(params.terrain)
    root = bpy.data.objects["CI Gimbal"]
    site, heading = tuple(root.location), root.rotation_euler.z
    nodes = gimbal.gimbal_nodes(params.hierarchy, staging.island_bounds(maps), maps, site, heading)
    axes = set()
    for frame in (5, 100):
        scene.frame_set(frame)
        phase = staging.loop_phase(frame, scene.frame_start, scene.frame_end)
        for node in nodes:
            ob = bpy.data.objects[f"CI {node.name}"]
            rot = list(node.rotation)
            scale = node.scale
            for c in node.channels:
                if c.path == "rotation_euler":
                    rot[c.index] = float(c.value(phase))
                    axes.add(c.index)
                else:
                    scale = float(c.value(phase))
            local = ref.trs_matrix(node.location, rot, scale, order="TRS")
            np.testing.assert_allclose(np.array(ob.matrix_basis), local, atol=1e-4)
    assert axes == {0, 1, 2}


def test_drivers_are_simple_expressions(clean_scene):
    build(clean_scene, camera={"move": "orbit"})
    drivers = [
        d for ob in clean_scene.objects if ob.animation_data for d in ob.animation_data.drivers
    ]
    assert len(drivers) >= 20
    assert all(d.driver.is_simple_expression and d.driver.is_valid for d in drivers)


def test_point_light_follows_its_sphere_round_the_camera(clean_scene):
    build(clean_scene, camera={"move": "orbit"})
    scene = clean_scene
    light, ball, cam = obj(scene, "orbit_light"), obj(scene, "light_sphere"), scene.camera
    assert light.parent == ball and ball.parent.parent == cam
    offsets = []
    for frame in FRAMES:
        scene.frame_set(frame)
        lp = light.matrix_world.translation
        assert (lp - ball.matrix_world.translation).length < 1e-6 * max(lp.length, 1)
        offsets.append(np.array(cam.matrix_world.inverted() @ lp))
    radii = np.linalg.norm(offsets, axis=1)
    np.testing.assert_allclose(radii, radii[0], rtol=1e-5)  # on a circle round the camera
    assert np.ptp(np.array(offsets), axis=0).max() > 0.5 * radii[0]  # and goes round it


@pytest.mark.parametrize("move", ["orbit", "coast"])
def test_animation_loops(clean_scene, move):
    build(clean_scene, camera={"move": move})
    scene = clean_scene
    # The sun and moon follow the day-night cycle (day_length frames), not the frame range.
    animated = [
        ob
        for ob in scene.objects
        if (ob.animation_data or ob.parent or ob.constraints)
        and ob.get("ci_role") not in {"sun", "moon"}
    ]
    assert scene.camera in animated

    def pose(frame):
        scene.frame_set(frame)
        return {ob.name: np.array(ob.matrix_world) for ob in animated}

    first, after, middle = pose(scene.frame_start), pose(scene.frame_end + 1), pose(100)
    for name in first:
        np.testing.assert_allclose(after[name], first[name], atol=1e-3)
    assert not np.allclose(middle[scene.camera.name], first[scene.camera.name])


def test_default_frame_range_is_set_once(clean_scene):
    clean_scene.frame_end = 77
    build(clean_scene)
    assert (clean_scene.frame_start, clean_scene.frame_end) == staging.DEFAULT_FRAME_RANGE
    clean_scene.frame_end = 100
    build(clean_scene)
    assert clean_scene.frame_end == 100  # the user's range survives regeneration


def _land_corners(scene):
    terrain = obj(scene, "terrain")
    me = terrain.data
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.attributes["position"].data.foreach_get("vector", co)
    co = co.reshape(-1, 3)
    land = co[co[:, 2] > 0]
    lo, hi = land.min(axis=0), land.max(axis=0)
    return [Vector((x, y, z)) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (0, hi[2])]


@pytest.mark.parametrize("extent", [300.0, 3000.0])
def test_camera_frames_the_whole_island(clean_scene, extent):
    build(clean_scene, terrain={"extent": extent, "height_scale": extent / 8})
    scene, cam = clean_scene, clean_scene.camera
    corners = _land_corners(scene)
    terrain = obj(scene, "terrain")
    co = np.empty(len(terrain.data.vertices) * 3, np.float32)
    terrain.data.attributes["position"].data.foreach_get("vector", co)
    co = co.reshape(-1, 3)
    land = [Vector(p) for p in co[co[:, 2] > 0.5][::5]]
    for move in ("still", "orbit"):
        build(
            scene,
            terrain={"extent": extent, "height_scale": extent / 8},
            camera={"move": move},
        )
        # The still shot fits the land itself (its box's corners lie out at sea); the
        # orbit the box, from every side.
        for frame in (1, 60, 130):
            scene.frame_set(frame)
            for c in land if move == "still" else corners:
                v = world_to_camera_view(scene, cam, c)
                assert 0.0 < v.x < 1.0 and 0.0 < v.y < 1.0 and v.z > 0, (move, frame, v)


CAMERAS = [
    (20.0, 64, 48, "AUTO"),
    (50.0, 160, 90, "AUTO"),
    (85.0, 48, 64, "AUTO"),
    (35.0, 90, 160, "HORIZONTAL"),
    (120.0, 100, 100, "VERTICAL"),
    (28.0, 200, 50, "VERTICAL"),
]


@pytest.mark.parametrize("fov_deg,width,height,fit", CAMERAS)
def test_frustum_agrees_with_world_to_camera_view(clean_scene, fov_deg, width, height, fit):
    scene = clean_scene
    scene.render.resolution_x, scene.render.resolution_y = width, height
    data = bpy.data.cameras.new("probe")
    data.sensor_fit = fit
    data.angle = math.radians(fov_deg)
    data.clip_start, data.clip_end = 0.5, 60.0
    cam = bpy.data.objects.new("probe", data)
    scene.collection.objects.link(cam)
    rng = np.random.default_rng(int(fov_deg * width))
    cam.location = tuple(rng.normal(size=3) * 5)
    cam.rotation_euler = tuple(rng.uniform(-math.pi, math.pi, 3))
    bpy.context.view_layer.update()
    aspect = width / height
    f = Frustum.from_matrix(
        np.array(cam.matrix_world),
        blender_fov_y(data.angle, aspect, fit),
        aspect,
        data.clip_start,
        data.clip_end,
    )
    # Points in and around the view volume, in camera space (-Z forward), then to world.
    m = np.array(cam.matrix_world)
    n = 4000
    depth = rng.uniform(-5.0, 70.0, n)
    tan_y = math.tan(blender_fov_y(data.angle, aspect, fit) / 2)
    spread = np.abs(depth)[:, None] * [tan_y * aspect, tan_y] * 1.4
    local = np.column_stack([rng.uniform(-1, 1, (n, 2)) * spread, -depth])
    pts = local @ m[:3, :3].T + m[:3, 3]
    ours = f.contains_points(pts)
    dist = np.abs(f.signed_distances(pts)).min(axis=1)
    blender = np.empty(len(pts), bool)
    for i, p in enumerate(pts):
        v = world_to_camera_view(scene, cam, Vector(p))
        blender[i] = 0 < v.x < 1 and 0 < v.y < 1 and data.clip_start < v.z < data.clip_end
    clear = dist > 1e-6  # points on a plane within rounding are either
    assert clear.sum() > 3900
    assert 500 < ours.sum() < 3500
    np.testing.assert_array_equal(ours[clear], blender[clear])


# Render tests compare images: a fixed, bright noon keeps their noise floor low.
NOON = {"time_of_day": 12.0, "animate": False}


def _partial_view(scene, **extra):
    """A coast flight rendered for a few frames: the camera sees part of the island."""
    # A 70 mm lens: at 35 mm these first frames see the gimbal on its headland too.
    values = {
        "camera": {"move": "coast", "lens": 70.0},
        "scatter": {"density": 6.0},
        "sky": dict(NOON),
    }
    for k, v in extra.items():
        values.setdefault(k, {}).update(v)
    build(scene, **values)
    return api.cull_for_frames(scene, [1, 2, 3])


def _count(ev) -> int:
    dg = bpy.context.evaluated_depsgraph_get()
    return sum(1 for inst in dg.object_instances if inst.is_instance and inst.parent == ev)


def test_culling_removes_exactly_the_instances_outside(clean_scene):
    scene = clean_scene
    report = _partial_view(scene)
    ob = obj(scene, "scatter")
    cands = scatter_scene.candidates(scene)
    assert report.instances_total == len(cands) > 300
    assert 0 < report.instances_kept < report.instances_total
    # The same decision recomputed here from the camera of each frame.
    margin = scene["ci_culling"]["margin"]
    keep = np.zeros(len(cands), bool)
    inside_view = np.zeros(len(cands), bool)
    for frame in (1, 2, 3):
        scene.frame_set(frame)
        cam = scene.camera
        f = culling_scene.camera_frustum(scene, cam, margin)
        keep |= f.intersects_spheres(cands.positions, cands.radii)
        for i, p in enumerate(cands.positions):
            v = world_to_camera_view(scene, cam, Vector(p.tolist()))
            if 0 < v.x < 1 and 0 < v.y < 1 and cam.data.clip_start < v.z < cam.data.clip_end:
                inside_view[i] = True
    written = np.empty(len(ob.data.vertices) * 3, np.float32)
    ob.data.attributes["position"].data.foreach_get("vector", written)
    np.testing.assert_array_equal(written.reshape(-1, 3), cands.positions[keep])
    assert keep[inside_view].all()  # nothing the camera sees is culled
    assert (~keep).sum() > 100
    assert _count(ob.evaluated_get(bpy.context.evaluated_depsgraph_get())) == keep.sum()
    # Culling off generates every candidate.
    off = _partial_view(scene, camera={"culling": False})
    assert not off.enabled and len(ob.data.vertices) == len(cands)


def test_objects_never_in_view_are_excluded_from_rendering(clean_scene):
    scene = clean_scene
    report = _partial_view(scene)
    culled = [bpy.data.objects[n] for n in report.objects_culled]
    assert culled and all(ob.hide_render for ob in culled)
    for frame in (1, 2, 3):
        scene.frame_set(frame)
        for ob in culled:
            for corner in ob.bound_box:
                v = world_to_camera_view(scene, scene.camera, ob.matrix_world @ Vector(corner))
                assert not (0 < v.x < 1 and 0 < v.y < 1 and v.z > 0), ob.name
    # The full loop sees them again.
    full = api.cull_for_frames(scene)
    assert len(full.objects_culled) < len(culled)
    assert all(
        not bpy.data.objects[n].hide_render
        for n in report.objects_culled
        if n not in full.objects_culled
    )


def test_still_camera_culls_with_one_frustum_and_no_frame_walk(clean_scene):
    """A camera that never moves culls once; what it hides is out of view at every frame."""
    scene = clean_scene
    report, _ = build(scene, camera={"lens": 70.0, "facing": "azimuth"}, scatter={"density": 6.0})
    assert report.culling.still and report.culling.frames == 1
    # Turn the (still) camera aside: part of the island and of the hierarchy is out.
    scene.camera.rotation_euler.z -= 0.3
    walked = []

    def count(scene_, *args):
        walked.append(scene_.frame_current)

    bpy.app.handlers.frame_change_pre.append(count)
    try:
        again = api.cull_for_frames(scene)
    finally:
        bpy.app.handlers.frame_change_pre.remove(count)
    assert walked == []  # no frame was set: one frustum for the whole loop
    assert again.still and again.frames == 1
    assert 0 < again.instances_kept < again.instances_total
    # The scatter decision is the one frustum's.
    margin = scene["ci_culling"]["margin"]
    f = culling_scene.camera_frustum(scene, scene.camera, margin)
    cands = scatter_scene.candidates(scene)
    ob = obj(scene, "scatter")
    written = np.empty(len(ob.data.vertices) * 3, np.float32)
    ob.data.attributes["position"].data.foreach_get("vector", written)
    keep = f.intersects_spheres(cands.positions, cands.radii)
    np.testing.assert_array_equal(written.reshape(-1, 3), cands.positions[keep])
    # Culled objects (animated ones too) stay out of the view over the whole loop.
    culled = [bpy.data.objects[n] for n in again.objects_culled]
    assert culled, "the test view should hide something"
    kept_moving = [
        ob
        for ob in culling_scene._cullable(scene)
        if culling_scene.is_animated(ob) and not ob.hide_render
    ]
    for frame in range(scene.frame_start, scene.frame_end + 1, 12):
        scene.frame_set(frame)
        for ob in culled:
            for corner in ob.bound_box:
                v = world_to_camera_view(scene, scene.camera, ob.matrix_world @ Vector(corner))
                assert not (0 < v.x < 1 and 0 < v.y < 1 and v.z > 0), (ob.name, frame)
    assert kept_moving  # the gimbal in view is kept


def _render(scene, path, seed: int = 0, samples: int = 2) -> np.ndarray:
    return render_cycles(scene, path, samples, seed)[..., :3]


def _blocks(img: np.ndarray, k: int = 3) -> np.ndarray:
    """Means over k×k pixel blocks: sampling noise averages out, a tree's pixels do not."""
    h, w = img.shape[0] // k * k, img.shape[1] // k * k
    return img[:h, :w].reshape(h // k, k, w // k, k, -1).mean(axis=(1, 3))


def test_render_with_culling_matches_render_without(clean_scene, tmp_path):
    scene = clean_scene
    scene.render.resolution_x, scene.render.resolution_y = 96, 54
    on = _partial_view(scene)
    assert on.instances_culled > 0 and on.objects_culled
    scene.frame_set(2)
    # Compared on 3x3 block means: at 48 samples the per-pixel noise of the lit terrain is
    # as large as the scatter's effect (0.034 against 0.039), on blocks it is a quarter.
    a = _blocks(_render(scene, os.path.join(tmp_path, "on.png"), samples=48))
    # The noise floor: the same scene with another sampling seed. (A rebuilt scene is
    # not bit-exact at 2 samples either: the BVH changes the paths.)
    noise = np.abs(
        a - _blocks(_render(scene, os.path.join(tmp_path, "on2.png"), seed=1, samples=48))
    ).mean()
    assert noise > 0
    off = _partial_view(scene, camera={"culling": False})
    assert off.instances_kept > on.instances_kept
    scene.frame_set(2)
    b = _blocks(_render(scene, os.path.join(tmp_path, "off.png"), samples=48))
    diff = np.abs(a - b).mean()
    assert diff <= 1.2 * noise
    # ... while the scatter itself is clearly in the picture: without it the image changes.
    build(scene, camera={"move": "coast"}, scatter={"enabled": False}, sky=dict(NOON))
    scene.frame_set(2)
    c = _blocks(_render(scene, os.path.join(tmp_path, "none.png"), samples=48))
    effect = np.abs(a - c).mean()
    assert effect > 1.5 * noise and effect > 2.5 * diff


def test_gimbal_is_in_the_picture(clean_scene, tmp_path):
    scene = clean_scene
    # Only the gimbal differs between the two renders: the hierarchy's lights are kept off.
    lights_off = {"orbit_light": False, "lighthouse": False}
    build(scene, hierarchy=lights_off)
    root = obj(scene, "gimbal")
    v = world_to_camera_view(scene, scene.camera, root.matrix_world.translation)
    assert 0.1 < v.x < 0.9 and 0.1 < v.y < 0.95
    a = _render(scene, os.path.join(tmp_path, "with.png"))
    build(scene, hierarchy={"enabled": False, **lights_off})
    assert not any(str(ob.get("ci_role", "")).startswith("gimbal") for ob in scene.objects)
    b = _render(scene, os.path.join(tmp_path, "without.png"))
    h, w = a.shape[:2]
    x, y = int(v.x * w), int(v.y * h)  # image rows count from the bottom, as camera y does
    win = (slice(max(y - 4, 0), y + 5), slice(max(x - 4, 0), x + 5))
    rest = np.abs(a - b).mean()
    assert np.abs(a[win] - b[win]).mean() > 0.05 > rest


@pytest.mark.parametrize("move", ["still", "orbit"])
def test_first_build_of_a_file_faces_the_lighthouse_as_a_rebuild_does(clean_scene, move):
    # The lighthouse faces the island camera where it stands in this build; in a new file
    # the camera was only just placed (its world matrix not evaluated yet).
    roles = ("lighthouse", "lighthouse_head")
    build(clean_scene, camera={"move": move})
    first = [np.array(obj(clean_scene, role).matrix_basis) for role in roles]
    build(clean_scene, camera={"move": move})
    again = [np.array(obj(clean_scene, role).matrix_basis) for role in roles]
    np.testing.assert_array_equal(first, again)
