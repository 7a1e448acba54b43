"""Node trees built from specs in pip's bpy: build, reuse, rebuild, errors, round trip."""

from __future__ import annotations

import copy
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from chance_island_addon import compat, nodes  # noqa: E402
from chance_island_addon.core import node_spec as ns  # noqa: E402
from chance_island_addon.core.node_spec import NodeSpecError  # noqa: E402

SHIPPED = ns.list_specs(nodes.spec_dir())


@pytest.fixture
def empty():
    """An empty file. Local on purpose: it must not depend on the add-on registering."""
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene


def build_any(spec_or_path, **kw) -> bpy.types.NodeTree:
    spec = ns.load_spec(spec_or_path) if isinstance(spec_or_path, str) else spec_or_path
    target = spec.get("target", "group")
    if target == "material":
        return nodes.build_material(spec, **kw).node_tree
    if target == "world":
        return nodes.build_world(spec, **kw).node_tree
    return nodes.build_group(spec, **kw)


# --- specs used below -------------------------------------------------------------------


def inner_spec() -> dict:
    return {
        "format": 1,
        "name": "CI Test Inner",
        "version": 1,
        "tree_type": "GeometryNodeTree",
        "interface": [
            {"name": "Geometry", "in_out": "INPUT", "socket_type": "NodeSocketGeometry"},
            {"name": "Geometry", "in_out": "OUTPUT", "socket_type": "NodeSocketGeometry"},
        ],
        "nodes": {
            "group_input": {"bl_idname": "NodeGroupInput"},
            "group_output": {"bl_idname": "NodeGroupOutput", "location": [200.0, 0.0]},
        },
        "links": [["group_input", "Geometry", "group_output", "Geometry"]],
    }


def geometry_spec() -> dict:
    """A GN group in normal form touching most features of the format."""
    return {
        "format": 1,
        "name": "CI Test Geometry",
        "version": 1,
        "tree_type": "GeometryNodeTree",
        "description": "test group",
        "interface": [
            {"name": "Geometry", "in_out": "INPUT", "socket_type": "NodeSocketGeometry"},
            {
                "name": "Strength",
                "in_out": "INPUT",
                "socket_type": "NodeSocketFloat",
                "subtype": "FACTOR",
                "default": 0.5,
                "min": 0.0,
                "max": 2.0,
                "description": "how far",
            },
            {
                "name": "Offset",
                "in_out": "INPUT",
                "socket_type": "NodeSocketVector",
                "default": [0.0, 0.0, 1.0],
            },
            {"name": "Count", "in_out": "INPUT", "socket_type": "NodeSocketInt", "default": 3},
            {"name": "Geometry", "in_out": "OUTPUT", "socket_type": "NodeSocketGeometry"},
        ],
        "nodes": {
            "group_input": {"bl_idname": "NodeGroupInput", "location": [-800.0, 0.0]},
            "frame": {"bl_idname": "NodeFrame", "label": "Offsets", "props": {"label_size": 24}},
            "pos": {
                "bl_idname": "GeometryNodeInputPosition",
                "parent": "frame",
                "location": [-600.0, 200.0],
            },
            "sep": {"bl_idname": "ShaderNodeSeparateXYZ", "parent": "frame", "hide": True},
            "curve": {
                "bl_idname": "ShaderNodeFloatCurve",
                "location": [-400.0, 200.0],
                "props": {
                    "mapping": {
                        "use_clip": False,
                        "curves": [[[0.0, 0.0], [0.5, 0.8, "VECTOR"], [1.0, 1.0]]],
                    }
                },
            },
            "ramp": {
                "bl_idname": "ShaderNodeValToRGB",
                "props": {
                    "color_ramp": {
                        "interpolation": "CONSTANT",
                        "elements": [[0.0, [1.0, 0.0, 0.0, 1.0]], [0.5, [0.0, 1.0, 0.0, 0.5]]],
                    }
                },
            },
            "math": {
                "bl_idname": "ShaderNodeMath",
                "label": "Scale",
                "width": 200.0,
                "props": {"operation": "MULTIPLY", "use_clamp": True},
                "inputs": {"Value_001": 0.25},
            },
            "scale": {
                "bl_idname": "ShaderNodeVectorMath",
                "props": {"operation": "SCALE"},
                "mute": True,
            },
            "inner": {
                "bl_idname": "GeometryNodeGroup",
                "location": [0.0, -200.0],
                "props": {"node_tree": "CI Test Inner"},
            },
            "set": {"bl_idname": "GeometryNodeSetPosition", "location": [200.0, 0.0]},
            "group_output": {"bl_idname": "NodeGroupOutput", "location": [400.0, 0.0]},
        },
        "links": [
            ["pos", "Position", "sep", "Vector"],
            ["sep", "Z", "curve", "Value"],
            ["curve", "Value", "math", "Value"],
            ["group_input", "Strength", "math", "Value_001"],
            ["group_input", "Offset", "scale", "Vector"],
            ["math", "Value", "scale", "Scale"],
            ["group_input", "Geometry", "inner", "Geometry"],
            ["inner", "Geometry", "set", "Geometry"],
            ["scale", "Vector", "set", "Offset"],
            ["set", "Geometry", "group_output", "Geometry"],
        ],
    }


def compositor_spec() -> dict:
    """A compositor group with menu sockets, a 2D vector and an output value."""
    return {
        "format": 1,
        "name": "CI Test Comp",
        "version": 1,
        "tree_type": "CompositorNodeTree",
        "interface": [
            {"name": "Image", "in_out": "INPUT", "socket_type": "NodeSocketColor"},
            {"name": "Image", "in_out": "OUTPUT", "socket_type": "NodeSocketColor"},
        ],
        "nodes": {
            "group_input": {"bl_idname": "NodeGroupInput"},
            "glare": {
                "bl_idname": "CompositorNodeGlare",
                "inputs": {"Type": "Bloom", "Quality": "Low", "Size": 0.7},
            },
            "blur": {"bl_idname": "CompositorNodeBlur", "inputs": {"Size": [4.0, 6.0]}},
            "tint": {"bl_idname": "CompositorNodeRGB", "outputs": {"Color": [1.0, 0.5, 0.2, 1.0]}},
            "mix": {
                "bl_idname": "ShaderNodeMix",
                "props": {"data_type": "RGBA", "blend_type": "MULTIPLY"},
                "inputs": {"Factor": 1.0},
            },
            "group_output": {"bl_idname": "NodeGroupOutput"},
        },
        "links": [
            ["group_input", "Image", "glare", "Image"],
            ["glare", "Image", "blur", "Image"],
            ["blur", "Image", "mix", "A"],
            ["tint", "Color", "mix", "B"],
            ["mix", "Result", "group_output", "Image"],
        ],
    }


def write_specs(tmp_path, *specs) -> str:
    for spec in specs:
        (tmp_path / ns.spec_filename(spec["name"])).write_text(ns.dump_spec(spec))
    return str(tmp_path)


# --- shipped specs --------------------------------------------------------------------


def test_spec_dir_is_repo_node_groups():
    assert nodes.spec_dir() == os.path.join(ROOT, "node_groups")
    assert len(SHIPPED) >= 2


@pytest.mark.parametrize("path", SHIPPED, ids=os.path.basename)
def test_shipped_spec_builds(empty, path):
    spec = ns.load_spec(path)
    tree = build_any(spec)
    assert tree.bl_idname == spec["tree_type"]
    assert tree[nodes.STAMP_VERSION] == spec["version"]
    assert tree[nodes.STAMP_HASH] == ns.spec_hash(spec)
    assert {n.name for n in tree.nodes} == set(ns.normalize_spec(spec)["nodes"])
    assert len(tree.links) == len(spec.get("links", []))
    assert all(link.is_valid for link in tree.links)


@pytest.mark.parametrize("path", SHIPPED, ids=os.path.basename)
def test_shipped_spec_round_trip(empty, path):
    spec = ns.load_spec(path)
    exported = nodes.export_tree(build_any(spec))
    assert exported == ns.normalize_spec(spec)


@pytest.mark.parametrize("name", ["ci_greyscale.json", "ci_placeholder_terrain.json"])
def test_example_specs_are_in_export_form(empty, name):
    """The example specs are exactly what the exporter writes: export(build(f)) == f."""
    spec = ns.load_spec(os.path.join(nodes.spec_dir(), name))
    exported = nodes.export_tree(build_any(spec))
    assert exported == {k: v for k, v in ns.round_value(spec).items() if k != "_source"}
    with open(spec["_source"], encoding="utf-8") as fh:
        assert fh.read() == ns.dump_spec(exported)  # an artist's export gives no diff


def test_placeholder_terrain_material(empty):
    mat = nodes.build_material("CI Placeholder Terrain")
    assert mat.name == "CI Placeholder Terrain"
    tree = mat.node_tree
    assert tree.nodes["height"].attribute_name == "height"
    ramp = tree.nodes["colours"].color_ramp
    assert len(ramp.elements) >= 4
    out = tree.nodes["output"]
    assert out.inputs["Surface"].links[0].from_node.name == "bsdf"
    assert nodes.build_material("CI Placeholder Terrain") == mat  # reused, not duplicated
    assert len(bpy.data.materials) == 1


def test_greyscale_renders_bt601(empty):
    """The compositor group gives R = G = B = BT.601 luma of a flat red-ish sky."""
    scene = empty
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = 16, 12
    scene.render.dither_intensity = 0.0
    scene.view_settings.view_transform = "Standard"
    world = bpy.data.worlds.new("W")
    scene.world = world
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (1.0, 0.1, 0.05, 1)
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    scene.collection.objects.link(cam)
    scene.camera = cam

    grey = nodes.build_group("CI Greyscale")
    comp = bpy.data.node_groups.new("Comp", "CompositorNodeTree")
    comp.interface.new_socket(name="Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    rl = comp.nodes.new("CompositorNodeRLayers")
    gn = comp.nodes.new("CompositorNodeGroup")
    gn.node_tree = grey
    out = comp.nodes.new("NodeGroupOutput")
    comp.links.new(rl.outputs["Image"], gn.inputs["Image"])
    comp.links.new(gn.outputs["Image"], out.inputs["Image"])
    compat.set_scene_compositor_tree(scene, comp)

    def render(factor: float):
        gn.inputs["Factor"].default_value = factor
        path = os.path.join(bpy.app.tempdir or "/tmp", f"ci_grey_{factor}.png")
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True)
        img = bpy.data.images.load(path)
        px = list(img.pixels[:4])
        bpy.data.images.remove(img)
        return px

    def srgb(v: float) -> float:
        return 12.92 * v if v <= 0.0031308 else 1.055 * v ** (1 / 2.4) - 0.055

    r, g, b, _ = render(1.0)
    assert r == pytest.approx(g, abs=1 / 255) and g == pytest.approx(b, abs=1 / 255)
    assert r == pytest.approx(srgb(0.299 * 1.0 + 0.587 * 0.1 + 0.114 * 0.05), abs=2 / 255)
    r0, g0, b0, _ = render(0.0)  # Factor 0: the image passes through
    assert r0 > 0.9 and g0 < 0.5 and b0 < 0.3


# --- reuse and rebuild ----------------------------------------------------------------


def test_up_to_date_group_is_reused(empty, tmp_path):
    spec = compositor_spec()
    tree = nodes.build_group(spec)
    tree.nodes.new("NodeReroute").name = "artist_edit"  # would vanish on a rebuild
    again = nodes.build_group(copy.deepcopy(spec))
    assert again == tree
    assert "artist_edit" in again.nodes
    assert len([g for g in bpy.data.node_groups if g.name.startswith("CI Test Comp")]) == 1
    nodes.build_group(spec, force=True)
    assert "artist_edit" not in tree.nodes


@pytest.mark.parametrize("change", ["version", "content", "unstamped"])
def test_stale_group_is_rebuilt_in_place(empty, tmp_path, change):
    spec = geometry_spec()
    directory = write_specs(tmp_path, inner_spec(), spec)
    tree = nodes.build_group(spec, directory=directory)
    # Users of the group: a modifier with a value on "Strength", and a group node in
    # another tree with a link into its "Strength" socket.
    ident = tree.interface.items_tree["Strength"].identifier
    obj = bpy.data.objects.new("Ob", bpy.data.meshes.new("Me"))
    mod = obj.modifiers.new("CI", "NODES")
    mod.node_group = tree
    compat.set_modifier_input(mod, ident, 1.5)
    user = bpy.data.node_groups.new("User", "GeometryNodeTree")
    gnode = user.nodes.new("GeometryNodeGroup")
    gnode.node_tree = tree
    val = user.nodes.new("ShaderNodeValue")
    user.links.new(val.outputs[0], gnode.inputs["Strength"])
    tree.nodes.new("NodeReroute").name = "artist_edit"

    new = copy.deepcopy(spec)
    if change == "version":
        new["version"] = 2
    elif change == "content":
        new["nodes"]["math"]["inputs"]["Value_001"] = 0.75
    else:
        del tree[nodes.STAMP_HASH]
    rebuilt = nodes.build_group(new, directory=directory)

    assert rebuilt == tree  # same datablock: users keep pointing at it
    assert "artist_edit" not in rebuilt.nodes
    assert rebuilt[nodes.STAMP_VERSION] == new["version"]
    assert rebuilt[nodes.STAMP_HASH] == ns.spec_hash(new)
    assert rebuilt.interface.items_tree["Strength"].identifier == ident
    assert mod.node_group == tree and compat.get_modifier_input(mod, ident) == pytest.approx(1.5)
    assert gnode.inputs["Strength"].is_linked
    assert nodes.export_tree(rebuilt) == ns.normalize_spec(new)


def test_interface_change_keeps_matching_sockets(empty):
    spec = geometry_spec()
    spec["nodes"]["inner"] = {"bl_idname": "NodeReroute"}
    spec["links"] = [[a, b, c, d] for a, b, c, d in spec["links"] if "inner" not in (a, c)] + [
        ["group_input", "Geometry", "set", "Geometry"]
    ]
    tree = nodes.build_group(spec)
    idents = {it.name: it.identifier for it in tree.interface.items_tree}
    new = copy.deepcopy(spec)
    new["version"] = 2
    # Drop Count, add Seed, move Offset before Strength.
    items = new["interface"]
    count = next(i for i in items if i["name"] == "Count")
    items.remove(count)
    offset = next(i for i in items if i["name"] == "Offset")
    items.remove(offset)
    items.insert(1, offset)
    items.insert(3, {"name": "Seed", "in_out": "INPUT", "socket_type": "NodeSocketInt"})
    nodes.build_group(new)
    after = [(it.in_out, it.name) for it in tree.interface.items_tree]
    assert after == [
        ("OUTPUT", "Geometry"),
        ("INPUT", "Geometry"),
        ("INPUT", "Offset"),
        ("INPUT", "Strength"),
        ("INPUT", "Seed"),
    ]
    for name in ("Strength", "Offset"):
        assert tree.interface.items_tree[name].identifier == idents[name]
    assert nodes.export_tree(tree) == ns.normalize_spec(new)


# --- round trip of richer specs ---------------------------------------------------------


def test_geometry_round_trip_with_dependency(empty, tmp_path):
    directory = write_specs(tmp_path, inner_spec(), geometry_spec())
    tree = nodes.build_group("CI Test Geometry", directory=directory)
    assert bpy.data.node_groups["CI Test Inner"][nodes.STAMP_VERSION] == 1
    assert tree.nodes["inner"].node_tree.name == "CI Test Inner"
    assert tree.nodes["pos"].parent.name == "frame"
    curve = tree.nodes["curve"].mapping.curves[0]
    assert [p.handle_type for p in curve.points] == ["AUTO", "VECTOR", "AUTO"]
    assert nodes.export_tree(tree) == ns.normalize_spec(geometry_spec())
    # The group evaluates on a real mesh (the link types are right).
    me = bpy.data.meshes.new("M")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("O", me)
    empty.collection.objects.link(obj)
    obj.modifiers.new("CI", "NODES").node_group = tree
    dg = bpy.context.evaluated_depsgraph_get()
    assert len(obj.evaluated_get(dg).data.vertices) == 3


def test_compositor_round_trip(empty):
    spec = compositor_spec()
    tree = nodes.build_group(spec)
    assert tree.nodes["glare"].inputs["Type"].default_value == "Bloom"
    assert tuple(tree.nodes["blur"].inputs["Size"].default_value) == (4.0, 6.0)
    assert nodes.export_tree(tree) == ns.normalize_spec(spec)


def test_material_round_trip_with_image_and_identifiers(empty):
    """Identifiers and indices work as keys; export writes the canonical keys."""
    img = bpy.data.images.new("CI Test Image", 4, 4)
    spec = {
        "format": 1,
        "name": "CI Test Material",
        "version": 1,
        "tree_type": "ShaderNodeTree",
        "target": "material",
        "nodes": {
            "tex": {"bl_idname": "ShaderNodeTexImage", "props": {"image": "CI Test Image"}},
            "mix": {
                "bl_idname": "ShaderNodeMix",
                "props": {"data_type": "RGBA"},
                "inputs": {"B_Color": [1.0, 0.0, 0.0, 1.0], "0": 0.25},
            },
            "out": {"bl_idname": "ShaderNodeOutputMaterial"},
        },
        "links": [
            ["tex", "Color", "mix", 6],
            ["mix", "Result_Color", "out", "Surface"],
        ],
    }
    mat = nodes.build_material(spec)
    mix = mat.node_tree.nodes["mix"]
    assert mat.node_tree.nodes["tex"].image == img
    assert tuple(mix.inputs[7].default_value) == (1.0, 0.0, 0.0, 1.0)
    assert mix.inputs[0].default_value == pytest.approx(0.25)
    assert mix.inputs["A"].links[0].from_node.name == "tex"
    exported = nodes.export_tree(mat.node_tree)
    assert exported["name"] == "CI Test Material" and exported["target"] == "material"
    assert exported["nodes"]["mix"]["inputs"] == {"Factor": 0.25, "B": [1.0, 0.0, 0.0, 1.0]}
    assert exported["links"] == [["tex", "Color", "mix", "A"], ["mix", "Result", "out", "Surface"]]
    # Export is a fixed point: build(export(tree)) exports the same again.
    mat2 = bpy.data.materials.new("Copy")
    nodes.build_into(mat2.node_tree, dict(exported, name="Copy"))
    assert nodes.export_tree(mat2.node_tree) == dict(exported, name="Copy")


def test_world_target(empty):
    spec = {
        "format": 1,
        "name": "CI Test World",
        "version": 1,
        "tree_type": "ShaderNodeTree",
        "target": "world",
        "nodes": {
            "bg": {"bl_idname": "ShaderNodeBackground", "inputs": {"Strength": 0.5}},
            "out": {"bl_idname": "ShaderNodeOutputWorld", "location": [200.0, 0.0]},
        },
        "links": [["bg", "Background", "out", "Surface"]],
    }
    world = nodes.build_world(spec)
    assert world.name == "CI Test World"
    assert nodes.export_tree(world.node_tree) == ns.normalize_spec(spec)
    with pytest.raises(NodeSpecError, match="not a group"):
        nodes.build_group(spec)


# --- build-time errors name the file and the element --------------------------------------


def _error_for(tmp_path, mutate) -> str:
    spec = compositor_spec()
    mutate(spec)
    path = tmp_path / "ci_test_comp.json"
    path.write_text(json.dumps(spec))
    with pytest.raises(NodeSpecError) as info:
        nodes.build_group(str(path))
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    return msg


def test_unknown_node_type(empty, tmp_path):
    msg = _error_for(tmp_path, lambda s: s["nodes"]["blur"].update(bl_idname="CompositorNodeFoo"))
    assert "node 'blur'" in msg and "CompositorNodeFoo" in msg


def test_node_not_allowed_in_tree(empty, tmp_path):
    msg = _error_for(tmp_path, lambda s: s["nodes"]["tint"].update(bl_idname="ShaderNodeRGB"))
    assert "node 'tint'" in msg and "Not a shader node tree" in msg


def test_missing_input_socket(empty, tmp_path):
    msg = _error_for(tmp_path, lambda s: s["nodes"]["blur"]["inputs"].update(Sise=[1, 1]))
    assert "node 'blur'" in msg and "'Sise'" in msg and "Size" in msg  # lists what exists


def test_bad_property(empty, tmp_path):
    msg = _error_for(tmp_path, lambda s: s["nodes"]["mix"]["props"].update(data_type="RGB"))
    assert "node 'mix'" in msg and "data_type" in msg


def test_bad_menu_value(empty, tmp_path):
    msg = _error_for(tmp_path, lambda s: s["nodes"]["glare"]["inputs"].update(Type="Blom"))
    assert "node 'glare'" in msg and "Type" in msg


def test_bad_link_socket(empty, tmp_path):
    msg = _error_for(tmp_path, lambda s: s["links"].append(["blur", "Imag", "mix", "Factor"]))
    assert "link 5" in msg and "'Imag'" in msg


def test_link_into_linked_input(empty, tmp_path):
    msg = _error_for(tmp_path, lambda s: s["links"].append(["glare", "Image", "mix", "A"]))
    assert "link 5" in msg and "already linked by link 2" in msg


def test_missing_group_dependency(empty, tmp_path):
    def mutate(s):
        s["nodes"]["sub"] = {"bl_idname": "CompositorNodeGroup", "props": {"node_tree": "CI Nope"}}

    msg = _error_for(tmp_path, mutate)
    assert "node 'sub'" in msg and "CI Nope" in msg


def test_missing_image(empty, tmp_path):
    spec = {
        "format": 1,
        "name": "CI Test Image Mat",
        "version": 1,
        "tree_type": "ShaderNodeTree",
        "target": "material",
        "nodes": {"tex": {"bl_idname": "ShaderNodeTexImage", "props": {"image": "nope.png"}}},
    }
    with pytest.raises(NodeSpecError, match=r"spec 'CI Test Image Mat': node 'tex'.*nope\.png"):
        nodes.build_material(spec)


def test_group_cycle(empty, tmp_path):
    a = compositor_spec()
    a["name"] = "CI A"
    a["nodes"]["sub"] = {"bl_idname": "CompositorNodeGroup", "props": {"node_tree": "CI B"}}
    b = copy.deepcopy(a)
    b["name"] = "CI B"
    b["nodes"]["sub"]["props"]["node_tree"] = "CI A"
    directory = write_specs(tmp_path, a, b)
    with pytest.raises(NodeSpecError, match="group cycle: CI A -> CI B -> CI A"):
        nodes.build_group("CI A", directory=directory)


def test_failed_dependency_leaves_tree_alone(empty):
    tree = nodes.build_group(compositor_spec())
    bad = compositor_spec()
    bad["version"] = 2
    bad["nodes"]["sub"] = {"bl_idname": "CompositorNodeGroup", "props": {"node_tree": "CI Nope"}}
    with pytest.raises(NodeSpecError):
        nodes.build_group(bad)
    assert tree[nodes.STAMP_VERSION] == 1  # still marked as what it is


# --- export to file and the script -----------------------------------------------------


def test_export_group_to_file_bumps_version(empty, tmp_path):
    spec = compositor_spec()
    spec["_comment"] = "kept"
    directory = write_specs(tmp_path, spec)
    path = os.path.join(directory, "ci_test_comp.json")
    tree = nodes.build_group("CI Test Comp", directory=directory)
    before = open(path).read()
    assert nodes.export_group_to_file(tree, directory=directory) == path
    assert open(path).read() == before  # unchanged tree: file untouched, no bump

    tree.nodes["glare"].inputs["Size"].default_value = 0.9  # the artist's edit
    nodes.export_group_to_file(tree, directory=directory)
    saved = ns.load_spec(path)
    assert saved["version"] == 2
    assert saved["nodes"]["glare"]["inputs"]["Size"] == 0.9
    assert saved["_comment"] == "kept"
    # The tree now counts as built from the saved spec: building by name keeps the edit.
    assert nodes.build_group("CI Test Comp", directory=directory) == tree
    assert tree.nodes["glare"].inputs["Size"].default_value == pytest.approx(0.9)


def test_export_script(empty, tmp_path):
    spec = compositor_spec()
    nodes.build_group(spec).use_fake_user = True  # a group without users is not saved
    blend = str(tmp_path / "edit.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True)
    out = str(tmp_path / "out.json")
    script = os.path.join(ROOT, "scripts", "export_node_group.py")
    res = subprocess.run(
        [sys.executable, script, blend, "CI Test Comp", "-o", out],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert ns.normalize_spec(ns.load_spec(out)) == ns.normalize_spec(spec)
    # --stdout is the spec alone (Blender's own log lines go to stderr), so it can be piped.
    res = subprocess.run(
        [sys.executable, script, blend, "CI Test Comp", "--stdout"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert ns.normalize_spec(json.loads(res.stdout)) == ns.normalize_spec(spec)
    res = subprocess.run(
        [sys.executable, script, blend, "CI Missing", "-o", out],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2 and "CI Missing" in res.stderr


# --- installed-extension layout -------------------------------------------------------


def test_spec_dir_in_extension_layout(tmp_path):
    """Installed, the repo root is the extension folder: node_groups/ sits beside the
    inner package, and the package imports under another name."""
    ext = tmp_path / "ci_layout_test"
    shutil.copytree(
        os.path.join(ROOT, "chance_island_addon"),
        ext / "chance_island_addon",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    shutil.copytree(os.path.join(ROOT, "node_groups"), ext / "node_groups")
    shutil.copy(os.path.join(ROOT, "__init__.py"), ext / "__init__.py")
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]);"
        "import importlib;"
        "m = importlib.import_module('ci_layout_test.chance_island_addon.nodes');"
        "d = m.spec_dir(); n = len(m.ns.list_specs(d)); g = m.build_group('CI Greyscale').name;"
        "print('RESULT', d, n, g, sep='|')"
    )
    res = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stderr
    # Blender 5.2+ logs on stdout too: read the marked line only.
    result = [ln for ln in res.stdout.splitlines() if ln.startswith("RESULT|")]
    assert len(result) == 1, res.stdout
    _, directory, count, group = result[0].split("|")
    assert directory == str(ext / "node_groups")
    assert int(count) == len(SHIPPED)
    assert group == "CI Greyscale"


# --- one spec format on every Blender version ------------------------------------------


TREE_TYPES = ("ShaderNodeTree", "GeometryNodeTree", "CompositorNodeTree")
# "*" holds in every tree type the node can go in: each is tried.
REFERENCE_CASES = [
    (one_type, bl_idname, section, key, value)
    for (tree_type, bl_idname), sections in ns.REFERENCE_DEFAULTS.items()
    for one_type in (TREE_TYPES if tree_type == "*" else (tree_type,))
    for section, values in sections.items()
    for key, value in values.items()
]


@pytest.mark.parametrize(("tree_type", "bl_idname", "section", "key", "value"), REFERENCE_CASES)
def test_reference_defaults_hold_on_this_version(empty, tree_type, bl_idname, section, key, value):
    """A node the spec leaves alone gets the spec format's (5.0's) default on this Blender,
    and the exporter leaves it out again."""
    spec = {
        "format": 1,
        "name": "CI Reference Default",
        "version": 1,
        "tree_type": tree_type,
        "nodes": {"n": {"bl_idname": bl_idname}},
    }
    tree = nodes.build_group(spec)
    node = tree.nodes["n"]
    if section == "props":
        assert getattr(node, key) == value
    else:
        sock = next(s for s in node.inputs if s.identifier == key)
        assert sock.default_value == pytest.approx(value)
    assert "props" not in nodes.export_tree(tree)["nodes"]["n"]
    assert "inputs" not in nodes.export_tree(tree)["nodes"]["n"]


def test_mix_factor_is_exported_when_it_is_this_versions_default(empty):
    """Factor 1.0 is Blender 5.2's default for Mix but not the spec format's: it is written,
    so the spec mixes fully on 5.0 too."""
    spec = {
        "format": 1,
        "name": "CI Mix Full",
        "version": 1,
        "tree_type": "CompositorNodeTree",
        "nodes": {
            "mix": {
                "bl_idname": "ShaderNodeMix",
                "props": {"data_type": "RGBA"},
                "inputs": {"Factor": 1.0},
            }
        },
    }
    tree = nodes.build_group(spec)
    assert tree.nodes["mix"].inputs["Factor"].default_value == 1.0
    assert nodes.export_tree(tree)["nodes"]["mix"]["inputs"] == {"Factor": 1.0}
    del spec["nodes"]["mix"]["inputs"]
    assert nodes.build_group(spec).nodes["mix"].inputs["Factor"].default_value == 0.5


DEFAULTS_RECORD = os.path.join(os.path.dirname(__file__), "data", "node_defaults.json")


def _recorded_defaults() -> dict:
    with open(DEFAULTS_RECORD, encoding="utf-8") as fh:
        return json.load(fh)


NEWER_DEFAULTS = {
    ("GeometryNodeTree/GeometryNodeRealizeInstances", "props", "realize_to_point_domain"): False,
    ("GeometryNodeTree/GeometryNodeRealizeInstances", "inputs", "Preserve Normals"): False,
    ("ShaderNodeTree/ShaderNodeAttribute", "inputs", "LightIndex"): 0,
    ("ShaderNodeTree/ShaderNodeBsdfPrincipled", "inputs", "Thin Wall"): False,
    # No dispersion at scale 0, whatever the Abbe number.
    ("ShaderNodeTree/ShaderNodeBsdfPrincipled", "inputs", "Transmission Dispersion Scale"): 0.0,
    ("ShaderNodeTree/ShaderNodeBsdfPrincipled", "inputs", "Transmission Dispersion Abbe Number"): (
        20.0
    ),
}
"""Props and sockets newer than 5.0 in the shipped node types: the default that keeps 5.0's
result (a spec leaves them alone)."""


def test_new_nodes_match_the_spec_formats_defaults(empty):
    """Every node type the shipped specs use, made new on this Blender, has the defaults
    recorded on 5.0 (after the reference defaults): a default that moves in a later release
    fails here instead of silently changing what a spec means."""
    record = _recorded_defaults()
    drift = []
    for key, recorded in record["nodes"].items():
        tree_type, bl_idname = key.split("/")
        tree = bpy.data.node_groups.new(".defaults", tree_type)
        try:
            now = nodes.new_node_defaults(tree, bl_idname)
        finally:
            bpy.data.node_groups.remove(tree)
        for section in ("props", "inputs"):
            # A prop or socket on one side only is drift too: one that 5.0 had and this
            # version lost, or a new one whose default the spec format never fixed.
            for name in recorded[section].keys() ^ now[section].keys():
                if section == "inputs" and name in recorded[section]:
                    # From 5.2 on a node lists only the sockets of its current mode (5.0
                    # listed every mode's, unavailable): one no spec uses changes nothing.
                    if name not in _sockets_the_specs_use(tree_type, bl_idname):
                        continue
                if name in now[section] and (key, section, name) in NEWER_DEFAULTS:
                    # Added after 5.0 with a default that renders as 5.0 did: it must stay so.
                    if now[section][name] == NEWER_DEFAULTS[key, section, name]:
                        continue
                value = now[section].get(name)
                where = "5.0 only" if name in recorded[section] else f"new here ({value!r})"
                drift.append(f"{key} {section} {name}: {where}")
            for name in recorded[section].keys() & now[section].keys():
                a, b = recorded[section][name], now[section][name]
                same = a == b or (
                    isinstance(a, float | list) and np.allclose(a, b, rtol=0, atol=1e-5)
                )
                if not same:
                    drift.append(f"{key} {section} {name}: 5.0 {a!r}, here {b!r}")
    assert not drift, "add these to core.node_spec.REFERENCE_DEFAULTS:\n" + "\n".join(drift)


def _sockets_the_specs_use(tree_type: str, bl_idname: str) -> set:
    """Input keys the shipped specs set or link on nodes of this type."""
    used = set()
    for spec in (ns.load_spec(p) for p in SHIPPED):
        if spec["tree_type"] != tree_type:
            continue
        keys = {k for k, n in spec["nodes"].items() if n["bl_idname"] == bl_idname}
        for k in keys:
            used |= set(spec["nodes"][k].get("inputs", {}))
        used |= {link[3] for link in spec.get("links", []) if link[2] in keys}
    return used


def test_defaults_record_covers_every_shipped_node_type():
    record = _recorded_defaults()["nodes"]
    used = {
        f"{spec['tree_type']}/{n['bl_idname']}"
        for spec in (ns.load_spec(p) for p in SHIPPED)
        for n in spec["nodes"].values()
    }
    missing = sorted(used - record.keys())
    assert not missing, (
        f"not in {DEFAULTS_RECORD}: {missing}; rerun scripts/snapshot_node_defaults.py on 5.0.1"
    )
