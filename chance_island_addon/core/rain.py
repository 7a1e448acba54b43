"""Rain settings (seed 4.7) and the reference of the plain (undistorted) rain mode.

The drops are built by the geometry-nodes group of ``node_groups/ci_rain_drops.json``
(streaks turned into camera-facing quads, falling over time in a box around the
active camera), rendered in their own view layer, then combined with the scene in the
compositor (``node_groups/ci_rain_combine.json``): the "distort" mode is the seed's
post-processing, :func:`chance_island_addon.core.effects.rain_displace`; the "plain"
mode, for comparison, lays the drops over the scene as light streaks
(:func:`rain_plain`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .params import param, validate_fields

__all__ = ["RainParams", "RAIN_MODES", "rain_plain", "drop_count"]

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

    def __post_init__(self) -> None:
        validate_fields(self)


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
