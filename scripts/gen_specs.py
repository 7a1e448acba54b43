"""Write the generated node specs (Blinn-Phong terms, sea waves) into node_groups/.

Some specs are long chains of maths nodes; they are described here in Python and written
as JSON in the exporter's normal form (built and exported through pip's bpy, so the
files are exactly what ``nodes.export_tree`` writes back).

Blinn-Phong (seed eqs 1-6):
The same equations run in two trees: per pixel in a shader group (PHONG) and per vertex
in a geometry-nodes group (GOURAUD). Both use only Math/Vector Math nodes, which exist
in both tree types, so one description here gives two specs that differ only in name and
tree type (tests/blender/test_look.py checks that). Run after changing the equations:

    .venv/bin/python scripts/gen_specs.py
"""

from __future__ import annotations

import json
import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "node_groups")
VERSION = 1

V = "NodeSocketVector"


class _Graph:
    """The nodes and links of one spec, as the generators below add them."""

    def __init__(self) -> None:
        self.nodes: dict[str, dict] = {}
        self.links: list[list] = []

    def node(self, key, idname, props=None, inputs=None, loc=(0, 0), label=None) -> str:
        """Add a node (only the given fields are written) and return its key."""
        n = {"bl_idname": idname}
        if label:
            n["label"] = label
        if props:
            n["props"] = props
        if inputs:
            n["inputs"] = inputs
        n["location"] = list(loc)
        self.nodes[key] = n
        return key

    def link(self, a, sa, b, sb) -> None:
        """Link output ``sa`` of node ``a`` to input ``sb`` of node ``b``."""
        self.links.append([a, sa, b, sb])


def _terms(name: str, tree_type: str) -> dict:
    graph = _Graph()
    nodes, links, node, link = graph.nodes, graph.links, graph.node, graph.link

    def vmath(key, op, a, b=None, loc=(0, 0), label=None, scale=None):
        node(key, "ShaderNodeVectorMath", {"operation": op}, loc=loc, label=label)
        if a is not None:
            link(*a, key, 0)
        if b is not None:
            link(*b, key, 1)
        if scale is not None:
            link(*scale, key, "Scale")
        return key

    def math(key, op, a, b=None, loc=(0, 0), label=None, inputs=None, clamp=False):
        props = {"operation": op}
        if clamp:
            props["use_clamp"] = True
        node(key, "ShaderNodeMath", props, inputs=inputs, loc=loc, label=label)
        if a is not None:
            link(*a, key, 0)
        if b is not None:
            link(*b, key, 1)
        return key

    gi = "group_input"
    node("k", "ShaderNodeSeparateXYZ", loc=(-1200, -900), label="Ambient, specular, shininess")
    link(gi, "Phong", "k", "Vector")
    vmath("n", "NORMALIZE", (gi, "Normal"), loc=(-1200, 300), label="n")

    def shade(prefix, l_key, colour, y):
        """Diffuse (eq 1) and specular (eqs 2, 4, 5) of one light."""
        vmath(f"{prefix}_ndl", "DOT_PRODUCT", ("n", "Vector"), (l_key, "Vector"), (-200, y))
        math(
            f"{prefix}_ndl0",
            "MAXIMUM",
            (f"{prefix}_ndl", "Value"),
            None,
            (0, y),
            inputs={"1": 0.0},
        )
        vmath(
            f"{prefix}_diffuse",
            "SCALE",
            colour,
            None,
            (200, y),
            f"eq 1 {prefix}",
            scale=(f"{prefix}_ndl0", "Value"),
        )
        vmath(f"{prefix}_lv", "ADD", (l_key, "Vector"), (gi, "View"), (-200, y - 150))
        vmath(
            f"{prefix}_h",
            "NORMALIZE",
            (f"{prefix}_lv", "Vector"),
            None,
            (0, y - 150),
            f"eq 2 half vector {prefix}",
        )
        vmath(
            f"{prefix}_ndh",
            "DOT_PRODUCT",
            ("n", "Vector"),
            (f"{prefix}_h", "Vector"),
            (200, y - 150),
        )
        math(
            f"{prefix}_ndh0",
            "MAXIMUM",
            (f"{prefix}_ndh", "Value"),
            None,
            (400, y - 150),
            inputs={"1": 0.0},
        )
        math(
            f"{prefix}_kpow",
            "POWER",
            (f"{prefix}_ndh0", "Value"),
            ("k", "Z"),
            (600, y - 150),
            f"eq 4 {prefix}",
        )
        math(
            f"{prefix}_kspec", "MULTIPLY", (f"{prefix}_kpow", "Value"), ("k", "Y"), (800, y - 150)
        )
        vmath(
            f"{prefix}_spec",
            "SCALE",
            colour,
            None,
            (1000, y - 150),
            f"eq 5 {prefix}",
            scale=(f"{prefix}_kspec", "Value"),
        )
        return f"{prefix}_diffuse", f"{prefix}_spec"

    # Sun: constant direction towards the light.
    vmath("sun_l", "NORMALIZE", (gi, "Sun Direction"), loc=(-600, 600))
    sun = shade("sun", "sun_l", (gi, "Sun Colour"), 600)

    def local_light(prefix, pos, y):
        vmath(f"{prefix}_d", "SUBTRACT", (gi, pos), (gi, "Position"), (-1000, y))
        vmath(
            f"{prefix}_d2",
            "DOT_PRODUCT",
            (f"{prefix}_d", "Vector"),
            (f"{prefix}_d", "Vector"),
            (-800, y - 150),
            "distance²",
        )
        math(
            f"{prefix}_att",
            "DIVIDE",
            None,
            (f"{prefix}_d2", "Value"),
            (-600, y - 150),
            "1 / d²",
            inputs={"0": 1.0},
        )
        vmath(f"{prefix}_l", "NORMALIZE", (f"{prefix}_d", "Vector"), None, (-600, y))
        return f"{prefix}_l", f"{prefix}_att"

    pt_l, pt_att = local_light("pt", "Point Position", 100)
    vmath("pt_c", "SCALE", (gi, "Point Colour"), None, (-400, 0), scale=(pt_att, "Value"))
    point = shade("pt", pt_l, ("pt_c", "Vector"), 100)

    sp_l, sp_att = local_light("sp", "Spot Position", -500)
    node("cone", "ShaderNodeSeparateXYZ", loc=(-1200, -1100), label="cos(size/2), blend width")
    link(gi, "Spot Cone", "cone", "Vector")
    vmath("sp_axis", "NORMALIZE", (gi, "Spot Axis"), None, (-1000, -800))
    vmath("sp_cos_neg", "DOT_PRODUCT", (sp_l, "Vector"), ("sp_axis", "Vector"), (-800, -800))
    math(
        "sp_cos_c0", "ADD", ("sp_cos_neg", "Value"), ("cone", "X"), (-600, -800), "c0 - cos(angle)"
    )
    math("sp_neg_t", "DIVIDE", ("sp_cos_c0", "Value"), ("cone", "Y"), (-400, -800), "-t")
    # smoothstep(t) = t*t*(3-2t) with t = clamp((cos(angle) - c0) / width, 0, 1)
    math(
        "sp_t",
        "MULTIPLY",
        ("sp_neg_t", "Value"),
        None,
        (-200, -800),
        "t",
        clamp=True,
        inputs={"1": -1.0},
    )
    math(
        "sp_3m2t",
        "MULTIPLY_ADD",
        ("sp_t", "Value"),
        None,
        (0, -800),
        "3 - 2t",
        inputs={"1": -2.0, "2": 3.0},
    )
    math("sp_tt", "MULTIPLY", ("sp_t", "Value"), ("sp_t", "Value"), (0, -950))
    math(
        "sp_cone", "MULTIPLY", ("sp_tt", "Value"), ("sp_3m2t", "Value"), (200, -950), "spot factor"
    )
    math("sp_f", "MULTIPLY", ("sp_cone", "Value"), (sp_att, "Value"), (400, -950))
    vmath("sp_c", "SCALE", (gi, "Spot Colour"), None, (600, -950), scale=("sp_f", "Value"))
    spot = shade("sp", sp_l, ("sp_c", "Vector"), -500)

    node("ambient", "ShaderNodeCombineXYZ", loc=(1000, 900), label="ambient")
    for ch in "XYZ":
        link("k", "X", "ambient", ch)
    vmath("lit1", "ADD", (sun[0], "Vector"), (point[0], "Vector"), (1200, 600))
    vmath("lit2", "ADD", ("lit1", "Vector"), (spot[0], "Vector"), (1400, 600))
    vmath(
        "lit",
        "ADD",
        ("lit2", "Vector"),
        ("ambient", "Vector"),
        (1600, 600),
        "diffuse + ambient (eq 6)",
    )
    vmath("spec1", "ADD", (sun[1], "Vector"), (point[1], "Vector"), (1200, 0))
    vmath("spec", "ADD", ("spec1", "Vector"), (spot[1], "Vector"), (1400, 0), "specular")
    link("lit", "Vector", "group_output", "Lit")
    link("spec", "Vector", "group_output", "Specular")

    iface = [
        {"name": n, "in_out": "INPUT", "socket_type": V}
        for n in (
            "Position",
            "Normal",
            "View",
            "Sun Direction",
            "Sun Colour",
            "Point Position",
            "Point Colour",
            "Spot Position",
            "Spot Axis",
            "Spot Colour",
            "Spot Cone",
            "Phong",
        )
    ] + [
        {"name": "Lit", "in_out": "OUTPUT", "socket_type": V},
        {"name": "Specular", "in_out": "OUTPUT", "socket_type": V},
    ]
    return {
        "format": 1,
        "name": name,
        "version": VERSION,
        "tree_type": tree_type,
        "description": (
            "Seed eqs 1-6 for a sun, a point and a spot light: Lit = ambient + sum of "
            "diffuse, Specular = sum of Blinn-Phong specular; colour = Lit * tex + Specular. "
            "Generated by scripts/gen_lighting_specs.py"
        ),
        "interface": iface,
        "nodes": nodes,
        "links": links,
    }


def _waves() -> dict:
    """CI Sea Waves: sum of the sine waves of core.water.WAVES, and two scrolling UVs."""
    sys.path.insert(0, ROOT)
    from chance_island_addon.core.water import NORMAL_SCROLL, WAVES

    graph = _Graph()
    nodes, links, node, link = graph.nodes, graph.links, graph.node, graph.link

    gi = "group_input"
    node("pos", "GeometryNodeInputPosition", loc=(-1400, 0))
    node("xyz", "ShaderNodeSeparateXYZ", loc=(-1200, 0))
    link("pos", "Position", "xyz", "Vector")
    node("time", "GeometryNodeInputSceneTime", loc=(-1400, -300))
    node(
        "travel",
        "ShaderNodeMath",
        {"operation": "MULTIPLY"},
        loc=(-1200, -300),
        label="distance travelled = speed * seconds",
    )
    link("time", "Seconds", "travel", 0)
    link(gi, "Wave Speed", "travel", 1)
    prev = None
    for i, (angle, length, share, speed, phase) in enumerate(WAVES):
        a = math.radians(angle)
        k = 2.0 * math.pi / length
        y = 400 - 300 * i
        w = f"w{i}"
        # k * (cos a * x + sin a * y) - k * speed * travel + phase
        node(
            f"{w}_x",
            "ShaderNodeMath",
            {"operation": "MULTIPLY"},
            {"1": round(k * math.cos(a), 6)},
            (-1000, y),
            f"wave {i}: {angle} deg, {length} m",
        )
        link("xyz", "X", f"{w}_x", 0)
        node(
            f"{w}_xy",
            "ShaderNodeMath",
            {"operation": "MULTIPLY_ADD"},
            {"1": round(k * math.sin(a), 6)},
            (-800, y),
        )
        link("xyz", "Y", f"{w}_xy", 0)
        link(f"{w}_x", "Value", f"{w}_xy", 2)
        node(
            f"{w}_t",
            "ShaderNodeMath",
            {"operation": "MULTIPLY_ADD"},
            {"1": round(-k * speed, 6)},
            (-600, y),
        )
        link("travel", "Value", f"{w}_t", 0)
        link(f"{w}_xy", "Value", f"{w}_t", 2)
        node(f"{w}_phase", "ShaderNodeMath", {"operation": "ADD"}, {"1": phase}, (-400, y))
        link(f"{w}_t", "Value", f"{w}_phase", 0)
        node(f"{w}_sin", "ShaderNodeMath", {"operation": "SINE"}, loc=(-200, y))
        link(f"{w}_phase", "Value", f"{w}_sin", 0)
        node(f"{w}_amp", "ShaderNodeMath", {"operation": "MULTIPLY"}, {"1": share}, (0, y))
        link(gi, "Wave Height", f"{w}_amp", 0)
        node(f"{w}_z", "ShaderNodeMath", {"operation": "MULTIPLY"}, loc=(200, y))
        link(f"{w}_sin", "Value", f"{w}_z", 0)
        link(f"{w}_amp", "Value", f"{w}_z", 1)
        if prev is None:
            prev = (f"{w}_z", "Value")
        else:
            node(f"sum{i}", "ShaderNodeMath", {"operation": "ADD"}, loc=(400, y))
            link(*prev, f"sum{i}", 0)
            link(f"{w}_z", "Value", f"sum{i}", 1)
            prev = (f"sum{i}", "Value")
    node("offset", "ShaderNodeCombineXYZ", loc=(600, 0))
    link(*prev, "offset", "Z")
    # Scrolling texture coordinates of the two normal maps (seed 4.2: computed with the
    # displacement, sampled in the fragment shader).
    node(
        "ripple",
        "ShaderNodeMath",
        {"operation": "MULTIPLY"},
        loc=(-1000, -900),
        label="ripple distance",
    )
    link("time", "Seconds", "ripple", 0)
    link(gi, "Ripple Speed", "ripple", 1)
    geo = (gi, "Geometry")
    for j, (tile, (dx, dy)) in enumerate(NORMAL_SCROLL):
        u = f"uv{j}"
        node(
            f"{u}_scale",
            "ShaderNodeVectorMath",
            {"operation": "SCALE"},
            {"Scale": round(1.0 / tile, 6)},
            (-800, -700 - 300 * j),
            f"map {j}: tiles every {tile} m",
        )
        link("pos", "Position", f"{u}_scale", 0)
        node(
            f"{u}_shift",
            "ShaderNodeVectorMath",
            {"operation": "MULTIPLY_ADD"},
            {"1": [round(dx / tile, 6), round(dy / tile, 6), 0.0]},
            (-600, -700 - 300 * j),
            "+ time * direction",
        )
        link("ripple", "Value", f"{u}_shift", 0)
        link(f"{u}_scale", "Vector", f"{u}_shift", 2)
        node(
            f"store_{u}",
            "GeometryNodeStoreNamedAttribute",
            {"data_type": "FLOAT_VECTOR"},
            {"Name": f"ci_uv_{'ab'[j]}"},
            (-200 + 200 * j, -500),
        )
        link(*geo, f"store_{u}", "Geometry")
        link(f"{u}_shift", "Vector", f"store_{u}", "Value")
        geo = (f"store_{u}", "Geometry")
    node("set_position", "GeometryNodeSetPosition", loc=(800, 0))
    link(*geo, "set_position", "Geometry")
    link("offset", "Vector", "set_position", "Offset")
    link("set_position", "Geometry", "group_output", "Geometry")
    F = "NodeSocketFloat"
    return {
        "format": 1,
        "name": "CI Sea Waves",
        "version": VERSION,
        "tree_type": "GeometryNodeTree",
        "description": (
            "Sea displacement: the sine waves of core.water.WAVES moving with the scene "
            "time (no drivers), and the scrolling coordinates ci_uv_a / ci_uv_b of the two "
            "water normal maps. Generated by scripts/gen_specs.py"
        ),
        "interface": [
            {"name": "Geometry", "in_out": "INPUT", "socket_type": "NodeSocketGeometry"},
            {"name": "Wave Height", "in_out": "INPUT", "socket_type": F, "default": 0.8},
            {"name": "Wave Speed", "in_out": "INPUT", "socket_type": F, "default": 6.0},
            {"name": "Ripple Speed", "in_out": "INPUT", "socket_type": F, "default": 0.6},
            {"name": "Geometry", "in_out": "OUTPUT", "socket_type": "NodeSocketGeometry"},
        ],
        "nodes": nodes,
        "links": links,
    }


def _canonical(spec: dict, path: str) -> None:
    """Write ``spec`` in the exporter's normal form when bpy is available, else as is."""
    try:
        import bpy  # noqa: F401
    except ImportError:
        with open(path, "w") as fh:
            json.dump(spec, fh, indent=1)
            fh.write("\n")
        return
    sys.path.insert(0, ROOT)
    from chance_island_addon import nodes
    from chance_island_addon.core import node_spec as ns

    tree = nodes.build_group(spec, force=True)
    ns.write_spec(nodes.export_tree(tree), path)


def main() -> int:
    """Write both specs; returns 0."""
    for fname, name, tree in (
        ("ci_blinn_phong_terms.json", "CI Blinn Phong Terms", "ShaderNodeTree"),
        ("ci_blinn_phong_terms_gn.json", "CI Blinn Phong Terms GN", "GeometryNodeTree"),
    ):
        path = os.path.join(OUT, fname)
        _canonical(_terms(name, tree), path)
        print(path)
    path = os.path.join(OUT, "ci_sea_waves.json")
    _canonical(_waves(), path)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
