"""Frustum culling against the frames that will be rendered (seed 4.6).

For every rendered frame the scene camera's six planes are built with
:class:`..core.frustum.Frustum` and widened by the cull margin (so shadows and
reflections of things just outside the view survive). Then

- scattered props outside every frustum are not generated (the scatter points are
  regenerated and only the kept ones written);
- island objects whose world bounding box is outside every frustum at its pose of
  that frame are excluded from rendering (``hide_render``), and shown again by the
  next culling pass if they come into view.

A camera that does not move (no animation, driver or constraint on it or its parents)
has the same frustum at every frame: it culls with that one frustum and no frame walk.
Then a still object is tested with its bounding box, and an animated one with the sphere
its builder wrote as :data:`MOTION_KEY` (all the places it reaches over the loop); an
animated object without one is kept.

Objects that are too big to matter (terrain, sea), lights, cameras, the scatter
object (culled per instance) and anything with ``ci_keep_render`` set are left alone.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import bpy
import numpy as np

from ..core.frustum import Frustum, aabbs_in_any, blender_fov_y, spheres_in_any
from ..core.terrain import TerrainMaps
from . import collections
from . import scatter as scatter_scene

SETTINGS_KEY = "ci_culling"
CULLED_KEY = "ci_culled"
KEEP_KEY = "ci_keep_render"
MOTION_KEY = "ci_motion_sphere"
"""``[x, y, z, r]``: a sphere holding an animated object over the whole loop, in the
space of the object named by :data:`MOTION_FRAME_KEY` (world space when absent)."""
MOTION_FRAME_KEY = "ci_motion_frame"
NEVER_CULL_ROLES = frozenset(
    {"terrain", "sea", "sea_far", "scatter", *scatter_scene.PROTO_ROLES.values()}
)


@dataclasses.dataclass
class CullReport:
    """What one culling pass did (for the render log)."""

    enabled: bool
    frames: int
    instances_total: int
    instances_kept: int
    objects_total: int
    objects_culled: list[str]

    still: bool = False

    @property
    def instances_culled(self) -> int:
        """Scatter instances not generated."""
        return self.instances_total - self.instances_kept

    def summary(self) -> str:
        """One line for the log."""
        if not self.enabled:
            return (
                f"culling off: all {self.instances_total} scatter instances and "
                f"{self.objects_total} cullable objects rendered"
            )
        return (
            f"culled {self.instances_culled} of {self.instances_total} scatter instances and "
            f"{len(self.objects_culled)} of {self.objects_total} objects over {self.frames} "
            + ("frame (still camera)" if self.still else "frames")
        )


def store_settings(scene: bpy.types.Scene, enabled: bool, margin: float) -> None:
    """Remember the culling settings of the last build (margin in metres)."""
    scene[SETTINGS_KEY] = {"enabled": bool(enabled), "margin": float(margin)}


def camera_frustum(scene: bpy.types.Scene, cam: bpy.types.Object, margin: float = 0.0) -> Frustum:
    """The frustum of ``cam`` (at the current frame) rendering ``scene``, widened by margin."""
    r = scene.render
    aspect = (r.resolution_x * r.pixel_aspect_x) / max(r.resolution_y * r.pixel_aspect_y, 1e-9)
    data = cam.data
    if data.type != "PERSP":
        raise ValueError(f"camera {cam.name!r} is {data.type}: only perspective cameras cull")
    fov_y = blender_fov_y(data.angle, aspect, data.sensor_fit)
    f = Frustum.from_matrix(
        np.array(cam.matrix_world), fov_y, aspect, data.clip_start, data.clip_end
    )
    return f.expanded(margin) if margin > 0 else f


def _cullable(scene: bpy.types.Scene) -> list[bpy.types.Object]:
    root = collections.island_root(scene, create=False)
    if root is None:
        return []
    return [
        ob
        for ob in root.all_objects
        if ob.type in {"MESH", "CURVE", "CURVES", "POINTCLOUD", "VOLUME"}
        and ob.get(collections.ROLE_KEY) not in NEVER_CULL_ROLES
        and not ob.get(KEEP_KEY)
        and (ob.get(CULLED_KEY) or not ob.hide_render)
    ]


def _pause_modifiers(
    scene: bpy.types.Scene, cullable: list[bpy.types.Object]
) -> list[bpy.types.Modifier]:
    """Switch off (viewport) the node and ocean modifiers of island objects whose bounds
    don't matter (the sea's two ocean simulations were most of a still camera's culling)."""
    root = collections.island_root(scene, create=False)
    keep = set(cullable)
    paused = []
    for ob in root.all_objects if root is not None else ():
        if ob in keep:
            continue
        for mod in ob.modifiers:
            if mod.type in ("NODES", "OCEAN") and mod.show_viewport:
                mod.show_viewport = False
                paused.append(mod)
    return paused


def _world_aabb(ob: bpy.types.Object) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array([tuple(c) for c in ob.bound_box], dtype=float)
    m = np.array(ob.matrix_world)
    world = corners @ m[:3, :3].T + m[:3, 3]
    return world.min(axis=0), world.max(axis=0)


def is_animated(ob: bpy.types.Object | None) -> bool:
    """Whether ``ob`` or any of its parents moves: an action, a driver or a constraint."""
    while ob is not None:
        ad = ob.animation_data
        if ad is not None and (ad.action is not None or len(ad.drivers) > 0):
            return True
        if len(ob.constraints) > 0:
            return True
        ob = ob.parent
    return False


def set_motion_sphere(
    ob: bpy.types.Object, centre, radius: float, frame: bpy.types.Object | None = None
) -> None:
    """Record where an animated object can be over the loop (see :data:`MOTION_KEY`).

    Parameters
    ----------
    ob:
        The animated object.
    centre, radius:
        A sphere holding the object at every frame, in ``frame``'s space.
    frame:
        The object whose (still) world matrix places the sphere; None = world space.
    """
    ob[MOTION_KEY] = [float(c) for c in centre] + [float(radius)]
    if frame is not None:
        ob[MOTION_FRAME_KEY] = frame.name
    elif MOTION_FRAME_KEY in ob:
        del ob[MOTION_FRAME_KEY]


def _motion_sphere(ob: bpy.types.Object) -> tuple[np.ndarray, float] | None:
    """World centre and radius of ``ob``'s motion sphere; None without a usable one."""
    sphere = ob.get(MOTION_KEY)
    if sphere is None or len(sphere) != 4:
        return None
    centre = np.array(sphere[:3], dtype=float)
    name = ob.get(MOTION_FRAME_KEY)
    if name:
        frame = bpy.data.objects.get(name)
        if frame is None or is_animated(frame):
            return None
        m = np.array(frame.matrix_world)
        centre = m[:3, :3] @ centre + m[:3, 3]
        # A scaled frame scales the sphere: take the largest axis.
        return centre, float(sphere[3]) * float(np.linalg.norm(m[:3, :3], axis=0).max())
    return centre, float(sphere[3])


def _cull_still(
    scene: bpy.types.Scene, objects: list[bpy.types.Object], margin: float
) -> tuple[Frustum, np.ndarray]:
    """One frustum (the camera does not move) and which ``objects`` may be seen."""
    paused = _pause_modifiers(scene, objects)
    try:
        # One evaluation brings matrices and drivers up to date; no frame changes.
        scene.view_layers[0].update()
        frustum = camera_frustum(scene, scene.camera, margin)
        seen = np.ones(len(objects), dtype=bool)
        for i, ob in enumerate(objects):
            if is_animated(ob):
                sphere = _motion_sphere(ob)
                if sphere is not None:
                    seen[i] = bool(spheres_in_any([frustum], sphere[0][None], sphere[1])[0])
            else:
                lo, hi = _world_aabb(ob)
                seen[i] = bool(aabbs_in_any([frustum], lo[None], hi[None])[0])
    finally:
        for mod in paused:
            mod.show_viewport = True
    return frustum, seen


def cull_for_frames(
    scene: bpy.types.Scene,
    frames: Iterable[int] | None = None,
    maps: TerrainMaps | None = None,
) -> CullReport:
    """Cull the island for the frames that will be rendered.

    Parameters
    ----------
    scene:
        A scene with an island and a camera.
    frames:
        The frames to render; default the scene's frame range.
    maps:
        The terrain maps the island was just built from (the scatter's candidates are
        then not read back from the terrain mesh); None reads them back.

    Returns
    -------
    CullReport
    """
    settings = scene.get(SETTINGS_KEY, {"enabled": True, "margin": 0.0})
    enabled = bool(settings["enabled"]) and scene.camera is not None
    margin = float(settings["margin"])
    frame_list = (
        list(range(scene.frame_start, scene.frame_end + 1)) if frames is None else list(frames)
    )
    objects = _cullable(scene)
    # Everything we hid before is back in play: visibility is decided afresh.
    for ob in objects:
        if ob.get(CULLED_KEY):
            ob.hide_render = False
            del ob[CULLED_KEY]

    scatter_ob = collections.find_object(scene, scatter_scene.ROLE)
    pts = scatter_scene.candidates(scene, maps) if scatter_ob is not None else None
    total = len(pts) if pts is not None else 0

    if not enabled or not frame_list:
        if pts is not None:
            scatter_scene.write_points(scatter_ob, pts)
        return CullReport(False, len(frame_list), total, total, len(objects), [])

    still = not is_animated(scene.camera)
    culled = []
    if still:
        frustum, seen = _cull_still(scene, objects, margin)
        frusta = [frustum]
    else:
        frusta, seen = _walk_frames(scene, objects, frame_list, margin)
    for ob, keep in zip(objects, seen, strict=True):
        if not keep:
            ob.hide_render = True
            ob[CULLED_KEY] = True
            culled.append(ob.name)
    kept = 0
    if pts is not None:
        keep = spheres_in_any(frusta, pts.positions, pts.radii)
        scatter_scene.write_points(scatter_ob, pts.subset(keep))
        kept = int(keep.sum())
    frames = 1 if still else len(frame_list)
    return CullReport(True, frames, total, kept, len(objects), culled, still)


def _walk_frames(
    scene: bpy.types.Scene, objects: list[bpy.types.Object], frame_list: list[int], margin: float
) -> tuple[list[Frustum], np.ndarray]:
    """A moving camera: one frustum per frame, objects' boxes at each frame's pose."""
    frusta, mins, maxs = [], [], []
    current = scene.frame_current, scene.frame_subframe
    # The walk needs transforms only: geometry nodes on objects that are not culled (the
    # animated sea, rain, scatter, per-vertex shading) would be re-evaluated at every
    # frame for nothing (the sea alone made culling 240 frames take 13 s).
    paused = _pause_modifiers(scene, objects)
    try:
        for frame in frame_list:
            scene.frame_set(frame)
            frusta.append(camera_frustum(scene, scene.camera, margin))
            boxes = [_world_aabb(ob) for ob in objects]
            mins.append([b[0] for b in boxes])
            maxs.append([b[1] for b in boxes])
    finally:
        for mod in paused:
            mod.show_viewport = True
        scene.frame_set(current[0], subframe=current[1])
    if not objects:
        return frusta, np.zeros(0, dtype=bool)
    return frusta, aabbs_in_any(frusta, np.array(mins), np.array(maxs))
