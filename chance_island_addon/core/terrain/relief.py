"""Relief (DESIGN.md §3b): heights made from the seed's masks, on the ``RELIEF_SIZE`` level.

The six steps decide *where* things are: the coastline (land growth), the ridge lines
(walkers) and the range footprints (mountain growth). This module turns them into heights:

1. a **shore profile** of the signed distance to the coast: a beach ramp of
   ``beach_slope`` degrees over ``beach_width`` metres, cliffs on the most exposed
   headlands only (``cliffs``), and under water a shelf that falls to ``sea_depth`` over
   ``shelf_width`` metres;
2. **lowland hills**: multi-octave noise whose amplitude grows inland from the beach;
3. **ranges** from the walkers: a sharp crest along each walker's path at the height it
   walked at, concave flanks falling to the edge of the mountain-growth footprint.

The shore profile is a function of distance in metres, so the full-resolution map
re-applies it to its own, finer coast (:func:`shore_profile`), while everything else is
the coarse *excess* over it, resampled: the same seed gives the same relief at any size.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .derived import coast_distance
from .grid import NEIGHBOURS, REFERENCE_SIZE, box_sum, resample_linear, smooth
from .params import TerrainParams

__all__ = [
    "Relief",
    "compose_relief",
    "cone_centre",
    "cone_field",
    "fbm",
    "ridge_field",
    "shore_profile",
    "stratovolcano",
]

_SPREAD = 1.2  # cells of a 128 grid per growth pass the flanks reach beyond the footprint


@dataclasses.dataclass(frozen=True)
class Relief:
    """The relief on the ``RELIEF_SIZE`` grid, in metres (before erosion)."""

    heights: np.ndarray
    """Shore profile plus lowland plus ranges."""
    mountain: np.ndarray
    """The ranges' part of ``heights``."""
    cliff: np.ndarray
    """0..1, how much of a full cliff the coast next to a cell has."""
    distance: np.ndarray
    """Signed metres to the coast of this grid (positive on land)."""
    lagoon: np.ndarray
    """Bool, water cells of a flooded interior (shallow lagoon)."""
    base: np.ndarray
    """The shore profile part of ``heights`` (beach, cliffs, shelf)."""
    uplift: np.ndarray
    """0..1 uplift rate before the coast ramp: 1 on a full range, the lowland's below."""
    mountain_share: np.ndarray
    """0..1, the ranges' share of ``uplift``."""
    ramp_start: float
    """Metres inland where uplift begins (the beach stays as waves made it)."""
    ramp_width: float
    """Metres over which uplift ramps in after ``ramp_start``."""


def _smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - np.float32(e0)) / np.float32(max(e1 - e0, 1e-9)), 0.0, 1.0)
    return (t * t * (3.0 - 2.0 * t)).astype(np.float32)


def _profile_tables(p: TerrainParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample the shore profile's two parts (no cliff, full cliff minus no cliff) over d."""
    k = math.tan(math.radians(p.beach_slope))
    bw = max(p.beach_width, 1e-3)
    run = max(p.cliff_height / 3.0, 1e-3)
    shelf = 0.2 * p.sea_depth  # the shallow shelf: a fifth of the open-sea depth
    far_land = max(4.0 * bw, run)
    far_sea = max(p.shelf_width, 3.0 * shelf / k)  # tanh(3) is within 0.5 % of 1
    # Dense near the waterline, where the profile bends most.
    d = np.concatenate(
        [-np.geomspace(far_sea, 1e-3, 256), [0.0], np.geomspace(1e-3, far_land, 256)]
    )
    land = d > 0
    dl = np.maximum(d, 0.0)
    s = np.maximum(-d, 0.0)
    # Land: a ramp of slope k at the waterline that levels off at k * bw (tanh keeps the
    # slope continuous, so there is no crease where the lowland begins). A cliff adds
    # most of cliff_height within a run of a third of its height (about 70°).
    beach = k * bw * np.tanh(dl / bw)
    t = np.clip(dl / run, 0.0, 1.0)
    cliff = p.cliff_height * t * t * (3.0 - 2.0 * t)
    # Sea: the beach slope continues under water (1:1 below a cliff) down to a shallow
    # shelf, then the shelf edge falls to the open-sea depth.
    u = np.clip((s - 0.35 * p.shelf_width) / (0.65 * p.shelf_width), 0.0, 1.0)
    edge = (p.sea_depth - shelf) * u * u * (3.0 - 2.0 * u)
    gentle = shelf * np.tanh(k * s / shelf) + edge
    steep = shelf * np.tanh(s / shelf) + edge
    base = np.where(land, beach, -gentle)
    extra = np.where(land, cliff, -(steep - gentle))
    return d, base, extra


def shore_profile(
    d: np.ndarray, cliff: np.ndarray, p: TerrainParams, lagoon: np.ndarray | None = None
) -> np.ndarray:
    """Height of the shore and shelf as a function of the signed coast distance.

    Parameters
    ----------
    d:
        Signed metres to the coast (positive on land), any shape.
    cliff:
        0..1 cliff share of the nearby coast, same shape.
    p:
        Parameters (``beach_width``, ``beach_slope``, ``cliff_height``, ``shelf_width``,
        ``sea_depth``).
    lagoon:
        Optional bool mask of lagoon water, which stays shallow.

    Returns
    -------
    numpy.ndarray
        Float32 metres: 0 at the waterline, a beach rising at ``beach_slope`` and
        levelling off after ``beach_width`` (a cliff adds ``cliff_height`` within a
        few metres), and a sea floor that continues the beach slope, then falls to
        ``-sea_depth`` across the shelf.
    """
    # The profile is base(d) + cliff * extra(d): two table look-ups instead of
    # transcendental functions on every cell of a large map.
    xs, base, extra = _profile_tables(p)
    # Beyond the tables' ends the profile is flat, which is what np.interp gives there
    # (the end values): most of a map lies within them, so look up every cell rather
    # than select the band (a mask, a gather and a scatter of the whole map).
    d64 = np.asarray(d, dtype=np.float64)
    out = np.interp(d64, xs, base).astype(np.float32)
    part = np.interp(d64, xs, extra).astype(np.float32)
    del d64
    part *= np.asarray(cliff, dtype=np.float32)
    out += part
    del part
    if lagoon is not None and lagoon.any():
        # A lagoon is shallow all over: a few metres, whatever the open sea does.
        shallow = np.float32(-0.12 * p.sea_depth)
        out = np.where(lagoon, np.maximum(out, shallow), out).astype(np.float32)
    return out


def fbm(n: int, octaves: int, rng: np.random.Generator, persistence: float = 0.5) -> np.ndarray:
    """Smooth multi-octave value noise on an ``n × n`` grid, normalised to [0, 1].

    Octave ``k`` is a ``(4·2^k + 1)²`` grid of uniform draws, resampled bilinearly and
    box-blurred by half its cell (so no straight creases remain). The draws depend only
    on ``octaves`` and ``rng``, not on ``n``.
    """
    total = np.zeros((n, n), dtype=np.float32)
    amp = 1.0
    for k in range(octaves):
        m = 4 * 2**k + 1
        g = rng.random((m, m), dtype=np.float32)
        up = resample_linear(g, n)
        r = max(1, int(n / (m - 1) / 2))
        if r < n // 2:
            up = box_sum(up, r) / np.float32((2 * r + 1) ** 2)
        total += np.float32(amp) * up
        amp *= persistence
    # float32 scalars: numpy 1.x and 2.x promote a float64 scalar differently.
    lo, hi = (np.float32(v) for v in np.percentile(total, [1.0, 99.0]))
    span = np.float32(max(float(hi - lo), 1e-6))
    return np.clip((total - lo) / span, np.float32(0.0), np.float32(1.0)).astype(np.float32)


def _nearest_value(values: np.ndarray, seeds: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """Spread ``values`` from ``seeds`` cells to every ``reach`` cell (grey dilation).

    Each pass gives every unassigned cell the largest value among its assigned
    8-neighbours, so a cell gets the crest height of the nearest ridge point (ties to
    the higher one). Vectorised; passes = the widest footprint in cells.
    """
    n0, n1 = values.shape
    v = np.where(seeds, values, np.float32(-1.0)).astype(np.float32)
    for _ in range(n0 + n1):
        todo = reach & (v < 0)
        if not todo.any():
            break
        vp = np.pad(v, 1, constant_values=-1.0)
        best = np.full(v.shape, -1.0, dtype=np.float32)
        for dy, dx in NEIGHBOURS:
            np.maximum(best, vp[1 + dy : 1 + dy + n0, 1 + dx : 1 + dx + n1], out=best)
        if not (todo & (best >= 0)).any():
            break
        v = np.where(todo & (best >= 0), best, v)
    return np.maximum(v, 0.0)


def ridge_field(
    ridge: np.ndarray, footprint: np.ndarray, land: np.ndarray, p: TerrainParams
) -> np.ndarray:
    """Range heights (0..1 of the height scale) from the walkers and the footprint.

    Parameters
    ----------
    ridge:
        Float32 crest heights the walkers stamped (0 off their paths), ``MOUNTAIN_SIZE``.
    footprint:
        Bool, where mountain growth reached (the ranges' extent).
    land:
        Bool land of the same grid (flanks stop at the coast).
    p:
        Parameters (``ridge_sharpness``).

    Returns
    -------
    numpy.ndarray
        Float32 ``crest * (1 - t) ** ridge_sharpness`` with ``t`` = distance to the
        ridge over (that distance + distance to the footprint's edge): 1 on the crest,
        0 at the edge of the footprint, concave flanks between.
    """
    crest_cells = ridge > 0
    if not crest_cells.any():
        return np.zeros(ridge.shape, dtype=np.float32)
    # The footprint, widened by a few cells of the grid (on land it grew on): mountain
    # growth spreads only a few cells, and flanks that short would be walls.
    reach = footprint | crest_cells
    grown = coast_distance(reach, 1.0)
    spread = _SPREAD * p.mountain_passes * reach.shape[0] / 128.0
    reach = (grown > -spread) & land
    # Distances in cells: coast_distance of a mask is positive inside, negative outside.
    to_ridge = np.maximum(-coast_distance(crest_cells, 1.0), 0.0)
    to_edge = np.maximum(coast_distance(reach, 1.0), 0.0)
    t = to_ridge / np.maximum(to_ridge + to_edge, 1e-6)
    crest = _nearest_value(ridge, crest_cells, reach)
    # Blur the crest heights along the ranges: saddles and peaks, no Voronoi creases.
    r = 2
    w = box_sum(reach.astype(np.float32), r)
    crest = box_sum(crest * reach, r) / np.maximum(w, 1e-6)
    m = crest * (1.0 - t) ** np.float32(p.ridge_sharpness)
    return np.where(reach, m, 0.0).astype(np.float32)


def cone_centre(land: np.ndarray) -> tuple[float, float, float] | None:
    """Centre (row, column) and radius in cells of a volcano's cone over ``land``.

    The centre is the most inland point; the radius is that of a disc of the island's
    area (a little more). None without land.
    """
    d = coast_distance(land, 1.0)
    if not land.any() or float(d.max()) <= 0.0:
        return None
    cy, cx = np.unravel_index(int(np.argmax(d)), d.shape)
    return float(cy), float(cx), 1.1 * math.sqrt(float(land.sum()) / math.pi)


def cone_field(land: np.ndarray, p: TerrainParams) -> np.ndarray:
    """A volcano's uplift: one cone over the whole island (0..1).

    Used instead of :func:`ridge_field` when ``crater > 0``. ``t`` is 0 at the island's
    most inland point and 1 at the radius of a disc of its area; the uplift is
    ``(1 - t) ** ridge_sharpness``. The erosion's steady state on it carves the
    lowlands' drainage; the cone that stands on them is built afterwards
    (:func:`stratovolcano`).
    """
    cone = cone_centre(land)
    if cone is None:
        return np.zeros(land.shape, dtype=np.float32)
    cy, cx, radius = cone
    yy, xx = np.indices(land.shape, dtype=np.float32)
    r = np.hypot(yy - np.float32(cy), xx - np.float32(cx))
    t = np.clip(r / np.float32(radius), 0.0, 1.0)
    m = (1.0 - t) ** np.float32(p.ridge_sharpness)
    return np.where(land, m, 0.0).astype(np.float32)


_RIM_STEEPER = 12.0  # degrees the flank under the rim is steeper than the talus angle
_FOOT = 0.4  # the cone's slope at its foot, a fraction of the slope under the rim
_GULLIES = 18  # radial gullies reaching up to the rim's shoulder
_GULLY_DEPTH = 0.18  # their deepest cut, a fraction of the rim height (< 0.24 keeps them draining)
_CRATER_WALL = 1.0  # the crater's inner wall at the rim: tan 45°
_CRATER_POWER = 2.5  # the bowl's profile 1 - (r / r_c)^this: its floor flattens as it grows
_RIM_WOBBLE = 0.12  # the rim's radius wanders by about this share (harmonics 2, 3, 5, 8)
_RIM_JAG = 0.06  # and its height by this share of the crater's depth
_BREACH_DEPTH = 0.6  # the breach lowers the rim by this share of the crater's depth
_BREACH_WIDTH = 0.3  # radians: the notch's half-width (a Gaussian in the azimuth)
_BREACH_REACH = 0.5  # its barranco fades out by this share of the way to the foot
_JAG_REACH = 0.08  # the rim's jaggedness, by this share


def stratovolcano(
    h: np.ndarray,
    dist: np.ndarray,
    cone: tuple[float, float, float],
    p: TerrainParams,
    cell: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Build a stratovolcano's cone, crater and radial gullies over ``h``.

    A stratovolcano is built by its eruptions, not lifted: its profile is the
    constructional one of ash and lava resting on their own slope, steepest under the
    rim and flattening to the foot (concave), and water cuts radial gullies into it.
    With ``u`` = 0 at the rim and 1 at the coast (the cone's foot) in every direction,
    the cone's slope falls linearly from about ``tan(talus_angle + 12°)`` under the rim
    to ``_FOOT`` of that at the foot (``H`` makes it so where the coast is as far as its
    median).
    The summit crater (``crater`` × the cone radius) is a flat-floored bowl
    ``H - D (1 - (r / r_c)^2.5)`` with 45° walls at a sharp rim, ``D = r_c / 2.5``; the
    rim's radius and height wander with the azimuth, and one side is breached: a notch
    ``_BREACH_DEPTH × D`` deep whose floor runs out down the flank as a barranco.
    Radial gullies (``_GULLIES`` from the shoulder, twice as many from mid-flank)
    meander in angle and are deepest at mid-flank, fading to nothing at the rim and
    the foot; their depth falls slower than the cone towards the foot, so every gully
    floor drains.

    Parameters
    ----------
    h:
        Heights in metres (the carved island; the cone replaces it where it is higher).
    dist:
        Signed distance to the coast in metres (> 0 on land).
    cone:
        Centre row, centre column and cone radius, as fractions of the map side.
    p:
        Parameters (``crater``, ``talus_angle``, ``height_scale`` caps the rim).
    cell:
        Metres between neighbouring cells.
    rng:
        Generator of the gullies' meanders and depths.

    Returns
    -------
    numpy.ndarray
        Float32 heights.
    """
    n = h.shape[0]
    cy, cx, radius = (v * n for v in cone)
    rc = max(p.crater * radius * cell, 2.0 * cell)
    yy, xx = np.indices(h.shape, dtype=np.float32)
    yy -= np.float32(cy)
    xx -= np.float32(cx)
    r = np.hypot(yy, xx) * np.float32(cell)
    theta = np.arctan2(yy, xx)
    del yy, xx
    # The cone's foot is the coast: u runs from the rim (0) to the coast (1) in every
    # direction, so the flanks are concave all the way down to the beach.
    out = np.maximum(r - np.float32(rc), np.float32(0.0))
    reach = out + np.maximum(dist, np.float32(0.0))
    u = np.clip(out / np.maximum(reach, np.float32(cell)), 0.0, 1.0)
    del out
    # The rim's height: the slope under it is s_rim where the coast is as far as it is
    # in the median direction.
    s_rim = math.tan(math.radians(min(p.talus_angle + _RIM_STEEPER, 60.0)))
    shoulder = (r >= rc) & (r < rc + 2.0 * cell) & (dist > 0)
    if not shoulder.any():
        return h
    # The slope falls linearly along u from s_rim to _FOOT × s_rim: the profile
    # (1 - u) - c (1 - u²) with c = (1 - _FOOT) / 2, 1 - c at the rim.
    c = 0.5 * (1.0 - _FOOT)
    top = min((1.0 - c) * s_rim * float(np.median(reach[shoulder])), p.height_scale)
    del reach
    v = np.float32(1.0) - u
    cone_h = np.float32(top / (1.0 - c)) * (v - np.float32(c) * (np.float32(1.0) - u * u))
    # Gullies: troughs around the cone whose angle meanders with a few random harmonics.
    wiggle = np.zeros(h.shape, dtype=np.float32)
    for m in (2, 3, 5, 7):
        a, b = rng.uniform(0.0, 2.0 * math.pi, 2)
        # A tenth of a radian at most: the gullies wander, they do not spiral.
        amp = np.float32(rng.uniform(0.5, 1.0) * 0.15 / math.sqrt(m))
        wiggle += amp * np.sin(np.float32(m) * theta + np.float32(a) + np.float32(0.5 * b) * u)
    bell = np.float32(16.0) * u * u * v * v
    cut = np.zeros(h.shape, dtype=np.float32)
    for count, start in ((_GULLIES, 0.0), (2 * _GULLIES, 0.35)):
        phase = np.float32(rng.uniform(0.0, 2.0 * math.pi))
        trough = (np.float32(1.0) - np.cos(np.float32(count) * (theta + wiggle) + phase)) * 0.5
        trough = trough**6
        # Each gully its own depth: a slow random modulation around the cone.
        strength = np.float32(0.7) + np.float32(0.3) * np.sin(
            np.float32(rng.integers(2, 6)) * theta + np.float32(rng.uniform(0, 6.3))
        )
        w = bell if start == 0.0 else bell * np.clip((u - start) / 0.25, 0.0, 1.0)
        cut = np.maximum(cut, trough * strength * w * np.float32(0.6 if start else 1.0))
    cone_h -= cut * np.float32(_GULLY_DEPTH * top)
    # The crater: a flat-floored bowl inside a sharp rim, the rim irregular (its radius
    # and height wander with a few harmonics of the azimuth) and breached on one side,
    # where a collapse or an outflow cut a notch whose floor runs out down the flank as
    # the deepest barranco. Drawn after the gullies: they stay as they were.
    depth = np.float32(_CRATER_WALL * rc / _CRATER_POWER)
    wobble = np.zeros(h.shape, dtype=np.float32)
    jag = np.zeros(h.shape, dtype=np.float32)
    for m in (2, 3, 5, 8):
        a, b = rng.uniform(0.0, 2.0 * math.pi, 2)
        wobble += np.float32(_RIM_WOBBLE / math.sqrt(m)) * np.sin(np.float32(m) * theta + a)
        jag += np.float32(1.0 / math.sqrt(m)) * np.sin(np.float32(m) * theta + b)
    rim_r = np.float32(rc) * (np.float32(1.0) + wobble)
    del wobble
    breach_at = rng.uniform(-math.pi, math.pi)
    off = np.angle(np.exp(1j * (theta.astype(np.float64) - breach_at))).astype(np.float32)
    notch = np.exp(-((off / np.float32(_BREACH_WIDTH)) ** 2))
    del off
    # How far the rim is lowered: the breach (a share of the crater's depth) plus the
    # rim's own jaggedness, fading down the flank (the barranco) and into the bowl.
    breach = depth * np.float32(_BREACH_DEPTH) * notch
    jagged = depth * np.float32(_RIM_JAG) * (jag + np.float32(1.2))
    del jag, notch
    q = np.minimum(r / rim_r, 1.0) ** np.float32(_CRATER_POWER)
    bowl = np.float32(top) - depth * (np.float32(1.0) - q)
    # The notch's floor crosses the rim into the bowl.
    bowl = np.minimum(bowl, np.float32(top) - breach - jagged)
    fall = np.clip(np.float32(1.0) - u / np.float32(_BREACH_REACH), 0.0, 1.0)
    cone_h -= breach * fall * fall
    fall = np.clip(np.float32(1.0) - u / np.float32(_JAG_REACH), 0.0, 1.0)
    cone_h -= jagged * fall * fall
    del fall, breach, jagged
    inside = r < rim_r
    cone_h = np.where(inside, bowl, cone_h)
    return np.where(dist > 0, np.maximum(h, cone_h), h).astype(np.float32)


def _exposure(land: np.ndarray, radius: int) -> np.ndarray:
    """Share of water within ``radius`` cells: high on headlands, low in bays."""
    water = (~land).astype(np.float32)
    return box_sum(water, radius) / np.float32((2 * radius + 1) ** 2)


def compose_relief(
    land: np.ndarray,
    lagoon: np.ndarray,
    mountains: np.ndarray,
    p: TerrainParams,
    rng: np.random.Generator,
) -> Relief:
    """Heights on the relief grid from its land mask and the range field.

    Parameters
    ----------
    land:
        Bool land mask of the relief grid (lagoon already flooded).
    lagoon:
        Bool mask of lagoon water.
    mountains:
        Range heights 0..1 (from :func:`ridge_field`), resampled to the relief grid.
    p:
        Parameters.
    rng:
        Generator; draws the lowland noise (a fixed number of draws).

    Returns
    -------
    Relief
        Heights in metres and their parts.
    """
    n = land.shape[0]
    cell = p.extent / n
    d = coast_distance(land, cell)
    np.clip(d, -2.0 * p.extent, 2.0 * p.extent, out=d)
    noise = fbm(n, 6, rng, persistence=0.55)
    # Cliffs on the most exposed coast: a quantile of the headland exposure.
    coast = land & (d < 2.0 * cell)
    expo = _exposure(land, max(2, n // 24))
    cliff = np.zeros((n, n), dtype=np.float32)
    if p.cliffs > 0.0 and p.cliff_height > 0.0 and coast.any():
        lo = float(np.quantile(expo[coast], 1.0 - p.cliffs))
        hi = float(expo[coast].max())
        cliff = _smoothstep(lo, lo + 0.25 * max(hi - lo, 1e-3), expo)
        # Spread along the coast a few cells so a headland is cliffed as one piece.
        cliff = box_sum(cliff, 2) / np.float32(25.0)
        cliff = np.clip(cliff * 1.5, 0.0, 1.0).astype(np.float32)
    base = shore_profile(d, cliff, p, lagoon)
    # Lowland: rolling hills that start after the beach and grow inland.
    inland_max = float(d.max()) if land.any() else 1.0
    start = 0.5 * p.beach_width + (p.cliff_height / 3.0) * cliff
    ramp = np.float32(max(0.25 * inland_max, 4.0 * cell))
    w = np.clip((d - start) / ramp, 0.0, 1.0)
    w = w * w * (3.0 - 2.0 * w)
    inland = np.clip(d / np.float32(max(inland_max, 1e-6)), 0.0, 1.0)
    hs = np.float32(p.height_scale)
    lowland = hs * np.float32(p.hills) * (0.3 * inland + 0.7 * noise) * w
    # Ranges: in the footprint, kept off the beach so shores stay gentle.
    mw = np.clip((d - start) / ramp, 0.0, 1.0)
    mountain = hs * mountains * (mw * mw * (3.0 - 2.0 * mw))
    # Hills and ranges combine smoothly: the higher wins, the lower still adds a little.
    excess = np.maximum(lowland, mountain) + 0.25 * np.minimum(lowland, mountain)
    # Step 5, the seed's smoothing (eq. 9), softens the skeleton the valleys are cut in
    # (its heights and its uplift); the radius is in cells of a REFERENCE_SIZE map.
    r = max(1, int(round(p.smooth_range * n / REFERENCE_SIZE)))
    excess = smooth(excess.astype(np.float32), p.smooth_passes, r)
    heights = np.where(land, base + excess, base).astype(np.float32)
    mountain = np.where(land, mountain, 0.0).astype(np.float32)
    # The same combination without the shore ramp is the uplift rate the erosion
    # carves against (each level ramps it in on its own coast).
    low_u = np.float32(p.hills) * (0.3 * inland + 0.7 * noise)
    rng_u = mountains.astype(np.float32)
    uplift = np.maximum(low_u, rng_u) + 0.25 * np.minimum(low_u, rng_u)
    uplift = smooth(uplift.astype(np.float32), p.smooth_passes, r)
    uplift = np.where(land, uplift, 0.0).astype(np.float32)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(uplift > 0, np.maximum(rng_u - low_u, 0.0) / uplift, 0.0)
    return Relief(
        heights=heights,
        mountain=mountain,
        cliff=cliff,
        distance=d,
        lagoon=lagoon,
        base=base,
        uplift=uplift,
        mountain_share=np.clip(share, 0.0, 1.0).astype(np.float32),
        ramp_start=float(p.beach_width),
        ramp_width=float(ramp),
    )
