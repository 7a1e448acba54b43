"""The scene camera: a view that frames the island, and optional moves over the frame range.

- ``still``: a level view under the sky that fits the land as large as the frame allows,
  from the sun's side of the island (or from ``azimuth``), optionally aimed at a target
  (:func:`still_framing`);
- ``orbit``: the same view on a rig at the island's centre, turning about Z by a
  simple-expression driver (``orbit_turns`` per loop of the frame range);
- ``coast``: a flight along the coast, out at sea: keyframed location and a keyframed
  look-at target (Track To constraint), both closed loops with Cycles modifiers.

Everything is placed from the terrain's bounds (:mod:`..core.staging`).
"""

from __future__ import annotations

import math

import bpy
import numpy as np
from mathutils import Matrix

from ..core import staging
from ..core.island import IslandParams
from ..core.terrain import TerrainMaps
from . import animation, collections, water
from .collections import PREFIX

PART = "Camera"
ROLE = "camera"
RIG_ROLE = "camera_rig"
TARGET_ROLE = "camera_target"
COAST_KEYS = 48
FRAMES_KEY = "ci_frame_range_initialised"


def fields_of_view(
    scene: bpy.types.Scene, cam: bpy.types.Camera, angle: float | None = None
) -> tuple[float, float]:
    """Horizontal and vertical field of view (radians) of ``cam`` rendering ``scene``
    (with ``angle``: of that lens angle on ``cam``'s sensor instead of its own)."""
    from ..core.frustum import blender_fov_y

    r = scene.render
    aspect = (r.resolution_x * r.pixel_aspect_x) / max(r.resolution_y * r.pixel_aspect_y, 1e-9)
    fov_y = blender_fov_y(cam.angle if angle is None else angle, aspect, cam.sensor_fit)
    fov_x = 2.0 * math.atan(math.tan(fov_y / 2.0) * aspect)
    return fov_x, fov_y


def still_framing(
    scene: bpy.types.Scene,
    params: IslandParams,
    maps: TerrainMaps,
    cam: bpy.types.Camera,
    bounds: staging.IslandBounds | None = None,
) -> tuple[staging.Framing, np.ndarray | None]:
    """The island camera's framing at the first frame, and the point it is aimed at.

    ``still``: :func:`..core.staging.frame_land` (the land as large as the frame allows
    under the sky); ``orbit``: :func:`..core.staging.frame_island` fitted from every
    azimuth. Both look from :func:`..core.staging.shot_azimuth`. Aimed at a target
    (not ``centre``) the camera stands where the framing at the
    :data:`..core.staging.REFERENCE_LENS` puts it and turns to the target.

    Returns
    -------
    (framing, target)
        ``target`` is None for ``centre``.
    """
    p = params.camera
    bounds = bounds or staging.island_bounds(maps)
    azimuth = staging.shot_azimuth(p, params.sky)
    target = staging.target_point(p.target, maps)
    fov_x, fov_y = fields_of_view(scene, cam)
    if target is not None:
        fov_x, fov_y = fields_of_view(
            scene, cam, 2.0 * math.atan(cam.sensor_width / (2.0 * staging.REFERENCE_LENS))
        )
    if p.move == "orbit":
        framing = staging.frame_island(
            bounds, fov_x, fov_y, p.elevation, azimuth, sky=p.sky, orbit=True
        )
    elif p.facing == "sun":
        points = staging.land_points(maps, bounds)
        framing, _ = staging.frame_land_facing_sun(points, bounds, fov_x, fov_y, p, params.sky)
    else:
        points = staging.land_points(maps, bounds)
        framing = staging.frame_land(points, bounds, fov_x, fov_y, p.elevation, azimuth, sky=p.sky)
    if target is not None:
        position, pivot = framing.position, framing.pivot
        if p.move == "orbit":
            # The orbit turns about the target's vertical, at the framed distance.
            pivot = np.array([target[0], target[1], pivot[2]])
            position = position - framing.pivot + pivot
        rotation = staging.look_rotation(position, target)
        pitch = math.asin(max(-1.0, min(1.0, float(rotation[2, 2]))))
        framing = staging.Framing(
            position, rotation, pivot, float(np.linalg.norm(position - pivot)), pitch
        )
    return framing, target


def _matrix(position: np.ndarray, rotation: np.ndarray) -> Matrix:
    m = Matrix.Identity(4)
    for i in range(3):
        for j in range(3):
            m[i][j] = float(rotation[i, j])
        m[i][3] = float(position[i])
    return m


def _remove_role(scene: bpy.types.Scene, role: str) -> None:
    ob = collections.find_object(scene, role)
    if ob is not None:
        data = ob.data
        animation.clear_animation(ob)
        bpy.data.objects.remove(ob)
        collections.free_if_unused(data)


def init_frame_range(scene: bpy.types.Scene) -> None:
    """Give a scene the default loop (:data:`.staging.DEFAULT_FRAME_RANGE`) the first time
    an island is built in it; later builds keep whatever range the user set."""
    if not scene.get(FRAMES_KEY):
        scene.frame_start, scene.frame_end = staging.DEFAULT_FRAME_RANGE
        scene[FRAMES_KEY] = True


def build_camera(
    scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps
) -> bpy.types.Object:
    """Create or update the island camera and its move; make it the scene camera
    unless the scene uses a camera of the user's.

    Parameters
    ----------
    scene, params, maps:
        As for every build step.

    Returns
    -------
    bpy.types.Object
        The camera object.
    """
    p = params.camera
    init_frame_range(scene)
    cam_data = bpy.data.cameras.get(f"{PREFIX}Camera") or bpy.data.cameras.new(f"{PREFIX}Camera")
    cam_data.lens = p.lens
    cam_data.sensor_fit = "AUTO"
    ob = collections.ensure_object(scene, PART, ROLE, f"{PREFIX}Camera", cam_data)
    # Start from a clean camera: no move, parent or constraint of an earlier build.
    animation.clear_animation(ob)
    for con in list(ob.constraints):
        ob.constraints.remove(con)
    ob.parent = None
    ob.matrix_parent_inverse = Matrix.Identity(4)
    ob.scale = (1.0, 1.0, 1.0)

    bounds = staging.island_bounds(maps)
    fov_x, fov_y = fields_of_view(scene, cam_data)
    framing, aim_at = still_framing(scene, params, maps, cam_data, bounds)
    position, target, distance = framing.position, framing.pivot, framing.distance
    if aim_at is not None:
        # What the lens sees is the aimed point: the orbiting light's distance.
        distance = float(np.linalg.norm(aim_at - position))
    # Far enough for the far-field sea out to the horizon (scene/water.py).
    far = max(distance + bounds.extent * 3.0, 1.01 * water.far_reach(bounds.extent))
    cam_data.clip_start = max(distance / 2000.0, 0.01)
    cam_data.clip_end = far
    fs, fe = scene.frame_start, scene.frame_end

    if p.move == "orbit":
        rig = collections.ensure_object(scene, PART, RIG_ROLE, f"{PREFIX}Camera Rig", None)
        rig.empty_display_type = "CIRCLE"
        rig.empty_display_size = bounds.radius
        rig.location = tuple(target)
        rig.rotation_euler = (0.0, 0.0, 0.0)
        animation.clear_animation(rig)
        expr = f"2 * pi * {p.orbit_turns} * {staging.LOOP_EXPRESSION}"
        animation.set_loop_driver(rig, "rotation_euler", 2, expr, scene)
        ob.parent = rig
        ob.matrix_basis = _matrix(position - target, framing.rotation)
    else:
        _remove_role(scene, RIG_ROLE)

    if p.move == "coast":
        # Level flight with the horizon where the still camera has it.
        pitch = staging.horizon_pitch(fov_y, p.sky)
        pos, targets = staging.coast_path(
            maps, bounds, COAST_KEYS, p.coast_offset, p.coast_altitude, pitch=pitch
        )
        aim = collections.ensure_object(scene, PART, TARGET_ROLE, f"{PREFIX}Camera Target", None)
        aim.empty_display_type = "SPHERE"
        aim.empty_display_size = bounds.radius * 0.02
        animation.clear_animation(aim)
        laps = p.orbit_turns
        reps = np.tile(np.arange(COAST_KEYS), laps)
        animation.keyframe_loop(aim, "location", targets[reps], fs, fe)
        ob.matrix_basis = _matrix(pos[0], staging.look_rotation(pos[0], targets[0]))
        animation.keyframe_loop(ob, "location", pos[reps], fs, fe)
        track = ob.constraints.new("TRACK_TO")
        track.target = aim
        track.track_axis = "TRACK_NEGATIVE_Z"
        track.up_axis = "UP_Y"
        # The flight sees the island from close by: a nearer near plane, and the
        # distance that sizes the orbiting light is the distance to what it looks at.
        cam_data.clip_start = max(bounds.radius * p.coast_altitude / 200.0, 0.01)
        distance = float(np.median(np.linalg.norm(targets - pos, axis=1)))
    else:
        _remove_role(scene, TARGET_ROLE)

    if p.move == "still":
        ob.matrix_basis = _matrix(position, framing.rotation)

    ob["ci_distance"] = float(distance)
    if scene.camera is None or scene.camera.get(collections.ROLE_KEY):
        scene.camera = ob
    return ob
