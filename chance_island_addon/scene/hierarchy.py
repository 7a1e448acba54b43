"""The hierarchy (seed 4.5): a gimbal with scaling spheres, a light orbiting the camera,
and a lighthouse whose spot sweeps the sea. Real parenting, simple-expression drivers.

Layout and motion come from :mod:`..core.gimbal`; each animated channel is a driver
whose expression is :meth:`..core.gimbal.Channel.expression`, so numpy and Blender
evaluate the same function (the tests check world matrices against
:mod:`..core.hierarchy`).
"""

from __future__ import annotations

import math

import bpy
import numpy as np
from mathutils import Matrix

from ..core import gimbal, staging
from ..core.island import IslandParams
from ..core.scatter import icosphere
from ..core.terrain import TerrainMaps
from . import animation, camera, collections, culling, sky
from .collections import PREFIX
from .materials import named_material

PART = "Hierarchy"
OWNER_KEY = "ci_owner"
OWNER = "hierarchy"

MATERIALS = {
    "metal": (f"{PREFIX}Hierarchy Metal", "CI Hierarchy Metal"),
    "glow": (f"{PREFIX}Hierarchy Glow", "CI Hierarchy Glow"),
    # The gimbal's own spheres: the glow on a dark amber glass, dimmed by day
    # (_glow_follows_the_lamps).
    "gimbal_glow": (f"{PREFIX}Gimbal Glow", "CI Gimbal Glow"),
    "stone": (f"{PREFIX}Hierarchy Stone", "CI Hierarchy Stone"),
}

# Orbiting light: height of its circle above the camera's view axis, as a fraction of
# the orbit radius (so it crosses the upper part of the picture, not the middle).
ORBIT_LIFT = 0.18


def material(kind: str) -> bpy.types.Material:
    """Our material of ``kind`` (``"metal"`` or ``"glow"``), built from its spec."""
    return named_material(*MATERIALS[kind])


def mesh_from_arrays(
    name: str, verts: np.ndarray, faces: np.ndarray, mat: bpy.types.Material
) -> bpy.types.Mesh:
    """A smooth mesh ``name`` (rewritten in place when it exists) with one material."""
    me = bpy.data.meshes.get(name)
    if me is None:
        me = bpy.data.meshes.new(name)
    else:
        me.clear_geometry()
    faces = faces.tolist() if isinstance(faces, np.ndarray) else [list(map(int, f)) for f in faces]
    me.from_pydata(np.asarray(verts).tolist(), [], faces, shade_flat=False)
    me.update()
    if not me.materials:
        me.materials.append(mat)
    else:
        me.materials[0] = mat
    return me


def torus(major: float, minor: float, seg: int = 64, ring: int = 12):
    """Torus in the XY plane: ``(verts, quads)``."""
    u = np.linspace(0, 2 * np.pi, seg, endpoint=False)[:, None]
    v = np.linspace(0, 2 * np.pi, ring, endpoint=False)[None, :]
    r = np.broadcast_to(major + minor * np.cos(v), (seg, ring))
    z = np.broadcast_to(minor * np.sin(v), r.shape)
    verts = np.stack([r * np.cos(u), r * np.sin(u), z], axis=-1).reshape(-1, 3)
    i = np.arange(seg)[:, None]
    j = np.arange(ring)[None, :]
    a = i * ring + j
    b = ((i + 1) % seg) * ring + j
    c = ((i + 1) % seg) * ring + (j + 1) % ring
    d = i * ring + (j + 1) % ring
    return verts, np.stack([a, b, c, d], axis=-1).reshape(-1, 4)


def tower(height: float, radius: float, seg: int = 24):
    """A tapered round tower standing on z = 0 (open at the bottom): ``(verts, faces)``."""
    a = np.linspace(0, 2 * np.pi, seg, endpoint=False)
    bottom = np.column_stack([radius * np.cos(a), radius * np.sin(a), np.zeros(seg)])
    top = np.column_stack(
        [0.65 * radius * np.cos(a), 0.65 * radius * np.sin(a), np.full(seg, height)]
    )
    verts = np.vstack([bottom, top, [[0.0, 0.0, height]]])
    i = np.arange(seg)
    sides = np.column_stack([i, (i + 1) % seg, seg + (i + 1) % seg, seg + i])
    cap = [[seg + k, seg + (k + 1) % seg, 2 * seg, 2 * seg] for k in range(seg)]
    faces = [list(f) for f in sides] + [f[:3] for f in cap]
    return verts, faces


def _unit_sphere(kind: str = "glow") -> bpy.types.Mesh:
    v, f = icosphere(3)
    name = f"{PREFIX}Hierarchy Sphere" if kind == "glow" else f"{PREFIX}Gimbal Sphere"
    return mesh_from_arrays(name, v, f, material(kind))


def _place(
    scene: bpy.types.Scene,
    role: str,
    name: str,
    data,
    parent: bpy.types.Object | None,
    location=(0.0, 0.0, 0.0),
    rotation=(0.0, 0.0, 0.0),
    scale: float = 1.0,
    built: set | None = None,
) -> bpy.types.Object:
    ob = collections.ensure_object(scene, PART, role, f"{PREFIX}{name}", data)
    ob[OWNER_KEY] = OWNER
    animation.clear_animation(ob)
    ob.parent = parent
    # Identity parent inverse: the world matrix is exactly parent world x local (eq. 10).
    ob.matrix_parent_inverse = Matrix.Identity(4)
    ob.rotation_mode = "XYZ"
    ob.location = tuple(float(x) for x in location)
    ob.rotation_euler = tuple(float(x) for x in rotation)
    ob.scale = (scale, scale, scale)
    if built is not None:
        built.add(role)
    return ob


def _drive(scene: bpy.types.Scene, ob: bpy.types.Object, channel: gimbal.Channel) -> None:
    indices = range(3) if channel.index < 0 else [channel.index]
    for i in indices:
        animation.set_loop_driver(ob, channel.path, i, channel.expression(), scene)


def role_of(name: str) -> str:
    """Role key of a gimbal node name (``"Ring 2 Sphere 1"`` → ``"gimbal_ring_2_sphere_1"``)."""
    key = name.lower().replace(" ", "_")
    return key if key.startswith("gimbal") else f"gimbal_{key}"


def build_hierarchy(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps) -> None:
    """Build (or remove, when disabled) the gimbal, the orbiting light and the lighthouse.

    Runs after the camera step: the orbiting light is parented to the island camera.
    """
    p = params.hierarchy
    built: set[str] = set()
    # (the lamps' day-night drivers are written at the end, from the sky settings)
    if p.enabled:
        bounds = staging.island_bounds(maps)
        sphere = _unit_sphere()
        metal = material("metal")
        # One evaluation of the layer for both: the gimbal keeps clear of the lighthouse.
        site = _lighthouse_site(scene, maps, bounds) if p.lighthouse else None
        dimmed = _unit_sphere("gimbal_glow")
        _build_gimbal(scene, params, bounds, maps, dimmed, metal, built, site)
        if p.orbit_light:
            _build_orbit_light(scene, p, bounds, sphere, built)
        if p.lighthouse:
            _build_lighthouse(scene, p, bounds, maps, sphere, metal, built, site)
    _remove_stale(scene, built)
    sky.apply_lamp_drivers(scene, params.sky)
    _glow_follows_the_lamps(scene)


def _glow_follows_the_lamps(scene: bpy.types.Scene) -> None:
    """The gimbal's glowing spheres shine as the lamps do: their emission is the spec's
    times the lamps' share of their night power (a driver reading a lamp's driven
    energy: 5 % by day, all of it at night). At full glow by day they were the brightest
    things in the default shot, seven times the island's mean brightness. The lamps'
    own bulbs (the orbiting light's sphere, the lighthouse lamp) keep their glow: a
    lighthouse's lamp shines at golden hour (and bloom has its sources)."""
    from .. import nodes
    from .drivers import set_driver

    mat = material("gimbal_glow")
    bsdf = mat.node_tree.nodes.get("bsdf") if mat.node_tree else None
    if bsdf is None:
        return
    socket = bsdf.inputs["Emission Strength"]
    path = socket.path_from_id("default_value")
    spec = nodes.get_spec(MATERIALS["gimbal_glow"][1])
    full = float(spec["nodes"]["bsdf"]["inputs"]["Emission Strength"])
    lamp = None
    for role in ("orbit_light", "lighthouse_spot"):
        ob = collections.find_object(scene, role)
        if ob is not None and ob.type == "LIGHT" and sky.LAMP_POWER_KEY in ob.data:
            lamp = ob.data
            break
    if lamp is None:
        try:
            mat.node_tree.driver_remove(path)
        except TypeError:
            pass
        socket.default_value = full
        return
    power = float(f"{float(lamp[sky.LAMP_POWER_KEY]):.6g}")
    set_driver(mat.node_tree, path, -1, f"{full!r}*e/{power!r}", [("e", lamp, "energy")])


def _still_view(scene: bpy.types.Scene, params: IslandParams, maps: TerrainMaps, bounds):
    """The default shot's position, rotation and fields of view: the island camera's
    framing at the first frame (for a coast flight too: the gimbal keeps the place
    composed for the still shot), or None without an island camera."""
    cam = collections.find_object(scene, "camera")
    if cam is None:
        return None
    fov_x, fov_y = camera.fields_of_view(scene, cam.data)
    framing, _ = camera.still_framing(scene, params, maps, cam.data, bounds)
    return np.asarray(framing.position), np.asarray(framing.rotation), fov_x, fov_y


def _flight_views(
    maps: TerrainMaps, camera_params: staging.CameraParams, bounds, fov_y: float
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The coast flight's views at its keys (as ``scene/camera.py`` flies it: every
    fourth key), for the gimbal's site; none for the other cameras."""
    p = camera_params
    if p.move != "coast":
        return []
    pitch = staging.horizon_pitch(fov_y, p.sky)
    pos, targets = staging.coast_path(
        maps, bounds, camera.COAST_KEYS, p.coast_offset, p.coast_altitude, pitch=pitch
    )
    return [(pos[i], staging.look_rotation(pos[i], targets[i])) for i in range(0, len(pos), 4)]


def site_of_gimbal(
    scene: bpy.types.Scene,
    params: IslandParams,
    bounds: staging.IslandBounds,
    maps: TerrainMaps,
    lighthouse: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[float, float, float] | None:
    """Where the gimbal's root stands: :func:`..core.gimbal.gimbal_site` for the still
    shot of the island camera, away from the lighthouse (its ``(foot, outward)``; None:
    found here); None keeps it over the mountains (no camera, or no land cell in the
    frame)."""
    view = _still_view(scene, params, maps, bounds)
    if view is None:
        return None
    pos, rot, fov_x, fov_y = view
    p = params.hierarchy
    reach = gimbal.gimbal_reach(gimbal.gimbal_nodes(p, bounds, maps))
    avoid = None
    if p.lighthouse:
        avoid = (lighthouse or _lighthouse_site(scene, maps, bounds))[0]
    # A coast flight sees the island from its coast: the gimbal must not stand over the
    # mountains' skyline there either (it showed its rings above them).
    views = _flight_views(maps, params.camera, bounds, fov_y)
    return gimbal.gimbal_site(maps, bounds, reach, pos, rot, fov_x, fov_y, avoid, views)


def _build_gimbal(scene, params, bounds, maps, sphere, metal, built, lighthouse) -> None:
    p = params.hierarchy
    objects: dict[str, bpy.types.Object] = {}
    site = site_of_gimbal(scene, params, bounds, maps, lighthouse)
    view = _still_view(scene, params, maps, bounds) if site is not None else None
    heading = gimbal.facing_heading(site, view[0]) if view is not None else 0.0
    nodes = gimbal.gimbal_nodes(p, bounds, maps, site, heading)
    # Where the turning, pulsing gimbal can be over the loop (still-camera culling).
    centre, reach = nodes[0].location, gimbal.gimbal_reach(nodes)
    if site is not None:
        # A monument on the headland: the gimbal turns on top of a stone column.
        foot, height, radius = gimbal.plinth(maps, site, reach, p.size * bounds.radius)
        v, f = tower(height, radius / 0.8, seg=16)
        me = mesh_from_arrays(f"{PREFIX}Gimbal Plinth", v, f, material("stone"))
        _place(scene, "gimbal_plinth", "Gimbal Plinth", me, None, foot, built=built)
    for node in nodes:
        if node.kind == "ring":
            v, f = torus(node.radius, node.tube)
            data = mesh_from_arrays(f"{PREFIX}{node.name}", v, f, metal)
        elif node.kind == "sphere":
            data = sphere
        else:
            data = None
        ob = _place(
            scene,
            role_of(node.name),
            node.name,
            data,
            objects.get(node.parent) if node.parent else None,
            node.location,
            node.rotation,
            node.scale,
            built,
        )
        if data is None:
            ob.empty_display_type = "PLAIN_AXES"
            ob.empty_display_size = p.size * bounds.radius
        for channel in node.channels:
            _drive(scene, ob, channel)
        if node.parent:
            culling.set_motion_sphere(ob, centre, reach)
        objects[node.name] = ob


def _build_orbit_light(scene, p, bounds, sphere, built) -> None:
    cam = collections.find_object(scene, "camera")
    if cam is None:
        return
    distance = float(cam.get("ci_distance", bounds.radius * 2.0))
    radius = p.orbit_radius * distance
    pivot = _place(scene, "light_orbit", "Light Orbit", None, cam, built=built)
    pivot.empty_display_type = "CIRCLE"
    pivot.empty_display_size = radius
    spin = gimbal.Channel("rotation_euler", 1, "linear", p.orbit_turns)
    _drive(scene, pivot, spin)
    ball = _place(
        scene,
        "light_sphere",
        "Light Sphere",
        sphere,
        pivot,
        (radius, ORBIT_LIFT * radius, 0.0),
        # A lamp's bulb, not a ball: 0.7 deg across from the camera (at 0.04 of the
        # orbit radius it was 4.6 deg, filling part of a frame as it passed in front).
        scale=0.006 * radius,
        built=built,
    )
    # The light sits inside its sphere: the sphere must not shadow it.
    ball.visible_shadow = False
    # It circles the camera at this distance (culling of a still camera).
    reach = math.hypot(radius, ORBIT_LIFT * radius) + ball.scale[0]
    culling.set_motion_sphere(ball, (0.0, 0.0, 0.0), reach, frame=cam)
    light = bpy.data.lights.get(f"{PREFIX}Orbit Light")
    if light is None or light.type != "POINT":
        light = bpy.data.lights.new(f"{PREFIX}Orbit Light", "POINT")
    light.color = (1.0, 0.72, 0.4)
    light.energy = gimbal.lamp_power(p.light_power, gimbal.ORBIT_REACH * distance)
    light[sky.LAMP_POWER_KEY] = light.energy  # dimmed by day (sky.apply_lamp_drivers)
    light.shadow_soft_size = 0.03 * radius
    lamp = _place(scene, "orbit_light", "Orbit Light", light, ball, built=built)
    # Undo the sphere's scale so the light's own size is in metres.
    lamp.scale = (1.0 / ball.scale[0],) * 3


def _lighthouse_site(scene, maps, bounds):
    """The lighthouse's foot and outward direction (:func:`..core.gimbal.lighthouse_site`,
    facing the island camera where it is now)."""
    cam = collections.find_object(scene, "camera")
    if cam is None:
        toward = bounds.centre
    elif culling.is_animated(cam) or cam.parent is not None:
        # A camera placed in this build has a stale matrix_world until the view layer is
        # evaluated; without this the first build of a file faced another way.
        scene.view_layers[0].update()
        toward = np.array(cam.matrix_world.translation)
    else:
        # A still camera's world matrix is its own: no evaluation of the whole layer
        # (the sea's modifiers, the terrain: about 0.05 s at 1024²).
        toward = np.array(cam.matrix_basis.translation)
    return gimbal.lighthouse_site(maps, bounds, toward)


def _build_lighthouse(scene, p, bounds, maps, sphere, metal, built, site) -> None:
    foot, outward = site
    height = 0.05 * bounds.radius
    width = 0.012 * bounds.radius
    v, f = tower(height, width)
    me = mesh_from_arrays(f"{PREFIX}Lighthouse", v, f, metal)
    base = _place(scene, "lighthouse", "Lighthouse", me, None, foot, built=built)
    heading = math.atan2(outward[1], outward[0])
    head = _place(
        scene,
        "lighthouse_head",
        "Lighthouse Head",
        None,
        base,
        (0, 0, height),
        (0, 0, heading),
        built=built,
    )
    head.empty_display_type = "SINGLE_ARROW"
    head.empty_display_size = width * 3
    sweep = gimbal.Channel("rotation_euler", 2, "linear", p.lighthouse_turns, base=heading)
    _drive(scene, head, sweep)
    lamp = _place(
        scene, "lighthouse_lamp", "Lighthouse Lamp", sphere, head, scale=width * 0.8, built=built
    )
    # The lamp turns on the spot, at the head: it never leaves this sphere.
    culling.set_motion_sphere(lamp, (0.0, 0.0, height), width * 0.8, frame=base)
    spot = bpy.data.lights.get(f"{PREFIX}Lighthouse Beam")
    if spot is None or spot.type != "SPOT":
        spot = bpy.data.lights.new(f"{PREFIX}Lighthouse Beam", "SPOT")
    spot.color = (1.0, 0.93, 0.75)
    spot.spot_size = math.radians(18.0)
    spot.spot_blend = 0.4
    spot.shadow_soft_size = width * 0.5
    spot.energy = gimbal.lamp_power(2.0 * p.light_power, gimbal.BEAM_REACH * bounds.radius)
    spot[sky.LAMP_POWER_KEY] = spot.energy
    # A spot shines along its local -Z: turn -Z to +X (out of the head), 8 degrees down.
    beam = _place(
        scene,
        "lighthouse_spot",
        "Lighthouse Beam",
        spot,
        head,
        (width, 0, 0),
        (0.0, -math.radians(82.0), 0.0),
        built=built,
    )
    beam.visible_shadow = False


def _remove_stale(scene: bpy.types.Scene, built: set[str]) -> None:
    """Remove hierarchy objects of an earlier build that this build did not make."""
    root = collections.island_root(scene, create=False)
    if root is None:
        return
    for ob in list(root.all_objects):
        if ob.get(OWNER_KEY) == OWNER and ob.get(collections.ROLE_KEY) not in built:
            data = ob.data
            animation.clear_animation(ob)
            bpy.data.objects.remove(ob)
            collections.free_if_unused(data)
    for kind in MATERIALS:
        mat = bpy.data.materials.get(MATERIALS[kind][0])
        if mat is not None and mat.users == 0:
            bpy.data.materials.remove(mat)
    for name in (f"{PREFIX}Hierarchy Sphere",):
        collections.free_if_unused(bpy.data.meshes.get(name))
