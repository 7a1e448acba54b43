"""Node specs without bpy: every shipped spec validates; broken specs fail loudly."""

from __future__ import annotations

import copy
import json
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from chance_island_addon.core import node_spec as ns  # noqa: E402
from chance_island_addon.core.node_spec import NodeSpecError  # noqa: E402

SPEC_DIR = os.path.join(ROOT, "node_groups")
SHIPPED = ns.list_specs(SPEC_DIR)


def _group() -> dict:
    return {
        "format": 1,
        "name": "CI Test",
        "version": 2,
        "tree_type": "ShaderNodeTree",
        "interface": [
            {"name": "Time", "in_out": "INPUT", "socket_type": "NodeSocketFloat", "default": 0},
            {"name": "Out", "in_out": "OUTPUT", "socket_type": "NodeSocketFloat"},
        ],
        "nodes": {
            "mix": {
                "bl_idname": "ShaderNodeMix",
                "props": {"data_type": "VECTOR"},
                "inputs": {"Factor": 0.3},
                "location": [200, 0],
            },
            "math": {"bl_idname": "ShaderNodeMath", "inputs": {"1": 2.0}},
        },
        "links": [
            ["group_input", "Time", "mix", "Factor"],
            ["group_input", "Time", "math", 0],
            ["math", "Value", "group_output", "Out"],
        ],
    }


def _write(tmp_path, spec, name="broken.json") -> str:
    path = tmp_path / name
    path.write_text(json.dumps(spec))
    return str(path)


def test_specs_are_shipped():
    names = [os.path.basename(p) for p in SHIPPED]
    assert "ci_placeholder_terrain.json" in names
    assert "ci_greyscale.json" in names


@pytest.mark.parametrize("path", SHIPPED, ids=os.path.basename)
def test_shipped_spec_validates(path):
    spec = ns.load_spec(path)
    assert spec["_source"] == os.path.abspath(path)
    # The file name follows the spec name, so export_group_to_file finds it again.
    assert os.path.basename(path) == ns.spec_filename(spec["name"])
    norm = ns.normalize_spec(spec)
    assert ns.normalize_spec(norm) == norm
    assert ns.validate_spec(norm) is norm  # the normal form is itself a valid spec


def test_shipped_names_are_unique():
    specs = ns.load_specs(SPEC_DIR)
    assert len(specs) == len(SHIPPED)


def test_placeholder_terrain_reads_height():
    spec = ns.load_spec(os.path.join(SPEC_DIR, "ci_placeholder_terrain.json"))
    assert spec["target"] == "material"
    attrs = [n for n in spec["nodes"].values() if n["bl_idname"] == "ShaderNodeAttribute"]
    assert [a["props"]["attribute_name"] for a in attrs] == ["height"]
    ramp = next(n for n in spec["nodes"].values() if n["bl_idname"] == "ShaderNodeValToRGB")
    elements = ramp["props"]["color_ramp"]["elements"]
    assert len(elements) >= 4  # sand, grass, rock, snow
    assert elements[-1][1][0] > 0.9  # the top is snow-white


def test_greyscale_uses_bt601_weights():
    spec = ns.load_spec(os.path.join(SPEC_DIR, "ci_greyscale.json"))
    # Version 2 exposes the weights as inputs (BT.709 is an option); BT.601 by default.
    defaults = {it["name"]: it.get("default") for it in spec["interface"]}
    weights = [defaults[f"{c} Weight"] for c in ("Red", "Green", "Blue")]
    assert weights == [0.299, 0.587, 0.114]


def test_valid_group_passes_and_normalizes():
    spec = _group()
    ns.validate_spec(spec)
    norm = ns.normalize_spec(spec)
    assert "group_input" in norm["nodes"] and "group_output" in norm["nodes"]
    assert norm["nodes"]["math"]["inputs"] == {"1": 2.0}
    assert norm["links"][1] == ["group_input", "Time", "math", 0]
    assert ns.normalize_spec(norm) == norm  # idempotent


def test_normal_form_drops_defaults_and_rounds():
    spec = _group()
    spec["nodes"]["math"].update(location=[0, 0], label="", hide=False, props={})
    spec["nodes"]["mix"]["inputs"]["Factor"] = 0.1 + 0.2  # 0.30000000000000004
    spec["_comment"] = "ignored"
    norm = ns.normalize_spec(spec)
    assert norm["nodes"]["math"] == {"bl_idname": "ShaderNodeMath", "inputs": {"1": 2.0}}
    assert norm["nodes"]["mix"]["inputs"]["Factor"] == 0.3
    assert "_comment" not in norm


def test_interface_inputs_before_outputs():
    spec = _group()
    spec["interface"].reverse()
    assert [i["in_out"] for i in ns.normalize_spec(spec)["interface"]] == ["INPUT", "OUTPUT"]


def test_hash_ignores_form_but_not_content():
    a = _group()
    b = copy.deepcopy(a)
    b["nodes"]["math"]["inputs"]["1"] = 2  # int spelling of the same float
    b["_source"] = "elsewhere"
    assert ns.spec_hash(a) == ns.spec_hash(b)
    b["nodes"]["math"]["inputs"]["1"] = 2.5
    assert ns.spec_hash(a) != ns.spec_hash(b)
    c = copy.deepcopy(a)
    c["version"] = 3
    assert ns.spec_hash(a) != ns.spec_hash(c)


def test_dump_roundtrips(tmp_path):
    spec = _group()
    path = str(tmp_path / "ci_test.json")
    ns.write_spec(spec, path)
    assert ns.normalize_spec(ns.load_spec(path)) == ns.normalize_spec(spec)
    assert max(len(line.rstrip("\n")) for line in open(path)) <= 99


def test_dependencies():
    spec = _group()
    spec["nodes"]["sub"] = {"bl_idname": "ShaderNodeGroup", "props": {"node_tree": "CI Other"}}
    assert ns.dependencies(spec) == ["CI Other"]


def test_spec_filename():
    assert ns.spec_filename("CI Water Surface") == "ci_water_surface.json"


# --- broken specs: the message names the file and the element ------------------------------


def _broken(mutate):
    spec = _group()
    mutate(spec)
    return spec


BROKEN = {
    "missing name": (lambda s: s.pop("name"), None, "missing required key 'name'"),
    "bad tree type": (lambda s: s.update(tree_type="TextureNodeTree"), None, "tree_type"),
    "bad version": (lambda s: s.update(version="3"), None, "version"),
    "unknown top key": (lambda s: s.update(nodez={}), None, "unknown key 'nodez'"),
    "no bl_idname": (lambda s: s["nodes"]["mix"].pop("bl_idname"), "node 'mix'", "bl_idname"),
    "bad location": (
        lambda s: s["nodes"]["mix"].update(location=[1]),
        "node 'mix'",
        "location",
    ),
    "unknown node key": (
        lambda s: s["nodes"]["mix"].update(input={}),
        "node 'mix'",
        "unknown key 'input'",
    ),
    "bad prop value": (
        lambda s: s["nodes"]["mix"]["props"].update(data_type={"x": 1}),
        "node 'mix'",
        "props['data_type']",
    ),
    "bad ramp": (
        lambda s: s["nodes"]["mix"]["props"].update(color_ramp={"elements": [[2, [1, 1, 1]]]}),
        "node 'mix'",
        "outside 0..1",
    ),
    "group node without tree": (
        lambda s: s["nodes"].update(g={"bl_idname": "ShaderNodeGroup"}),
        "node 'g'",
        "node_tree",
    ),
    "wrong group node type": (
        lambda s: s["nodes"].update(
            g={"bl_idname": "GeometryNodeGroup", "props": {"node_tree": "X"}}
        ),
        "node 'g'",
        "ShaderNodeGroup",
    ),
    "link to missing node": (
        lambda s: s["links"].append(["math", "Value", "nope", "A"]),
        "link 3",
        "'nope'",
    ),
    "link wrong length": (lambda s: s["links"].insert(0, ["a", "b"]), "link 0", "must be"),
    "link to missing interface output": (
        lambda s: s["links"].append(["math", "Value", "group_output", "Missing"]),
        "link 3",
        "not an interface output",
    ),
    "link from missing interface input": (
        lambda s: s["links"].append(["group_input", "Speed", "math", 1]),
        "link 3",
        "not an interface input",
    ),
    "bad socket key": (
        lambda s: s["links"].append(["math", None, "mix", "A"]),
        "link 3",
        "from socket",
    ),
    "duplicate interface": (
        lambda s: s["interface"].append(dict(s["interface"][0])),
        "interface 2",
        "duplicate",
    ),
    "bad in_out": (lambda s: s["interface"][0].update(in_out="IN"), "interface 0", "in_out"),
    "bad parent": (
        lambda s: s["nodes"]["mix"].update(parent="math"),
        "node 'mix'",
        "NodeFrame",
    ),
    "material with interface": (
        lambda s: s.update(target="material"),
        None,
        "no interface",
    ),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_spec_names_file_and_element(tmp_path, case):
    mutate, element, words = BROKEN[case]
    path = _write(tmp_path, _broken(mutate))
    with pytest.raises(NodeSpecError) as info:
        ns.load_spec(path)
    msg = str(info.value)
    assert msg.startswith(path), msg
    assert words in msg, msg
    if element is not None:
        assert element in msg, msg
        assert info.value.element.startswith(element)
    assert isinstance(info.value, ValueError)


def test_material_target_rejects_group_nodes(tmp_path):
    spec = _group()
    spec.pop("interface")
    spec["target"] = "material"
    path = _write(tmp_path, spec)
    with pytest.raises(NodeSpecError, match=r"link 0: from node 'group_input' is not in nodes"):
        ns.load_spec(path)


def test_invalid_json_names_line(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"format": 1,\n "name": }')
    with pytest.raises(NodeSpecError, match=r"bad\.json: invalid JSON at line 2"):
        ns.load_spec(str(path))


def test_duplicate_names_in_directory(tmp_path):
    _write(tmp_path, _group(), "a.json")
    _write(tmp_path, _group(), "b.json")
    with pytest.raises(NodeSpecError, match="also used by"):
        ns.load_specs(str(tmp_path))


def test_list_specs_missing_dir(tmp_path):
    assert ns.list_specs(str(tmp_path / "none")) == []


def test_dict_spec_error_names_spec():
    spec = _broken(lambda s: s["links"].append(["x", "y", "math", 0]))
    with pytest.raises(NodeSpecError, match=r"^spec 'CI Test': link 3"):
        ns.validate_spec(spec)


def test_core_does_not_import_bpy():
    source = open(ns.__file__, encoding="utf-8").read()
    assert "import bpy" not in source and "mathutils" not in source


def test_load_specs_cache_sees_changed_added_and_removed_files(tmp_path):
    spec = _group()
    path = _write(tmp_path, spec, "one.json")
    assert ns.load_specs(str(tmp_path))[spec["name"]]["version"] == spec["version"]
    changed = dict(spec, version=spec["version"] + 1, description="a longer description")
    _write(tmp_path, changed, "one.json")
    assert ns.load_specs(str(tmp_path))[spec["name"]]["version"] == spec["version"] + 1
    _write(tmp_path, dict(spec, name="CI Second"), "two.json")
    assert set(ns.load_specs(str(tmp_path))) == {spec["name"], "CI Second"}
    os.remove(path)
    assert set(ns.load_specs(str(tmp_path))) == {"CI Second"}
