"""Rain settings (seed 4.7) and the reference of the plain (undistorted) rain mode.

The drops are built by the geometry-nodes group of ``node_groups/ci_rain_drops.json``
(streaks turned into camera-facing quads, falling over time in a box around the
active camera), rendered in their own view layer, then combined with the scene in the
compositor (``node_groups/ci_rain_combine.json``): the "distort" mode is the seed's
post-processing, :func:`chance_island_addon.core.effects.rain_displace`; the "plain"
mode, for comparison, lays the drops over the scene as light streaks
(:func:`rain_plain`).

Rain is also the weather (issue 12): with rain on, the sky turns overcast (grey, the
stars and moon hidden), the sun is dimmed behind the clouds and the terrain is wet
(darker albedo, lower roughness). :func:`weather_of` gives those amounts from the
settings, :func:`overcast_sky`, :func:`sun_through_clouds` and :func:`wet_surface` are
the reference of what the world and terrain node specs do with them.

Streaks stay visible at every resolution: a drop is never drawn narrower than
``min_pixels`` pixels (nor shorter than :data:`LENGTH_PIXELS` times that), measured at
its distance from the camera (:func:`drop_scale`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .params import param, validate_fields

__all__ = [
    "RainParams",
    "RAIN_MODES",
    "Weather",
    "rain_plain",
    "drop_count",
    "drop_scale",
    "pixel_tangent",
    "weather_of",
    "overcast_sky",
    "clear_share",
    "sun_through_clouds",
    "wet_surface",
]

RAIN_MODES = (
    ("distort", "Distorted", "The seed's post-processing: the scene shifted up and darkened"),
    ("plain", "Plain", "Drops drawn over the scene as light streaks, no distortion"),
)


@dataclasses.dataclass(frozen=True)
class RainParams:
    """Rain drops around the camera and their compositing (all live)."""

    enabled: bool = param(
        False, "Rain", "Render rain (an extra view layer)", live=True, cli="rain"
    )
    intensity: float = param(
        0.5,
        "Intensity",
        "How hard it rains: the fraction of the maximum number of drops",
        minimum=0.0,
        maximum=1.0,
        live=True,
        cli="rain-intensity",
    )
    max_drops: int = param(
        6000,
        "Max Drops",
        "Number of drops at intensity 1",
        minimum=1,
        maximum=200000,
        live=True,
    )
    speed: float = param(
        9.0, "Speed", "Falling speed", unit="VELOCITY", minimum=0.0, maximum=100.0, live=True
    )
    radius: float = param(
        12.0,
        "Radius",
        "Half size of the box of rain around the camera",
        unit="LENGTH",
        minimum=0.5,
        maximum=1000.0,
        live=True,
    )
    drop_length: float = param(
        0.35,
        "Drop Length",
        "Length of a streak",
        unit="LENGTH",
        minimum=0.001,
        maximum=100.0,
        live=True,
    )
    drop_width: float = param(
        0.012,
        "Drop Width",
        "Width of a streak",
        unit="LENGTH",
        minimum=0.0001,
        maximum=10.0,
        live=True,
    )
    cull: bool = param(
        True,
        "Cull Drops",
        "Generate only the drops inside the camera's view (widened by Cull Margin)",
        live=True,
    )
    cull_margin: float = param(
        0.15,
        "Cull Margin",
        "How much wider than the camera's view the kept drops reach (fraction of the view)",
        minimum=0.0,
        maximum=10.0,
        live=True,
    )
    mode: str = param(
        "distort", "Mode", "How drops are combined with the scene", choices=RAIN_MODES, live=True
    )
    shift: float = param(
        0.03,
        "Distortion",
        "Upward shift of the scene at full drop strength, in image heights (seed: 0.03)",
        minimum=-1.0,
        maximum=1.0,
        live=True,
    )
    darken: float = param(
        0.3,
        "Darken",
        "How much drops darken the scene (distorted mode)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    opacity: float = param(
        0.6,
        "Opacity",
        "Opacity of the light streaks (plain mode)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )

    min_pixels: float = param(
        1.2,
        "Min Width (px)",
        "Narrowest a streak is drawn, in pixels at its distance (keeps rain visible at "
        "low resolutions)",
        minimum=0.0,
        maximum=20.0,
        live=True,
    )
    overcast: float = param(
        0.85,
        "Overcast",
        "How grey the sky turns while it rains (hides the sun, stars and moon)",
        minimum=0.0,
        maximum=1.0,
        live=True,
        cli="rain-overcast",
    )
    wetness: float = param(
        0.8,
        "Wetness",
        "How wet the terrain gets while it rains (darker and glossier)",
        minimum=0.0,
        maximum=1.0,
        live=True,
        cli="rain-wetness",
    )

    def __post_init__(self) -> None:
        validate_fields(self)


LENGTH_PIXELS = 8.0
"""A streak is at least this many times ``min_pixels`` long."""
SUN_HIDDEN = 0.9
"""Share of the sun light the clouds take at overcast 1."""
OVERCAST_TINT = (0.86, 0.9, 0.97)
"""Colour of the overcast sky relative to its grey level (a cool grey)."""
OVERCAST_LEVEL = (0.35, 0.9)
"""Grey level of the overcast sky: ``0.35 * luminance(sky here) + 0.9 * luminance(zenith)``
(the clouds even out the sky: the bright glow round the sun is mostly gone)."""
CLOUDS_HIDE = 0.6
"""Overcast amount from which the stars and the moon are hidden (linearly fading before)."""
WET_ALBEDO = 0.45
"""Albedo factor of fully wet ground (wet soil and sand reflect about half)."""
WET_ROUGHNESS = 0.3
"""Roughness of fully wet ground (a water film: glossy)."""


@dataclasses.dataclass(frozen=True)
class Weather:
    """What the weather does to the scene (0: clear and dry)."""

    overcast: float = 0.0
    wetness: float = 0.0


def weather_of(rain: RainParams) -> Weather:
    """The weather the rain settings make: clear and dry while rain is off."""
    if not rain.enabled:
        return Weather()
    return Weather(overcast=rain.overcast, wetness=rain.wetness)


def sun_through_clouds(overcast: float | np.ndarray) -> np.ndarray:
    """Factor on the sun's strength under an overcast amount: ``1 - SUN_HIDDEN * o``."""
    return 1.0 - SUN_HIDDEN * np.asarray(overcast, float)


def clear_share(overcast: float | np.ndarray) -> np.ndarray:
    """How much of the stars and the moon shows through clouds: 1 clear, 0 from CLOUDS_HIDE."""
    return np.clip(1.0 - np.asarray(overcast, float) / CLOUDS_HIDE, 0.0, 1.0)


def overcast_sky(sky_rgb: np.ndarray, zenith_rgb: np.ndarray, overcast: float) -> np.ndarray:
    """The sky's colour under clouds (reference of the ``CI Sky`` world's overcast nodes).

    ``grey = 0.35 * Y(sky) + 0.9 * Y(zenith)`` (Y the Rec. 709 luminance Blender's RGB to
    BW node uses), ``out = mix(sky, grey * OVERCAST_TINT, overcast)``.

    Parameters
    ----------
    sky_rgb:
        ``(..., 3)`` clear-sky colour in each direction.
    zenith_rgb:
        ``(3,)`` clear-sky colour straight up.
    overcast:
        0 clear, 1 fully overcast.
    """
    sky_rgb = np.asarray(sky_rgb, float)
    lum = np.array([0.2126, 0.7152, 0.0722])
    grey = OVERCAST_LEVEL[0] * (sky_rgb @ lum) + OVERCAST_LEVEL[1] * float(
        np.asarray(zenith_rgb, float) @ lum
    )
    cloud = grey[..., None] * np.asarray(OVERCAST_TINT)
    return sky_rgb + (cloud - sky_rgb) * overcast


def wet_surface(
    albedo: np.ndarray, roughness: np.ndarray, wetness: float
) -> tuple[np.ndarray, np.ndarray]:
    """Wet ground: ``albedo * (1 - (1 - WET_ALBEDO) w)``, roughness towards WET_ROUGHNESS.

    The reference of the terrain material's Wetness nodes (``ci_terrain.json``).
    """
    a = np.asarray(albedo, float) * (1.0 - (1.0 - WET_ALBEDO) * wetness)
    r = np.asarray(roughness, float)
    return a, r + (WET_ROUGHNESS - r) * wetness


def pixel_tangent(tan_half_x: float, resolution_x: int) -> float:
    """Tangent of the angle one pixel covers at the image centre: ``2 tan(fov/2) / width``."""
    return 2.0 * tan_half_x / max(int(resolution_x), 1)


def drop_scale(
    distance: np.ndarray, rain: RainParams, pixel_tan: float
) -> tuple[np.ndarray, np.ndarray]:
    """Width and length scale of each drop's quad (the ``CI Rain Drops`` group).

    A drop at ``distance`` covers ``pixel_tan * distance`` metres per pixel, so its width
    is widened to ``min_pixels`` of them and its length to ``LENGTH_PIXELS`` times that,
    never narrowed: ``sx = max(1, min_pixels * pixel_tan * d / drop_width)``.
    """
    px = np.asarray(distance, float) * pixel_tan * rain.min_pixels
    sx = np.maximum(1.0, px / rain.drop_width)
    sy = np.maximum(1.0, px * LENGTH_PIXELS / rain.drop_length)
    return sx, sy


RAIN_COLOUR = (0.85, 0.9, 1.0)
"""Colour of the streaks in the plain mode."""


def drop_count(rain: RainParams) -> int:
    """Number of drops: ``round(intensity * max_drops)``."""
    return int(round(rain.intensity * rain.max_drops))


def rain_plain(
    scene_img: np.ndarray,
    rain_intensity: np.ndarray,
    opacity: float = 0.6,
    colour: tuple[float, float, float] = RAIN_COLOUR,
) -> np.ndarray:
    """Plain rain: ``out = mix(scene, colour, opacity * r)`` per pixel, alpha kept.

    Parameters
    ----------
    scene_img:
        ``(H, W, 3|4)``.
    rain_intensity:
        ``(H, W)`` drop strength in [0, 1].
    opacity:
        Streak opacity at strength 1.
    colour:
        Streak colour.
    """
    a = np.array(scene_img, dtype=float, copy=True)
    t = (opacity * np.asarray(rain_intensity, dtype=float))[..., None]
    a[..., :3] = a[..., :3] * (1.0 - t) + np.asarray(colour) * t
    return a
