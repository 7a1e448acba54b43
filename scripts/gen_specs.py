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

    def math(self, key, op, a, b=None, loc=(0, 0), label=None, inputs=None, clamp=False) -> str:
        """A Math node ``op`` on the outputs ``a`` and ``b`` (``(node, socket)`` or None)."""
        props = {"operation": op}
        if clamp:
            props["use_clamp"] = True
        self.node(key, "ShaderNodeMath", props, inputs, loc, label)
        if a is not None:
            self.link(*a, key, 0)
        if b is not None:
            self.link(*b, key, 1)
        return key

    def vmath(self, key, op, a, b=None, loc=(0, 0), label=None, scale=None, c=None) -> str:
        """A Vector Math node ``op`` on ``a``, ``b`` and ``c`` (its third input), or scaled."""
        self.node(key, "ShaderNodeVectorMath", {"operation": op}, loc=loc, label=label)
        if a is not None:
            self.link(*a, key, 0)
        if b is not None:
            self.link(*b, key, 1)
        if c is not None:
            self.link(*c, key, 2)
        if scale is not None:
            self.link(*scale, key, "Scale")
        return key


def _terms(name: str, tree_type: str) -> dict:
    graph = _Graph()
    nodes, links, node, link = graph.nodes, graph.links, graph.node, graph.link
    vmath, math = graph.vmath, graph.math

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
    """CI Sea Waves: the wind sea and the refracted swell, the seed's sine detail,
    breaking lines, whitecaps, two UVs.

    Runs after the two Ocean modifiers: their displacement (position - ci_rest) gives
    way to the refracted swell over shallow water, is scaled by the per-vertex gain
    (core.water.wave_gains, written on the mesh), the sine detail of core.water.WAVES
    is added on top (same gain), and the breaking-foam lines, the whitecaps and the
    scrolling normal-map coordinates are stored for the material.
    """
    sys.path.insert(0, ROOT)
    from chance_island_addon.core.water import (
        GRAVITY,
        NORMAL_SCROLL,
        NORMAL_TURN,
        WAVES,
    )

    graph = _Graph()
    nodes, links, node, link = graph.nodes, graph.links, graph.node, graph.link

    gi = "group_input"

    def math_(key, op, a, b=None, loc=(0, 0), label=None, inputs=None, clamp=False):
        return (graph.math(key, op, a, b, loc, label, inputs, clamp), "Value")

    def attr(key, name, kind, loc):
        node(
            key,
            "GeometryNodeInputNamedAttribute",
            {"data_type": kind},
            {"Name": name},
            loc,
        )
        return (key, "Attribute")

    node("pos", "GeometryNodeInputPosition", loc=(-1600, 300))
    rest = attr("rest", "ci_rest", "FLOAT_VECTOR", (-1600, 100))
    # What the water does to the waves, per vertex for the current wind sea (written by
    # scene/water.py from core.water.wave_gains: the same at every frame, so not
    # computed here at each one): the height gain (shoaling, breaker limit, shelter,
    # grid), the refracted swell's share and phase, and where its crests break.
    gain = attr("gain", "ci_wave_gain", "FLOAT", (-1600, -200))
    sw_w = attr("window", "ci_swell", "FLOAT", (-1600, -1100))
    phase_attr = attr("phase", "ci_phase", "FLOAT", (-1600, -1250))
    surf = attr("surf", "ci_surf", "FLOAT", (-1600, -1000))
    kp = (gi, "Peak Wavenumber")
    hs = (gi, "Sea Height")

    # The refracted swell (core.water.sea_phase): over water shallower than a third of
    # the peak wavelength it takes over from the Ocean's sea, sin(phase - omega t) at
    # the Ocean's standard deviation, shorter and turned along the depth contours.
    g_k = math_("g_k", "MULTIPLY", kp, None, (-1300, -800), inputs={"1": GRAVITY})
    omega = math_("omega", "SQRT", g_k, None, (-1150, -800), "omega = sqrt(g k)")
    wt = math_("wt", "MULTIPLY", omega, ("time", "Seconds"), (-1000, -800))
    phase = math_("sw_phase", "SUBTRACT", phase_attr, wt, (-850, -1250), "phase - omega t")
    sw_sin = math_("sw_sin", "SINE", phase, None, (-700, -1250))
    sw_amp = math_("sw_amp", "MULTIPLY", hs, sw_w, (-700, -1100), inputs=None, label="Hs x share")
    sw_z = math_("sw_z", "MULTIPLY", sw_sin, sw_amp, (-550, -1200), "swell height (sqrt 2 / 4 Hs)")
    sw_z2 = math_("sw_z2", "MULTIPLY", sw_z, None, (-400, -1200), inputs={"1": 0.353553})
    node("swell", "ShaderNodeCombineXYZ", loc=(-250, -1200))
    link(*sw_z2, "swell", "Z")
    keep = math_("sw_keep", "SUBTRACT", None, sw_w, (-700, -950), "Ocean's share", {"0": 1.0})

    # The seed's sine detail at the rest position, moving with the scene time.
    node("xyz", "ShaderNodeSeparateXYZ", loc=(-1300, 700))
    link(*rest, "xyz", "Vector")
    node("time", "GeometryNodeInputSceneTime", loc=(-1600, 600))
    travel = math_(
        "travel",
        "MULTIPLY",
        ("time", "Seconds"),
        (gi, "Wave Speed"),
        (-1300, 500),
        "distance travelled = speed * seconds",
    )
    prev = None
    for i, (angle, length, share, speed, phase) in enumerate(WAVES):
        ang = math.radians(angle)
        k = 2.0 * math.pi / length
        y = 1100 - 200 * i
        w = f"w{i}"
        math_(
            f"{w}_x",
            "MULTIPLY",
            ("xyz", "X"),
            None,
            (-1100, y),
            f"wave {i}: {angle} deg, {length} m",
            {"1": round(k * math.cos(ang), 6)},
        )
        math_(
            f"{w}_xy",
            "MULTIPLY_ADD",
            ("xyz", "Y"),
            None,
            (-950, y),
            inputs={"1": round(k * math.sin(ang), 6)},
        )
        link(f"{w}_x", "Value", f"{w}_xy", 2)
        math_(
            f"{w}_t", "MULTIPLY_ADD", travel, None, (-800, y), inputs={"1": round(-k * speed, 6)}
        )
        link(f"{w}_xy", "Value", f"{w}_t", 2)
        math_(f"{w}_phase", "ADD", (f"{w}_t", "Value"), None, (-650, y), inputs={"1": phase})
        math_(f"{w}_sin", "SINE", (f"{w}_phase", "Value"), None, (-500, y))
        math_(f"{w}_amp", "MULTIPLY", (gi, "Wave Height"), None, (-350, y), inputs={"1": share})
        z = math_(f"{w}_z", "MULTIPLY", (f"{w}_sin", "Value"), (f"{w}_amp", "Value"), (-200, y))
        if prev is None:
            prev = z
        else:
            prev = math_(f"sum{i}", "ADD", prev, z, (0, y))
    node("detail", "ShaderNodeCombineXYZ", loc=(150, 700))
    link(*prev, "detail", "Z")
    # position = rest + gain * (ocean displacement + detail)
    vmath = graph.vmath
    vmath("disp", "SUBTRACT", ("pos", "Position"), rest, (-1300, 300))
    vmath(
        "ocean_kept",
        "MULTIPLY_ADD",
        ("disp", "Vector"),
        keep,
        (150, 400),
        "ocean x its share + swell",
        c=("swell", "Vector"),
    )
    vmath("disp_all", "ADD", ("ocean_kept", "Vector"), ("detail", "Vector"), (300, 400))
    vmath(
        "scaled",
        "MULTIPLY_ADD",
        ("disp_all", "Vector"),
        gain,
        (450, 300),
        "rest + gain * displacement",
        c=rest,
    )

    # Breaking lines: the refracted swell's crests where the water is shallower than
    # 1.6 Hs, on the open sea side of any reef.
    crest = sw_sin
    node(
        "b_band",
        "ShaderNodeMapRange",
        {"interpolation_type": "SMOOTHSTEP"},
        {"From Min": 0.4, "From Max": 0.95},
        (-550, -800),
        "crest band",
    )
    link(*crest, "b_band", "Value")
    brk_f = math_("break", "MULTIPLY", surf, ("b_band", "Result"), (-250, -900), "breaking foam")

    # Whitecaps: how far the crest stands over the height the wind's coverage sets
    # (core.water), in standard deviations of the sea, signed and unclamped: it
    # interpolates smoothly across the faces, and the material thresholds it per pixel
    # (with a lace noise), so the caps are patches on the crests, not the grid's cells.
    # The crest is the Ocean's height where it is drawn; where the refracted swell takes
    # over (share s) the wind still breaks the sea, so there it is 0.5 of the swell plus
    # 0.85 of the Ocean's (about one sigma still; more of the swell drew a white line on
    # each of its crests): caps on the swell's crests where the wind sea's meet them. The
    # wind breaks the sea over the shelf too, so the crests are not lowered by the gain
    # (the drawn crests are where these are); only where the gain falls under 0.3 (a
    # lagoon, behind a reef, a coarse grid, a calm) they sink up to 6 sigmas under the
    # threshold: none there.
    node("disp_z", "ShaderNodeSeparateXYZ", loc=(-1100, 300))
    link("disp", "Vector", "disp_z", "Vector")
    part = math_(
        "cap_s", "MULTIPLY_ADD", sw_w, None, (-1100, 150), "1 - 0.15 s", {"1": -0.15, "2": 1.0}
    )
    cap_o = math_(
        "cap_o", "MULTIPLY", ("disp_z", "Z"), part, (-950, 250), "Ocean's crest x (1 - 0.15 s)"
    )
    cap_k = math_("cap_k", "MULTIPLY_ADD", sw_z2, None, (-800, 250), "+ 0.5 swell", {"1": 0.5})
    link(*cap_o, "cap_k", 2)
    over = math_("cap_over", "SUBTRACT", cap_k, (gi, "Whitecap Height"), (-650, 250))
    node(
        "cap_gate",
        "ShaderNodeMapRange",
        inputs={"From Min": 0.05, "From Max": 0.3, "To Min": -6.0, "To Max": 0.0},
        loc=(-650, 100),
        label="-6 sigma under gain 0.05, 0 from 0.3",
    )
    link(*gain, "cap_gate", "Value")
    cap = math_(
        "cap",
        "MULTIPLY_ADD",
        over,
        (gi, "Whitecap Sharpness"),
        (-350, 250),
        "whitecaps: (z - threshold) / sigma + gate",
    )
    link("cap_gate", "Result", "cap", 2)

    geo = (gi, "Geometry")
    stores = [("ci_break", brk_f), ("ci_cap", cap)]
    for j, (name, value) in enumerate(stores):
        key = f"store_{name}"
        node(
            key,
            "GeometryNodeStoreNamedAttribute",
            {"data_type": "FLOAT"},
            {"Name": name},
            (600 + 150 * j, -200),
        )
        link(*geo, key, "Geometry")
        link(*value, key, "Value")
        geo = (key, "Geometry")
    # Scrolling texture coordinates of the two normal maps (seed 4.2: computed with the
    # displacement, sampled in the fragment shader); the second turned off the first's
    # lattice.
    ripple = math_(
        "ripple",
        "MULTIPLY",
        ("time", "Seconds"),
        (gi, "Ripple Speed"),
        (-1000, -1400),
        "ripple distance",
    )
    node(
        "turn",
        "ShaderNodeVectorRotate",
        {"rotation_type": "Z_AXIS"},
        {"Angle": round(math.radians(NORMAL_TURN), 6)},
        (-1000, -1700),
        f"map 1 turned {NORMAL_TURN} deg",
    )
    link(*rest, "turn", "Vector")
    for j, (tile, (dx, dy)) in enumerate(NORMAL_SCROLL):
        u = f"uv{j}"
        node(
            f"{u}_scale",
            "ShaderNodeVectorMath",
            {"operation": "SCALE"},
            {"Scale": round(1.0 / tile, 6)},
            (-800, -1400 - 300 * j),
            f"map {j}: tiles every {tile} m",
        )
        if j == 0:
            link(*rest, f"{u}_scale", 0)
        else:
            link("turn", "Vector", f"{u}_scale", 0)
        node(
            f"{u}_shift",
            "ShaderNodeVectorMath",
            {"operation": "MULTIPLY_ADD"},
            {"1": [round(dx / tile, 6), round(dy / tile, 6), 0.0]},
            (-600, -1400 - 300 * j),
            "+ time * direction",
        )
        link(*ripple, f"{u}_shift", 0)
        link(f"{u}_scale", "Vector", f"{u}_shift", 2)
        node(
            f"store_{u}",
            "GeometryNodeStoreNamedAttribute",
            {"data_type": "FLOAT_VECTOR"},
            {"Name": f"ci_uv_{'ab'[j]}"},
            (900 + 150 * j, -200),
        )
        link(*geo, f"store_{u}", "Geometry")
        link(f"{u}_shift", "Vector", f"store_{u}", "Value")
        geo = (f"store_{u}", "Geometry")
    node("set_position", "GeometryNodeSetPosition", loc=(1300, 0))
    link(*geo, "set_position", "Geometry")
    link("scaled", "Vector", "set_position", "Position")
    link("set_position", "Geometry", "group_output", "Geometry")
    F = "NodeSocketFloat"
    return {
        "format": 1,
        "name": "CI Sea Waves",
        "version": 5,
        "tree_type": "GeometryNodeTree",
        "description": (
            "Sea waves after the two Ocean modifiers: their displacement from ci_rest, over "
            "shallow water giving way (by the share ci_swell) to a refracted swell "
            "sin(ci_phase - omega t) (the eikonal phase of core.water.sea_phase), times the "
            "gain ci_wave_gain (core.water.wave_gains: shoaling, breaker limit, shelter, "
            "grid), plus the sine detail of core.water.WAVES; stores the breaking-foam "
            "lines ci_break (the swell's crests where ci_surf), the whitecaps ci_cap "
            "(the crest over the Whitecap Height, in sea sigmas, signed) and the "
            "scrolling normal-map coordinates ci_uv_a / ci_uv_b. Generated by "
            "scripts/gen_specs.py"
        ),
        "interface": [
            {"name": "Geometry", "in_out": "INPUT", "socket_type": "NodeSocketGeometry"},
            {"name": "Wave Height", "in_out": "INPUT", "socket_type": F, "default": 0.15},
            {"name": "Wave Speed", "in_out": "INPUT", "socket_type": F, "default": 6.0},
            {"name": "Ripple Speed", "in_out": "INPUT", "socket_type": F, "default": 0.6},
            {"name": "Peak Wavenumber", "in_out": "INPUT", "socket_type": F, "default": 0.12},
            {"name": "Sea Height", "in_out": "INPUT", "socket_type": F, "default": 1.3},
            {"name": "Whitecap Height", "in_out": "INPUT", "socket_type": F, "default": 0.8},
            {"name": "Whitecap Sharpness", "in_out": "INPUT", "socket_type": F, "default": 3.0},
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
