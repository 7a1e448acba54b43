"""Sea surface settings and the wave model shared by the geometry nodes and the tests.

The sea is a grid displaced by a sum of travelling sine waves (several directions), made
in geometry nodes from the scene time, so it animates with no driver at all. Two
tileable normal maps (:mod:`.normalmap`) scroll in different directions over it and
are mixed 70 % / 30 % (seed 4.2).

Wave ``i`` has a direction ``(cos a_i, sin a_i)``, a wavelength ``L_i`` (metres), an
amplitude ``A_i`` (a share of ``wave_height``) and moves at ``wave_speed`` metres per
second times a per-wave factor::

    z(x, y, t) = sum_i A_i * sin(k_i * (d_i . (x, y)) - k_i * c_i * t + p_i),  k_i = 2 pi / L_i
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .params import param, validate_fields

__all__ = [
    "WaterParams",
    "WAVES",
    "NORMAL_SCROLL",
    "FAR_SEA",
    "wave_height_at",
    "far_sea_rings",
]

FAR_SEA = 1000.0
"""Radius of the far-field sea in map extents.

A flat sea seen from a height ``h`` ends ``atan(h / R)`` below the horizon: at
``R = 1000`` extents (1000 km for a 1 km map) a camera 400 m up sees its edge 0.023 deg
below the horizon, under a pixel of a 1080-row 35 mm frame (0.03 deg per row), so no band
of empty world separates the sea from the sky."""

# (direction in degrees, wavelength in metres, share of wave_height, speed factor, phase)
WAVES: tuple[tuple[float, float, float, float, float], ...] = (
    (20.0, 90.0, 0.55, 1.0, 0.0),
    (-35.0, 57.0, 0.3, 0.8, 1.3),
    (110.0, 41.0, 0.15, 0.6, 2.1),
)
"""Three wave trains from different directions (their shares sum to 1)."""

NORMAL_SCROLL: tuple[tuple[float, tuple[float, float]], ...] = (
    (23.0, (0.8, 0.6)),
    (37.0, (-0.45, 0.89)),
)
"""The two water normal maps: (tile size in metres, scroll direction), mixed 70 % / 30 %."""


@dataclasses.dataclass(frozen=True)
class WaterParams:
    """The sea: waves, normal maps, colours. All but ``resolution`` apply live."""

    enabled: bool = param(True, "Water", "Build the animated sea surface")
    resolution: int = param(
        256,
        "Resolution",
        "Grid vertices per side of the sea mesh (waves need a few per wavelength)",
        minimum=8,
        maximum=2048,
        soft_max=512,
    )
    wave_height: float = param(
        0.8,
        "Wave Height",
        "Crest-to-mean height of the combined waves in metres",
        unit="LENGTH",
        minimum=0.0,
        maximum=20.0,
        live=True,
    )
    wave_speed: float = param(
        6.0,
        "Wave Speed",
        "How fast the waves travel, metres per second",
        minimum=0.0,
        maximum=100.0,
        live=True,
    )
    normal_strength: float = param(
        0.6,
        "Normal Strength",
        "Strength of the two scrolling normal maps (ripples)",
        minimum=0.0,
        maximum=5.0,
        live=True,
    )
    ripple_speed: float = param(
        0.6,
        "Ripple Speed",
        "How fast the normal maps scroll, metres per second",
        minimum=0.0,
        maximum=50.0,
        live=True,
    )
    deep_r: float = param(
        0.005, "Deep Colour R", "Colour of deep water (red)", minimum=0.0, maximum=1.0, live=True
    )
    deep_g: float = param(
        0.04, "Deep Colour G", "Colour of deep water (green)", minimum=0.0, maximum=1.0, live=True
    )
    deep_b: float = param(
        0.09, "Deep Colour B", "Colour of deep water (blue)", minimum=0.0, maximum=1.0, live=True
    )
    shallow_r: float = param(
        0.05,
        "Shallow Colour R",
        "Colour of shallow water (red)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    shallow_g: float = param(
        0.35,
        "Shallow Colour G",
        "Colour of shallow water (green)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    shallow_b: float = param(
        0.33,
        "Shallow Colour B",
        "Colour of shallow water (blue)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    shallow_depth: float = param(
        6.0,
        "Shallow Depth",
        "Water depth (m) over which the colour goes from shallow to deep",
        unit="LENGTH",
        minimum=0.01,
        maximum=200.0,
        live=True,
    )

    foam: float = param(
        0.8,
        "Foam",
        "Strength of the foam where the sea meets the shore (0: none)",
        minimum=0.0,
        maximum=1.0,
        live=True,
    )
    foam_depth: float = param(
        0.6,
        "Foam Depth",
        "Water depth (m) up to which the shore foam reaches",
        unit="LENGTH",
        minimum=0.01,
        maximum=20.0,
        live=True,
    )

    def __post_init__(self) -> None:
        validate_fields(self)

    @property
    def deep_colour(self) -> tuple[float, float, float]:
        """Linear RGB of deep water."""
        return (self.deep_r, self.deep_g, self.deep_b)

    @property
    def shallow_colour(self) -> tuple[float, float, float]:
        """Linear RGB of shallow water."""
        return (self.shallow_r, self.shallow_g, self.shallow_b)


def wave_height_at(
    x: np.ndarray, y: np.ndarray, seconds: float, wave_height: float, wave_speed: float
) -> np.ndarray:
    """Reference sea height (metres) at positions and time, the sum in the module doc.

    Parameters
    ----------
    x, y:
        World positions in metres (broadcast together).
    seconds:
        Scene time in seconds.
    wave_height, wave_speed:
        As in :class:`WaterParams`.
    """
    z = np.zeros(np.broadcast(np.asarray(x), np.asarray(y)).shape)
    for angle, length, share, speed, phase in WAVES:
        a = math.radians(angle)
        k = 2.0 * math.pi / length
        along = np.cos(a) * np.asarray(x) + np.sin(a) * np.asarray(y)
        z = z + share * wave_height * np.sin(k * along - k * speed * wave_speed * seconds + phase)
    return z


def far_sea_rings(
    half_width: float, radius: float, segments: int = 64, rings: int = 8
) -> tuple[np.ndarray, np.ndarray]:
    """A flat annulus from the square sea grid's border out to a circle of ``radius``.

    Loop 0 runs along the square of half-width ``half_width`` (so it meets the grid's
    border exactly: ``segments`` is a multiple of 8, so the corners are vertices); loops
    1 .. ``rings - 1`` are circles whose radii grow geometrically to ``radius``, so a few
    hundred vertices reach the horizon (the waves there are far below a pixel).

    Returns
    -------
    (vertices, quads)
        ``(segments * rings, 3)`` float positions (z = 0) and ``(segments * (rings - 1),
        4)`` vertex indices, counter-clockwise seen from above.
    """
    if segments % 8:
        raise ValueError(f"segments = {segments}: must be a multiple of 8 (square corners)")
    if radius <= half_width * math.sqrt(2.0) * 1.05:
        raise ValueError(f"radius {radius} must clear the grid's corners ({half_width} * sqrt 2)")
    theta = np.arange(segments) * (2.0 * np.pi / segments)
    c, s = np.cos(theta), np.sin(theta)
    square = half_width / np.maximum(np.abs(c), np.abs(s))
    # Circles from just outside the square's corners to the far radius, geometrically.
    first = half_width * math.sqrt(2.0) * 1.05
    radii = first * (radius / first) ** np.linspace(0.0, 1.0, rings - 1)
    r = np.vstack([square[None], np.repeat(radii[:, None], segments, axis=1)])
    verts = np.stack([r * c, r * s, np.zeros_like(r)], axis=-1).reshape(-1, 3)
    j = np.arange(segments)
    quads = []
    for k in range(rings - 1):
        a, b = k * segments + j, k * segments + (j + 1) % segments
        quads.append(np.stack([a, a + segments, b + segments, b], axis=-1))
    return verts, np.concatenate(quads)
