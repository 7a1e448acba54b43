"""Sea surface settings and the wave model shared by the geometry nodes and the tests.

The sea is a wind sea: Blender's Ocean modifier (Tessendorf's FFT of a directional
spectrum, Phillips, Pierson-Moskowitz, JONSWAP or TMA) displaces the sea grid twice, with
two tiles of incommensurate sizes and turned a little apart, so no repeat shows. Its
height follows the wind (:func:`significant_height`, the fetch-limited JONSWAP growth
law, capped at the fully developed Pierson-Moskowitz sea) and its peak wavelength too
(:func:`peak_wavelength`). Geometry nodes then scale the displacement per vertex by a
gain that knows the water (:func:`sea_vertex_maps`): lower over the shelf
(``tanh(k d / 2)``, and at most ``0.78 d``: the breaker index), calm in lagoons and
behind reefs (water not reachable from the open sea through water deeper than
:data:`REEF_PASS`), and zero where the grid gets too coarse for the waves (no
aliasing, no moiré towards the horizon).

On top, as fine detail, the seed's own displacement (a sum of travelling sine waves, in
geometry nodes from the scene time) and two tileable normal maps (:mod:`.normalmap`)
that scroll in different directions and are mixed 70 % / 30 % (seed 4.2); the second is
turned by :data:`NORMAL_TURN` so the two never line up into one repeating pattern.

Detail wave ``i`` has a direction ``(cos a_i, sin a_i)``, a wavelength ``L_i`` (metres), an
amplitude ``A_i`` (a share of ``wave_height``) and moves at ``wave_speed`` metres per
second times a per-wave factor::

    z(x, y, t) = sum_i A_i * sin(k_i * (d_i . (x, y)) - k_i * c_i * t + p_i),  k_i = 2 pi / L_i
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .params import param, validate_fields
from .raster import box_mean, smoothstep

__all__ = [
    "WaterParams",
    "WAVES",
    "NORMAL_SCROLL",
    "NORMAL_TURN",
    "FAR_SEA",
    "OCEAN_TILES",
    "SPECTRA",
    "REEF_PASS",
    "SWELL_DEEP",
    "SWELL_FULL",
    "wave_height_at",
    "far_sea_rings",
    "significant_height",
    "peak_wavelength",
    "ocean_tiles",
    "CAP_NOISE",
    "whitecap_coverage",
    "whitecap_threshold",
    "far_roughness",
    "fade_roughness",
    "far_waves",
    "SEA_SCALE",
    "sea_axis",
    "sea_wave",
    "sea_grid",
    "sea_vertex_maps",
    "spectral_concentration",
    "local_wavenumber",
    "refracted_phase",
    "sea_phase",
    "wave_gains",
]

GRAVITY = 9.81
SPECTRA = (
    ("JONSWAP", "JONSWAP", "Fetch-limited wind sea (peaked spectrum): the default"),
    ("PIERSON_MOSKOWITZ", "Pierson-Moskowitz", "Fully developed sea (unlimited fetch)"),
    ("PHILLIPS", "Phillips", "Tessendorf's original spectrum (height as Pierson-Moskowitz)"),
    ("TEXEL_MARSEN_ARSLOE", "TMA", "JONSWAP in finite depth (Texel, Marsen, Arsloe)"),
)
"""The Ocean modifier's spectra (its own identifiers)."""
OCEAN_TILES: tuple[tuple[float, float, float, int], ...] = (
    (7.0, 0.0, 0.64, 0),
    (4.3, 17.0, 0.36, 1),
)
"""The two ocean tiles: (size in peak wavelengths, turn of the wind in degrees, share of
the height variance, random seed). 7 / 4.3 is far from any small ratio, so the tiles'
common period is dozens of tiles."""
REEF_PASS = 2.0
"""Water shallower than this (m) breaks the waves: what lies behind it is sheltered."""
EDGE_TAPER = 0.55
"""Outer share of the sea grid's half-width over which every wave fades out."""
OFF_MAP_SLOPE = 0.1
"""Fall of the sea floor beyond the map's border (m per m out)."""
SURF_RUN = 40.0
"""Metres waves run on from water deeper than :data:`REEF_PASS` over shallower water."""
SWELL_DEEP = 0.35
"""Depth (in deep-water peak wavelengths) from which the refracted swell starts to take
over from the Ocean's sea ..."""
SWELL_FULL = 0.1
"""... and the depth (in peak wavelengths) where it is all of it: the waves feel the
bottom, shorten and turn along the depth contours (:func:`sea_phase`)."""
MIN_DEPTH = 0.2
"""Shallowest water (m) the dispersion relation is solved for (waves have broken there)."""
BREAKER_INDEX = 0.78
"""Largest wave height over depth before a wave breaks (solitary-wave limit)."""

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
NORMAL_TURN = 29.0
"""Degrees the second normal map's coordinates turn about Z (breaks the shared lattice)."""


@dataclasses.dataclass(frozen=True)
class WaterParams:
    """The sea: waves, normal maps, colours. All but ``resolution`` apply live."""

    enabled: bool = param(True, "Water", "Build the animated sea surface")
    resolution: int = param(
        384,
        "Resolution",
        "Grid vertices per side of the sea mesh (waves need a few per wavelength)",
        minimum=8,
        maximum=2048,
        soft_max=512,
    )
    wind_speed: float = param(
        8.0,
        "Wind Speed",
        "Wind at 10 m over the sea, m/s: sets the height and length of the waves "
        "(0: no wind sea, only the detail waves)",
        minimum=0.0,
        maximum=40.0,
        live=True,
    )
    wind_direction: float = param(
        30.0,
        "Wind Direction",
        "Where the wind blows towards, degrees anticlockwise from +X",
        minimum=-360.0,
        maximum=360.0,
        live=True,
    )
    spectrum: str = param(
        "JONSWAP",
        "Spectrum",
        "Wave spectrum of the wind sea",
        choices=SPECTRA,
        live=True,
    )
    fetch: float = param(
        100.0,
        "Fetch",
        "Distance the wind has blown over open water, km (JONSWAP, TMA: shorter is lower)",
        minimum=1.0,
        maximum=2000.0,
        live=True,
    )
    choppiness: float = param(
        1.0,
        "Choppiness",
        "Sideways pinch of the crests (0: round swell; higher: sharper crests)",
        minimum=0.0,
        maximum=3.0,
        live=True,
    )
    whitecaps: float = param(
        1.0,
        "Whitecaps",
        "Foam on breaking crests out at sea; grows with the wind (0: none)",
        minimum=0.0,
        maximum=3.0,
        live=True,
    )
    wave_height: float = param(
        0.15,
        "Detail Height",
        "Crest-to-mean height of the seed's sine detail waves on top of the wind sea, m",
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


# ------------------------------------------------------------------- the wind sea


def significant_height(wind: float, fetch_km: float, spectrum: str = "JONSWAP") -> float:
    """Significant wave height ``Hs`` (m, four standard deviations of the surface).

    Fully developed (Pierson-Moskowitz, Phillips): ``Hs = 0.21 U^2 / g``. Fetch-limited
    (JONSWAP, TMA): ``g Hs / U^2 = 1.6e-3 sqrt(g F / U^2)``, capped at the fully
    developed sea.

    Parameters
    ----------
    wind:
        Wind speed at 10 m, m/s.
    fetch_km:
        Fetch in kilometres.
    spectrum:
        One of :data:`SPECTRA`.
    """
    if wind <= 0.0:
        return 0.0
    full = 0.21 * wind**2 / GRAVITY
    if spectrum in ("PIERSON_MOSKOWITZ", "PHILLIPS"):
        return full
    limited = 1.6e-3 * math.sqrt(GRAVITY * fetch_km * 1000.0 / wind**2) * wind**2 / GRAVITY
    return min(limited, full)


def peak_wavelength(wind: float, fetch_km: float, spectrum: str = "JONSWAP") -> float:
    """Deep-water wavelength (m) of the spectrum's peak, ``2 pi g / omega_p^2``.

    Fully developed: ``omega_p = 0.877 g / U``; fetch-limited: ``omega_p = 22 (g^2 / (U
    F))^(1/3)`` (not longer than the fully developed peak). A calm (``wind`` 0) gives
    the wavelength at 1 m/s, so callers never divide by zero.
    """
    u = max(wind, 1.0)
    w_full = 0.877 * GRAVITY / u
    w = w_full
    if spectrum not in ("PIERSON_MOSKOWITZ", "PHILLIPS"):
        w = max(22.0 * (GRAVITY**2 / (u * fetch_km * 1000.0)) ** (1.0 / 3.0), w_full)
    return 2.0 * math.pi * GRAVITY / w**2


def ocean_tiles(wind: float, fetch_km: float, spectrum: str = "JONSWAP") -> list[dict]:
    """Settings of the two Ocean modifiers for a wind sea (see :data:`OCEAN_TILES`).

    Returns
    -------
    list of dict
        Per tile: ``spatial_size`` (m, an integer as the modifier wants),
        ``turn`` (radians added to the wind direction), ``share`` (of the variance),
        ``seed``, ``wave_scale_min`` (m: shorter waves are left to the normal maps, a
        few grid spacings at the island).
    """
    lam = peak_wavelength(wind, fetch_km, spectrum)
    tiles = []
    for size, turn, share, seed in OCEAN_TILES:
        tiles.append(
            {
                "spatial_size": int(max(round(size * lam), 40)),
                "turn": math.radians(turn),
                "share": share,
                "seed": seed,
                "wave_scale_min": max(0.12 * lam, 1.0),
            }
        )
    return tiles


def whitecap_coverage(wind: float, whitecaps: float) -> float:
    """Share of the sea's surface under whitecaps, 0..1.

    Monahan's fit ``W = 3.84e-6 U^3.41`` (0.5 % at 8 m/s, 4 % at 15 m/s), times the
    user's ``whitecaps`` factor, clipped to 0.3.
    """
    if wind <= 0.0:
        return 0.0
    return float(min(3.84e-6 * wind**3.41 * whitecaps, 0.3))


CAP_NOISE = 0.35
"""Standard deviation of the lace noise the water material adds to the crest height
before it thresholds the whitecaps, in standard deviations of the sea's height: it
breaks the caps into patches finer than the sea grid."""


def whitecap_threshold(
    coverage: float, height: float, noise: float = CAP_NOISE
) -> tuple[float, float]:
    """Crest height above which the sea is white (m), and one over the sea's sigma (1/m).

    The heights of a wind sea are nearly Gaussian with ``sigma = Hs / 4``; the water
    material whitens where ``z / sigma + noise * n`` (``n`` about standard normal, the
    lace) is over ``threshold / sigma``, which covers ``coverage`` of the surface when
    ``P(N(0, sqrt(1 + noise^2)) > threshold / sigma) = coverage``.

    Parameters
    ----------
    coverage:
        From :func:`whitecap_coverage`.
    height:
        Significant wave height (m).
    noise:
        The lace noise's standard deviation in sigmas (:data:`CAP_NOISE`).
    """
    sigma = height / 4.0
    if coverage <= 0.0 or sigma <= 0.0:
        # Far below any crest: (z - threshold) * 1 is never near zero.
        return 1.0e6, 1.0
    # Inverse of the normal tail by bisection on erfc (stdlib only, 40 steps: exact enough).
    lo, hi = -6.0, 6.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if 0.5 * math.erfc(mid / math.sqrt(2.0)) > coverage:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi) * sigma * math.sqrt(1.0 + noise * noise), 1.0 / sigma


def far_roughness(wind: float) -> float:
    """Roughness the far sea gains over the near (0.04): the waves too small to draw
    there, steeper to the eye the more wind (``0.05 + 0.0003 U^2``: 0.07 at 8 m/s)."""
    return 0.05 + 0.0003 * max(wind, 0.0) ** 2


def fade_roughness(wind: float) -> float:
    """Roughness added where the sea grid no longer draws the waves (its far edge and
    the flat far ring): the slopes of the waves that faded, more of them in a wind
    (``0.0003 U^2``: 0.02 at 8 m/s, 0.1 at 18 m/s). Without it a rough sea's far, flat
    water was a brighter mirror than the waves before it, a line near the horizon."""
    return 0.0003 * max(wind, 0.0) ** 2


PIXEL_ANGLE = 1.0e-3
"""Radians a pixel spans in the water material's footprint estimate (960 pixels across a
35-50 mm lens' view: 0.7-1.0 mrad)."""
FAR_NOISE_UNITS = 2.45
"""Noise Texture units (Detail 1) per wavelength of its first octave's height spectrum."""
FAR_NOISE_SLOPE = 0.34
"""RMS gradient of that noise's Fac per unit along an axis (measured on a 400^2 grid)."""
FAR_CREST = 1.25
"""How much longer the far waves' crests are than their spacing along the wind."""
FAR_STEEPNESS = (0.15, 0.3, 0.47)
"""RMS slope of the waves the sea grid draws where its fade starts, over ``Hs k_p``:
``0.15 (log2(L / spacing) - 0.3)`` (it carries more octaves of the spectrum the finer it
is), at most ``0.47``. Measured on the evaluated grid (the default 1 km map, 384^2,
spacing 20.8 m there): 0.135-0.175 at 8 m/s, 0.22-0.24 at 12 m/s, 0.26-0.28 at 18 m/s
over 100 km, 0.46 over 400 km."""
FAR_RESOLVED = (0.12, 0.45)
"""Pixel footprints, in peak wavelengths, where the far waves start to fade into
roughness and where they are gone (under Nyquist's half wavelength of the first octave:
no speckle)."""


def far_waves(
    height: float, wavelength: float, direction: float, spacing: float
) -> dict[str, object]:
    """The bump that carries the waves past the grid's fade (the ``CI Water`` far nodes).

    Where the sea grid no longer draws the waves (``1 - ci_fade``) a wind-aligned noise
    at the peak wavelength bumps the normal, as steep as the grid's waves where they
    start to fade (:data:`FAR_STEEPNESS`), while a pixel resolves it. The pixel's
    footprint on the water is taken as ``PIXEL_ANGLE * d / sqrt(cos)`` (``d`` the view
    distance, ``cos`` that of the view to the surface): the mean of its width across the
    view (``d``) and along it (``d / cos``), so far crests still read as streaks across
    the view. Where it grows past :data:`FAR_RESOLVED` wavelengths the bump fades and its
    slopes go on as the roughness of :func:`fade_roughness`. So the texture and glints of
    the waves run on past the grid and the far sea turns into a filtered, glittering
    mirror of the sky with no edge.

    Parameters
    ----------
    height:
        Significant wave height, m (0: no bump).
    wavelength:
        Peak wavelength as drawn, m.
    direction:
        Where the wind blows towards, radians anticlockwise from +x.
    spacing:
        The sea grid's vertex spacing where its waves start to fade, m.

    Returns
    -------
    dict
        ``size`` (the noise's Mapping scale, m per unit: along the wind, across it,
        vertical), ``distance`` (the Bump's, m per unit of Fac), ``velocity`` (m/s in x
        and y: the waves' phase speed ``sqrt(g L / 2 pi)`` along the wind), ``resolved``
        (the Map Range bounds on ``d / sqrt(cos)``, m: full below, none above).
    """
    if wavelength <= 0.0:
        raise ValueError(f"wavelength = {wavelength}: must be > 0 m")
    if spacing <= 0.0:
        raise ValueError(f"spacing = {spacing}: must be > 0 m")
    along = wavelength / FAR_NOISE_UNITS
    per_octave, start, most = FAR_STEEPNESS
    share = min(most, per_octave * max(math.log2(wavelength / spacing) - start, 0.0))
    slope = share * max(height, 0.0) * 2.0 * math.pi / wavelength
    speed = math.sqrt(GRAVITY * wavelength / (2.0 * math.pi))
    lo, hi = FAR_RESOLVED
    return {
        "size": (along, FAR_CREST * along, along),
        "distance": slope * along / FAR_NOISE_SLOPE,
        "velocity": (speed * math.cos(direction), speed * math.sin(direction)),
        "resolved": (lo * wavelength / PIXEL_ANGLE, hi * wavelength / PIXEL_ANGLE),
    }


def _grow(mask: np.ndarray, within: np.ndarray) -> np.ndarray:
    """``mask`` and its 4-neighbours, inside ``within``."""
    grown = mask.copy()
    grown[1:] |= mask[:-1]
    grown[:-1] |= mask[1:]
    grown[:, 1:] |= mask[:, :-1]
    grown[:, :-1] |= mask[:, 1:]
    return grown & within


def _open_sea(depth: np.ndarray, passable: float) -> np.ndarray:
    """Water reachable from the map's border through water deeper than ``passable``."""
    ok = depth > passable
    reach = np.zeros_like(ok)
    reach[0, :], reach[-1, :], reach[:, 0], reach[:, -1] = ok[0], ok[-1], ok[:, 0], ok[:, -1]
    # Grow inside the passable water until nothing changes: a few hundred cheap steps
    # on the coarse grid (a winding channel takes as many steps as it is long).
    for _ in range(4 * max(depth.shape)):
        grown = _grow(reach, ok)
        if np.array_equal(grown, reach):
            break
        reach = grown
    return reach


def sea_vertex_maps(
    heights: np.ndarray,
    extent: float,
    axis: np.ndarray,
    coast_distance: np.ndarray | None = None,
    coarse: int = 192,
) -> dict[str, np.ndarray]:
    """What each sea-grid vertex knows of the water under it (for the waves' gain).

    Parameters
    ----------
    heights:
        The island's heightmap ``[iy, ix]`` (m; the sea floor is negative), cell ``ix``
        at ``x = ix * extent / n - extent / 2``.
    extent:
        Side of the map, m.
    axis:
        The sea grid's coordinates along one side (m), as :func:`scene.water.sea_axis`;
        vertex ``iy * len(axis) + ix`` sits at ``(axis[ix], axis[iy])``.
    coast_distance:
        Signed metres to the coast (negative at sea), the map's own; None: derived
        from the water depth only.
    coarse:
        Cells per side of the working grid (the waves are metres long: the map's full
        resolution adds nothing).

    Returns
    -------
    dict
        Float32 arrays of ``len(axis)**2`` values: ``depth`` (m of water, 0 on land;
        beyond the map the depth of its border, deepening by :data:`OFF_MAP_SLOPE`),
        ``shelter`` (1 on the open sea, 0 in a lagoon or behind a reef, smooth across
        a few tens of metres), ``shore`` (m to the waterline, for the breaking lines)
        ``spacing`` (m between the vertex and its neighbours, the shortest wave the
        grid carries well is about four) and ``edge`` (1 inside, falling smoothly to 0
        over the outer :data:`EDGE_TAPER` of the grid: every wave fades out there).
    """
    n = heights.shape[0]
    step = max(1, int(math.ceil(n / coarse)))
    h = heights[::step, ::step].astype(np.float64)
    m = h.shape[0]
    cell = extent * step / n
    depth_c = np.maximum(-h, 0.0)
    # The map's border is open sea (the island never touches it): shelter is reached from there.
    open_c = _open_sea(depth_c, REEF_PASS)
    # Waves run on from the open sea over a beach's shallows (a surf zone), not across a
    # reef flat wider than SURF_RUN into the lagoon behind it.
    for _ in range(max(1, int(round(SURF_RUN / cell)))):
        open_c = _grow(open_c, depth_c > 0.0)
    open_c = open_c.astype(np.float64)
    # Blurred over the water only (normalised by the blurred water): the open sea stays
    # 1 up to the beach, the blur softens only the edge between open and sheltered water.
    radius = max(1, int(round(20.0 / cell)))
    wet = (depth_c > 0.0).astype(np.float64)
    shelter_c = box_mean(open_c, radius) / np.maximum(box_mean(wet, radius), 1e-6)
    shelter_c = np.where(depth_c > 0.0, np.clip(shelter_c, 0.0, 1.0), 0.0)
    if coast_distance is not None:
        shore_c = np.maximum(-coast_distance[::step, ::step].astype(np.float64), 0.0)
    else:
        shore_c = depth_c * 10.0
    # Bilinear lookup at the vertices; beyond the map the border's values, the shore
    # distance growing with the distance out.
    f = (np.asarray(axis, np.float64) + extent / 2.0) / cell
    i0 = np.clip(np.floor(f).astype(int), 0, m - 2)
    t = np.clip(f - i0, 0.0, 1.0)
    beyond = np.maximum(np.maximum(-f, f - (m - 1)), 0.0) * cell

    def sample(a: np.ndarray) -> np.ndarray:
        # Separable: along x for every coarse row, then along y.
        rows = a[:, i0] * (1 - t)[None, :] + a[:, i0 + 1] * t[None, :]
        return rows[i0] * (1 - t)[:, None] + rows[i0 + 1] * t[:, None]

    out_of_map = np.hypot(beyond[:, None], beyond[None, :])
    out = {
        # Off the map the sea floor goes on falling (a 1 in 10 slope) from its border.
        "depth": sample(depth_c) + OFF_MAP_SLOPE * out_of_map,
        "shelter": sample(shelter_c),
        "shore": sample(shore_c) + out_of_map,
    }
    d = np.gradient(np.asarray(axis, np.float64))
    out["spacing"] = np.maximum(d[:, None], d[None, :])
    # Towards the grid's border every wave fades out (smoothly over its outer
    # EDGE_TAPER, so no line shows where the displaced grid meets the flat far sea).
    reach = np.abs(np.asarray(axis, np.float64))
    taper = smoothstep(0.0, EDGE_TAPER * reach.max(), reach.max() - reach)
    out["edge"] = np.minimum(taper[:, None], taper[None, :])
    return {k: v.astype(np.float32).ravel() for k, v in out.items()}


def spectral_concentration(z: np.ndarray) -> tuple[float, float]:
    """How concentrated a height field's variance is in its 2D power spectrum.

    Parameters
    ----------
    z:
        Heights on a regular ``(ny, nx)`` grid.

    Returns
    -------
    (strongest, spread)
        The strongest single bin's share of the variance, and the share of the bins
        that together hold 90 % of it (strongest first). Three sine trains give about
        (0.15, 0.02); a wind sea (0.005, 0.2).
    """
    z = np.asarray(z, np.float64)
    power = np.abs(np.fft.fft2(z - z.mean())) ** 2
    power = np.sort(power.ravel())[::-1]
    total = power.sum()
    if total <= 0.0:
        return 1.0, 0.0
    cum = np.cumsum(power) / total
    return float(power[0] / total), float((np.searchsorted(cum, 0.9) + 1) / power.size)


# ------------------------------------------------------------- waves over the shelf


def local_wavenumber(depth: np.ndarray, deep_wavenumber: float) -> np.ndarray:
    """Wavenumber (rad/m) of a wave of deep-water wavenumber ``k0`` in water ``depth`` deep.

    The linear dispersion relation ``omega^2 = g k tanh(k h)`` with the frequency kept
    (``omega^2 = g k0``): ``k tanh(k h) = k0``. Eckart's explicit guess
    ``k0 / sqrt(tanh(k0 h))`` and three Newton steps (exact to 1e-6 relative).

    Parameters
    ----------
    depth:
        Water depth, m (clipped to :data:`MIN_DEPTH`: the waves have broken by then).
    deep_wavenumber:
        ``k0 = 2 pi / L0``, rad/m, positive.
    """
    h = np.maximum(np.asarray(depth, np.float64), MIN_DEPTH)
    k0 = float(deep_wavenumber)
    k = k0 / np.sqrt(np.tanh(k0 * h))
    for _ in range(3):
        t = np.tanh(k * h)
        k = k - (k * t - k0) / (t + k * h * (1.0 - t * t))
    return k


def _godunov(a, b, f, ha, hb):
    """Upwind update of ``|grad u| = f`` from the smaller neighbours ``a`` (spacing ``ha``)
    and ``b`` (``hb``) on each axis: the 2D solution where both are upwind, else 1D."""
    one = np.minimum(a + f * ha, b + f * hb)
    wa, wb = 1.0 / (ha * ha), 1.0 / (hb * hb)
    s = wa + wb
    # Infinite neighbours (unreached, land) give inf - inf here: the 1D update decides.
    with np.errstate(invalid="ignore"):
        m = (a * wa + b * wb) / s
        disc = m * m - (a * a * wa + b * b * wb - f * f) / s
        two = m + np.sqrt(np.maximum(disc, 0.0))
        ok = (disc >= 0.0) & (two >= np.maximum(a, b)) & np.isfinite(a) & np.isfinite(b)
    return np.where(ok, np.minimum(two, one), one)


def _sweep(phi, slow, hy, hx, frozen, order):
    """One Gauss-Seidel pass of fast sweeping in one of the four diagonal orders.

    ``phi`` is padded (a ring of infinity round the grid), flat; ``order`` lists, per
    anti-diagonal in sweep order, the flat indices of its cells: a cell's two upwind
    neighbours lie on the diagonal before it, so each diagonal is one vectorised update
    and the pass is exactly the sequential one.
    """
    width = phi.size // (slow.shape[0] + 2)
    for idx, cell, hy_d, hx_d in order:
        a = np.minimum(phi[idx - width], phi[idx + width])
        b = np.minimum(phi[idx - 1], phi[idx + 1])
        new = _godunov(a, b, slow.flat[cell], hy_d, hx_d)
        old = phi[idx]
        phi[idx] = np.where(frozen.flat[cell], old, np.minimum(old, new))


def _diagonals(m: int, n: int, hy: np.ndarray, hx: np.ndarray) -> list:
    """The four sweep orders of an ``m x n`` grid for :func:`_sweep`."""
    iy, ix = np.mgrid[0:m, 0:n]
    orders = []
    for sy in (1, -1):
        for sx in (1, -1):
            ry = iy if sy > 0 else m - 1 - iy
            rx = ix if sx > 0 else n - 1 - ix
            diag = (ry + rx).ravel()
            sort = np.argsort(diag, kind="stable")
            bounds = np.searchsorted(diag[sort], np.arange(m + n))
            order = []
            for k in range(m + n - 1):
                cell = sort[bounds[k] : bounds[k + 1]]
                cy, cx = cell // n, cell % n
                order.append(((cy + 1) * (n + 2) + cx + 1, cell, hy[cy], hx[cx]))
            orders.append(order)
    return orders


def refracted_phase(
    depth: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    deep_wavenumber: float,
    direction: float,
    max_wavenumber: np.ndarray | float = np.inf,
    iterations: int = 6,
) -> np.ndarray:
    """Phase (radians) of a wave train coming in from the open sea and refracting over the
    sea floor: the eikonal ``|grad phi| = k(h)`` (:func:`local_wavenumber`).

    A plane wave ``phi = k0 (d . x)`` enters through the grid's sides that face the
    oncoming waves; from there the phase is its first arrival (fast sweeping, Godunov's
    upwind scheme, exact for plane waves in any direction on the tensor grid). Over
    shoaling water ``k`` grows, so the wavelength shrinks and the crests turn to run
    along the depth contours (Snell's law); behind an island the waves wrap round it.
    Land (depth 0) blocks them; its cells get the plane wave's phase.

    Parameters
    ----------
    depth:
        Water depth ``[iy, ix]`` on the tensor grid ``(x[ix], y[iy])``, m (0: land).
    x, y:
        Increasing grid coordinates, m (any spacing).
    deep_wavenumber:
        ``k0``, rad/m.
    direction:
        Direction the waves travel towards, radians anticlockwise from +X.
    max_wavenumber:
        Largest wavenumber drawn (scalar or per cell): the grid's own limit, so a
        shortening wave never aliases.
    iterations:
        Most rounds of four sweeps (stops early once nothing changes).
    """
    depth = np.asarray(depth, np.float64)
    x = np.asarray(x, np.float64)
    y = np.asarray(y, np.float64)
    dx, dy = math.cos(direction), math.sin(direction)
    plane = deep_wavenumber * (dx * x[None, :] + dy * y[:, None])
    k = np.minimum(local_wavenumber(depth, deep_wavenumber), max_wavenumber)
    land = depth <= 0.0
    phi = np.full(depth.shape, np.inf)
    source = np.zeros(depth.shape, bool)
    # Sides the waves come in through: their inward normal along the travel direction.
    if dx > 1e-6:
        source[:, 0] = True
    if dx < -1e-6:
        source[:, -1] = True
    if dy > 1e-6:
        source[0, :] = True
    if dy < -1e-6:
        source[-1, :] = True
    source &= ~land
    phi[source] = plane[source]
    frozen = source | land
    hx, hy = np.gradient(x), np.gradient(y)
    m, n = depth.shape
    padded = np.full((m + 2, n + 2), np.inf)
    padded[1:-1, 1:-1] = phi
    flat = padded.ravel()
    orders = _diagonals(m, n, hy, hx)
    for _ in range(iterations):
        before = flat.copy()
        for order in orders:
            _sweep(flat, k, hy, hx, frozen, order)
        done = np.isfinite(flat)
        if np.array_equal(done, np.isfinite(before)) and np.all(
            np.abs(flat[done] - before[done]) < 1e-3
        ):
            break
    phi = padded[1:-1, 1:-1]
    return np.where(np.isfinite(phi), phi, plane)


SWELL_WINDOW = 0.6
"""Half-width (map extents) of the square the refracted phase is solved on; the swell
fades out over its outer :data:`SWELL_TAPER` (beyond it, deep water: the Ocean's sea)."""
SWELL_TAPER = 0.15
SWELL_CELLS = 96
"""Most cells per side of the grid the phase is solved on (the phase is smooth: the
sea grid's vertices interpolate it)."""


def sea_phase(
    depth: np.ndarray, axis: np.ndarray, extent: float, wavelength: float, direction: float
) -> tuple[np.ndarray, np.ndarray]:
    """The refracted swell's phase at every sea-grid vertex, and where the swell may show.

    :func:`refracted_phase` on the sea grid's own vertices within :data:`SWELL_WINDOW`
    map extents of the centre (every few, at most :data:`SWELL_CELLS` per side),
    interpolated back along each axis; no wave shorter than four grid spacings.

    Parameters
    ----------
    depth:
        Water depth at the sea-grid vertices, ``len(axis)**2`` values (``sea_vertex_maps``).
    axis:
        The sea grid's coordinates along one side, m.
    extent:
        Side of the map, m.
    wavelength:
        Deep-water wavelength of the swell (the wind sea's peak), m.
    direction:
        Direction the waves travel towards, radians anticlockwise from +X.

    Returns
    -------
    (phase, window)
        Float32 arrays of ``len(axis)**2`` values: radians (the plane wave's outside the
        window) and the window's weight (1 inside, 0 outside, smooth between).
    """
    axis = np.asarray(axis, np.float64)
    n = axis.size
    d = np.asarray(depth, np.float64).reshape(n, n)
    k0 = 2.0 * math.pi / wavelength
    half = SWELL_WINDOW * extent
    inside = np.nonzero(np.abs(axis) <= half)[0]
    plane = k0 * (math.cos(direction) * axis[None, :] + math.sin(direction) * axis[:, None])
    phase = plane.copy()
    window = np.zeros((n, n))
    if inside.size >= 4:
        stride = max(1, int(math.ceil(inside.size / SWELL_CELLS)))
        sub = inside[::stride]
        if sub[-1] != inside[-1]:
            sub = np.append(sub, inside[-1])
        spacing = np.gradient(axis)[sub]
        cap = 2.0 * math.pi / (4.0 * np.maximum(spacing[:, None], spacing[None, :]))
        phi = refracted_phase(d[np.ix_(sub, sub)], axis[sub], axis[sub], k0, direction, cap)
        lo, hi = inside[0], inside[-1] + 1
        xs = axis[lo:hi]
        rows = np.array([np.interp(xs, axis[sub], r) for r in phi])  # [len(sub), len(xs)]
        phase[lo:hi, lo:hi] = np.array([np.interp(xs, axis[sub], c) for c in rows.T]).T
        edge = smoothstep(0.0, SWELL_TAPER * half, half - np.abs(axis))
        window = edge[:, None] * edge[None, :]
    return phase.astype(np.float32).ravel(), window.astype(np.float32).ravel()


def wave_gains(
    depth: np.ndarray,
    shelter: np.ndarray,
    spacing: np.ndarray,
    edge: np.ndarray,
    window: np.ndarray,
    wavenumber: float,
    height: float,
) -> dict[str, np.ndarray]:
    """What each sea vertex does to the waves for one wind sea (``CI Sea Waves`` reads it).

    Computed once per setting rather than by the geometry nodes at every frame.

    Parameters
    ----------
    depth, shelter, spacing, edge:
        Per vertex, from :func:`sea_vertex_maps`.
    window:
        Per vertex, where the refracted swell may show (:func:`sea_phase`).
    wavenumber:
        Of the spectrum's peak as drawn, rad/m.
    height:
        Significant wave height, m.

    Returns
    -------
    dict
        Float32 arrays: ``gain`` (the waves' height factor: shoaling ``tanh(k d / 2)``,
        at most the breaker limit ``0.78 d / Hs``, times shelter and ``fade``),
        ``fade`` (the grid: full at 4 vertices per wavelength, none at 2.5, times
        ``edge``), ``swell`` (the refracted swell's share of the waves: none deeper
        than :data:`SWELL_DEEP` peak wavelengths, all shallower than
        :data:`SWELL_FULL`, inside ``window``) and ``surf`` (where the swell's crests
        break: from ``1.6 Hs + 0.3 m`` or :data:`SWELL_FULL` peak wavelengths deep,
        whichever is deeper, all of them from 0.4 of that depth to the waterline, on the
        open sea's side).
    """
    depth = np.asarray(depth, np.float64)
    kd = wavenumber * depth
    shoal = np.minimum(
        np.tanh(0.5 * kd), np.clip(BREAKER_INDEX * depth / max(height, 0.01), 0.0, 1.0)
    )
    rel = np.asarray(spacing, np.float64) * wavenumber
    lo, hi = 2.0 * math.pi / 4.0, 2.0 * math.pi / 2.5
    grid = np.clip((hi - rel) / (hi - lo), 0.0, 1.0)
    fade = grid * np.asarray(edge, np.float64)
    gain = shoal * np.asarray(shelter, np.float64) * fade
    swell = smoothstep(2.0 * math.pi * SWELL_DEEP, 2.0 * math.pi * SWELL_FULL, kd) * np.asarray(
        window, np.float64
    )
    # Waves break from 1.6 Hs + 0.3 m deep, or where the swell has taken over (on a
    # steep beach the first is a strip a vertex wide); all of them by 0.4 of that depth.
    top = max(1.6 * height + 0.3, SWELL_FULL * 2.0 * math.pi / wavenumber)
    surf = smoothstep(top, 0.4 * top, depth) * np.asarray(shelter, np.float64)
    if height <= 0.02:
        surf = np.zeros_like(surf)
    return {
        k: v.astype(np.float32)
        for k, v in (("gain", gain), ("fade", fade), ("swell", swell), ("surf", surf))
    }


SEA_SCALE = 3.0
"""Half-width of the sea in map extents: far enough that the camera sees water to the horizon."""


def sea_axis(resolution: int, extent: float) -> np.ndarray:
    """Vertex coordinates along one side of the sea grid, dense at the island.

    ``x = R * (0.3 u + 0.7 u^3)`` for ``u`` in [-1, 1] and ``R = SEA_SCALE * extent``:
    the spacing at the centre is 0.3 of a uniform grid's and grows slowly out to about
    one extent (where the island's waves are seen), then faster towards the far sea,
    where the waves fade (:func:`sea_vertex_maps`: ``spacing``).
    """
    u = np.linspace(-1.0, 1.0, resolution)
    return (SEA_SCALE * extent * (0.3 * u + 0.7 * u**3)).astype(np.float32)


def sea_wave(params: WaterParams) -> tuple[float, float]:
    """The wind sea the sea grid is drawn for: ``(wavelength, height)`` in metres.

    The spectrum's peak wavelength, not shorter than the shortest detail wave of
    :data:`WAVES` (the grid must carry those too), and the significant wave height.
    """
    lam = peak_wavelength(params.wind_speed, params.fetch, params.spectrum)
    height = significant_height(params.wind_speed, params.fetch, params.spectrum)
    return max(lam, min(w[1] for w in WAVES)), height


def sea_grid(
    heights: np.ndarray, coast_distance: np.ndarray | None, extent: float, params: WaterParams
) -> dict[str, np.ndarray]:
    """Every per-vertex map of the sea grid for one island and one wind sea.

    What the sea's builder writes on its mesh, in one call (the command line computes it
    in its worker process): :func:`sea_vertex_maps` on the grid of :func:`sea_axis`, the
    refracted swell's :func:`sea_phase` for :func:`sea_wave`, and :func:`wave_gains`.

    Parameters
    ----------
    heights, coast_distance:
        The island's heightmap and coast distance (m), as for :func:`sea_vertex_maps`.
    extent:
        Side of the map, m.
    params:
        The water settings (``resolution`` and the wind sea).

    Returns
    -------
    dict
        Float32 arrays of ``resolution**2`` values: ``depth``, ``shelter``, ``spacing``,
        ``edge``, ``phase``, ``window``, ``gain``, ``fade``, ``swell``, ``surf``.
    """
    axis = sea_axis(params.resolution, extent)
    out = sea_vertex_maps(heights, extent, axis, coast_distance)
    del out["shore"]  # the gains' input, not the grid's
    wavelength, height = sea_wave(params)
    out["phase"], out["window"] = sea_phase(
        out["depth"], axis, extent, wavelength, math.radians(params.wind_direction)
    )
    out.update(
        wave_gains(
            out["depth"],
            out["shelter"],
            out["spacing"],
            out["edge"],
            out["window"],
            2.0 * math.pi / wavelength,
            height,
        )
    )
    return out
