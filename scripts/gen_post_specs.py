"""Write the generated post-effect specs (bloom, edges, cel shading, sepia) into node_groups/.

These compositor groups are long chains of Math, Translate and Mix nodes (eight shifted
copies of an image per input of the edge detector), so they are described here in
Python and written as JSON in the exporter's normal form, like ``scripts/gen_specs.py``
does for its specs. Run after changing them:

    .venv/bin/python scripts/gen_post_specs.py

Bloom (seed 4.9, eqs 18-19)
    ``i = max(r, g, b)``. The bright pass keeps the pixels with ``i > Cutoff``. Default
    (Seed Literal = 0): the pixel's own colour scaled so its brightest channel is the
    excess ``i - Cutoff`` (a soft start: no hard rim where the image crosses the
    cutoff), blurred at four radii ``Radius, Radius/2, Radius/4, Radius/8`` (a fraction
    of the image height) and averaged, like the mip chain of modern bloom: a tight core
    and a wide halo that falls off smoothly. Seed literal (Seed Literal = 1): the grey
    ``(i, i, i)`` above the cutoff, one Gaussian blur at ``Radius``. Either glow is
    multiplied by ``Strength`` (any value >= 0: a Math node, not a Mix factor, which
    Blender clamps to 1) and added.

Edge detection (seed 4.11)
    The seed's operator: ``d = max |I(n) - I(c)|``, ``I = (r + g + b) / 3`` over the eight
    neighbours ``Range`` away, kept above ``Threshold``, times ``Gain`` (so the strongest
    edges are bright). Added, each with its weight, from the render passes:

    - depth: ``max |1/z(a) + 1/z(b) - 2/z(c)| / (1/z(c))`` over the four neighbour pairs
      (a, b) through the pixel. The inverse depth of a plane is linear on screen, so
      any plane (the sea to its horizon, a flank) gives 0 and only silhouettes and
      creases count; it is ramped from 0 at ``Depth Threshold`` to 1 at twice that;
    - normal: the largest distance between the pixel's normal and a neighbour's, ramped
      from ``Normal Threshold`` to twice that (ridges, the sides of trees and rocks);
    - object: 1 where a neighbour has another object index (the coast between terrain and
      sea, trees against the ground, everything against the sky).

    ``edge = clamp(max(Gain d, wd depth, wn normal, wo object), 0, 1) * Tint``.

Cel shading (seed 4.12)
    The edge detector's (untinted) value inks the image: ``mix(image, black, edge)``, so
    outlines are anti-aliased; Seed Literal = 1 inks every pixel whose edge value is not 0
    black (the seed's rule). The ink ramps from 0 at ``Ink Threshold`` to 1 at an edge
    value of 1, so the faint normal edges of foliage do not blacken the land. Toon = 1
    puts the lit colour into ``Toon Steps`` bands: the brightest channel ``v`` (up to 1)
    (smoothed over ``Toon Smoothing`` pixels to choose the band, so glints and foliage do
    not fray the band boundaries) is rounded in gamma 2.2 to the nearest of the levels
    ``(k / N)^2.2``, k = 1..N, and the colour scaled to it, so the hue stays (black stays
    black); pixels above 1 (light sources) keep their colour.
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from gen_specs import OUT, _canonical, _Graph  # noqa: E402

F = "NodeSocketFloat"
NEIGHBOURS = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)]
PAIRS = [(1, 0), (0, 1), (1, 1), (1, -1)]


def _socket(name, socket_type=F, default=None, lo=None, hi=None, subtype=None, io="INPUT"):
    item = {"name": name, "in_out": io, "socket_type": socket_type}
    if subtype:
        item["subtype"] = subtype
    if default is not None:
        item["default"] = default
    if lo is not None:
        item["min"] = lo
    if hi is not None:
        item["max"] = hi
    return item


class _Post(_Graph):
    """A compositor graph with helpers for the maths and mixes these groups use."""

    def math(self, key, op, a, b=None, inputs=None, clamp=False, loc=(0, 0)):
        props = {"operation": op}
        if clamp:
            props["use_clamp"] = True
        self.node(key, "ShaderNodeMath", props, inputs=inputs, loc=loc)
        if a is not None:
            self.link(*a, key, "Value")
        if b is not None:
            self.link(*b, key, "Value_001")
        return (key, "Value")

    def mix(self, key, blend, a, b, factor=None, data="RGBA", inputs=None, loc=(0, 0)):
        values = dict(inputs or {})
        if not isinstance(factor, tuple):
            values["Factor"] = 1.0 if factor is None else factor
        self.node(key, "ShaderNodeMix", {"data_type": data, "blend_type": blend}, values, loc)
        if isinstance(factor, tuple):
            self.link(*factor, key, "Factor")
        for sock, src in (("A", a), ("B", b)):
            if isinstance(src, tuple):
                self.link(*src, key, sock)
        return (key, "Result")

    def shift(self, key, src, dx, dy, loc=(0, 0)):
        """``src`` moved by (dx, dy) x Range pixels (nearest pixel, edges extended)."""
        inputs = {"Interpolation": "Nearest", "Extension X": "Extend", "Extension Y": "Extend"}
        self.node(key, "CompositorNodeTranslate", inputs=inputs, loc=loc, label=f"({dx}, {dy})")
        self.link(*src, key, "Image")
        for axis, d in (("X", dx), ("Y", dy)):
            if d:
                self.link(*(("range", "Value") if d > 0 else ("neg_range", "Value")), key, axis)
        return (key, "Image")

    def maximum(self, prefix, values, loc=(0, 0)):
        acc = values[0]
        for k, v in enumerate(values[1:], 1):
            acc = self.math(f"{prefix}_max_{k}", "MAXIMUM", acc, v, loc=loc)
        return acc


def _spec(name, description, interface, graph, version=2):
    return {
        "format": 1,
        "name": name,
        "version": version,
        "tree_type": "CompositorNodeTree",
        "description": description,
        "interface": interface,
        "nodes": graph.nodes,
        "links": graph.links,
    }


def bloom() -> dict:
    """The ``CI Bloom`` spec (module docstring)."""
    g = _Post()
    gi = "group_input"
    g.node(gi, "NodeGroupInput", loc=(-1200, 0))
    g.node("separate", "CompositorNodeSeparateColor", loc=(-1000, -200))
    g.link(gi, "Image", "separate", "Image")
    rg = g.math("max_rg", "MAXIMUM", ("separate", "Red"), ("separate", "Green"))
    i = g.math("intensity", "MAXIMUM", rg, ("separate", "Blue"))
    above = g.math("above", "GREATER_THAN", i, (gi, "Cutoff"))
    excess = g.math("excess", "SUBTRACT", i, (gi, "Cutoff"))
    excess = g.math("excess_pos", "MAXIMUM", excess, inputs={"Value_001": 0.0})
    scale = g.math("soft_scale", "DIVIDE", excess, i)
    scale = g.math("soft_strength", "MULTIPLY", scale, (gi, "Strength"))
    soft = g.mix("soft", "MULTIPLY", (gi, "Image"), scale)
    lit = g.math("literal", "MULTIPLY", i, above)
    lit = g.math("literal_strength", "MULTIPLY", lit, (gi, "Strength"))
    g.node("grey", "CompositorNodeCombineColor")
    for ch in ("Red", "Green", "Blue"):
        g.link(*lit, "grey", ch)
    bright = g.mix("bright", "MIX", soft, ("grey", "Image"), factor=(gi, "Seed Literal"))
    g.node("radius_px", "CompositorNodeRelativeToPixel", {"reference_dimension": "Y"})
    g.link(gi, "Radius", "radius_px", "Value")
    g.link(gi, "Image", "radius_px", "Image")
    levels = []
    for k in range(4):
        key = f"blur_{k}"
        g.node(key, "CompositorNodeGroup", {"node_tree": "CI Gaussian Blur"}, loc=(0, -200 * k))
        g.link(*bright, key, "Image")
        if k == 0:
            g.link("radius_px", "Value", key, "Range")
        else:
            r = g.math(
                f"radius_{k}", "MULTIPLY", ("radius_px", "Value"), inputs={"Value_001": 0.5**k}
            )
            g.link(*r, key, "Range")
        levels.append((key, "Image"))
    acc = levels[0]
    for k, level in enumerate(levels[1:], 1):
        acc = g.mix(f"sum_{k}", "ADD", acc, level)
    chain = g.mix("average", "MULTIPLY", acc, None, inputs={"B": [0.25, 0.25, 0.25, 1.0]})
    glow = g.mix("glow", "MIX", chain, levels[0], factor=(gi, "Seed Literal"))
    out = g.mix("add", "ADD", (gi, "Image"), glow)
    g.node("group_output", "NodeGroupOutput", loc=(1600, 0))
    g.link(*out, "group_output", "Image")
    interface = [
        _socket("Image", "NodeSocketColor"),
        _socket("Cutoff", default=2.0, lo=0.0, hi=10000.0),
        _socket("Radius", default=0.08, lo=0.0, hi=1.0),
        _socket("Strength", default=3.0, lo=0.0, hi=1000.0),
        _socket("Seed Literal", default=0.0, lo=0.0, hi=1.0, subtype="FACTOR"),
        _socket("Image", "NodeSocketColor", io="OUTPUT"),
    ]
    description = (
        "Bloom (seed 4.9, eqs 18-19): bright pass on i = max(r, g, b) above Cutoff (its "
        "colour scaled to i - Cutoff; Seed Literal: (i, i, i)), Gaussian blurs at Radius "
        "(fraction of the height), /2, /4, /8 averaged (Seed Literal: one blur), times "
        "Strength, added"
    )
    return _spec("CI Bloom", description, interface, g)


def _edge_graph(g: _Post, gi: str) -> tuple:
    """Nodes of the edge detector; returns the untinted edge value (0..1) socket."""
    g.math("range", "MULTIPLY", (gi, "Range"), inputs={"Value_001": 1.0})
    g.math("neg_range", "MULTIPLY", (gi, "Range"), inputs={"Value_001": -1.0})
    # Colour: the seed's operator on (r + g + b) / 3.
    g.node("separate", "CompositorNodeSeparateColor")
    g.link(gi, "Image", "separate", "Image")
    s = g.math("sum_rg", "ADD", ("separate", "Red"), ("separate", "Green"))
    s = g.math("sum_rgb", "ADD", s, ("separate", "Blue"))
    i = g.math("intensity", "DIVIDE", s, inputs={"Value_001": 3.0})
    diffs = []
    for k, (dx, dy) in enumerate(NEIGHBOURS):
        sh = g.shift(f"shift_{k}", i, dx, dy)
        d = g.math(f"diff_{k}", "SUBTRACT", sh, i)
        diffs.append(g.math(f"abs_{k}", "ABSOLUTE", d))
    d = g.maximum("colour", diffs)
    above = g.math("above", "GREATER_THAN", d, (gi, "Threshold"))
    kept = g.math("kept", "MULTIPLY", d, above)
    colour = g.math("gain", "MULTIPLY", kept, (gi, "Gain"))
    # Depth: the relative second difference of the inverse depth.
    inv = g.math("inverse_depth", "DIVIDE", None, (gi, "Depth"), inputs={"Value": 1.0})
    twice = g.math("twice_inverse", "MULTIPLY", inv, inputs={"Value_001": 2.0})
    laps = []
    for k, (dx, dy) in enumerate(PAIRS):
        a = g.shift(f"depth_a_{k}", inv, dx, dy)
        b = g.shift(f"depth_b_{k}", inv, -dx, -dy)
        ab = g.math(f"depth_ab_{k}", "ADD", a, b)
        lap = g.math(f"depth_lap_{k}", "SUBTRACT", ab, twice)
        laps.append(g.math(f"depth_abs_{k}", "ABSOLUTE", lap))
    lap = g.maximum("depth", laps)
    rel = g.math("depth_relative", "DIVIDE", lap, inv)
    depth = _ramp(g, "depth_ramp", rel, (gi, "Depth Threshold"))
    depth = g.math("depth_weighted", "MULTIPLY", depth, (gi, "Depth Weight"))
    # Normal: distance to the neighbours' normals.
    dists = []
    for k, (dx, dy) in enumerate(NEIGHBOURS):
        sh = g.shift(f"normal_shift_{k}", (gi, "Normal"), dx, dy)
        g.node(f"normal_dist_{k}", "ShaderNodeVectorMath", {"operation": "DISTANCE"})
        g.link(*sh, f"normal_dist_{k}", "Vector")
        g.link(gi, "Normal", f"normal_dist_{k}", "Vector_001")
        dists.append((f"normal_dist_{k}", "Value"))
    normal = _ramp(g, "normal_ramp", g.maximum("normal", dists), (gi, "Normal Threshold"))
    normal = g.math("normal_weighted", "MULTIPLY", normal, (gi, "Normal Weight"))
    # Object: another object index next door.
    ids = []
    for k, (dx, dy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
        sh = g.shift(f"object_shift_{k}", (gi, "Object"), dx, dy)
        d = g.math(f"object_diff_{k}", "SUBTRACT", sh, (gi, "Object"))
        ids.append(g.math(f"object_abs_{k}", "ABSOLUTE", d))
    other = g.math(
        "object_other", "GREATER_THAN", g.maximum("object", ids), inputs={"Value_001": 0.5}
    )
    obj = g.math("object_weighted", "MULTIPLY", other, (gi, "Object Weight"))
    edge = g.maximum("combined", [colour, depth, normal, obj])
    return g.math("edge", "MINIMUM", edge, inputs={"Value_001": 1.0})


def _ramp(g: _Post, key: str, value: tuple, threshold: tuple) -> tuple:
    """0 at ``threshold``, 1 at twice it, clamped."""
    g.node(key, "ShaderNodeMapRange", inputs={"To Min": 0.0, "To Max": 1.0})
    g.link(*value, key, "Value")
    g.link(*threshold, key, "From Min")
    twice = g.math(f"{key}_top", "MULTIPLY", threshold, inputs={"Value_001": 2.0})
    g.link(*twice, key, "From Max")
    return (key, "Result")


def _edge_interface() -> list:
    return [
        _socket("Image", "NodeSocketColor"),
        _socket("Depth", default=0.0, lo=0.0, hi=1e10),
        _socket("Normal", "NodeSocketVector"),
        _socket("Object", default=0.0, lo=0.0, hi=1e6),
        _socket("Range", default=1.0, lo=0.0, hi=64.0),
        _socket("Threshold", default=0.1, lo=0.0, hi=100.0),
        _socket("Gain", default=4.0, lo=0.0, hi=1000.0),
        _socket("Depth Weight", default=1.0, lo=0.0, hi=1.0, subtype="FACTOR"),
        _socket("Depth Threshold", default=0.02, lo=0.0, hi=100.0),
        _socket("Normal Weight", default=0.6, lo=0.0, hi=1.0, subtype="FACTOR"),
        _socket("Normal Threshold", default=0.5, lo=0.0, hi=2.0),
        _socket("Object Weight", default=1.0, lo=0.0, hi=1.0, subtype="FACTOR"),
    ]


def edge_detect() -> dict:
    """The ``CI Edge Detect`` spec (module docstring)."""
    g = _Post()
    gi = "group_input"
    g.node(gi, "NodeGroupInput", loc=(-1200, 0))
    edge = _edge_graph(g, gi)
    g.node("grey", "CompositorNodeCombineColor")
    for ch in ("Red", "Green", "Blue"):
        g.link(*edge, "grey", ch)
    g.link("separate", "Alpha", "grey", "Alpha")
    tinted = g.mix("tint", "MULTIPLY", ("grey", "Image"), (gi, "Tint"))
    g.node("group_output", "NodeGroupOutput", loc=(1600, 0))
    g.link(*tinted, "group_output", "Image")
    interface = [
        *_edge_interface(),
        _socket("Tint", "NodeSocketColor", default=[1.0, 1.0, 1.0, 1.0]),
        _socket("Image", "NodeSocketColor", io="OUTPUT"),
    ]
    description = (
        "Edge detection (seed 4.11): the largest |I(neighbour) - I(centre)|, I = (r+g+b)/3, "
        "over the 8 pixels Range away where above Threshold, times Gain; with the depth "
        "(relative second difference of 1/z), normal and object-index edges of the render "
        "passes by their weights; clamped to 1, times Tint"
    )
    return _spec("CI Edge Detect", description, interface, g)


def cel_shade() -> dict:
    """The ``CI Cel Shade`` spec (module docstring)."""
    g = _Post()
    gi = "group_input"
    g.node(gi, "NodeGroupInput", loc=(-1200, 0))
    edge = _edge_graph(g, gi)
    is_edge = g.math("is_edge", "GREATER_THAN", edge, inputs={"Value_001": 0.0})
    # Only the stronger lines ink: the fine normal edges of foliage would blacken it.
    g.node(
        "ink_ramp", "ShaderNodeMapRange", inputs={"To Min": 0.0, "To Max": 1.0, "From Max": 1.0}
    )
    g.link(*edge, "ink_ramp", "Value")
    g.link(gi, "Ink Threshold", "ink_ramp", "From Min")
    soft_ink = ("ink_ramp", "Result")
    ink = g.mix("ink_amount", "MIX", soft_ink, is_edge, factor=(gi, "Seed Literal"), data="FLOAT")
    # Toon bands of the brightest channel, in gamma 2.2, the hue kept.
    g.node("channels", "CompositorNodeSeparateColor")
    g.link(gi, "Image", "channels", "Image")
    v = g.math("value_rg", "MAXIMUM", ("channels", "Red"), ("channels", "Green"))
    v = g.math("value", "MAXIMUM", v, ("channels", "Blue"))
    # The band is chosen from the smoothed value: the sea's glints and the foliage's
    # texture would otherwise fray every band boundary into speckle.
    g.node("smooth_size", "ShaderNodeCombineXYZ")
    g.link(gi, "Toon Smoothing", "smooth_size", "X")
    g.link(gi, "Toon Smoothing", "smooth_size", "Y")
    g.node("smooth", "CompositorNodeBlur")
    g.link(*v, "smooth", "Image")
    g.link("smooth_size", "Vector", "smooth", "Size")
    vc = g.math("value_clamped", "MINIMUM", ("smooth", "Image"), inputs={"Value_001": 1.0})
    gam = g.math("gamma", "POWER", vc, inputs={"Value_001": 1.0 / 2.2})
    band = g.math("band_scaled", "MULTIPLY", gam, (gi, "Toon Steps"))
    band = g.math("band", "ROUND", band)
    band = g.math("band_lowest", "MAXIMUM", band, inputs={"Value_001": 1.0})
    band = g.math("band_value", "DIVIDE", band, (gi, "Toon Steps"))
    lin = g.math("band_linear", "POWER", band, inputs={"Value_001": 2.2})
    scale = g.math("band_scale", "DIVIDE", lin, v)
    banded = g.mix("banded", "MULTIPLY", (gi, "Image"), scale)
    light = g.math("light_source", "GREATER_THAN", v, inputs={"Value_001": 1.0})
    banded = g.mix("keep_lights", "MIX", banded, (gi, "Image"), factor=light)
    toon = g.mix("toon", "MIX", (gi, "Image"), banded, factor=(gi, "Toon"))
    inked = g.mix("ink", "MIX", toon, None, factor=ink, inputs={"B": [0.0, 0.0, 0.0, 1.0]})
    g.node("group_output", "NodeGroupOutput", loc=(1600, 0))
    g.link(*inked, "group_output", "Image")
    interface = [
        *_edge_interface(),
        _socket("Ink Threshold", default=0.4, lo=0.0, hi=1.0, subtype="FACTOR"),
        _socket("Toon", default=1.0, lo=0.0, hi=1.0, subtype="FACTOR"),
        _socket("Toon Steps", default=4.0, lo=1.0, hi=1024.0),
        _socket("Toon Smoothing", default=3.0, lo=0.0, hi=64.0),
        _socket("Seed Literal", default=0.0, lo=0.0, hi=1.0, subtype="FACTOR"),
        _socket("Image", "NodeSocketColor", io="OUTPUT"),
    ]
    description = (
        "Cel shading (seed 4.12): the image inked black by the edges of CI Edge Detect's "
        "operator (Seed Literal: black wherever an edge is found); Toon puts the lit colour "
        "into Toon Steps levels of its brightest channel (gamma 2.2), lights above 1 kept"
    )
    return _spec("CI Cel Shade", description, interface, g, version=2)


def sepia() -> dict:
    """The ``CI Sepia`` spec: greyscale plus the seed's offset, added in ``Gamma``."""
    g = _Post()
    gi = "group_input"
    g.node(gi, "NodeGroupInput", loc=(-1200, 0))
    g.node("grey", "CompositorNodeGroup", {"node_tree": "CI Greyscale"})
    for name in ("Image", "Red Weight", "Green Weight", "Blue Weight"):
        g.link(gi, name, "grey", name)
    g.node("separate", "CompositorNodeSeparateColor")
    g.link("grey", "Image", "separate", "Image")
    inverse = g.math("inverse_gamma", "DIVIDE", None, (gi, "Gamma"), inputs={"Value": 1.0})
    g.node("combine", "CompositorNodeCombineColor")
    for channel, offset in zip(("Red", "Green", "Blue"), (0.314, 0.169, -0.090), strict=True):
        low = channel.lower()
        v = g.math(f"{low}_positive", "MAXIMUM", ("separate", channel), inputs={"Value_001": 0.0})
        v = g.math(f"{low}_encoded", "POWER", v, inverse)
        v = g.math(low, "ADD", v, inputs={"Value_001": offset}, clamp=True)
        v = g.math(f"{low}_linear", "POWER", v, (gi, "Gamma"))
        g.link(*v, "combine", channel)
    g.link("separate", "Alpha", "combine", "Alpha")
    g.node("group_output", "NodeGroupOutput", loc=(1600, 0))
    g.link("combine", "Image", "group_output", "Image")
    interface = [
        _socket("Image", "NodeSocketColor"),
        _socket("Red Weight", default=0.299, lo=0.0, hi=1.0),
        _socket("Green Weight", default=0.587, lo=0.0, hi=1.0),
        _socket("Blue Weight", default=0.114, lo=0.0, hi=1.0),
        _socket("Gamma", default=2.2, lo=0.1, hi=10.0),
        _socket("Image", "NodeSocketColor", io="OUTPUT"),
    ]
    description = (
        "Sepia (seed 4.10): greyscale plus (0.314, 0.169, -0.090), clamped to [0, 1], added "
        "to grey^(1/Gamma) and raised back (Gamma 1: the seed's literal form in linear light)"
    )
    return _spec("CI Sepia", description, interface, g)


def main() -> int:
    """Write the specs; returns 0."""
    for fname, build in (
        ("ci_sepia.json", sepia),
        ("ci_bloom.json", bloom),
        ("ci_edge_detect.json", edge_detect),
        ("ci_cel_shade.json", cel_shade),
    ):
        path = os.path.join(OUT, fname)
        _canonical(build(), path)
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
