"""Sky and day-night cycle: where the sun is at a time of day, and what light it gives.

Pure functions of the time of day ``t`` (hours, 0-24), used three ways:

- evaluated here in numpy (tests, and the scene builder's starting values);
- written out as Blender *simple-expression* driver strings by :func:`driver_expressions`,
  so a saved .blend animates the day with no Python and no auto-run;
- the two agree because both come from the same coefficients (:func:`_coefficients`), and
  a test evaluates the drivers in Blender against these functions.

Model
-----
The sun moves on the celestial circle of a fixed declination ``delta`` seen from a
latitude ``phi`` (the standard horizontal-coordinates formulae), with the hour angle
``H = (t - 12) * 15 deg``. World axes: +X east, +Y north, +Z up (the island's camera
looks north). The unit vector from the ground towards the sun is::

    east  = -cos(delta) sin(H)
    north =  cos(phi) sin(delta) - sin(phi) cos(delta) cos(H)
    up    =  sin(phi) sin(delta) + cos(phi) cos(delta) cos(H)

so the sun rises in the east, culminates in the south at noon (northern latitudes) and
sets in the west. Over an animation the time is
``t = time_of_day + 24 * (frame - frame_start) / day_length``.

The whole path is turned by ``sun_heading`` about the vertical (where the island's
"north" is relative to +Y), which lets a sunset come from behind the camera.

Sun light: strength ``sun_strength * smoothstep(0, 5 deg, elevation)`` (zero below the
horizon: no direct sunlight at night), colour from white towards orange-red as the sun
gets low (the longer path through the air removes blue first). Moon light: the opposite
direction, strength ``moon_strength * smoothstep(0, 8 deg, -elevation)``, bluish. The night
factor ``smoothstep(0, 6 deg, -elevation)`` fades the stars in.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .params import param, validate_fields
from .rain import SUN_HIDDEN, sun_through_clouds
from .raster import smoothstep

__all__ = [
    "SkyParams",
    "SKY_TYPES",
    "time_at_frame",
    "sun_vector",
    "sun_elevation",
    "sun_azimuth",
    "sun_strength",
    "sun_colour",
    "moon_strength",
    "moon_vector",
    "moon_disc_range",
    "night_factor",
    "twilight_factor",
    "lamp_factor",
    "sun_euler",
    "driver_expressions",
    "hour_for_elevation",
    "exposure",
    "sky_fill",
]

SKY_TYPES = (
    ("MULTIPLE_SCATTERING", "Multiple Scattering", "Physical sky with multiple scattering"),
    ("SINGLE_SCATTERING", "Single Scattering", "Physical sky with single scattering (faster)"),
)
DECLINATION = math.radians(15.0)
"""Declination of the sun (a late-spring day): fixed, the cycle is one day."""
SUN_FADE = math.radians(5.0)
MOON_FADE = math.radians(8.0)
NIGHT_FADE = math.radians(6.0)
WARM_RANGE = math.radians(35.0)
TWILIGHT = (math.radians(1.0), math.radians(7.0), math.radians(16.0))
"""Blue hour: the twilight glow rises as the sun goes 0-1 deg below the horizon, holds,
and fades out between 7 and 16 deg below (nautical to astronomical twilight)."""
MAX_EXPRESSION = 255
"""Longest driver expression Blender keeps (``ChannelDriver.expression`` is 256 bytes)."""
MOON_RADIUS = math.radians(0.25)
"""Angular radius of the moon's disc at the default :attr:`SkyParams.moon_size` (the real
moon: 0.5 deg across)."""
MOON_BRIGHTNESS = 4.0
"""Emission of the moon's disc at night (above the sky: a bright disc under AgX)."""
OVERCAST_VARIABLE = "overcast"
"""Driver variable of the sun's energy: the world's overcast amount (rain, core.rain)."""
LAMP_DAY = 0.05
"""Share of their night power the hierarchy's lamps keep by day (they are lit, not off)."""
LAMP_ON = (math.radians(-4.0), math.radians(6.0))
"""Lamps come up as the sun sinks from 4 deg above the horizon to 6 deg below it."""
SKY_FILL = (
    (0.1398452, 0.1526349),
    (0.2142814, 0.3019416),
    (0.3419821, 0.5815084),
)
"""Per channel (r, g, b), ``(a, b)`` of the sky's fill ``(a + b sin(elevation))``: the
radiance a white upward Lambert surface reflects under the island's sky alone (no sun
lamp), at :data:`SKY_FILL_STRENGTH`. Fitted (within 4 %) to Cycles renders of that surface
under the Multiple Scattering sky from 1.4 deg below to 65 deg above the horizon."""
SKY_FILL_FADE = (-0.15, 0.25)
"""Sines of the sun's elevation over which the fill rises from nothing (deep dusk)."""
SKY_FILL_STRENGTH = 0.1
"""The sky strength :data:`SKY_FILL` was measured at (the default)."""
# Sun colour at the horizon and the change towards white as the sun climbs (linear RGB).
_SUN_LOW = (1.0, 0.42, 0.13)
_SUN_HIGH = (1.0, 0.96, 0.9)
MOON_COLOUR = (0.55, 0.65, 1.0)
VIEW_TRANSFORM = "AgX"
LOOK = "AgX - Punchy"
"""Colour management of the island's scene, one setting for every hour: AgX keeps the
bright sun and the dark night in range; its Punchy look restores the saturation AgX
takes from skies (a golden horizon read pale, a noon sky white, without it)."""
EXPOSURE = 0.0
"""Exposure (stops) with the sun high: the noon land reads at AgX's own exposure."""
EXPOSURE_LOW = 0.6
"""Exposure with the sun near the horizon (golden and blue hour): its light is a few
times weaker than at noon, and at 0 the lit land of the default golden-hour shot read at
a median luma of 0.11 (0.17 with this; a full stop, 0.21, also lifted the dry golden sky
into AgX's shoulder, so rain greyed it less than issue 12 measured)."""
EXPOSURE_NIGHT = 0.0
"""Exposure by night: AgX's own, the night stays night (the moonlit land at 0.01)."""
EXPOSURE_SUN = (0.14, 0.64)
"""Sines of the sun's elevation (8 to 40 degrees) over which the exposure goes from
:data:`EXPOSURE_LOW` to :data:`EXPOSURE` as the sun climbs."""
EXPOSURE_DUSK = (-0.2, -0.035)
"""... and (-11.5 to -2 degrees) from :data:`EXPOSURE_NIGHT` to :data:`EXPOSURE_LOW` as it
comes up to the horizon. Short numbers: the driver's expression has 255 characters."""


@dataclasses.dataclass(frozen=True)
class SkyParams:
    """Sky, sun, moon and the day-night cycle. All settings apply live."""

    time_of_day: float = param(
        18.4,
        "Time of Day",
        "Hour of the day at the first frame (0-24; 12 is noon, 18.4 golden hour)",
        minimum=0.0,
        maximum=24.0,
        live=True,
        cli="time-of-day",
    )
    day_length: int = param(
        28800,
        "Day Length",
        "Frames for one full day and night (the sun and sky go round once; the default, "
        "20 minutes at 24 fps, keeps the 10 s loop of a camera flight in the golden hour)",
        minimum=1,
        maximum=1000000,
        soft_max=10000,
        live=True,
        cli="day-length",
    )
    animate: bool = param(
        True,
        "Animate Day",
        "Advance the time of day with the frame (off: the sky stays at Time of Day)",
        live=True,
    )
    latitude: float = param(
        40.0,
        "Latitude",
        "Latitude of the island in degrees: how high the sun climbs at noon",
        minimum=-80.0,
        maximum=80.0,
        live=True,
    )
    sun_heading: float = param(
        -25.0,
        "Sun Heading",
        "Turns the sun's path about the vertical, in degrees (0: sets due west)",
        minimum=-180.0,
        maximum=180.0,
        live=True,
    )
    sky_type: str = param(
        "MULTIPLE_SCATTERING",
        "Sky Type",
        "Physical sky model",
        choices=SKY_TYPES,
        live=True,
        cli="sky-type",
    )
    sky_strength: float = param(
        0.1,
        "Sky Strength",
        "Brightness of the sky (light and background)",
        minimum=0.0,
        maximum=10.0,
        live=True,
        cli="sky-strength",
    )
    sun_strength: float = param(
        5.0,
        "Sun Strength",
        "Sun light strength when the sun is high (W/m²)",
        minimum=0.0,
        maximum=100.0,
        live=True,
    )
    moon_strength: float = param(
        0.25,
        "Moon Strength",
        "Moon light strength at night (W/m²)",
        minimum=0.0,
        maximum=10.0,
        live=True,
    )
    moon_size: float = param(
        0.5,
        "Moon Size",
        "Angular diameter of the moon's disc in degrees (0.5: the real moon)",
        minimum=0.05,
        maximum=10.0,
        live=True,
    )
    stars: float = param(
        2.0,
        "Stars",
        "Brightness of the stars at night (0: none)",
        minimum=0.0,
        maximum=50.0,
        live=True,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


# ---------------------------------------------------------------------- numeric model


def _coefficients(latitude_deg: float) -> tuple[float, float, float, float, float]:
    """``(A, B, C, D, E)``: up = A + B cos H, north = C - D cos H, east = -E sin H."""
    phi = math.radians(latitude_deg)
    d = DECLINATION
    return (
        math.sin(phi) * math.sin(d),
        math.cos(phi) * math.cos(d),
        math.cos(phi) * math.sin(d),
        math.sin(phi) * math.cos(d),
        math.cos(d),
    )


def time_at_frame(params: SkyParams, frame: float, frame_start: int = 1) -> float:
    """Time of day (hours, wrapped to [0, 24)) shown at ``frame``.

    Parameters
    ----------
    params:
        Sky settings (``time_of_day``, ``day_length``, ``animate``).
    frame:
        Scene frame.
    frame_start:
        The frame at which the time is ``time_of_day``.
    """
    if not params.animate:
        return params.time_of_day % 24.0
    return (params.time_of_day + 24.0 * (frame - frame_start) / params.day_length) % 24.0


def sun_vector(
    hour: float | np.ndarray, latitude: float = 40.0, heading: float = 0.0
) -> np.ndarray:
    """Unit vector from the ground towards the sun, ``(..., 3)`` in world X, Y, Z.

    Parameters
    ----------
    hour:
        Time of day in hours (any shape).
    latitude:
        Degrees north.
    heading:
        Degrees the path is turned counter-clockwise about +Z (0: east is +X).
    """
    a, b, c, d, e = _coefficients(latitude)
    h = (np.asarray(hour, float) - 12.0) * (math.pi / 12.0)
    east, north = -e * np.sin(h), c - d * np.cos(h)
    th = math.radians(heading)
    x = math.cos(th) * east - math.sin(th) * north
    y = math.sin(th) * east + math.cos(th) * north
    return np.stack([x, y, a + b * np.cos(h)], axis=-1)


def sun_elevation(hour: float | np.ndarray, latitude: float = 40.0) -> np.ndarray:
    """Sun elevation above the horizon in radians (negative at night)."""
    return np.arcsin(np.clip(sun_vector(hour, latitude)[..., 2], -1.0, 1.0))


def sun_azimuth(
    hour: float | np.ndarray, latitude: float = 40.0, heading: float = 0.0
) -> np.ndarray:
    """Azimuth in radians from +Y clockwise towards +X.

    This is Blender 5's Sky Texture ``sun_rotation`` convention.
    """
    v = sun_vector(hour, latitude, heading)
    return np.arctan2(v[..., 0], v[..., 1])


def sun_strength(
    elevation: float | np.ndarray, strength: float, overcast: float = 0.0
) -> np.ndarray:
    """Sun light strength at an elevation (radians): zero at and below the horizon.

    ``overcast`` (rain's clouds, 0-1) takes ``SUN_HIDDEN * overcast`` of it
    (:func:`.rain.sun_through_clouds`).
    """
    return strength * smoothstep(0.0, SUN_FADE, elevation) * sun_through_clouds(overcast)


def sun_colour(elevation: float | np.ndarray) -> np.ndarray:
    """Linear RGB of the sun light, ``(..., 3)``: orange-red low, near white high.

    ``colour = low + (high - low) * w`` with ``w = clamp(elevation / 35 deg, 0, 1)``.
    """
    w = np.clip(np.asarray(elevation, float) / WARM_RANGE, 0.0, 1.0)[..., None]
    low, high = np.asarray(_SUN_LOW), np.asarray(_SUN_HIGH)
    return low + (high - low) * w


def moon_strength(elevation: float | np.ndarray, strength: float) -> np.ndarray:
    """Moon light strength for a *sun* elevation: it takes over when the sun is down."""
    return strength * smoothstep(0.0, MOON_FADE, -np.asarray(elevation, float))


def moon_disc_range(size_deg: float) -> tuple[float, float]:
    """The moon disc's smoothstep over ``cos(angle to the moon)``: ``(edge, inside)``.

    Full brightness inside the radius (``size_deg / 2``), fading to nothing over a
    further quarter of it (a soft limb without a ring of aliasing).
    """
    r = math.radians(size_deg) / 2.0
    return math.cos(1.25 * r), math.cos(r)


def moon_vector(
    hour: float | np.ndarray, latitude: float = 40.0, heading: float = 0.0
) -> np.ndarray:
    """Unit vector towards the moon: opposite the sun (a full moon), ``(..., 3)``."""
    return -sun_vector(hour, latitude, heading)


def night_factor(elevation: float | np.ndarray) -> np.ndarray:
    """0 by day, 1 at night: how much the stars show."""
    return smoothstep(0.0, NIGHT_FADE, -np.asarray(elevation, float))


def twilight_factor(elevation: float | np.ndarray) -> np.ndarray:
    """0 by day and deep night, 1 in the blue hour (sun 1-7 deg below the horizon)."""
    below = -np.asarray(elevation, float)
    rise = smoothstep(0.0, TWILIGHT[0], below)
    return rise * (1.0 - smoothstep(TWILIGHT[1], TWILIGHT[2], below))


def lamp_factor(elevation: float | np.ndarray) -> np.ndarray:
    """Share of their power the hierarchy's lamps give: :data:`LAMP_DAY` by day, 1 at night."""
    on = smoothstep(LAMP_ON[0], LAMP_ON[1], -np.asarray(elevation, float))
    return LAMP_DAY + (1.0 - LAMP_DAY) * on


def exposure(elevation: float | np.ndarray) -> np.ndarray:
    """View exposure (stops) for a sun elevation (radians): the land reads at every hour.

    ``NIGHT + (LOW - NIGHT) * s(DUSK) + (DAY - LOW) * s(SUN)`` with :data:`EXPOSURE_NIGHT`,
    :data:`EXPOSURE_LOW` and :data:`EXPOSURE` (day), ``s`` a smoothstep over the sine of
    the elevation (what the driver reads: its expression stays within 255 characters).
    """
    up = np.sin(np.asarray(elevation, float))
    dusk = smoothstep(EXPOSURE_DUSK[0], EXPOSURE_DUSK[1], up)
    day = smoothstep(EXPOSURE_SUN[0], EXPOSURE_SUN[1], up)
    return (
        EXPOSURE_NIGHT + (EXPOSURE_LOW - EXPOSURE_NIGHT) * dusk + (EXPOSURE - EXPOSURE_LOW) * day
    )


def sky_fill(elevation: float | np.ndarray, sky_strength: float = SKY_FILL_STRENGTH) -> np.ndarray:
    """Linear RGB the sky alone lights a white upward Lambert surface with, ``(..., 3)``.

    The Phong and Gouraud models' ambient term (the seed's eq. 6 with the sky's colour
    and strength at that hour instead of a constant): bluish and strong at noon, weaker
    and fading at dusk. ``fade * (a + b sin(elevation)) * sky_strength / 0.1`` with
    :data:`SKY_FILL` and a smoothstep over :data:`SKY_FILL_FADE`.
    """
    up = np.sin(np.asarray(elevation, float))[..., None]
    fade = smoothstep(SKY_FILL_FADE[0], SKY_FILL_FADE[1], up)
    a, b = np.asarray(SKY_FILL).T
    return fade * (a + b * up) * (sky_strength / SKY_FILL_STRENGTH)


def sun_euler(direction: np.ndarray) -> tuple[float, float, float]:
    """XYZ Euler angles of a Blender light whose -Z axis travels along ``-direction``.

    ``direction`` points from the ground to the light (e.g. :func:`sun_vector`). With
    rotation ``(x, 0, z)`` the light's -Z axis is ``(-sin z sin x, cos z sin x, -cos x)``,
    so ``x = acos(up)`` and ``z = atan2(east, -north)``.
    """
    e, n, u = (float(v) for v in direction)
    return (math.acos(max(-1.0, min(1.0, u))), 0.0, math.atan2(e, -n))


def hour_for_elevation(
    elevation_deg: float, latitude: float = 40.0, evening: bool = True
) -> float:
    """The hour at which the sun stands at ``elevation_deg`` (evening or morning).

    Raises
    ------
    ValueError
        If the sun never reaches that elevation at this latitude.
    """
    a, b, _, _, _ = _coefficients(latitude)
    cos_h = (math.sin(math.radians(elevation_deg)) - a) / b
    if not -1.0 <= cos_h <= 1.0:
        raise ValueError(f"elevation {elevation_deg} deg is never reached at latitude {latitude}")
    h = math.degrees(math.acos(cos_h)) / 15.0
    return 12.0 + h if evening else 12.0 - h


# ------------------------------------------------------------ simple-expression drivers


def _num(x: float) -> str:
    return repr(round(float(x), 9))


def driver_expressions(params: SkyParams, frame_start: int = 1) -> dict[str, str]:
    """Blender driver expressions (simple expressions: no Python needed) for the cycle.

    Every expression is self-contained (only ``frame`` and the functions of Blender's
    simple-expression evaluator), so no driver depends on another driver.

    Parameters
    ----------
    params:
        Sky settings; their values are baked into the strings (a live change rewrites them).
    frame_start:
        Frame at which the time is ``time_of_day``.

    Returns
    -------
    dict
        Keys: ``elevation``, ``azimuth`` (Sky Texture), ``sun_rot_x``, ``sun_rot_z``,
        ``moon_rot_x``, ``moon_rot_z`` (light objects), ``sun_energy``, ``sun_r``,
        ``sun_g``, ``sun_b``, ``moon_energy``, ``night``, ``depression`` (radians the
        sun is below the horizon, for the blue hour: :func:`twilight_factor`),
        ``lamps`` (the hierarchy lamps' share of their power), ``exposure`` (the view
        exposure: :func:`exposure`) and ``moon_x``,
        ``moon_y``, ``moon_z`` (:func:`moon_vector`, for the moon's disc in the world),
        ``fill_r``, ``fill_g``, ``fill_b`` (:func:`sky_fill`, the Phong models' ambient).
        ``sun_energy`` reads one variable, :data:`OVERCAST_VARIABLE` (the world's
        overcast amount); the others only ``frame``. Each is shorter than
        :data:`MAX_EXPRESSION` characters.
    """
    a, b, c, d, e = _coefficients(params.latitude)
    # A UI float (18.399999619) to the microhour: Blender keeps 255 characters of a
    # driver expression, and a longer one silently stops being a simple expression.
    hour = round(params.time_of_day, 6)
    if params.animate:
        t = f"({_num(hour)}+{_num(24.0 / params.day_length)}*(frame-{frame_start}))"
    else:
        t = _num(hour)
    h = f"(({t}-12)*{_num(math.pi / 12.0)})"
    up = f"({_num(a)}+{_num(b)}*cos({h}))"
    north = f"({_num(c)}-{_num(d)}*cos({h}))"
    east = f"(-{_num(e)}*sin({h}))"
    el = f"asin(clamp({up},-1,1))"
    th_rad = math.radians(params.sun_heading)
    th = f"({_num(th_rad)})"
    w = f"clamp({el}/{_num(WARM_RANGE)},0,1)"
    low, high = _SUN_LOW, _SUN_HIGH
    out = {
        "elevation": el,
        "azimuth": f"atan2({east},{north})-{th}",
        "sun_rot_x": f"acos(clamp({up},-1,1))",
        "sun_rot_z": f"atan2({east},-{north})+{th}",
        "moon_rot_x": f"acos(clamp(-{up},-1,1))",
        "moon_rot_z": f"atan2(-{east},{north})+{th}",
        "sun_energy": (
            f"{_num(params.sun_strength)}*smoothstep(0,{_num(SUN_FADE)},{el})"
            f"*(1-{_num(SUN_HIDDEN)}*{OVERCAST_VARIABLE})"
        ),
        "moon_x": f"-(({_num(math.cos(th_rad))})*{east}-({_num(math.sin(th_rad))})*{north})",
        "moon_y": f"-(({_num(math.sin(th_rad))})*{east}+({_num(math.cos(th_rad))})*{north})",
        "moon_z": f"-{up}",
        "moon_energy": f"{_num(params.moon_strength)}*smoothstep(0,{_num(MOON_FADE)},-{el})",
        "night": f"smoothstep(0,{_num(NIGHT_FADE)},-{el})",
        # The sun's depression below the horizon: the world's nodes shape the blue hour
        # from it (TWILIGHT), as one copy of the elevation keeps the driver short.
        "depression": f"-{el}",
        "lamps": (
            f"{_num(LAMP_DAY)}+{_num(1.0 - LAMP_DAY)}"
            f"*smoothstep({_num(LAMP_ON[0])},{_num(LAMP_ON[1])},-{el})"
        ),
    }
    s_dusk = [_num(v) for v in EXPOSURE_DUSK]
    s_sun = [_num(v) for v in EXPOSURE_SUN]
    out["exposure"] = (
        f"{_num(EXPOSURE_NIGHT)}+{_num(EXPOSURE_LOW - EXPOSURE_NIGHT)}"
        f"*smoothstep({s_dusk[0]},{s_dusk[1]},{up})"
        f"-{_num(EXPOSURE_LOW - EXPOSURE)}*smoothstep({s_sun[0]},{s_sun[1]},{up})"
    )
    for i, ch in enumerate("rgb"):
        out[f"sun_{ch}"] = f"{_num(low[i])}+{_num(high[i] - low[i])}*{w}"
    k = params.sky_strength / SKY_FILL_STRENGTH
    fade = f"smoothstep({_num(SKY_FILL_FADE[0])},{_num(SKY_FILL_FADE[1])},{up})"
    for i, ch in enumerate("rgb"):
        a, b = SKY_FILL[i]
        out[f"fill_{ch}"] = f"{_num(k)}*{fade}*({_num(a)}+{_num(b)}*{up})"
    return out
