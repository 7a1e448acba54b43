"""Node-tree specs: the JSON files in ``node_groups/`` (DESIGN.md section 4), without bpy.

A spec describes one node tree as data, so it can be reviewed in a diff, checked
without Blender and built by one small interpreter (``chance_island_addon.nodes``).
This module loads, validates, normalises, hashes and writes specs; it never imports
bpy, so every shipped spec is checked by the fast test suite.

Format 1, in short (the README carries the full reference)::

    {"format": 1, "name": "CI Greyscale", "version": 1,
     "tree_type": "CompositorNodeTree",        # or ShaderNodeTree, GeometryNodeTree
     "target": "group",                         # or "material", "world" (default "group")
     "description": "...",                      # optional
     "interface": [{"name": "Image", "in_out": "INPUT", "socket_type": "NodeSocketColor"}],
     "nodes": {"key": {"bl_idname": "ShaderNodeMath", "props": {...}, "inputs": {...},
                       "outputs": {...}, "location": [x, y], "label": "", "width": 140,
                       "hide": false, "mute": false, "parent": "frame_key"}},
     "links": [["from_node", "from_socket", "to_node", "to_socket"]]}

Top-level keys starting with ``_`` are comments or metadata (``load_spec`` records
the file in ``"_source"``): validation allows them, normalisation and the hash drop them.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "FORMAT",
    "TREE_TYPES",
    "TARGETS",
    "GROUP_NODE_TYPES",
    "GROUP_INPUT",
    "GROUP_OUTPUT",
    "INTERFACE_KEYS",
    "NodeSpecError",
    "load_spec",
    "list_specs",
    "load_specs",
    "validate_spec",
    "normalize_spec",
    "spec_hash",
    "spec_source",
    "dependencies",
    "parse_socket_key",
    "round_value",
    "dump_spec",
    "write_spec",
    "spec_filename",
]

FORMAT = 1
TREE_TYPES = ("ShaderNodeTree", "GeometryNodeTree", "CompositorNodeTree")
TARGETS = ("group", "material", "world")
# The node type that instances a group inside a tree of each type.
GROUP_NODE_TYPES = {
    "ShaderNodeTree": "ShaderNodeGroup",
    "GeometryNodeTree": "GeometryNodeGroup",
    "CompositorNodeTree": "CompositorNodeGroup",
}
GROUP_INPUT = "group_input"
GROUP_OUTPUT = "group_output"
_GROUP_IO_TYPES = {GROUP_INPUT: "NodeGroupInput", GROUP_OUTPUT: "NodeGroupOutput"}

_TOP_REQUIRED = ("format", "name", "version", "tree_type", "nodes")
_TOP_OPTIONAL = ("target", "description", "interface", "links")
_NODE_KEYS = (
    "bl_idname",
    "label",
    "parent",
    "location",
    "width",
    "hide",
    "mute",
    "props",
    "inputs",
    "outputs",
)
# Interface socket keys in the order a builder applies them: subtype and dimensions
# change what ``default``/``min``/``max`` mean, so they come first. Spec key -> RNA name.
INTERFACE_KEYS = {
    "subtype": "subtype",
    "dimensions": "dimensions",
    "default": "default_value",
    "min": "min_value",
    "max": "max_value",
    "description": "description",
    "hide_value": "hide_value",
    "hide_in_modifier": "hide_in_modifier",
    "force_non_field": "force_non_field",
    "default_input": "default_input",
    "attribute_domain": "attribute_domain",
    "default_attribute_name": "default_attribute_name",
}
_IFACE_REQUIRED = ("name", "in_out", "socket_type")

# The spec format's defaults where Blender's own changed after 5.0 (measured on 5.0.1,
# 5.2.4 and 5.3.1). A spec that leaves one of these out means the 5.0 value on every
# version: the builder sets it on each new node before the spec's own values, and the
# exporter compares against it, so a spec exported on any version loads the same on all.
# Keys: (tree type or "*", node bl_idname); values: {"props": {...}, "inputs": {identifier:
# value}}.
REFERENCE_DEFAULTS: dict[tuple[str, str], dict[str, dict[str, Any]]] = {
    ("*", "ShaderNodeMix"): {"inputs": {"Factor_Float": 0.5}},
    ("ShaderNodeTree", "ShaderNodeBsdfPrincipled"): {"inputs": {"Subsurface Scale": 0.05}},
    ("ShaderNodeTree", "ShaderNodeSubsurfaceScattering"): {"inputs": {"Scale": 0.05}},
    ("CompositorNodeTree", "ShaderNodeTexNoise"): {"props": {"noise_dimensions": "3D"}},
    ("CompositorNodeTree", "ShaderNodeTexVoronoi"): {"props": {"voronoi_dimensions": "3D"}},
    ("CompositorNodeTree", "ShaderNodeTexWhiteNoise"): {"props": {"noise_dimensions": "3D"}},
    ("GeometryNodeTree", "GeometryNodeSwitch"): {"props": {"input_type": "GEOMETRY"}},
    ("GeometryNodeTree", "GeometryNodeIndexSwitch"): {"props": {"data_type": "GEOMETRY"}},
}
_RAMP_KEYS = ("interpolation", "color_mode", "hue_interpolation", "elements")
_CURVE_KEYS = (
    "extend",
    "use_clip",
    "clip_min_x",
    "clip_min_y",
    "clip_max_x",
    "clip_max_y",
    "curves",
)
# Blender truncates ID and node names to 63 bytes; a longer key would silently change.
_MAX_NAME = 63


class NodeSpecError(ValueError):
    """A node spec is malformed or cannot be built.

    The message always starts with the spec's source (file path, or the spec's name
    when it did not come from a file) and names the element at fault.

    Parameters
    ----------
    message:
        What is wrong.
    source:
        The spec file (or ``"spec 'NAME'"``).
    element:
        The element at fault, e.g. ``"node 'mix'"``, ``"link 3"``, ``"interface 0"``.
    """

    def __init__(self, message: str, source: str | None = None, element: str | None = None):
        self.source = source
        self.element = element
        self.detail = message
        prefix = ": ".join(p for p in (source, element) if p)
        super().__init__(f"{prefix}: {message}" if prefix else message)


# --------------------------------------------------------------------------------------
# Files


def list_specs(directory: str) -> list[str]:
    """List the spec files in a directory.

    Parameters
    ----------
    directory:
        Folder to scan (not recursive).

    Returns
    -------
    list of str
        Absolute paths of the ``*.json`` files, sorted by file name; empty when the
        folder does not exist.
    """
    if not os.path.isdir(directory):
        return []
    return [
        os.path.abspath(os.path.join(directory, f))
        for f in sorted(os.listdir(directory))
        if f.endswith(".json") and os.path.isfile(os.path.join(directory, f))
    ]


def load_spec(path: str) -> dict[str, Any]:
    """Read and validate one spec file.

    Parameters
    ----------
    path:
        The ``.json`` file.

    Returns
    -------
    dict
        The spec as written in the file, plus ``"_source"`` (the absolute path) so
        that later build errors can name the file.

    Raises
    ------
    NodeSpecError
        If the file cannot be read, is not JSON, or fails :func:`validate_spec`.
    """
    path = os.path.abspath(path)
    try:
        with open(path, encoding="utf-8") as fh:
            spec = json.load(fh)
    except OSError as exc:
        raise NodeSpecError(f"cannot read: {exc.strerror}", source=path) from exc
    except json.JSONDecodeError as exc:
        raise NodeSpecError(
            f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}", source=path
        ) from exc
    validate_spec(spec, source=path)
    spec["_source"] = path
    return spec


def load_specs(directory: str) -> dict[str, dict[str, Any]]:
    """Load every spec of a directory, keyed by spec name.

    Parameters
    ----------
    directory:
        Folder to scan (see :func:`list_specs`).

    Returns
    -------
    dict
        ``{spec name: spec}``.

    Raises
    ------
    NodeSpecError
        If a file is invalid, or two files share a name (a build by name would be
        ambiguous).

    Notes
    -----
    Results are cached per directory until a file is added, removed or modified
    (builders look specs up by name many times per generation). The specs returned are
    shared: treat them as read-only.
    """
    paths = list_specs(directory)
    signature = tuple((p, os.stat(p).st_mtime_ns, os.stat(p).st_size) for p in paths)
    cached = _SPEC_CACHE.get(directory)
    if cached is not None and cached[0] == signature:
        return dict(cached[1])
    specs: dict[str, dict[str, Any]] = {}
    for path in paths:
        spec = load_spec(path)
        other = specs.get(spec["name"])
        if other is not None:
            raise NodeSpecError(
                f"name {spec['name']!r} is also used by {other['_source']}", source=path
            )
        specs[spec["name"]] = spec
    _SPEC_CACHE[directory] = (signature, specs)
    _SHARED_SPECS.clear()  # the specs were read again: forget the old dicts and hashes
    _HASH_MEMO.clear()
    for held in _SPEC_CACHE.values():
        _SHARED_SPECS.update({id(spec): spec for spec in held[1].values()})
    return dict(specs)


_SPEC_CACHE: dict[str, tuple[tuple, dict[str, dict[str, Any]]]] = {}


def spec_source(spec: Mapping[str, Any]) -> str:
    """Name a spec for error messages: its file, or ``spec 'NAME'``."""
    src = spec.get("_source")
    if src:
        return str(src)
    return f"spec {spec.get('name', '?')!r}"


def spec_filename(name: str) -> str:
    """File name for a spec of this name: ``"CI Greyscale"`` -> ``"ci_greyscale.json"``."""
    slug = "".join(c.lower() if c.isalnum() else "_" for c in name).strip("_")
    while "__" in slug:
        slug = slug.replace("__", "_")
    return (slug or "node_group") + ".json"


# --------------------------------------------------------------------------------------
# Validation


def _is_number(v: Any) -> bool:
    # bool is an int subclass, but True is never a sensible number in a spec.
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _is_socket_key(v: Any) -> bool:
    return (isinstance(v, str) and v != "") or (
        isinstance(v, int) and not isinstance(v, bool) and v >= 0
    )


def parse_socket_key(key: str | int) -> str | int:
    """Turn a socket key from a spec into a name/identifier (str) or an index (int).

    JSON object keys are always strings, so an index in ``inputs``/``outputs`` is
    written as a string of digits (``"6"``); links may use a plain integer.
    """
    if isinstance(key, str) and key.isdigit():
        return int(key)
    return key


def _check_value(value: Any, where: str, err) -> None:
    """Check a property or socket value: scalar, number list, null or a struct dict."""
    if value is None or isinstance(value, str | bool) or _is_number(value):
        return
    if isinstance(value, list):
        if all(_is_number(v) for v in value) or all(isinstance(v, str) for v in value):
            return
        if all(isinstance(v, list) and all(_is_number(x) for x in v) for v in value):
            return  # a matrix
        err(f"{where}: a list must hold only numbers or only strings")
    if isinstance(value, dict):
        if "elements" in value:
            _check_ramp(value, where, err)
            return
        if "curves" in value:
            _check_curves(value, where, err)
            return
        err(f"{where}: a dict value must be a colour ramp ('elements') or curves ('curves')")
    err(f"{where}: unsupported value {value!r}")


def _check_ramp(ramp: dict, where: str, err) -> None:
    for k in ramp:
        if k not in _RAMP_KEYS:
            err(f"{where}: unknown colour ramp key {k!r} (allowed: {', '.join(_RAMP_KEYS)})")
    for k in ("interpolation", "color_mode", "hue_interpolation"):
        if k in ramp and not isinstance(ramp[k], str):
            err(f"{where}: {k} must be a string")
    elems = ramp["elements"]
    if not isinstance(elems, list) or not elems:
        err(f"{where}: elements must be a non-empty list of [position, [r, g, b, a]]")
    last = -math.inf
    for i, e in enumerate(elems):
        ok = (
            isinstance(e, list)
            and len(e) == 2
            and _is_number(e[0])
            and isinstance(e[1], list)
            and len(e[1]) in (3, 4)
            and all(_is_number(c) for c in e[1])
        )
        if not ok:
            err(f"{where}: element {i} must be [position, [r, g, b(, a)]], got {e!r}")
        if not 0.0 <= e[0] <= 1.0:
            err(f"{where}: element {i} position {e[0]} is outside 0..1")
        if e[0] < last:
            err(f"{where}: element {i} position {e[0]} is before the previous one")
        last = e[0]


def _check_curves(mapping: dict, where: str, err) -> None:
    for k in mapping:
        if k not in _CURVE_KEYS:
            err(f"{where}: unknown curve mapping key {k!r} (allowed: {', '.join(_CURVE_KEYS)})")
    curves = mapping["curves"]
    if not isinstance(curves, list) or not curves:
        err(f"{where}: curves must be a list of point lists")
    for ci, pts in enumerate(curves):
        if not isinstance(pts, list) or len(pts) < 2:
            err(f"{where}: curve {ci} needs at least 2 points")
        for pi, p in enumerate(pts):
            ok = (
                isinstance(p, list)
                and len(p) in (2, 3)
                and _is_number(p[0])
                and _is_number(p[1])
                and (len(p) == 2 or isinstance(p[2], str))
            )
            if not ok:
                err(f"{where}: curve {ci} point {pi} must be [x, y] or [x, y, handle_type]")


def validate_spec(spec: Any, source: str | None = None) -> dict[str, Any]:
    """Check the structure of a spec.

    Checks required keys and their types, node entries, interface sockets, that link
    endpoints name existing nodes, and that links to Group Input/Output use interface
    sockets that exist. It cannot know Blender's node types or socket names: those are
    checked when the tree is built.

    Parameters
    ----------
    spec:
        The decoded JSON.
    source:
        Name of the file, for messages (defaults to :func:`spec_source`).

    Returns
    -------
    dict
        ``spec`` itself, so calls can be chained.

    Raises
    ------
    NodeSpecError
        Naming the source and the element (``node 'KEY'``, ``link N``, ``interface N``).
    """
    if not isinstance(spec, dict):
        raise NodeSpecError("a spec must be a JSON object", source=source or "spec")
    src = source or spec_source(spec)

    def fail(element: str | None, message: str):
        raise NodeSpecError(message, source=src, element=element)

    for key in _TOP_REQUIRED:
        if key not in spec:
            fail(None, f"missing required key {key!r}")
    for key in spec:
        if not key.startswith("_") and key not in _TOP_REQUIRED + _TOP_OPTIONAL:
            fail(None, f"unknown key {key!r}")
    if spec["format"] != FORMAT or isinstance(spec["format"], bool):
        fail(None, f"format must be {FORMAT}, got {spec['format']!r}")
    name = spec["name"]
    if not isinstance(name, str) or not name.strip() or len(name.encode()) > _MAX_NAME:
        fail(None, f"name must be a non-empty string of at most {_MAX_NAME} bytes")
    version = spec["version"]
    if not isinstance(version, int) or isinstance(version, bool) or version < 0:
        fail(None, f"version must be an integer >= 0, got {version!r}")
    tree_type = spec["tree_type"]
    if tree_type not in TREE_TYPES:
        fail(None, f"tree_type must be one of {', '.join(TREE_TYPES)}, got {tree_type!r}")
    target = spec.get("target", "group")
    if target not in TARGETS:
        fail(None, f"target must be one of {', '.join(TARGETS)}, got {target!r}")
    if target != "group" and tree_type != "ShaderNodeTree":
        fail(None, f"target {target!r} needs tree_type ShaderNodeTree, got {tree_type}")
    if not isinstance(spec.get("description", ""), str):
        fail(None, "description must be a string")

    # Interface.
    interface = spec.get("interface", [])
    if not isinstance(interface, list):
        fail(None, "interface must be a list")
    if target != "group" and interface:
        fail(None, f"a {target} tree has no interface (only groups do)")
    seen: dict[tuple[str, str], int] = {}
    for i, item in enumerate(interface):
        el = f"interface {i}"
        if not isinstance(item, dict):
            fail(el, "must be an object")
        for k in _IFACE_REQUIRED:
            if k not in item:
                fail(el, f"missing required key {k!r}")
        for k in item:
            if k not in _IFACE_REQUIRED and k not in INTERFACE_KEYS:
                fail(el, f"unknown key {k!r}")
        if not isinstance(item["name"], str) or not item["name"]:
            fail(el, "name must be a non-empty string")
        el = f"interface {i} ({item['name']!r})"
        if item["in_out"] not in ("INPUT", "OUTPUT"):
            fail(el, f"in_out must be INPUT or OUTPUT, got {item['in_out']!r}")
        st = item["socket_type"]
        if not isinstance(st, str) or not st.startswith("NodeSocket"):
            fail(el, f"socket_type must be a NodeSocket* type, got {st!r}")
        ident = (item["in_out"], item["name"])
        if ident in seen:
            fail(el, f"duplicate {item['in_out'].lower()} name (also interface {seen[ident]})")
        seen[ident] = i
        for k in ("subtype", "description", "default_input", "attribute_domain"):
            if k in item and not isinstance(item[k], str):
                fail(el, f"{k} must be a string")
        for k in ("min", "max"):
            if k in item and not _is_number(item[k]):
                fail(el, f"{k} must be a number")
        if "default" in item:
            _check_value(item["default"], "default", lambda m, el=el: fail(el, m))

    # Nodes.
    nodes = spec["nodes"]
    if not isinstance(nodes, dict) or not nodes:
        fail(None, "nodes must be a non-empty object {key: node}")
    for key, node in nodes.items():
        el = f"node {key!r}"
        if not key or len(key.encode()) > _MAX_NAME:
            fail(el, f"node keys must be non-empty and at most {_MAX_NAME} bytes")
        if not isinstance(node, dict):
            fail(el, "must be an object")
        for k in node:
            if k not in _NODE_KEYS:
                fail(el, f"unknown key {k!r} (allowed: {', '.join(_NODE_KEYS)})")
        bl_idname = node.get("bl_idname")
        if not isinstance(bl_idname, str) or not bl_idname:
            fail(el, "missing bl_idname (the node type, e.g. 'ShaderNodeMath')")
        if bl_idname in ("NodeGroupInput", "NodeGroupOutput") and target != "group":
            fail(el, f"{bl_idname} only exists in node groups, not in a {target} tree")
        if key in _GROUP_IO_TYPES and bl_idname != _GROUP_IO_TYPES[key]:
            fail(el, f"key {key!r} is reserved for {_GROUP_IO_TYPES[key]} nodes")
        loc = node.get("location", [0, 0])
        if not (isinstance(loc, list) and len(loc) == 2 and all(_is_number(v) for v in loc)):
            fail(el, f"location must be [x, y], got {loc!r}")
        if "width" in node and not (_is_number(node["width"]) and node["width"] > 0):
            fail(el, "width must be a positive number")
        for k in ("hide", "mute"):
            if k in node and not isinstance(node[k], bool):
                fail(el, f"{k} must be true or false")
        if "label" in node and not isinstance(node["label"], str):
            fail(el, "label must be a string")
        if "parent" in node:
            parent = node["parent"]
            if parent not in nodes or parent == key:
                fail(el, f"parent {parent!r} is not another node of this spec")
            if nodes[parent].get("bl_idname") != "NodeFrame":
                fail(el, f"parent {parent!r} is not a NodeFrame")
        for section in ("props", "inputs", "outputs"):
            values = node.get(section, {})
            if not isinstance(values, dict):
                fail(el, f"{section} must be an object")
            for vk, v in values.items():
                _check_value(v, f"{section}[{vk!r}]", lambda m, el=el: fail(el, m))
        group_type = GROUP_NODE_TYPES[tree_type]
        if bl_idname in GROUP_NODE_TYPES.values() and bl_idname != group_type:
            fail(el, f"{bl_idname} cannot be used in a {tree_type}; use {group_type}")
        if bl_idname == group_type:
            ref = node.get("props", {}).get("node_tree")
            if not isinstance(ref, str) or not ref:
                fail(el, "a group node needs props.node_tree, the name of the group it uses")
            if ref == name:
                fail(el, "a group cannot contain itself")
    # A frame chain must end: parent cycles would hang Blender's layout.
    for key in nodes:
        chain, cur = [key], nodes[key].get("parent")
        while cur is not None:
            if cur in chain:
                fail(f"node {key!r}", f"parent cycle {' -> '.join(chain + [cur])}")
            chain.append(cur)
            cur = nodes[cur].get("parent")

    # Links.
    links = spec.get("links", [])
    if not isinstance(links, list):
        fail(None, "links must be a list")
    all_nodes = _with_group_io(spec)
    iface_names = {
        d: [it["name"] for it in interface if it["in_out"] == d] for d in ("INPUT", "OUTPUT")
    }
    for i, link in enumerate(links):
        el = f"link {i}"
        if not (isinstance(link, list) and len(link) == 4):
            fail(el, f"must be [from_node, from_socket, to_node, to_socket], got {link!r}")
        fn, fs, tn, ts = link
        for role, node_key in (("from", fn), ("to", tn)):
            if not isinstance(node_key, str) or node_key not in all_nodes:
                hint = " (groups only)" if node_key in _GROUP_IO_TYPES else ""
                fail(el, f"{role} node {node_key!r} is not in nodes{hint}")
        for role, sock in (("from", fs), ("to", ts)):
            if not _is_socket_key(sock):
                fail(el, f"{role} socket must be a name, identifier or index, got {sock!r}")
        if fn == tn:
            fail(el, f"links node {fn!r} to itself")
        ends = ((fn, fs, "INPUT", "from"), (tn, ts, "OUTPUT", "to"))
        for node_key, sock, direction, role in ends:
            bl = all_nodes[node_key]["bl_idname"]
            if bl != ("NodeGroupInput" if direction == "INPUT" else "NodeGroupOutput"):
                continue
            names = iface_names[direction]
            key = parse_socket_key(sock)
            ok = key < len(names) if isinstance(key, int) else key in names
            if not ok:
                fail(
                    el,
                    f"{role} socket {sock!r} of {node_key!r} is not an interface "
                    f"{direction.lower()} (have: {', '.join(names) or 'none'})",
                )
    return spec


def _with_group_io(spec: Mapping[str, Any]) -> dict[str, Any]:
    """The spec's nodes plus the implicit Group Input/Output nodes of a group.

    A group spec may leave out ``group_input``/``group_output``: they are created
    anyway (at location 0, 0), unless the spec has its own node of that type.
    """
    nodes = dict(spec["nodes"])
    if spec.get("target", "group") != "group":
        return nodes
    types = {n.get("bl_idname") for n in nodes.values() if isinstance(n, dict)}
    for key, bl in _GROUP_IO_TYPES.items():
        if key not in nodes and bl not in types:
            nodes[key] = {"bl_idname": bl}
    return nodes


def dependencies(spec: Mapping[str, Any]) -> list[str]:
    """Names of the groups that the spec's group nodes use, in first-use order."""
    out: list[str] = []
    group_type = GROUP_NODE_TYPES.get(spec.get("tree_type", ""))
    for node in spec.get("nodes", {}).values():
        if node.get("bl_idname") == group_type:
            ref = node.get("props", {}).get("node_tree")
            if isinstance(ref, str) and ref not in out:
                out.append(ref)
    return out


# --------------------------------------------------------------------------------------
# Normal form, hash, writing


def round_value(value: Any) -> Any:
    """Round floats (also inside lists/dicts) to the shortest text of their float32.

    Blender stores float32: 0.299 comes back as 0.29899999499. Rounding both the spec
    and the exported tree this way makes the round trip compare equal and keeps
    exported files readable.
    """
    if isinstance(value, bool) or value is None or isinstance(value, str | int):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            return value
        return float(str(np.float32(value)))
    if isinstance(value, list | tuple):
        return [round_value(v) for v in value]
    if isinstance(value, dict):
        return {k: round_value(v) for k, v in value.items()}
    return value


def _normalize_struct(value: Any) -> Any:
    if isinstance(value, dict) and "elements" in value:
        out = {k: v for k, v in value.items() if k != "elements"}
        # A colour without alpha means opaque.
        out["elements"] = [[p, list(c) + [1.0] * (4 - len(c))] for p, c in value["elements"]]
        return out
    if isinstance(value, dict) and "curves" in value:
        out = {k: v for k, v in value.items() if k != "curves"}
        out["curves"] = [
            [list(p[:2]) if len(p) == 3 and p[2] == "AUTO" else list(p) for p in pts]
            for pts in value["curves"]
        ]
        return out
    return value


def normalize_spec(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Bring a valid spec into its normal form, the form :func:`export_tree` writes.

    The normal form leaves out what is default (``target`` "group", empty ``props``/
    ``inputs``/``outputs``/``links``/``interface``, location [0, 0], empty label,
    ``hide``/``mute`` false, metadata keys starting with ``_``), adds the implicit Group
    Input/Output nodes, lists interface inputs before outputs, writes socket indices in
    ``inputs``/``outputs`` as digit strings and in links as integers, and rounds floats
    with :func:`round_value`. Node and key order is kept.

    Parameters
    ----------
    spec:
        A spec that passed :func:`validate_spec`.

    Returns
    -------
    dict
        A new dict; ``spec`` is not modified.
    """
    out: dict[str, Any] = {
        "format": spec["format"],
        "name": spec["name"],
        "version": spec["version"],
        "tree_type": spec["tree_type"],
    }
    if spec.get("target", "group") != "group":
        out["target"] = spec["target"]
    if spec.get("description"):
        out["description"] = spec["description"]
    interface = [dict(it) for it in spec.get("interface", [])]
    interface.sort(key=lambda it: it["in_out"] != "INPUT")  # stable: inputs, then outputs
    if interface:
        out["interface"] = [
            {k: it[k] for k in (*_IFACE_REQUIRED, *INTERFACE_KEYS) if k in it} for it in interface
        ]
    nodes: dict[str, Any] = {}
    for key, node in _with_group_io(spec).items():
        n: dict[str, Any] = {"bl_idname": node["bl_idname"]}
        if node.get("label"):
            n["label"] = node["label"]
        if node.get("parent"):
            n["parent"] = node["parent"]
        if list(node.get("location", [0, 0])) != [0, 0]:
            n["location"] = list(node["location"])
        if "width" in node:
            n["width"] = node["width"]
        for flag in ("hide", "mute"):
            if node.get(flag):
                n[flag] = True
        if node.get("props"):
            n["props"] = {k: _normalize_struct(v) for k, v in node["props"].items()}
        for section in ("inputs", "outputs"):
            if node.get(section):
                n[section] = {str(parse_socket_key(k)): v for k, v in node[section].items()}
        nodes[key] = n
    out["nodes"] = nodes
    links = [
        [fn, parse_socket_key(fs), tn, parse_socket_key(ts)]
        for fn, fs, tn, ts in spec.get("links", [])
    ]
    if links:
        out["links"] = links
    return round_value(out)


def _hash_form(value: Any) -> Any:
    # 0 and 0.0 are the same value in a float socket; hash them alike.
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, list | tuple):
        return [_hash_form(v) for v in value]
    if isinstance(value, dict):
        return {k: _hash_form(v) for k, v in value.items()}
    return value


def spec_hash(spec: Mapping[str, Any]) -> str:
    """Content hash of a spec's normal form (16 hex digits of SHA-256).

    Formatting, key order inside objects, metadata keys and int/float spelling do not
    change it; any change of content does.
    """
    # The specs load_specs keeps (and hands out, shared, until their files change) are
    # hashed once: every build checks the stamps of every tree against them, and
    # normalising a big spec takes milliseconds. Any other dict is hashed every time.
    shared = _SHARED_SPECS.get(id(spec)) is spec
    if shared and id(spec) in _HASH_MEMO:
        return _HASH_MEMO[id(spec)]
    text = json.dumps(_hash_form(normalize_spec(spec)), sort_keys=True, separators=(",", ":"))
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    if shared:
        _HASH_MEMO[id(spec)] = digest
    return digest


_SHARED_SPECS: dict[int, Mapping[str, Any]] = {}
"""id → spec, for the specs held by load_specs' cache (their ids stay valid while held)."""
_HASH_MEMO: dict[int, str] = {}


def _dump(value: Any, indent: int, width: int, used: int = 0) -> str:
    # ``used``: characters already on this line before the value (key, indent, comma).
    flat = json.dumps(value, ensure_ascii=False)
    if len(flat) + used + 1 <= width or not isinstance(value, dict | list) or not value:
        return flat
    pad = " " * (indent + 2)
    if isinstance(value, dict):
        items = []
        for k, v in value.items():
            key = f"{pad}{json.dumps(k, ensure_ascii=False)}: "
            items.append(key + _dump(v, indent + 2, width, len(key)))
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    items = [f"{pad}{_dump(v, indent + 2, width, len(pad))}" for v in value]
    return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"


def dump_spec(spec: Mapping[str, Any], width: int = 99) -> str:
    """Format a spec as JSON text for a file: small parts on one line, for short diffs.

    Metadata keys (``_source``) are left out.
    """
    clean = {k: v for k, v in spec.items() if k != "_source"}
    return _dump(clean, 0, width) + "\n"


def write_spec(spec: Mapping[str, Any], path: str) -> None:
    """Validate a spec and write it with :func:`dump_spec` (atomically: temp + rename)."""
    validate_spec(dict(spec), source=path)
    tmp = f"{path}.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(dump_spec(spec))
    os.replace(tmp, path)


def reference_defaults(tree_type: str, bl_idname: str) -> dict[str, dict[str, Any]]:
    """The spec format's own defaults for one node type in one tree type.

    Parameters
    ----------
    tree_type : str
        ``ShaderNodeTree``, ``GeometryNodeTree`` or ``CompositorNodeTree``.
    bl_idname : str
        The node type.

    Returns
    -------
    dict
        ``{"props": {...}, "inputs": {...}}`` (either may be missing): values a new node
        takes before the spec's own, so that leaving them out means the same on every
        supported Blender. Empty for node types whose defaults never changed.
    """
    out: dict[str, dict[str, Any]] = {}
    for key in (("*", bl_idname), (tree_type, bl_idname)):
        for section, values in REFERENCE_DEFAULTS.get(key, {}).items():
            out.setdefault(section, {}).update(values)
    return out
