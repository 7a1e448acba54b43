"""Lighting settings: which shading model renders the island, and the Blinn-Phong terms.

``shading_model`` picks, live, between EEVEE's own lights and BSDFs (``PBR``, shadows on)
and the seed's Blinn-Phong equations 1-6 (:mod:`.lighting`) evaluated per pixel
(``PHONG``) or per vertex and interpolated (``GOURAUD``). The Phong terms below are the
material and light constants those equations use.
"""

from __future__ import annotations

import dataclasses
import math

from .params import param, validate_fields

__all__ = [
    "LightingParams",
    "SHADING_MODELS",
    "SHADING_INDEX",
    "AMBIENT_SOURCES",
    "light_scale",
]

SHADING_MODELS = (
    ("PBR", "PBR", "EEVEE's own lights, BSDFs and shadows (beauty render)"),
    ("PHONG", "Phong", "The seed's Blinn-Phong equations per pixel"),
    ("GOURAUD", "Gouraud", "The seed's Blinn-Phong equations per vertex, interpolated"),
)
AMBIENT_SOURCES = (
    ("SKY", "Sky", "The constant ambient plus the sky's fill at this hour (colour and strength)"),
    ("CONSTANT", "Constant", "The seed's eq. 6 as written: only the constant grey ambient"),
)
SHADING_INDEX = {ident: i for i, (ident, _, _) in enumerate(SHADING_MODELS)}
"""Model identifier → the value of the materials' shading switch."""


@dataclasses.dataclass(frozen=True)
class LightingParams:
    """Shading model, the extra point and spot lights, and the Phong constants."""

    shading_model: str = param(
        "PBR",
        "Shading Model",
        "How the island is lit: PBR, Phong (per pixel) or Gouraud (per vertex)",
        choices=SHADING_MODELS,
        live=True,
        cli="shading",
    )
    point_light: float = param(
        3000.0,
        "Point Light",
        "Power of the warm point light over the island (W, 0: off)",
        minimum=0.0,
        maximum=1e7,
        live=True,
    )
    spot_light: float = param(
        30000.0,
        "Spot Light",
        "Power of the spot light shining down on the island (W, 0: off)",
        minimum=0.0,
        maximum=1e8,
        live=True,
    )
    spot_size: float = param(
        math.radians(40.0),
        "Spot Size",
        "Full cone angle of the spot light",
        unit="ROTATION",
        minimum=math.radians(1.0),
        maximum=math.radians(180.0),
        live=True,
    )
    ambient: float = param(
        0.03,
        "Ambient",
        "Constant ambient light of the Phong and Gouraud models (seed eq. 6)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    ambient_source: str = param(
        "SKY",
        "Ambient Source",
        "Ambient light of the Phong and Gouraud models: the sky's fill at this hour "
        "(a golden sun under a blue sky), or the seed's constant alone",
        choices=AMBIENT_SOURCES,
        live=True,
    )
    shininess: float = param(
        40.0,
        "Shininess",
        "Blinn-Phong exponent of the terrain (seed eq. 4); the water uses 8x",
        minimum=1.0,
        maximum=2000.0,
        live=True,
    )
    # 0.04, a dielectric's reflectance at normal incidence (matte ground): at 0.25 every
    # small ridge facing the half vector caught the sun in white streaks (11 % of the
    # noon upland, seed 7 at 512², over the PBR render's 99th percentile; 0.4 % at 0.04).
    specular: float = param(
        0.04,
        "Specular",
        "Specular colour (grey level) of the terrain (the seed's scenes: 0.25); the water uses 1",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    surface_detail: float = param(
        1.0,
        "Surface Detail",
        "Close-up terrain detail (rock strata and cracks, grain) as bump and shading; "
        "0 turns it off",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


def light_scale(kind: str) -> float:
    """Factor from a Blender light's strength to ``light_c`` in the Phong equations.

    A sun of strength ``S`` (W/m²) gives ``S / pi`` (the radiance a white Lambert surface
    reflects, so PHONG and PBR have similar brightness). A point or spot light of power
    ``P`` (W) gives ``P / (4 pi^2)`` at 1 m, falling off with ``1 / d^2`` (Blender's
    convention for point lights).

    Parameters
    ----------
    kind:
        ``"SUN"``, ``"POINT"`` or ``"SPOT"``.
    """
    if kind == "SUN":
        return 1.0 / math.pi
    if kind in ("POINT", "SPOT"):
        return 1.0 / (4.0 * math.pi**2)
    raise ValueError(f"kind = {kind!r}: expected SUN, POINT or SPOT")
