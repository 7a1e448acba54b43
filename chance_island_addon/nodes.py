"""Build node trees from the specs in ``node_groups/`` and export trees back to specs.

The spec format is described in :mod:`.core.node_spec` (which also validates it
without bpy). This module is the one interpreter that turns a spec into a Blender
node tree:

- :func:`build_group` makes (or reuses, or rebuilds in place) a node group in
  ``bpy.data.node_groups``;
- :func:`build_into` fills an existing tree, e.g. ``material.node_tree`` or
  ``world.node_tree``; :func:`build_material` and :func:`build_world` wrap it;
- :func:`export_tree` turns a tree back into a spec (non-default values only), and
  :func:`export_group_to_file` saves it over its spec file with a bumped version.

A tree built from a spec carries ``tree["ci_spec_name"]``, ``tree["ci_spec_version"]``
and ``tree["ci_spec_hash"]`` (see :func:`.core.node_spec.spec_hash`): a tree whose
stamps match its spec is reused, any other is rebuilt, never silently reused.

No bpy.ops here: everything writes bpy.data directly.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from typing import Any

import bpy

from . import node_cache
from .core import node_spec as ns
from .core.node_spec import NodeSpecError

__all__ = [
    "NodeSpecError",
    "spec_dir",
    "get_spec",
    "is_current",
    "build_group",
    "build_into",
    "build_material",
    "build_world",
    "export_tree",
    "export_group_to_file",
    "spec_path",
    "find_tree",
]

STAMP_NAME = "ci_spec_name"
STAMP_VERSION = "ci_spec_version"
STAMP_HASH = "ci_spec_hash"

# bpy.data collection for each ID type a node property or socket can point to.
_ID_COLLECTIONS = {
    "Image": "images",
    "NodeTree": "node_groups",
    "Object": "objects",
    "Material": "materials",
    "Collection": "collections",
    "Scene": "scenes",
    "Text": "texts",
    "Texture": "textures",
    "MovieClip": "movieclips",
    "Mask": "masks",
    "VectorFont": "fonts",
    "World": "worlds",
    "Mesh": "meshes",
    "Light": "lights",
    "Camera": "cameras",
}
# Properties every node has; the spec keeps the few that matter as node-level keys.
_BASE_NODE_PROPS = frozenset(bpy.types.Node.bl_rna.properties.keys())
# Group Input/Output sockets mirror the interface; their values live there.
_IO_NODES = ("NodeGroupInput", "NodeGroupOutput", "NodeReroute")
_SKIP = object()


def spec_dir() -> str:
    """The folder of the shipped specs.

    ``node_groups/`` sits at the top of the repository, next to the manifest, and the
    extension zip is the repository root; so it is one level above this package both
    in a checkout and in an installed extension
    (``.../extensions/<repo>/<id>/node_groups``).

    Returns
    -------
    str
        Absolute path of ``node_groups/``.
    """
    return os.path.normpath(
        os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "node_groups")
    )


def get_spec(name: str, directory: str | None = None) -> dict[str, Any]:
    """Find a spec by its name.

    Parameters
    ----------
    name:
        The spec's ``"name"`` (e.g. ``"CI Greyscale"``).
    directory:
        Where to look (default :func:`spec_dir`).

    Returns
    -------
    dict
        The loaded, validated spec.

    Raises
    ------
    NodeSpecError
        If no spec has this name, or a spec file of the directory is invalid.
    """
    directory = directory or spec_dir()
    specs = ns.load_specs(directory)
    if name not in specs:
        raise NodeSpecError(
            f"no spec named {name!r} (have: {', '.join(sorted(specs)) or 'none'})",
            source=directory,
        )
    return specs[name]


def _resolve_spec(spec_or_name: Mapping[str, Any] | str, directory: str | None) -> dict:
    if isinstance(spec_or_name, Mapping):
        spec = dict(spec_or_name)
        return ns.validate_spec(spec, source=ns.spec_source(spec))
    if spec_or_name.endswith(".json") or os.sep in spec_or_name:
        return ns.load_spec(spec_or_name)
    return get_spec(spec_or_name, directory)


def is_current(tree: bpy.types.NodeTree | None, spec: Mapping[str, Any]) -> bool:
    """Whether ``tree`` was built from exactly this spec (name, version and content).

    Parameters
    ----------
    tree:
        A node tree (None gives False).
    spec:
        A validated spec.
    """
    return (
        tree is not None
        and tree.bl_idname == spec["tree_type"]
        and tree.get(STAMP_NAME) == spec["name"]
        and tree.get(STAMP_VERSION) == spec["version"]
        and tree.get(STAMP_HASH) == ns.spec_hash(spec)
    )


def _stamp(tree: bpy.types.NodeTree, spec: Mapping[str, Any]) -> None:
    tree[STAMP_NAME] = spec["name"]
    tree[STAMP_VERSION] = spec["version"]
    tree[STAMP_HASH] = ns.spec_hash(spec)


# --------------------------------------------------------------------------------------
# Sockets


def _sockets(node: bpy.types.Node, is_output: bool):
    return node.outputs if is_output else node.inputs


def find_socket(node: bpy.types.Node, key: str | int, is_output: bool):
    """Look up a socket by spec key; None when there is none.

    An int (or a digit string) is an index over all sockets, unavailable ones included.
    A string is tried as the name of an available socket (what ``node.inputs[name]``
    does), then as an identifier over all sockets (``ShaderNodeMix.inputs["A_Color"]``
    raises KeyError in Blender 5.0, so this matches ``socket.identifier`` itself), then
    as the name of an unavailable socket.
    """
    sockets = list(_sockets(node, is_output))
    key = ns.parse_socket_key(key)
    if isinstance(key, int):
        return sockets[key] if key < len(sockets) else None
    for test in (
        lambda s: s.enabled and s.name == key,
        lambda s: s.identifier == key,
        lambda s: s.name == key,
    ):
        for s in sockets:
            if test(s):
                return s
    return None


def _socket_key(socket, is_output: bool) -> str | int:
    """The shortest key that finds this socket again: name, else identifier, else index."""
    node = socket.node
    sockets = list(_sockets(node, is_output))
    ptr = socket.as_pointer()
    index = next(i for i, s in enumerate(sockets) if s.as_pointer() == ptr)
    enabled_same_name = [s for s in sockets if s.enabled and s.name == socket.name]
    candidates = []
    if socket.name and len(enabled_same_name) == 1:
        candidates.append(socket.name)
    if sum(s.identifier == socket.identifier for s in sockets) == 1:
        candidates.append(socket.identifier)
    for key in candidates:
        if isinstance(ns.parse_socket_key(key), str):
            found = find_socket(node, key, is_output)
            if found is not None and found.as_pointer() == ptr:
                return key
    return index


def _socket_list(node: bpy.types.Node, is_output: bool) -> str:
    return ", ".join(
        f"{s.name}[{s.identifier}]" + ("" if s.enabled else " (unavailable)")
        for s in _sockets(node, is_output)
    )


# --------------------------------------------------------------------------------------
# Values: spec <-> RNA


def _to_json(value: Any) -> Any:
    """An RNA value as JSON data (floats rounded like the spec's normal form)."""
    if isinstance(value, bpy.types.ID):
        return value.name
    if isinstance(value, str | bool | int | float) or value is None:
        return ns.round_value(value)
    if isinstance(value, set):
        return sorted(value)
    try:
        seq = list(value)
    except TypeError:
        return _SKIP
    if seq and not isinstance(seq[0], int | float | bool):
        try:  # a matrix: rows of numbers
            return [ns.round_value([float(x) for x in row]) for row in seq]
        except TypeError:
            return _SKIP
    return ns.round_value([float(x) if not isinstance(x, bool) else x for x in seq])


def _ramp_to_json(ramp, fresh) -> dict | None:
    out: dict[str, Any] = {}
    for k in ("interpolation", "color_mode", "hue_interpolation"):
        if fresh is None or getattr(ramp, k) != getattr(fresh, k):
            out[k] = getattr(ramp, k)
    out["elements"] = [
        [ns.round_value(e.position), ns.round_value(list(e.color))] for e in ramp.elements
    ]
    return out


def _curves_points(mapping) -> list:
    return [
        [
            [*ns.round_value(list(p.location)), p.handle_type]
            if p.handle_type != "AUTO"
            else ns.round_value(list(p.location))
            for p in curve.points
        ]
        for curve in mapping.curves
    ]


def _curves_to_json(mapping, fresh) -> dict:
    out: dict[str, Any] = {}
    for k in ("extend", "use_clip", "clip_min_x", "clip_min_y", "clip_max_x", "clip_max_y"):
        v = ns.round_value(getattr(mapping, k))
        if fresh is None or v != ns.round_value(getattr(fresh, k)):
            out[k] = v
    out["curves"] = _curves_points(mapping)
    return out


def _apply_ramp(ramp, value: Mapping[str, Any]) -> None:
    for k in ("color_mode", "interpolation", "hue_interpolation"):
        if k in value:
            setattr(ramp, k, value[k])
    elements = value["elements"]
    # A ramp always keeps one element: trim to one, then add the rest in order.
    while len(ramp.elements) > 1:
        ramp.elements.remove(ramp.elements[-1])
    first = ramp.elements[0]
    first.position = elements[0][0]
    first.color = _rgba(elements[0][1])
    for pos, color in elements[1:]:
        ramp.elements.new(pos).color = _rgba(color)


def _rgba(c) -> tuple:
    return tuple(c) + (1.0,) * (4 - len(c))


def _apply_curves(mapping, value: Mapping[str, Any]) -> None:
    for k in ("extend", "use_clip", "clip_min_x", "clip_min_y", "clip_max_x", "clip_max_y"):
        if k in value:
            setattr(mapping, k, value[k])
    curves = value["curves"]
    if len(curves) != len(mapping.curves):
        raise ValueError(f"needs {len(mapping.curves)} curve(s), the spec has {len(curves)}")
    for curve, pts in zip(mapping.curves, curves, strict=True):
        # A curve keeps at least two points: trim to two, then add the rest.
        while len(curve.points) > 2:
            curve.points.remove(curve.points[-1])
        for i, p in enumerate(pts):
            point = curve.points[i] if i < 2 else curve.points.new(p[0], p[1])
            point.location = (p[0], p[1])
            point.handle_type = p[2] if len(p) > 2 else "AUTO"
    mapping.update()


IdResolver = Callable[[str, str], Any]


def _lookup_id(collection: str, name: str):
    return getattr(bpy.data, collection).get(name)


def _set_rna(owner, attr: str, value: Any, resolve_id: IdResolver) -> None:
    """Set ``owner.attr`` from a spec value; raises ValueError with a readable reason."""
    prop = owner.bl_rna.properties.get(attr)
    if prop is None:
        raise ValueError(f"{owner.bl_rna.identifier} has no property {attr!r}")
    if prop.type == "POINTER":
        ft = prop.fixed_type.identifier
        if ft == "ColorRamp" and isinstance(value, Mapping):
            _apply_ramp(getattr(owner, attr), value)
        elif ft == "CurveMapping" and isinstance(value, Mapping):
            _apply_curves(getattr(owner, attr), value)
        elif _id_collection(prop.fixed_type) is not None:
            coll = _id_collection(prop.fixed_type)
            if value is None:
                setattr(owner, attr, None)
                return
            if not isinstance(value, str):
                raise ValueError(f"{attr} takes the name of a {ft}, got {value!r}")
            idblock = resolve_id(coll, value)
            if idblock is None:
                raise ValueError(f"{attr}: no {ft} named {value!r} in bpy.data.{coll}")
            setattr(owner, attr, idblock)
        else:
            raise ValueError(f"{attr} ({ft}) cannot be set from a spec")
        return
    if prop.type == "ENUM" and prop.is_enum_flag:
        value = set(value)
    try:
        setattr(owner, attr, value)
    except (TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"{attr} = {value!r}: {exc}") from exc


def _id_collection(fixed_type) -> str | None:
    # Walk up the RNA base chain: a pointer typed 'ShaderNodeTree' still lives in node_groups.
    t = fixed_type
    while t is not None:
        if t.identifier in _ID_COLLECTIONS:
            return _ID_COLLECTIONS[t.identifier]
        t = t.base
    return None


def _get_rna(owner, attr: str, fresh=None) -> Any:
    """``owner.attr`` as JSON data, or _SKIP when it is not something a spec stores."""
    prop = owner.bl_rna.properties[attr]
    if prop.type == "COLLECTION":
        return _SKIP
    if prop.type == "POINTER":
        ft = prop.fixed_type.identifier
        value = getattr(owner, attr)
        if ft == "ColorRamp":
            return _ramp_to_json(value, getattr(fresh, attr) if fresh is not None else None)
        if ft == "CurveMapping":
            return _curves_to_json(value, getattr(fresh, attr) if fresh is not None else None)
        if _id_collection(prop.fixed_type) is not None:
            return None if value is None else value.name
        return _SKIP
    if prop.is_readonly:
        return _SKIP
    try:
        return _to_json(getattr(owner, attr))
    except (AttributeError, TypeError):
        return _SKIP


# --------------------------------------------------------------------------------------
# Building


class _Builder:
    """State of one build call: where specs come from and which groups are in progress."""

    def __init__(self, directory: str | None):
        self.directory = directory or spec_dir()
        # Only trees of the shipped specs are cached (node_cache): other folders are
        # tests and work in progress.
        self.cached = os.path.normpath(self.directory) == spec_dir()
        self._specs: dict[str, dict] | None = None
        self.stack: list[str] = []

    def specs(self) -> dict[str, dict]:
        if self._specs is None:
            self._specs = ns.load_specs(self.directory)
        return self._specs

    # Groups ---------------------------------------------------------------------------

    def group(self, spec: dict, force: bool = False) -> bpy.types.NodeTree:
        name = spec["name"]
        src = ns.spec_source(spec)
        if spec.get("target", "group") != "group":
            raise NodeSpecError(
                f"is a {spec['target']} tree, not a group: use build_{spec['target']}",
                source=src,
            )
        if name in self.stack:
            raise NodeSpecError(f"group cycle: {' -> '.join([*self.stack, name])}", source=src)
        self.stack.append(name)
        try:
            tree = bpy.data.node_groups.get(name)
            if tree is None and not force and self.cached:
                tree = node_cache.load_group(spec)
            # Dependencies next: even when this group is current, a group it uses may
            # have changed on disk and must be rebuilt (in place, so we keep pointing at it).
            self.dependencies(spec)
            if not force and is_current(tree, spec):
                return tree
            if tree is not None and tree.bl_idname != spec["tree_type"]:
                # Another kind of tree holds the name; it cannot be rebuilt in place.
                tree.name = f"{name} (old {tree.bl_idname})"
                tree = None
            created = tree is None
            if created:
                tree = bpy.data.node_groups.new(name, spec["tree_type"])
            self.fill(tree, spec)
            if created and self.cached:
                node_cache.store(tree, spec)
            return tree
        finally:
            self.stack.pop()

    def dependencies(self, spec: dict) -> None:
        """Build (or reuse) the groups that ``spec``'s group nodes use."""
        for dep in ns.dependencies(spec):
            if dep in self.specs():
                self.group(self.specs()[dep])

    def resolve_id(self, collection: str, name: str):
        if collection == "node_groups" and name in self.specs():
            return self.group(self.specs()[name])
        return _lookup_id(collection, name)

    # Trees ----------------------------------------------------------------------------

    def fill(self, tree: bpy.types.NodeTree, spec: dict) -> None:
        src = ns.spec_source(spec)
        norm = ns.normalize_spec(spec)
        if tree.bl_idname != norm["tree_type"]:
            raise NodeSpecError(
                f"tree_type {norm['tree_type']} cannot be built into a {tree.bl_idname}",
                source=src,
            )
        # Build dependencies before clearing: a failure there leaves the tree untouched.
        self.dependencies(norm)
        if norm.get("target", "group") == "group":
            _sync_interface(tree, norm.get("interface", []), src)
        tree.nodes.clear()
        tree.description = norm.get("description", "")

        built: dict[str, bpy.types.Node] = {}
        for key, nd in norm["nodes"].items():
            el = f"node {key!r}"
            try:
                node = tree.nodes.new(nd["bl_idname"])
            except RuntimeError as exc:
                reason = str(exc).replace("Error: ", "").strip().replace("\n", " ")
                raise NodeSpecError(
                    f"cannot add node type {nd['bl_idname']!r} to a {tree.bl_idname}: {reason}",
                    source=src,
                    element=el,
                ) from exc
            node.name = key
            if node.name != key:
                raise NodeSpecError(f"Blender renamed the node to {node.name!r}", src, el)
            built[key] = node
        for key, nd in norm["nodes"].items():
            try:
                _apply_node(built[key], nd, built, self.resolve_id)
            except NodeSpecError:
                raise
            except (ValueError, TypeError, KeyError, RuntimeError, AttributeError) as exc:
                raise NodeSpecError(str(exc), source=src, element=f"node {key!r}") from exc
        _make_links(tree, norm.get("links", []), built, src)
        _stamp(tree, spec)


def _apply_node(node, nd: Mapping[str, Any], built: Mapping[str, Any], resolve_id) -> None:
    if "label" in nd:
        node.label = nd["label"]
    if "parent" in nd:
        node.parent = built[nd["parent"]]
    if "width" in nd:
        node.width = nd["width"]
    node.hide = nd.get("hide", False)
    node.mute = nd.get("mute", False)
    # Properties first: they decide which sockets exist (ShaderNodeMix data_type). The
    # spec format's own defaults go first of all, so the spec's values override them.
    tree_type = node.id_data.bl_idname
    apply_reference_defaults(node, tree_type, "props")
    for attr, value in nd.get("props", {}).items():
        _set_rna(node, attr, value, resolve_id)
    apply_reference_defaults(node, tree_type, "inputs")
    # Location after the parent: it is relative to the frame.
    node.location = nd.get("location", (0.0, 0.0))
    for is_output, section in ((False, "inputs"), (True, "outputs")):
        values = nd.get(section, {})
        # Menu sockets first (compositor options in 5.0): like props, they pick a mode.
        order = sorted(
            values.items(),
            key=lambda kv: getattr(find_socket(node, kv[0], is_output), "type", "") != "MENU",
        )
        for key, value in order:
            sock = find_socket(node, key, is_output)
            if sock is None:
                raise ValueError(
                    f"no {section[:-1]} socket {key!r} on {node.bl_idname} "
                    f"(have: {_socket_list(node, is_output)})"
                )
            if "default_value" not in sock.bl_rna.properties:
                raise ValueError(f"{section[:-1]} socket {key!r} ({sock.bl_idname}) has no value")
            try:
                _set_rna(sock, "default_value", value, resolve_id)
            except ValueError as exc:
                raise ValueError(f"{section[:-1]} socket {key!r}: {exc}") from exc


def apply_reference_defaults(node: bpy.types.Node, tree_type: str, section: str) -> None:
    """Give a new node the spec format's defaults where Blender's own differ by version.

    Parameters
    ----------
    node : bpy.types.Node
        A node just added (and, for ``"inputs"``, with its props set).
    tree_type : str
        The bl_idname of the tree the node is in.
    section : str
        ``"props"`` (before the spec's props) or ``"inputs"`` (after them, before the
        spec's socket values: props decide which sockets exist).
    """
    values = ns.reference_defaults(tree_type, node.bl_idname).get(section, {})
    for key, value in values.items():
        if section == "props":
            setattr(node, key, value)
            continue
        sock = next((s for s in node.inputs if s.identifier == key), None)
        if sock is not None:
            sock.default_value = value


def _plain_default(value: Any) -> Any:
    if isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return round(value, 6)
    try:
        items = list(value)
    except TypeError:
        return None
    if all(isinstance(v, float | int) and not isinstance(v, bool) for v in items):
        return [round(float(v), 6) for v in items]
    return None


def new_node_defaults(tree: bpy.types.NodeTree, bl_idname: str) -> dict[str, dict[str, Any]]:
    """What a spec that names only a node's type gets: its props and input defaults.

    Parameters
    ----------
    tree : bpy.types.NodeTree
        A scratch tree of the type the node goes in (a node is added and removed).
    bl_idname : str
        The node type.

    Returns
    -------
    dict
        ``{"props": {identifier: value}, "inputs": {socket identifier: value}}`` with the
        spec format's reference defaults applied; plain values only (numbers, strings,
        number lists), floats rounded to 6 places.
    """
    node = tree.nodes.new(bl_idname)
    try:
        apply_reference_defaults(node, tree.bl_idname, "props")
        apply_reference_defaults(node, tree.bl_idname, "inputs")
        props = {}
        for prop in node.bl_rna.properties:
            if prop.identifier in _BASE_NODE_PROPS or prop.is_readonly:
                continue
            if prop.type not in ("BOOLEAN", "INT", "FLOAT", "ENUM", "STRING"):
                continue
            value = _plain_default(getattr(node, prop.identifier))
            if value is not None:
                props[prop.identifier] = value
        inputs = {}
        for sock in node.inputs:
            if "default_value" in sock.bl_rna.properties:
                value = _plain_default(sock.default_value)
                if value is not None:
                    inputs[sock.identifier] = value
        return {"props": props, "inputs": inputs}
    finally:
        tree.nodes.remove(node)


def _make_links(tree, links: list, built: Mapping[str, Any], src: str) -> None:
    linked_inputs: dict[int, int] = {}
    for i, (fn, fs, tn, ts) in enumerate(links):
        el = f"link {i}"
        if fn not in built or tn not in built:
            missing = fn if fn not in built else tn
            raise NodeSpecError(f"node {missing!r} does not exist", src, el)
        a = find_socket(built[fn], fs, True)
        if a is None:
            raise NodeSpecError(
                f"{fn!r} has no output {fs!r} (have: {_socket_list(built[fn], True)})", src, el
            )
        b = find_socket(built[tn], ts, False)
        if b is None:
            raise NodeSpecError(
                f"{tn!r} has no input {ts!r} (have: {_socket_list(built[tn], False)})", src, el
            )
        ptr = b.as_pointer()
        if ptr in linked_inputs and not b.is_multi_input:
            raise NodeSpecError(
                f"input {ts!r} of {tn!r} is already linked by link {linked_inputs[ptr]}", src, el
            )
        linked_inputs.setdefault(ptr, i)
        try:
            tree.links.new(a, b)
        except RuntimeError as exc:
            raise NodeSpecError(f"Blender refused the link: {exc}", src, el) from exc


def _sync_interface(tree, items: list, src: str) -> None:
    """Make the tree's interface match ``items``, keeping sockets that already match.

    Kept sockets keep their identifiers, so modifier values (``mod["Socket_1"]``) and
    links to group nodes that use this group survive a rebuild.
    """
    iface = tree.interface
    for item in list(iface.items_tree):
        if item.item_type == "PANEL":
            iface.remove(item, move_content_to_parent=True)
    existing = [it for it in iface.items_tree if it.item_type == "SOCKET"]
    used: set[int] = set()
    wanted = []
    for i, spec_item in enumerate(items):
        el = f"interface {i} ({spec_item['name']!r})"
        match = next(
            (
                it
                for it in existing
                if it.as_pointer() not in used
                and it.name == spec_item["name"]
                and it.in_out == spec_item["in_out"]
                and it.socket_type == spec_item["socket_type"]
            ),
            None,
        )
        if match is None:
            try:
                match = iface.new_socket(
                    name=spec_item["name"],
                    in_out=spec_item["in_out"],
                    socket_type=spec_item["socket_type"],
                )
            except (TypeError, RuntimeError) as exc:
                raise NodeSpecError(str(exc), src, el) from exc
        used.add(match.as_pointer())
        wanted.append((match, spec_item))
    for it in existing:
        if it.as_pointer() not in used:
            iface.remove(it)
    # Blender lists outputs before inputs; place each socket at its final position.
    ordered = [w for w in wanted if w[0].in_out == "OUTPUT"] + [
        w for w in wanted if w[0].in_out == "INPUT"
    ]
    for pos, (item, _) in enumerate(ordered):
        if item.position != pos:
            iface.move(item, pos)
    for i, (item, spec_item) in enumerate(wanted):
        el = f"interface {i} ({spec_item['name']!r})"
        fresh = _fresh_interface_values(tree.bl_idname, spec_item)
        for key, attr in ns.INTERFACE_KEYS.items():
            if not hasattr(item, attr):
                if key in spec_item:
                    raise NodeSpecError(f"{spec_item['socket_type']} has no {key!r}", src, el)
                continue
            # A reused socket may carry old values: reset what the spec leaves out.
            value = spec_item.get(key, fresh.get(key, _SKIP))
            if value is _SKIP:
                continue
            try:
                _set_rna(item, attr, value, _lookup_id)
            except ValueError as exc:
                raise NodeSpecError(str(exc), src, el) from exc


_FRESH_IFACE: dict[tuple, dict] = {}


def _fresh_interface_values(tree_type: str, spec_item: Mapping[str, Any]) -> dict[str, Any]:
    """Default values of a new interface socket of this type (and subtype/dimensions)."""
    key = (
        tree_type,
        spec_item["in_out"],
        spec_item["socket_type"],
        spec_item.get("subtype"),
        spec_item.get("dimensions"),
    )
    if key not in _FRESH_IFACE:
        with _Scratch(tree_type) as scratch:
            item = scratch.interface.new_socket(
                name="x", in_out=spec_item["in_out"], socket_type=spec_item["socket_type"]
            )
            for k in ("subtype", "dimensions"):
                if k in spec_item and hasattr(item, k):
                    setattr(item, k, spec_item[k])
            _FRESH_IFACE[key] = {
                k: v
                for k, attr in ns.INTERFACE_KEYS.items()
                if hasattr(item, attr) and (v := _get_rna(item, attr)) is not _SKIP
            }
    return _FRESH_IFACE[key]


class _Scratch:
    """A hidden temporary node group, removed on exit (for reading default values)."""

    def __init__(self, tree_type: str):
        self.tree_type = tree_type

    def __enter__(self) -> bpy.types.NodeTree:
        self.tree = bpy.data.node_groups.new(".ci_scratch", self.tree_type)
        return self.tree

    def __exit__(self, *exc) -> None:
        bpy.data.node_groups.remove(self.tree)


# --------------------------------------------------------------------------------------
# Public build API


def build_group(
    spec_or_name: Mapping[str, Any] | str,
    *,
    directory: str | None = None,
    force: bool = False,
) -> bpy.types.NodeTree:
    """Build a node group from its spec, or reuse it when it is up to date.

    A group in ``bpy.data.node_groups`` with the spec's name is reused if its stamps
    (name, version, content hash) match the spec; otherwise it is rebuilt in place, so
    group nodes and modifiers that use it keep working. Groups that the spec's group
    nodes use (``"node_tree"``) are built first, from specs of the same directory.

    Parameters
    ----------
    spec_or_name:
        A spec dict, the path of a spec file, or a spec name from ``directory``.
    directory:
        Where named specs are found (default :func:`spec_dir`).
    force:
        Rebuild even when the group is up to date.

    Returns
    -------
    bpy.types.NodeTree
        The group.

    Raises
    ------
    NodeSpecError
        If the spec is invalid, is not a group, or cannot be built (unknown node type,
        missing socket, bad link ...); the message names the spec file and element.
    """
    builder = _Builder(directory)
    return builder.group(_resolve_spec(spec_or_name, directory), force=force)


def build_into(
    node_tree: bpy.types.NodeTree,
    spec_or_name: Mapping[str, Any] | str,
    *,
    directory: str | None = None,
) -> bpy.types.NodeTree:
    """Replace the content of an existing tree with a spec's nodes and links.

    Meant for ``material.node_tree`` and ``world.node_tree`` (targets "material" and
    "world"), but any tree of the spec's tree_type works; for a group spec the interface
    is synced too. The tree is always rebuilt (see :func:`build_material` for reuse).

    Parameters
    ----------
    node_tree:
        The tree to fill.
    spec_or_name:
        A spec dict, the path of a spec file, or a spec name.
    directory:
        Where named specs (and groups the spec uses) are found.

    Returns
    -------
    bpy.types.NodeTree
        ``node_tree``.
    """
    builder = _Builder(directory)
    builder.fill(node_tree, _resolve_spec(spec_or_name, directory))
    return node_tree


def _build_owner(kind: str, spec_or_name, owner, directory, force):
    spec = _resolve_spec(spec_or_name, directory)
    if spec.get("target", "group") != kind:
        raise NodeSpecError(
            f"target is {spec.get('target', 'group')!r}, not {kind!r}", ns.spec_source(spec)
        )
    coll = bpy.data.materials if kind == "material" else bpy.data.worlds
    if owner is None:
        owner = coll.get(spec["name"]) or coll.new(spec["name"])
    if owner.node_tree is None:  # only for data made with use_nodes off in old files
        owner.use_nodes = True
    if force or not is_current(owner.node_tree, spec):
        builder = _Builder(directory)
        unused = owner.users == 0
        if not force and builder.cached:
            owner = node_cache.load_owner(kind, spec, owner) or owner
            builder.dependencies(spec)  # groups that came along may be older than their specs
        if force or not is_current(owner.node_tree, spec):
            builder.fill(owner.node_tree, spec)
            if unused and builder.cached:
                node_cache.store(owner, spec)
    return owner


def build_material(
    spec_or_name: Mapping[str, Any] | str,
    material: bpy.types.Material | None = None,
    *,
    directory: str | None = None,
    force: bool = False,
) -> bpy.types.Material:
    """Build a material from a ``"target": "material"`` spec, reusing it when current.

    Parameters
    ----------
    spec_or_name:
        A spec dict, the path of a spec file, or a spec name.
    material:
        The material to fill; default: the material named like the spec (made if missing).
    directory:
        Where named specs are found.
    force:
        Rebuild even when the material's tree is up to date.

    Returns
    -------
    bpy.types.Material
        Use this, not ``material``: an unused ``material`` may be replaced by the same
        tree appended from the node cache (same name, see :mod:`.node_cache`).
    """
    return _build_owner("material", spec_or_name, material, directory, force)


def build_world(
    spec_or_name: Mapping[str, Any] | str,
    world: bpy.types.World | None = None,
    *,
    directory: str | None = None,
    force: bool = False,
) -> bpy.types.World:
    """Build a world from a ``"target": "world"`` spec, reusing it when current.

    Parameters
    ----------
    spec_or_name:
        A spec dict, the path of a spec file, or a spec name.
    world:
        The world to fill; default: the world named like the spec (made if missing).
    directory:
        Where named specs are found.
    force:
        Rebuild even when the world's tree is up to date.

    Returns
    -------
    bpy.types.World
        Use this, not ``world``: an unused ``world`` may be replaced by the same tree
        appended from the node cache (same name, see :mod:`.node_cache`).
    """
    return _build_owner("world", spec_or_name, world, directory, force)


# --------------------------------------------------------------------------------------
# Export


def _owner_of(tree) -> tuple[str, str]:
    ptr = tree.as_pointer()
    for kind, coll in (("material", bpy.data.materials), ("world", bpy.data.worlds)):
        for owner in coll:
            if owner.node_tree is not None and owner.node_tree.as_pointer() == ptr:
                return kind, owner.name
    raise NodeSpecError(f"the embedded tree {tree.name!r} belongs to no material or world")


def _export_node(node, scratch) -> dict[str, Any]:
    out: dict[str, Any] = {"bl_idname": node.bl_idname}
    fresh = scratch.nodes.new(node.bl_idname)
    # Compare with what the builder makes from an empty spec, not with this version's
    # defaults: an export then loads the same on every supported Blender.
    apply_reference_defaults(fresh, node.id_data.bl_idname, "props")
    try:
        if node.label:
            out["label"] = node.label
        if node.parent is not None:
            out["parent"] = node.parent.name
        loc = ns.round_value([float(v) for v in node.location])
        if loc != [0.0, 0.0]:
            out["location"] = loc
        if ns.round_value(node.width) != ns.round_value(fresh.width):
            out["width"] = ns.round_value(node.width)
        if node.hide:
            out["hide"] = True
        if node.mute:
            out["mute"] = True
        props: dict[str, Any] = {}
        for prop in node.bl_rna.properties:
            attr = prop.identifier
            if attr in _BASE_NODE_PROPS:
                continue
            value = _get_rna(node, attr, fresh)
            if value is _SKIP:
                continue
            default = _get_rna(fresh, attr, fresh)
            if value != default:
                props[attr] = value
                # Apply it to the fresh node too: later props and the sockets compared
                # below may depend on it (Mix data_type), as they do when building.
                try:
                    _set_rna(fresh, attr, value, _lookup_id)
                except ValueError:
                    pass
        if props:
            out["props"] = props
        apply_reference_defaults(fresh, node.id_data.bl_idname, "inputs")
        if node.bl_idname not in _IO_NODES:
            for is_output, section in ((False, "inputs"), (True, "outputs")):
                values: dict[str, Any] = {}
                fresh_sockets = list(_sockets(fresh, is_output))
                for i, sock in enumerate(_sockets(node, is_output)):
                    if not sock.enabled or "default_value" not in sock.bl_rna.properties:
                        continue
                    value = _get_rna(sock, "default_value")
                    if value is _SKIP:
                        continue
                    default = (
                        _get_rna(fresh_sockets[i], "default_value")
                        if i < len(fresh_sockets)
                        and "default_value" in fresh_sockets[i].bl_rna.properties
                        else _SKIP
                    )
                    if value != default:
                        values[str(_socket_key(sock, is_output))] = value
                if values:
                    out[section] = values
    finally:
        scratch.nodes.remove(fresh)
    return out


def _export_interface(tree) -> list[dict[str, Any]]:
    items = [it for it in tree.interface.items_tree if it.item_type == "SOCKET"]
    items.sort(key=lambda it: it.in_out != "INPUT")  # the spec lists inputs first
    out = []
    for it in items:
        entry: dict[str, Any] = {
            "name": it.name,
            "in_out": it.in_out,
            "socket_type": it.socket_type,
        }
        probe = dict(entry)
        for k in ("subtype", "dimensions"):
            if hasattr(it, k):
                probe[k] = getattr(it, k)
        # subtype/dimensions compare against a plain socket, the rest against one of the
        # same subtype and dimensions (they change the defaults of min/max/default).
        plain = _fresh_interface_values(tree.bl_idname, entry)
        fresh = _fresh_interface_values(tree.bl_idname, probe)
        for key, attr in ns.INTERFACE_KEYS.items():
            if not hasattr(it, attr):
                continue
            value = _get_rna(it, attr)
            ref = plain if key in ("subtype", "dimensions") else fresh
            if value is not _SKIP and value != ref.get(key, _SKIP):
                entry[key] = value
        out.append(entry)
    return out


def export_tree(
    node_tree: bpy.types.NodeTree,
    name: str | None = None,
    version: int | None = None,
) -> dict[str, Any]:
    """Turn a node tree into a spec (normal form: only non-default values).

    For a tree built from a spec, ``export_tree(build(spec)) == normalize_spec(spec)``.

    Parameters
    ----------
    node_tree:
        A node group, or the embedded tree of a material or world.
    name:
        The spec name; default: the group's name, or the owning material's/world's.
    version:
        The spec version; default: the version the tree was built from, else 1.

    Returns
    -------
    dict
        A spec that passes :func:`.core.node_spec.validate_spec`.

    Notes
    -----
    Not kept: node colours and selection, values of unavailable sockets, interface
    panels, zones (repeat/simulation/foreach) and nodes with dynamic item lists
    (capture attribute items, menu switch items ...) beyond their defaults.
    """
    if node_tree.bl_idname not in ns.TREE_TYPES:
        raise NodeSpecError(f"cannot export a {node_tree.bl_idname}")
    target = "group"
    owner_name = node_tree.name
    if node_tree.is_embedded_data:
        target, owner_name = _owner_of(node_tree)
    spec: dict[str, Any] = {
        "format": ns.FORMAT,
        "name": name or owner_name,
        "version": int(version if version is not None else node_tree.get(STAMP_VERSION, 1)),
        "tree_type": node_tree.bl_idname,
    }
    if target != "group":
        spec["target"] = target
    if node_tree.description:
        spec["description"] = node_tree.description
    if target == "group":
        interface = _export_interface(node_tree)
        if interface:
            spec["interface"] = interface
    with _Scratch(node_tree.bl_idname) as scratch:
        spec["nodes"] = {node.name: _export_node(node, scratch) for node in node_tree.nodes}
    links = [
        [
            link.from_node.name,
            _socket_key(link.from_socket, True),
            link.to_node.name,
            _socket_key(link.to_socket, False),
        ]
        for link in node_tree.links
    ]
    if links:
        spec["links"] = links
    return spec


def spec_path(name: str, directory: str | None = None) -> str:
    """The file that holds (or would hold) the spec called ``name``.

    Parameters
    ----------
    name:
        Spec name.
    directory:
        Spec folder (default :func:`spec_dir`).

    Returns
    -------
    str
        The existing file with that spec name, else ``directory/<snake_case>.json``.
    """
    directory = directory or spec_dir()
    for path in ns.list_specs(directory):
        if ns.load_spec(path)["name"] == name:
            return path
    return os.path.join(os.path.abspath(directory), ns.spec_filename(name))


def export_group_to_file(
    tree: bpy.types.NodeTree,
    path: str | None = None,
    *,
    bump: bool = True,
    directory: str | None = None,
) -> str:
    """Save a tree over its spec file (what an "Export to spec" operator calls).

    The version goes up by one when the content differs from the file (with
    ``bump``); an unchanged tree leaves the file alone. Top-level ``_`` comment keys
    of the old file are kept. The tree is stamped with the new version and hash, so it
    counts as up to date and is not rebuilt over the artist's edits.

    Parameters
    ----------
    tree:
        The node group (or material/world tree) to save.
    path:
        Target file; default: the file of the spec with the tree's name in
        ``directory``, else ``directory/<name as snake case>.json``.
    bump:
        Raise the version when the content changed.
    directory:
        Spec folder (default :func:`spec_dir`).

    Returns
    -------
    str
        The path of the spec file.
    """
    spec = export_tree(tree)
    path = os.path.abspath(path or spec_path(spec["name"], directory))
    old = ns.load_spec(path) if os.path.exists(path) else None
    if old is not None:
        same = ns.normalize_spec({**spec, "version": old["version"]}) == ns.normalize_spec(old)
        if same:
            spec["version"] = old["version"]
            _stamp(tree, spec)
            return path
        if bump:
            spec["version"] = max(old["version"], spec["version"]) + 1
        for k, v in old.items():
            if k.startswith("_") and k != "_source":
                spec[k] = v
    ns.write_spec(spec, path)
    _stamp(tree, spec)
    return path


def find_tree(name: str) -> bpy.types.NodeTree:
    """The node group, material tree or world tree called ``name`` (in that order).

    Raises
    ------
    KeyError
        If there is none.
    """
    if name in bpy.data.node_groups:
        return bpy.data.node_groups[name]
    for coll in (bpy.data.materials, bpy.data.worlds):
        owner = coll.get(name)
        if owner is not None and owner.node_tree is not None:
            return owner.node_tree
    raise KeyError(f"no node group, material or world named {name!r}")
