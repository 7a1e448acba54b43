"""Lighting: point and spot lights, and the live PBR / Phong / Gouraud switch.

Every island material ends in the ``CI Shading Models`` group, which reads the scene
property ``ci_shading`` (0 PBR, 1 PHONG, 2 GOURAUD) through an Attribute node, so the
switch is one property write: nothing is rebuilt. The Phong and Gouraud models need the
lights as data: the ``CI Lighting Inputs`` geometry-nodes modifier reads the light
objects (Object Info) and the active camera, evaluates the seed's equations per vertex
(Gouraud) and stores the light data as attributes for the per-pixel shader (Phong).
Light colours reach the modifier through simple-expression drivers on the light data.
"""

from __future__ import annotations

import math

import bpy
from mathutils import Vector

from .. import compat
from ..core.shading import SHADING_INDEX, LightingParams, light_scale
from ..core.terrain import TerrainMaps
from . import basics, collections
from .collections import PREFIX
from .drivers import set_driver

MODIFIER = "CI Lighting"
GROUP = "CI Lighting Inputs"
SHADING_PROP = "ci_shading"
SKY_AMBIENT_PROP = "ci_sky_ambient"
"""Scene property: weight (0 or 1) of the sky's fill in the Phong models' ambient."""
# Shaded objects: role → (specular grey, shininess factor of LightingParams.shininess)
SHADED = {"terrain": (None, 1.0), "sea": (1.0, 8.0), "sea_far": (1.0, 8.0), "rivers": (1.0, 8.0)}
POINT_COLOUR = (1.0, 0.72, 0.45)
PIXEL_PROPS = ("ci_sun_l", "ci_sun_c", "ci_pt_p", "ci_pt_c", "ci_sp_p", "ci_sp_d", "ci_sp_c")
SPOT_COLOUR = (0.85, 0.9, 1.0)


def _light(scene, role: str, name: str, kind: str) -> bpy.types.Object:
    data = bpy.data.lights.get(f"{PREFIX}{name}")
    if data is None or data.type != kind:
        data = bpy.data.lights.new(f"{PREFIX}{name}", kind)
    return collections.ensure_object(scene, "Lights", role, f"{PREFIX}{name}", data)


def build_lighting(scene: bpy.types.Scene, params: LightingParams, maps: TerrainMaps) -> None:
    """Create the point and spot lights, the lighting modifiers and the shading switch.

    Runs after the terrain, the sea and the sky (it reads their objects).

    Parameters
    ----------
    scene:
        Target scene.
    params:
        Lighting settings.
    maps:
        The island (light placement from the land's bounds, never fixed coordinates).
    """
    from .. import nodes

    centre, radius = basics.land_bounds(maps)
    top = float(maps.heights.max())
    point = _light(scene, "point_light", "Point Light", "POINT")
    point.data.color = POINT_COLOUR
    point.data.shadow_soft_size = max(radius * 0.01, 0.1)
    point.location = (centre.x, centre.y, top + 0.15 * radius)
    spot = _light(scene, "spot_light", "Spot Light", "SPOT")
    spot.data.color = SPOT_COLOUR
    spot.data.spot_blend = 0.15
    spot.location = centre + Vector((-0.5 * radius, -0.5 * radius, top + 0.6 * radius))
    spot.rotation_euler = (centre - spot.location).to_track_quat("-Z", "Y").to_euler()

    group = nodes.build_group(GROUP)
    sun = collections.find_object(scene, "sun")
    for role in SHADED:
        ob = collections.find_object(scene, role)
        if ob is None:
            continue
        attach(ob, group, sun, point, spot)
    # Plants and rocks: instances of the scatter prototypes, lit per pixel (their
    # materials read the prototype's properties; see CI Shading Models' Per Vertex).
    for ob in _prototypes(scene):
        attach(ob, group, sun, point, spot, per_vertex=False)
    apply_lighting(scene, params)


def _prototypes(scene: bpy.types.Scene) -> list[bpy.types.Object]:
    from .scatter import PROTO_ROLES

    found = (collections.find_object(scene, role) for role in PROTO_ROLES.values())
    return [ob for ob in found if ob is not None]


def _ident(group: bpy.types.NodeTree, name: str) -> str:
    return group.interface.items_tree[name].identifier


def attach(
    ob: bpy.types.Object,
    group: bpy.types.NodeTree,
    sun: bpy.types.Object | None,
    point: bpy.types.Object | None,
    spot: bpy.types.Object | None,
    per_vertex: bool = True,
) -> bpy.types.NodesModifier | None:
    """Give ``ob`` the lighting modifier (last in its stack), wired to the three lights.

    With ``per_vertex`` False (an instanced prototype: a per-vertex pass would light it
    in its own space, not where each instance stands) only the per-pixel properties
    below are written, and None is returned.

    The Gouraud modifier reads the light objects with Object Info; the light colours
    (``colour * strength * light_scale``) and the spot cone reach it through
    simple-expression drivers that read the light data. The per-pixel Phong shader reads
    the same light data from the object's properties ``ci_sun_l``, ``ci_sun_c``,
    ``ci_pt_p`` ... (uniform Attribute nodes: EEVEE limits per-vertex attributes), each
    driven by a one-variable simple expression, so editing or animating a light (the
    day-night cycle drives the sun) updates both models without Python.
    """
    mod = ob.modifiers.get(MODIFIER)
    if per_vertex:
        if mod is None:
            mod = ob.modifiers.new(MODIFIER, "NODES")
        mod.node_group = group
    elif mod is not None:
        ob.modifiers.remove(mod)
        mod = None
    lights = (
        ("Sun", "sun", sun, "SUN"),
        ("Point", "pt", point, "POINT"),
        ("Spot", "sp", spot, "SPOT"),
    )
    # The per-pixel shader's light data: 4-float object properties (EEVEE reads at most
    # 8 object attributes per material, so the scalars ride in the 4th components).
    for prop in PIXEL_PROPS:
        if prop not in ob or len(ob[prop]) != 4:
            ob[prop] = (0.0, 0.0, 1.0, 0.0)
    for name, short, light, kind in lights:
        paths = [f'["ci_{short}_c"]']
        if mod is not None:
            compat.set_modifier_input(mod, _ident(group, name), light)
            paths.append(compat.modifier_input_path(mod, _ident(group, f"{name} Colour")))
        for path in paths:
            for i in range(3):
                if light is None:
                    continue
                set_driver(
                    ob,
                    path,
                    i,
                    f"c*e*{light_scale(kind)!r}",
                    [("c", light.data, f"color[{i}]"), ("e", light.data, "energy")],
                )
    # Directions and positions from the lights' world matrices (column 2 = local +Z,
    # column 3 = location): the sun's +Z points at the sun, a spot shines along -Z. An RNA
    # path indexes a matrix column first: matrix_world[column][row].
    vectors = (
        ("ci_sun_l", sun, 2, "m"),
        ("ci_pt_p", point, 3, "m"),
        ("ci_sp_p", spot, 3, "m"),
        ("ci_sp_d", spot, 2, "-m"),
    )
    for prop, light, column, expression in vectors:
        if light is None:
            continue
        for i in range(3):
            set_driver(
                ob, f'["{prop}"]', i, expression, [("m", light, f"matrix_world[{column}][{i}]")]
            )
    if spot is not None:
        size = [("s", spot.data, "spot_size")]
        width = [("s", spot.data, "spot_size"), ("b", spot.data, "spot_blend")]
        # Cone terms: the modifier's Spot Cone (x, y), the shader's ci_pt_c.w, ci_sp_p.w.
        cones = [
            ('["ci_pt_c"]', 3, "cos(s/2)", size),
            ('["ci_sp_p"]', 3, "(1-cos(s/2))*b", width),
        ]
        if mod is not None:
            cone = compat.modifier_input_path(mod, _ident(group, "Spot Cone"))
            cones += [(cone, 0, "cos(s/2)", size), (cone, 1, "(1-cos(s/2))*b", width)]
        for path, index, expression, variables in cones:
            set_driver(ob, path, index, expression, variables)
    return mod


def set_phong_constants(
    ob: bpy.types.Object, ambient: float, specular: float, shininess: float
) -> None:
    """The material terms of the Phong/Gouraud equations for one object (live)."""
    mod = ob.modifiers.get(MODIFIER)
    value = (float(ambient), float(specular), float(shininess))
    if mod is not None and mod.node_group is not None:
        compat.set_modifier_input(mod, _ident(mod.node_group, "Phong"), value)
    if "ci_sun_l" not in ob:
        return
    # The shader reads them from the 4th components (see attach()).
    for prop, v in zip(("ci_sun_l", "ci_sun_c", "ci_pt_p"), value, strict=True):
        arr = list(ob[prop])
        arr[3] = v
        ob[prop] = arr
    ob.update_tag()


def set_shading_model(scene: bpy.types.Scene, model: str) -> None:
    """Switch every island material to ``model`` (PBR, PHONG, GOURAUD) without rebuilding.

    Parameters
    ----------
    scene:
        The scene (its ``ci_shading`` property is what the materials read).
    model:
        A :data:`..core.shading.SHADING_MODELS` identifier.
    """
    scene[SHADING_PROP] = float(SHADING_INDEX[model])
    # PBR is the beauty render with EEVEE's shadows; the seed's models have none.
    scene.eevee.use_shadows = model == "PBR"
    # Only Phong and Gouraud read what the lighting modifier computes. Under PBR it is
    # switched off: at 1024² it costs about 0.2 s every time the terrain is evaluated, and
    # it is evaluated on every frame where the sun, the lights or the camera move.
    per_vertex = model != "PBR"
    for ob in scene.objects:
        if ob.get(collections.ROLE_KEY) in SHADED:
            mod = ob.modifiers.get(MODIFIER)
            if mod is not None and (mod.show_viewport, mod.show_render) != (per_vertex,) * 2:
                mod.show_viewport = mod.show_render = per_vertex
            ob.update_tag()
    scene.update_tag()


def apply_lighting(scene: bpy.types.Scene, params: LightingParams) -> None:
    """Push the live lighting settings into the lights, modifiers and the switch."""
    point = collections.find_object(scene, "point_light")
    spot = collections.find_object(scene, "spot_light")
    if point is not None:
        point.data.energy = params.point_light
        point.hide_render = params.point_light <= 0.0
    if spot is not None:
        spot.data.energy = params.spot_light
        spot.data.spot_size = params.spot_size
        spot.hide_render = params.spot_light <= 0.0
    for role, (spec, shine) in SHADED.items():
        ob = collections.find_object(scene, role)
        if ob is not None:
            set_phong_constants(
                ob,
                params.ambient,
                params.specular if spec is None else spec,
                params.shininess * shine,
            )
    for ob in _prototypes(scene):
        # Leaves and bark: dull, a faint sheen (the seed's specular, a tenth).
        set_phong_constants(ob, params.ambient, 0.1 * params.specular, params.shininess)
    # The materials read the weight through a view-layer Attribute (CI Shading Models).
    scene[SKY_AMBIENT_PROP] = 1.0 if params.ambient_source == "SKY" else 0.0
    set_shading_model(scene, params.shading_model)
    terrain = collections.find_object(scene, "terrain")
    mat = terrain.active_material if terrain is not None else None
    if mat is not None and mat.node_tree is not None and "detail_amount" in mat.node_tree.nodes:
        mat.node_tree.nodes["detail_amount"].outputs[0].default_value = params.surface_detail


def spot_cone(spot_size: float, spot_blend: float) -> tuple[float, float]:
    """``(cos(size / 2), (1 - cos(size / 2)) * blend)``: the cone terms the nodes use."""
    c0 = math.cos(spot_size / 2.0)
    return c0, (1.0 - c0) * spot_blend
