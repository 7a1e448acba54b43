"""The scene's compositor: the post-effect chain, wired from the effect groups.

Every effect is a compositor group built from its spec in ``node_groups/``; this
module only assembles the scene's top-level tree from them, in the order of
:data:`chance_island_addon.core.post.EFFECT_ORDER`, with just the stages that are on.
The tree is wiring that changes with the toggles (which group nodes, which Render
Layers and history images exist), so it is rebuilt by code on every live change
instead of coming from one fixed spec; an effect that is off has no node at all, so
it costs nothing.

Motion trail (seed 4.13)
------------------------
With ``motion_blur = "trail"`` a File Output node writes every rendered frame's
scene image (after rain, before the look effects) as ``frame_####Image.exr`` into a
history folder; the ``CI Trail`` group blends the current frame with the up to
``trail_length - 1`` previous frames found there, *consecutive* frames only, with
the weights 1, 1/2, 1/4 ... normalised over the frames that exist. So:

- rendering a range ``A..B`` in order gives frame A alone (nothing before it), A+1
  blended with A, and so on;
- a single still blends what the history holds from earlier renders of this session;
  the command line renders a still's ``trail_length - 1`` earlier frames first (into
  the history only), so a still from ``scripts/render.py`` shows the full trail.

:func:`prepare_frame` re-counts the history for the scene's current frame; it runs on
every frame change (a ``frame_change_post`` handler) and before each CLI render.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile

import bpy

from .. import compat
from ..core import post
from ..core.effects import GREY_WEIGHTS
from ..core.island import PARTS
from ..core.params import from_mapping
from ..core.rain import weather_of
from . import minimap as minimap_scene
from . import rain as rain_scene
from . import sky as sky_scene
from .collections import PREFIX, island_root

TREE_KEY = "ci_compositor"
USER_TREE_KEY = "ci_user_tree"
TRAIL_DIR_KEY = "ci_trail_dir"
HISTORY_IMAGE = f"{PREFIX}Trail History"
TRAIL_SLOTS = 7
# Group spec of each stage of the chain.
SPECS = {
    "rain": "CI Rain Combine",
    "trail": "CI Trail",
    "blur": "CI Gaussian Blur",
    "bloom": "CI Bloom",
    "cel": "CI Cel Shade",
    "edges": "CI Edge Detect",
    "greyscale": "CI Greyscale",
    "sepia": "CI Sepia",
    "minimap": "CI Minimap Inset",
}


def read_part(scene: bpy.types.Scene, part: str):
    """The validated params record of one part, from the scene's settings."""
    from ..core.params import field_specs

    group = getattr(scene.chance_island, part)
    cls = PARTS[part]
    return from_mapping(cls, {f.name: getattr(group, f.name) for f, _ in field_specs(cls)})


def our_tree(scene: bpy.types.Scene) -> bpy.types.NodeTree | None:
    """The scene's compositor tree when it is ours, else None."""
    tree = compat.scene_compositor_tree(scene)
    if tree is not None and tree.get(TREE_KEY):
        return tree
    return None


def _ensure_tree(scene: bpy.types.Scene) -> bpy.types.NodeTree:
    tree = our_tree(scene)
    if tree is not None:
        return tree
    tree = bpy.data.node_groups.new(f"{PREFIX}Compositor", "CompositorNodeTree")
    tree[TREE_KEY] = True
    user = compat.scene_compositor_tree(scene)
    if user is not None:
        # Keep the user's own compositor safe and give it back on removal.
        user.use_fake_user = True
        tree[USER_TREE_KEY] = user
    tree.interface.new_socket(name="Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    compat.set_scene_compositor_tree(scene, tree)
    return tree


def trail_dir(scene: bpy.types.Scene) -> str:
    """The folder of the trail's frame history (``scene["ci_trail_dir"]`` overrides it)."""
    custom = scene.get(TRAIL_DIR_KEY)
    if custom:
        return str(custom)
    base = bpy.app.tempdir or tempfile.gettempdir()
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", scene.name)
    return os.path.join(base, "ci_trail", safe)


def history_path(scene: bpy.types.Scene, frame: int) -> str:
    """Path of the history image of ``frame`` (what the File Output node writes).

    The File Output node follows ``render.use_file_extension`` (the CLI turns it off).
    """
    ext = ".exr" if scene.render.use_file_extension else ""
    return os.path.join(trail_dir(scene), f"frame_{frame:04d}Image{ext}")


def clear_trail_history(scene: bpy.types.Scene) -> None:
    """Forget earlier frames: after a change of settings they no longer match."""
    folder = trail_dir(scene)
    if os.path.isdir(folder):
        shutil.rmtree(folder, ignore_errors=True)


TRAIL_COUNT_KEY = "ci_trail_history_count"
"""Tree property: how many earlier frames the trail chain was built to read."""


def history_count(scene: bpy.types.Scene, frame: int, length: int) -> int:
    """Number of consecutive earlier frames (``frame-1``, ``frame-2`` ...) on disk."""
    n = 0
    while n < min(length - 1, TRAIL_SLOTS) and os.path.exists(history_path(scene, frame - n - 1)):
        n += 1
    return n


def _group_node(tree, spec_name: str, location, **values):
    from .. import nodes

    node = tree.nodes.new("CompositorNodeGroup")
    node.node_tree = nodes.build_group(spec_name)
    node.name = node.label = spec_name.removeprefix("CI ")
    node.location = location
    for key, value in values.items():
        node.inputs[key].default_value = value
    return node


def build_compositor(scene: bpy.types.Scene, seed: int | None = None) -> bpy.types.NodeTree:
    """(Re)build the scene's compositor chain from its current settings.

    Also switches the rain view layer, the minimap scene and the engine's shutter
    motion blur to match the settings.

    Parameters
    ----------
    scene:
        The island's scene.
    seed:
        Seed of the rain drops (default: the island's last seed).

    Returns
    -------
    bpy.types.NodeTree
        The scene's compositor tree.
    """
    effects = read_part(scene, "effects")
    rain = read_part(scene, "rain")
    minimap = read_part(scene, "minimap")
    terrain = read_part(scene, "terrain")
    if seed is None:
        seed = int(scene.get("ci_last_seed", terrain.seed))

    rain_scene.apply_rain(scene, rain, seed)
    # Rain is also the weather: an overcast sky, a dimmer sun, wet ground (core.rain).
    sky_scene.apply_weather(scene, weather_of(rain))
    top = float(scene.get("ci_terrain_top", terrain.height_scale))
    mini = minimap_scene.build_minimap(scene, minimap, terrain.extent, top)

    # EEVEE's (and Cycles') own motion blur lives on the render settings.
    scene.render.use_motion_blur = effects.motion_blur == "shutter"
    scene.render.motion_blur_shutter = effects.shutter

    tree = _ensure_tree(scene)
    tree.nodes.clear()
    links = tree.links
    x = 0

    def step() -> tuple[int, int]:
        nonlocal x
        x += 250
        return (x, 0)

    main = tree.nodes.new("CompositorNodeRLayers")
    main.name = main.label = "Scene"
    main.layer = rain_scene.main_layers(scene)[0].name
    main.location = (x, 0)
    image = main.outputs["Image"]

    if rain.enabled:
        layer = tree.nodes.new("CompositorNodeRLayers")
        layer.name = layer.label = "Rain Layer"
        layer.layer = rain_scene.LAYER_NAME
        layer.location = (x, -400)
        node = _group_node(
            tree,
            SPECS["rain"],
            step(),
            Distort=1.0 if rain.mode == "distort" else 0.0,
            Shift=rain.shift,
            Darken=rain.darken,
            Opacity=rain.opacity,
        )
        links.new(image, node.inputs["Image"])
        links.new(layer.outputs["Image"], node.inputs["Rain"])
        image = node.outputs["Image"]

    if effects.motion_blur == "trail":
        image = _build_trail(scene, tree, image, effects.trail_length, step())

    params = post.effect_inputs(effects, GREY_WEIGHTS[effects.grey_weights])
    on = post.enabled_effects(effects)
    passes = _use_passes(scene, main, any(name in post.PASS_EFFECTS for name in on))
    for name in on:
        node = _group_node(tree, SPECS[name], step())
        for key, value in params[name].items():
            node.inputs[key].default_value = value
        if name in post.PASS_EFFECTS:
            for key, socket in passes.items():
                links.new(socket, node.inputs[key])
        links.new(image, node.inputs["Image"])
        image = node.outputs["Image"]

    if mini is not None:
        layer = tree.nodes.new("CompositorNodeRLayers")
        layer.name = layer.label = "Minimap Scene"
        layer.scene = mini
        layer.layer = mini.view_layers[0].name
        layer.location = (x, -400)
        ox, oy = post.inset_layout(minimap.size, minimap.corner)
        node = _group_node(
            tree, SPECS["minimap"], step(), Size=minimap.size, **{"Offset X": ox, "Offset Y": oy}
        )
        links.new(image, node.inputs["Image"])
        links.new(layer.outputs["Image"], node.inputs["Map"])
        image = node.outputs["Image"]

    out = tree.nodes.new("NodeGroupOutput")
    out.location = step()
    links.new(image, out.inputs[0])
    tree[CHAIN_KEY] = _chain_layout(effects, rain, minimap)
    return tree


CHAIN_KEY = "ci_effect_chain"
"""Tree property: the layout (nodes and links) :func:`build_compositor` made, so a change
of one effect value can be written into its node instead (:func:`update_effect_values`)."""


def _chain_layout(effects, rain, minimap) -> str:
    # Everything but the effects' input values: which nodes exist and how they link.
    # A trail reads the frame history on disk, which a change clears: rebuilt each time.
    return repr(
        (
            post.enabled_effects(effects),
            effects.motion_blur,
            effects.trail_length if effects.motion_blur == "trail" else 0,
            rain.enabled,
            minimap.enabled,
        )
    )


def update_effect_values(scene: bpy.types.Scene) -> bool:
    """Write the effect settings into the nodes of the existing chain, without rebuilding it.

    Only when the chain already has the layout the settings need (the same effects on,
    no motion trail): a slider of an effect then sets that node's inputs and the shutter.

    Returns
    -------
    bool
        False when the chain must be rebuilt (:func:`build_compositor`); nothing changed.
    """
    tree = our_tree(scene)
    if tree is None:
        return False
    effects = read_part(scene, "effects")
    layout = _chain_layout(effects, read_part(scene, "rain"), read_part(scene, "minimap"))
    if effects.motion_blur == "trail" or tree.get(CHAIN_KEY) != layout:
        return False
    on = post.enabled_effects(effects)
    found = {name: tree.nodes.get(SPECS[name].removeprefix("CI ")) for name in on}
    if any(node is None for node in found.values()):
        return False
    params = post.effect_inputs(effects, GREY_WEIGHTS[effects.grey_weights])
    for name, node in found.items():
        for key, value in params[name].items():
            socket = node.inputs[key]
            current = socket.default_value
            if hasattr(current, "__len__"):
                if tuple(current) != tuple(value):
                    socket.default_value = value
            elif current != value:
                socket.default_value = value
    if scene.render.motion_blur_shutter != effects.shutter:
        scene.render.motion_blur_shutter = effects.shutter
    return True


PASSES_KEY = "ci_edge_passes"
"""Scene property: the view-layer passes the edge effects turned on (turned off again)."""
PASS_FLAGS = {
    "Depth": "use_pass_z",
    "Normal": "use_pass_normal",
    "Object": "use_pass_object_index",
}
"""Edge group input -> the view layer's pass flag that gives it."""
LAND_PARTS = ("Terrain", "Scatter")
"""Parts that share one object index: the plants are outlined by depth and normal
edges, not each by a hard object line (at a distance that would ink the island black)."""
PASS_OUTPUTS = {"Depth": "Depth", "Normal": "Normal", "Object": "Object Index"}
"""Edge group input -> the Render Layers output it reads."""


def _use_passes(scene: bpy.types.Scene, main, needed: bool) -> dict:
    """Turn the depth, normal and object index passes on (or back off); their sockets.

    The edge effects read them. Each object of the island gets the object index of its
    part (Terrain, Water, Scatter ...), so object edges outline the parts against each
    other and the sky, not the sea's near and far pieces or the trees among themselves.
    """
    layer = scene.view_layers[main.layer]
    mine = set(scene.get(PASSES_KEY, []))
    if not needed:
        for flag in mine:
            setattr(layer, flag, False)
        if PASSES_KEY in scene:
            del scene[PASSES_KEY]
        return {}
    for flag in PASS_FLAGS.values():
        if not getattr(layer, flag):
            setattr(layer, flag, True)
            mine.add(flag)
    scene[PASSES_KEY] = sorted(mine)
    root = island_root(scene, create=False)
    if root is not None:
        parts = sorted(str(c.get("ci_part", c.name)) for c in root.children)
        others = [p for p in parts if p not in LAND_PARTS]
        for coll in root.children:
            part = str(coll.get("ci_part", coll.name))
            index = 1 if part in LAND_PARTS else 2 + others.index(part)
            for ob in coll.all_objects:
                if ob.pass_index != index:
                    ob.pass_index = index
    return {key: main.outputs[out] for key, out in PASS_OUTPUTS.items()}


def _history_image(scene: bpy.types.Scene) -> bpy.types.Image:
    img = bpy.data.images.get(HISTORY_IMAGE)
    if img is None:
        img = bpy.data.images.new(HISTORY_IMAGE, 4, 4, float_buffer=True)
        img.source = "SEQUENCE"
    path = history_path(scene, 1)
    if img.filepath != path:
        img.filepath = path
    # Frames on disk change between renders: drop what Blender cached.
    img.reload()
    return img


def _build_trail(scene, tree, image, length: int, location):
    links = tree.links
    folder = trail_dir(scene)
    os.makedirs(folder, exist_ok=True)
    writer = tree.nodes.new("CompositorNodeOutputFile")
    writer.name = writer.label = "Trail History"
    writer.location = (location[0], 300)
    writer.directory = folder + os.sep
    writer.file_name = "frame_####"
    writer.format.media_type = "IMAGE"
    writer.format.file_format = "OPEN_EXR"
    writer.format.color_depth = "32"
    writer.file_output_items.new("RGBA", "Image")
    links.new(image, writer.inputs["Image"])

    frame = scene.frame_current
    n_prev = history_count(scene, frame, length)
    tree[TRAIL_COUNT_KEY] = n_prev
    factors = post.trail_mix_factors(n_prev + 1)
    node = _group_node(tree, SPECS["trail"], location)
    node.inputs["Current Mix"].default_value = factors[0]
    for k in range(1, TRAIL_SLOTS):
        node.inputs[f"Previous {k} Mix"].default_value = factors[k] if k <= n_prev else 0.0
    if n_prev:
        img = _history_image(scene)
        for k in range(1, n_prev + 1):
            reader = tree.nodes.new("CompositorNodeImage")
            reader.name = reader.label = f"Frame -{k}"
            reader.image = img
            reader.frame_start = 1
            reader.frame_duration = 1048574
            reader.frame_offset = -k
            reader.location = (location[0] - 250, -200 - 150 * k)
            links.new(reader.outputs["Image"], node.inputs[f"Previous {k}"])
    links.new(image, node.inputs["Image"])
    return node.outputs["Image"]


def prepare_frame(scene: bpy.types.Scene) -> None:
    """Before rendering the scene's current frame: re-count the trail history.

    The chain reads earlier frames relative to the current one, so it only has to be
    rebuilt when the number of earlier frames on disk changes; a frame change that
    keeps the count (playback, culling's walk over the frame range) costs a few
    ``os.path.exists`` calls.
    """
    tree = our_tree(scene)
    if tree is None:
        return
    effects = read_part(scene, "effects")
    if effects.motion_blur != "trail":
        return
    if tree.get(TRAIL_COUNT_KEY) == history_count(
        scene, scene.frame_current, effects.trail_length
    ):
        return
    build_compositor(scene)


def remove_compositor(scene: bpy.types.Scene) -> None:
    """Delete our compositor tree (giving the user's back), rain layer, minimap, groups."""
    tree = our_tree(scene)
    if tree is not None:
        user = tree.get(USER_TREE_KEY)
        compat.set_scene_compositor_tree(scene, user)
        if user is not None:
            user.use_fake_user = False
        bpy.data.node_groups.remove(tree)
    clear_trail_history(scene)
    img = bpy.data.images.get(HISTORY_IMAGE)
    if img is not None and img.users == 0:
        bpy.data.images.remove(img)
    minimap_scene.remove_minimap(scene)
    rain_scene.remove_rain_layer(scene)
    # Groups the chain used: nested ones lose their last user once their parent goes.
    for _ in range(3):
        for name in (*SPECS.values(), "CI Rain Drops"):
            group = bpy.data.node_groups.get(name)
            if group is not None and group.users == 0:
                bpy.data.node_groups.remove(group)
    for name in (rain_scene.MATERIAL_SPEC,):
        mat = bpy.data.materials.get(name)
        if mat is not None and mat.users == 0:
            bpy.data.materials.remove(mat)


@bpy.app.handlers.persistent
def _on_frame_change(scene, depsgraph=None) -> None:
    try:
        prepare_frame(scene)
    except Exception as err:  # never break playback or a render over the trail
        print(f"Chance Island: trail update failed: {err}")


def register_handlers() -> None:
    """Keep the trail history count current on every frame change."""
    if _on_frame_change not in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.append(_on_frame_change)


def unregister_handlers() -> None:
    """Undo :func:`register_handlers`."""
    if _on_frame_change in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.remove(_on_frame_change)
