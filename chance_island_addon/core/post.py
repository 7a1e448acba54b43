"""Settings of the compositor post effects and of the minimap (seed 4.8-4.13, fig. 1e).

No bpy here: the dataclasses generate the panel, the properties and the CLI flags,
and :data:`EFFECT_ORDER` is the one documented order of the compositor chain, which
``scene/compositor.py`` follows.

The chain, from the render to the file::

    render layer -> rain -> trail -> blur -> bloom -> cel -> edges -> greyscale
    -> sepia -> minimap inset -> output

Why this order: rain distorts the *scene* image, so it comes first, and the trail
blends those finished scene frames (what a viewer saw) before any look effect. Blur
comes before bloom so a blurred picture still blooms from its (blurred) highlights;
cel and edge detection look for edges in the coloured image, then greyscale and
sepia grade whatever the earlier effects made. The minimap is a HUD: it is laid over
the finished picture and no effect touches it.
"""

from __future__ import annotations

import dataclasses

from .params import param, validate_fields

__all__ = [
    "EffectsParams",
    "MinimapParams",
    "EFFECT_ORDER",
    "EFFECT_TOGGLES",
    "MOTION_BLUR_MODES",
    "MINIMAP_CORNERS",
    "parse_effects_list",
    "enabled_effects",
    "trail_mix_factors",
    "inset_layout",
    "effect_inputs",
    "PASS_EFFECTS",
]

MOTION_BLUR_MODES = (
    ("off", "Off", "No motion blur"),
    ("shutter", "Shutter", "The render engine's own motion blur (EEVEE/Cycles shutter)"),
    (
        "trail",
        "Trail",
        "The seed's trail: the frame blended with earlier frames, weights halving per frame",
    ),
)

MINIMAP_CORNERS = (
    ("TOP_RIGHT", "Top Right", "Inset in the top right corner"),
    ("TOP_LEFT", "Top Left", "Inset in the top left corner"),
    ("BOTTOM_LEFT", "Bottom Left", "Inset in the bottom left corner"),
    ("BOTTOM_RIGHT", "Bottom Right", "Inset in the bottom right corner"),
)

BLOOM_STYLES = (
    ("soft", "Soft", "Colour above the cutoff, four blur radii summed (a mip chain)"),
    ("seed", "Seed", "The seed's grey bright pass (i, i, i) where i > cutoff, one blur"),
)

EDGE_STYLES = (
    ("lines", "Lines", "Colour edges with gain plus depth, normal and object edges"),
    ("seed", "Seed", "The seed's colour edges alone, unscaled"),
)

EDGE_TINTS = (
    ("WHITE", "White", "White edges"),
    ("BLUE", "Blue", "Blue edges, as in the seed's figure 10"),
)

EDGE_TINT_COLOURS = {"WHITE": (1.0, 1.0, 1.0, 1.0), "BLUE": (0.25, 0.55, 1.0, 1.0)}
"""Linear RGBA of each :data:`EDGE_TINTS` choice."""

GREY_CHOICES = (
    ("BT601", "BT.601", "ITU-R BT.601 weights 0.299, 0.587, 0.114"),
    ("BT709", "BT.709", "ITU-R BT.709 weights 0.2126, 0.7152, 0.0722"),
)


@dataclasses.dataclass(frozen=True)
class EffectsParams:
    """Post effects: one toggle per effect plus its parameters (all live)."""

    blur: bool = param(False, "Gaussian Blur", "Separable Gaussian blur", live=True)
    blur_range: float = param(
        4.0, "Blur Range", "Blur radius in pixels", minimum=0.0, maximum=256.0, live=True
    )
    bloom: bool = param(False, "Bloom", "Glow around bright parts of the image", live=True)
    bloom_style: str = param(
        "soft",
        "Bloom Style",
        "Soft: the colour above the cutoff, blurred at four radii; Seed: the seed's grey "
        "bright pass (i, i, i) and one blur",
        choices=BLOOM_STYLES,
        live=True,
    )
    bloom_cutoff: float = param(
        2.0,
        "Bloom Cutoff",
        "Pixels whose brightest channel max(r, g, b) (linear light) is above this glow; the "
        "default is above the sky and lit ground, below the lamps, glowing spheres and sun",
        minimum=0.0,
        maximum=1000.0,
        live=True,
    )
    # Named size, not radius: the radius in pixels it replaces stays unread in older files.
    bloom_size: float = param(
        0.08,
        "Bloom Size",
        "Radius of the widest glow, as a fraction of the image height",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    bloom_strength: float = param(
        3.0, "Bloom Strength", "How much glow is added", minimum=0.0, maximum=100.0, live=True
    )
    cel: bool = param(
        False,
        "Cel Shading",
        "Black outlines where edges are found, toon bands in the lit colour",
        live=True,
    )
    cel_bands: int = param(
        4,
        "Toon Bands",
        "Bands of the lit colour's brightness (0: the colours as rendered)",
        minimum=0,
        maximum=32,
        live=True,
    )
    edges: bool = param(False, "Edge Detection", "Show only the edges: a line drawing", live=True)
    edge_style: str = param(
        "lines",
        "Edge Style",
        "Lines: the seed's colour edges scaled by the gain plus the depth, normal and object "
        "edges of the render passes; Seed: the seed's colour edges alone",
        choices=EDGE_STYLES,
        live=True,
    )
    edge_range: int = param(
        1,
        "Edge Range",
        "Distance in pixels to the compared neighbours (edges and cel shading)",
        minimum=1,
        maximum=16,
        live=True,
    )
    edge_threshold: float = param(
        0.1,
        "Edge Threshold",
        "Smallest intensity difference that counts as an edge (edges and cel shading)",
        minimum=0.0,
        maximum=10.0,
        live=True,
    )
    edge_gain: float = param(
        4.0,
        "Edge Gain",
        "Scale of the colour edges, so the strongest are bright (Lines style)",
        minimum=0.0,
        maximum=100.0,
        live=True,
    )
    edge_depth_weight: float = param(
        1.0,
        "Depth Edges",
        "Weight of the silhouettes and creases found in the depth pass (Lines style)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    edge_normal_weight: float = param(
        0.6,
        "Normal Edges",
        "Weight of the ridges and corners found in the normal pass (Lines style)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    edge_object_weight: float = param(
        1.0,
        "Object Edges",
        "Weight of the outlines between objects (object index pass: coast, trees, sky)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    edge_tint: str = param(
        "WHITE",
        "Edge Tint",
        "Colour of the edges of the edge effect (the seed's figure draws them blue)",
        choices=EDGE_TINTS,
        live=True,
    )
    greyscale: bool = param(False, "Greyscale", "Luma greyscale", live=True)
    sepia: bool = param(False, "Sepia", "Greyscale plus a warm sepia tint", live=True)
    sepia_gamma: float = param(
        2.2,
        "Sepia Gamma",
        "Gamma in which the seed's sepia offset is added (1: linear light, the seed's literal "
        "form, which lifts the shadows to a milky brown)",
        minimum=0.1,
        maximum=10.0,
        live=True,
    )
    grey_weights: str = param(
        "BT601",
        "Luma Weights",
        "Weights of greyscale and sepia",
        choices=GREY_CHOICES,
        live=True,
    )
    motion_blur: str = param(
        "off",
        "Motion Blur",
        "Off, the engine's shutter blur, or the seed's trail of earlier frames",
        choices=MOTION_BLUR_MODES,
        live=True,
        cli="motion-blur",
    )
    shutter: float = param(
        0.5,
        "Shutter",
        "Shutter time in frames (shutter motion blur)",
        minimum=0.01,
        maximum=2.0,
        live=True,
    )
    trail_length: int = param(
        4,
        "Trail Frames",
        "Frames blended by the trail, the current one included (weights 1, 1/2, 1/4 ...)",
        minimum=2,
        maximum=8,
        live=True,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


@dataclasses.dataclass(frozen=True)
class MinimapParams:
    """The top-down inset of the island with a camera marker (seed figure 1e)."""

    enabled: bool = param(
        False,
        "Minimap",
        "Inset a top-down view of the island with the camera's position and heading",
        live=True,
        cli="minimap",
    )
    size: float = param(
        0.28,
        "Size",
        "Inset size as a fraction of the render's width and height",
        minimum=0.05,
        maximum=0.9,
        live=True,
    )
    corner: str = param(
        "TOP_RIGHT",
        "Corner",
        "Corner of the render that holds the inset",
        choices=MINIMAP_CORNERS,
        live=True,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


EFFECT_TOGGLES = ("blur", "bloom", "cel", "edges", "greyscale", "sepia")
"""The on/off effects of :class:`EffectsParams`, in chain order (``--effects`` names)."""

EFFECT_ORDER = ("rain", "trail", *EFFECT_TOGGLES, "minimap")
"""Every stage of the compositor chain, in the order it is applied (module docstring)."""


def parse_effects_list(text: str) -> dict[str, bool]:
    """``--effects`` text to effect toggles: ``"bloom,sepia"`` turns exactly those on.

    Parameters
    ----------
    text:
        Comma-separated effect names from :data:`EFFECT_TOGGLES`, or ``"none"``.
        ``"grayscale"`` and ``"edge"``/``"cel-shading"`` are accepted as spellings.

    Returns
    -------
    dict
        Every toggle name → bool (unlisted ones False).

    Raises
    ------
    ValueError
        Naming the unknown effect and the allowed names.
    """
    aliases = {"grayscale": "greyscale", "edge": "edges", "cel-shading": "cel", "gaussian": "blur"}
    names = [n.strip().lower() for n in text.split(",") if n.strip()]
    if names == ["none"]:
        return {name: False for name in EFFECT_TOGGLES}
    if not names:
        raise ValueError("--effects '': give effect names, or none")
    chosen = set()
    for name in names:
        name = aliases.get(name, name)
        if name not in EFFECT_TOGGLES:
            allowed = ", ".join(EFFECT_TOGGLES)
            raise ValueError(f"--effects: unknown effect {name!r} (allowed: {allowed}, none)")
        chosen.add(name)
    return {name: name in chosen for name in EFFECT_TOGGLES}


PASS_EFFECTS = ("cel", "edges")
"""Effects that read the depth, normal and object index passes of the render."""


def effect_inputs(effects: EffectsParams, grey_weights: tuple[float, float, float]) -> dict:
    """The input values of each effect's compositor group, from the settings.

    Parameters
    ----------
    effects:
        The settings.
    grey_weights:
        The luma weights of ``effects.grey_weights`` (red, green, blue).

    Returns
    -------
    dict
        Effect name -> {group input name: value}.
    """
    seed_edges = effects.edge_style == "seed"
    edges = {
        "Range": float(effects.edge_range),
        "Threshold": effects.edge_threshold,
        # The seed's operator alone is the Lines style with gain 1 and no pass edges.
        "Gain": 1.0 if seed_edges else effects.edge_gain,
        "Depth Weight": 0.0 if seed_edges else effects.edge_depth_weight,
        "Normal Weight": 0.0 if seed_edges else effects.edge_normal_weight,
        "Object Weight": 0.0 if seed_edges else effects.edge_object_weight,
    }
    grey = dict(zip(("Red Weight", "Green Weight", "Blue Weight"), grey_weights, strict=True))
    return {
        "blur": {"Range": effects.blur_range},
        "bloom": {
            "Cutoff": effects.bloom_cutoff,
            "Radius": effects.bloom_size,
            "Strength": effects.bloom_strength,
            "Seed Literal": 1.0 if effects.bloom_style == "seed" else 0.0,
        },
        "cel": {
            **edges,
            "Toon": 1.0 if effects.cel_bands >= 1 else 0.0,
            "Toon Steps": float(max(effects.cel_bands, 1)),
            "Seed Literal": 1.0 if seed_edges else 0.0,
        },
        "edges": {**edges, "Tint": EDGE_TINT_COLOURS[effects.edge_tint]},
        "greyscale": grey,
        "sepia": {**grey, "Gamma": effects.sepia_gamma},
    }


def enabled_effects(effects: EffectsParams) -> list[str]:
    """The toggled-on effects of ``effects``, in chain order."""
    return [name for name in EFFECT_TOGGLES if getattr(effects, name)]


def trail_mix_factors(n: int) -> list[float]:
    """Mix factors that blend ``n`` frames with the trail weights, oldest first.

    The trail is built as a chain of mixes starting from the oldest frame:
    ``acc = f[n-1]``; then for age ``k = n-2 .. 0``: ``acc = mix(acc, f[k], t[k])``.
    With ``t[k] = w_k / sum_{j >= k} w_j`` the result is exactly
    ``sum_k w_k f[k]`` with the normalised weights of
    :func:`chance_island_addon.core.effects.trail_weights`. For halving weights that
    is ``t[k] = 1 / (2 (1 - 0.5 ** (n - k)))``.

    Parameters
    ----------
    n:
        Number of frames available (current one included), >= 1.

    Returns
    -------
    list of float
        ``t[0] .. t[n-1]`` indexed by age; ``t[n-1]`` is 1 (the oldest frame replaces
        whatever older input the chain starts with).
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n = {n!r}: must be a whole number >= 1")
    return [1.0 / (2.0 * (1.0 - 0.5 ** (n - k))) for k in range(int(n))]


def inset_layout(size: float, corner: str, margin: float = 0.02) -> tuple[float, float]:
    """Centre of the minimap inset relative to the image centre, in image fractions.

    Parameters
    ----------
    size:
        Inset width and height as fractions of the image's width and height.
    corner:
        One of :data:`MINIMAP_CORNERS`.
    margin:
        Gap between the inset and the image border, as a fraction.

    Returns
    -------
    (x, y)
        Offsets in [-0.5, 0.5]: multiply by width/height for pixels (+y is up).
    """
    ids = [c[0] for c in MINIMAP_CORNERS]
    if corner not in ids:
        raise ValueError(f"corner = {corner!r}: allowed values are {', '.join(ids)}")
    d = 0.5 - size / 2.0 - margin
    sx = 1.0 if corner.endswith("RIGHT") else -1.0
    sy = 1.0 if corner.startswith("TOP") else -1.0
    return sx * d, sy * d
