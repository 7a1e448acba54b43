"""How real a relief is: the statistics DESIGN.md §3b compares with a real DEM.

Pure numpy. Every measure takes heights in metres and the cell spacing, so a generated
map and a real elevation model (different sizes, different spacings) compare directly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..raster import labels
from .erosion import fill_depressions
from .flow import outlets

__all__ = [
    "CarvingMeasures",
    "FacetMeasures",
    "ReliefMeasures",
    "contour_sinuosity",
    "measure_carving",
    "measure_facets",
    "measure_relief",
    "psd_slope",
    "slope_degrees",
    "tpi",
]


def slope_degrees(h: np.ndarray, dx: float, dy: float | None = None) -> np.ndarray:
    """Slope angle in degrees by central differences (one-sided at the edges).

    Parameters
    ----------
    h:
        Heights in metres ``(ny, nx)``.
    dx, dy:
        Metres between columns and between rows (``dy`` defaults to ``dx``).
    """
    h = np.asarray(h, dtype=np.float64)
    gy, gx = np.gradient(h, dy if dy is not None else dx, dx)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


@dataclasses.dataclass(frozen=True)
class ReliefMeasures:
    """Statistics of one relief (angles in degrees, fractions in [0, 1])."""

    slope_median: float
    """Median slope of the land."""
    slope_p95: float
    """95th percentile of the land slope."""
    flat_fraction: float
    """Share of the land flatter than 2°."""
    coast_slope_median: float
    """Median slope of the coast cells (land next to water); nan without a coast."""
    coast_steep_fraction: float
    """Share of the coast cells steeper than 35°; nan without a coast."""
    hypsometric_integral: float
    """(mean - min) / (max - min) of the land heights: ~0.5 mature, low = eroded."""
    depression_fraction: float
    """Share of the land in closed depressions (cells a priority-flood fill raises)."""

    def as_dict(self) -> dict[str, float]:
        """The measures by name (for reports)."""
        return dataclasses.asdict(self)


def measure_relief(
    h: np.ndarray,
    dx: float,
    dy: float | None = None,
    land: np.ndarray | None = None,
    depth_tolerance: float = 0.05,
) -> ReliefMeasures:
    """Measure a relief.

    Parameters
    ----------
    h:
        Heights in metres ``(ny, nx)``.
    dx, dy:
        Metres between columns and rows.
    land:
        Bool cells to measure; default ``h > 0``. Water drains every cell (an outlet),
        and so does the map border.
    depth_tolerance:
        Metres a fill must raise a cell for it to count as in a depression (ignores
        rounding and the drainage slope the fill adds).

    Returns
    -------
    ReliefMeasures
        The statistics; nan where a set is empty.
    """
    h = np.asarray(h, dtype=np.float32)
    land = (h > 0) if land is None else np.asarray(land, dtype=bool)
    if not land.any():
        nan = math.nan
        return ReliefMeasures(nan, nan, nan, nan, nan, nan, nan)
    s = slope_degrees(h, dx, dy)
    ls = s[land]
    # Coast: land with a water 4-neighbour (inside the map).
    water = ~land
    wp = np.pad(water, 1, constant_values=False)
    ny, nx = h.shape
    touch = wp[:-2, 1:-1] | wp[2:, 1:-1] | wp[1:-1, :-2] | wp[1:-1, 2:]
    coast = land & touch
    cs = s[coast]
    hl = h[land].astype(np.float64)
    lo, hi = float(hl.min()), float(hl.max())
    hyps = (float(hl.mean()) - lo) / (hi - lo) if hi > lo else math.nan
    outlet = outlets(water)
    filled = fill_depressions(h, outlet)
    pit = (filled - h > np.float32(depth_tolerance)) & land
    return ReliefMeasures(
        slope_median=float(np.median(ls)),
        slope_p95=float(np.percentile(ls, 95)),
        flat_fraction=float((ls < 2.0).mean()),
        coast_slope_median=float(np.median(cs)) if cs.size else math.nan,
        coast_steep_fraction=float((cs > 35.0).mean()) if cs.size else math.nan,
        hypsometric_integral=hyps,
        depression_fraction=float(pit.sum() / land.sum()),
    )


# --- how carved the uplands are (valleys, channels, contours, roughness) ---------------


def _ring_offsets(r: float) -> list[tuple[int, int]]:
    """Integer offsets at distance ``r ± 0.5`` cells: a one-cell-wide ring."""
    ri = int(math.ceil(r + 0.5))
    out = []
    for dy in range(-ri, ri + 1):
        for dx in range(-ri, ri + 1):
            if abs(math.hypot(dy, dx) - r) <= 0.5:
                out.append((dy, dx))
    return out


def tpi(h: np.ndarray, radius: float) -> np.ndarray:
    """Topographic position: ``(ring mean - h) / (ring max - ring min)``.

    The ring is one cell wide at ``radius`` cells (edge cells repeated). Positive in
    valleys, negative on ridges, about 0 on planes; 0 where the ring is flat.
    """
    h = np.asarray(h, dtype=np.float32)
    ny, nx = h.shape
    offs = _ring_offsets(radius)
    pad = max(max(abs(dy), abs(dx)) for dy, dx in offs)
    hp = np.pad(h, pad, mode="edge")
    total = np.zeros(h.shape, dtype=np.float64)
    hi = np.full(h.shape, -np.inf, dtype=np.float32)
    lo = np.full(h.shape, np.inf, dtype=np.float32)
    for dy, dx in offs:
        v = hp[pad + dy : pad + dy + ny, pad + dx : pad + dx + nx]
        total += v
        np.maximum(hi, v, out=hi)
        np.minimum(lo, v, out=lo)
    span = hi - lo
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (total / len(offs) - h) / span
    return np.where(span > 0, t, 0.0).astype(np.float32)


def _contour_length(f: np.ndarray, level: float) -> float:
    """Length in cells of the ``level`` contour of ``f`` (marching squares, vectorised)."""
    a = f[:-1, :-1] - level  # corners of every square: a b / c d
    b = f[:-1, 1:] - level
    c = f[1:, :-1] - level
    d = f[1:, 1:] - level

    def cross(u, v):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = u / (u - v)
        return ((u > 0) != (v > 0)), np.clip(np.nan_to_num(t), 0.0, 1.0)

    top_c, top_t = cross(a, b)  # point (x = t, y = 0)
    bot_c, bot_t = cross(c, d)  # (t, 1)
    lef_c, lef_t = cross(a, c)  # (0, t)
    rig_c, rig_t = cross(b, d)  # (1, t)
    pts = [
        (top_c, top_t, np.zeros_like(top_t)),
        (bot_c, bot_t, np.ones_like(bot_t)),
        (lef_c, np.zeros_like(lef_t), lef_t),
        (rig_c, np.ones_like(rig_t), rig_t),
    ]
    count = top_c.astype(np.int8) + bot_c + lef_c + rig_c
    total = 0.0
    # Two crossings: one segment between them.
    two = count == 2
    xs, ys = [], []
    for cm, x, y in pts:
        xs.append(np.where(cm & two, x, np.nan))
        ys.append(np.where(cm & two, y, np.nan))
    xs = np.stack(xs)[:, two]
    ys = np.stack(ys)[:, two]
    order = np.argsort(np.isnan(xs), axis=0, kind="stable")[:2]
    x2 = np.take_along_axis(xs, order, axis=0)
    y2 = np.take_along_axis(ys, order, axis=0)
    total += float(np.hypot(x2[0] - x2[1], y2[0] - y2[1]).sum())
    # Saddles (four crossings): two segments, paired around the corners.
    four = count == 4
    if four.any():
        tt, bt, lt, rt = top_t[four], bot_t[four], lef_t[four], rig_t[four]
        s1 = np.hypot(tt, lt) + np.hypot(1.0 - bt, 1.0 - rt)  # cut corners a and d
        s2 = np.hypot(1.0 - tt, rt) + np.hypot(bt, 1.0 - lt)  # cut corners b and c
        total += float(np.minimum(s1, s2).sum())
    return total


def contour_sinuosity(h: np.ndarray, land: np.ndarray, share: float = 0.5) -> float:
    """Length of the longest closed contour at ``share`` of the land's relief over the
    perimeter of a circle of the same area.

    The contour is the outline of the largest (8-connected) part of the land above the
    level, its holes filled; 1 for a round hill, large for one cut by valleys.
    """
    h = np.asarray(h, dtype=np.float32)
    land = np.asarray(land, dtype=bool)
    if not land.any():
        return math.nan
    level = float(share * h[land].max())
    above = land & (h >= level)
    if not above.any():
        return math.nan
    lab = labels(above)
    ids, counts = np.unique(lab[lab >= 0], return_counts=True)
    part = lab == ids[np.argmax(counts)]
    # Fill holes: what is not the part and not reached from the map's border.
    rows, cols = np.flatnonzero(part.any(axis=1)), np.flatnonzero(part.any(axis=0))
    y0, y1, x0, x1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    sub = np.pad(part[y0:y1, x0:x1], 1)
    outside = labels(~sub)
    filled = outside != outside[0, 0]
    hs = np.pad(h[y0:y1, x0:x1], 1, mode="edge")
    # The outline follows h where it crosses the level, the filled mask elsewhere.
    eps = np.float32(1e-4 * max(abs(level), 1.0))
    f = np.where(filled, np.maximum(hs, level + eps), np.minimum(hs, level - eps))
    length = _contour_length(f, level)
    area = float(filled.sum())
    return length / (2.0 * math.sqrt(math.pi * area))


def psd_slope(h: np.ndarray, land: np.ndarray | None = None) -> float:
    """Slope β of the radially averaged power spectrum, ``P(k) ~ k^-β``.

    Over the land's bounding box (the sea clipped to 0) with a fitted plane removed,
    fitted over wavelengths from 4 cells to half the box. matplotlib's two sample DEMs
    give 3.0 (Jacksboro fault) and 2.3 (topobathy); a surface too smooth at small
    scales gives a larger β.
    """
    h = np.asarray(h, dtype=np.float64)
    land = (h > 0) if land is None else np.asarray(land, dtype=bool)
    if land.any():
        rows, cols = np.flatnonzero(land.any(axis=1)), np.flatnonzero(land.any(axis=0))
        h = np.where(land, h, 0.0)[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    ny, nx = h.shape
    yy, xx = np.mgrid[0:ny, 0:nx]
    design = np.stack([np.ones(h.size), yy.ravel(), xx.ravel()], axis=1)
    coef, *_ = np.linalg.lstsq(design, h.ravel(), rcond=None)
    h = h - (design @ coef).reshape(h.shape)
    power = np.abs(np.fft.fft2(h)) ** 2
    ky = np.fft.fftfreq(ny)[:, None]
    kx = np.fft.fftfreq(nx)[None, :]
    k = np.hypot(ky, kx)
    side = min(ny, nx)
    lo, hi = 2.0 / side, 0.25
    edges = np.geomspace(lo, hi, 16)
    which = np.digitize(k.ravel(), edges)
    p = power.ravel()
    kk, pp = [], []
    for i in range(1, len(edges)):
        sel = which == i
        if sel.any():
            kk.append(float(k.ravel()[sel].mean()))
            pp.append(float(p[sel].mean()))
    if len(kk) < 3:
        return math.nan
    return float(-np.polyfit(np.log(kk), np.log(pp), 1)[0])


@dataclasses.dataclass(frozen=True)
class CarvingMeasures:
    """How carved the uplands are (the upland: land above 20 % of its relief)."""

    valley_fraction: float
    """Share of upland cells with ``tpi > 0.05`` (ring radius 2 % of the map side)."""
    channel_concavity: float
    """Median ``tpi`` of upland cells draining at least 0.2 % of the land (D8)."""
    sinuosity: float
    """Contour sinuosity at 50 % of the land relief (:func:`contour_sinuosity`)."""
    psd_beta: float
    """Power-spectrum slope (:func:`psd_slope`)."""

    def as_dict(self) -> dict[str, float]:
        """The measures by name (for reports)."""
        return dataclasses.asdict(self)


def measure_carving(h: np.ndarray, land: np.ndarray | None = None) -> CarvingMeasures:
    """Valley fraction, channel concavity, contour sinuosity and PSD slope of a relief.

    Parameters
    ----------
    h:
        Heights ``(ny, nx)`` (any unit: every measure is scale free).
    land:
        Bool land; default ``h > 0``. The rest and the map border drain the land.

    Returns
    -------
    CarvingMeasures
        The four measures (nan where there is no upland).
    """
    from .flow import accumulate, route

    h = np.asarray(h, dtype=np.float32)
    land = (h > 0) if land is None else np.asarray(land, dtype=bool)
    if not land.any():
        nan = math.nan
        return CarvingMeasures(nan, nan, nan, nan)
    top = float(h[land].max())
    upland = land & (h > 0.2 * top)
    t = tpi(h, 0.02 * max(h.shape))
    outlet = outlets(~land)
    area = accumulate(route(h, outlet), np.ones(h.shape, dtype=np.float32))
    channel = upland & (area >= 0.002 * land.sum())
    return CarvingMeasures(
        valley_fraction=float((t[upland] > 0.05).mean()) if upland.any() else math.nan,
        channel_concavity=float(np.median(t[channel])) if channel.any() else math.nan,
        sinuosity=contour_sinuosity(h, land, 0.5),
        psd_beta=psd_slope(h, land),
    )


# --- facets: slopes piled up at one angle, planes (issue 25) ----------------------------


@dataclasses.dataclass(frozen=True)
class FacetMeasures:
    """How faceted the upland is (the upland: land above 20 % of its relief; degrees)."""

    slope_mode: float
    """Centre of the modal 1° bin of the upland slopes."""
    talus_share: float
    """Share of upland cells within ±1.5° of ``slope_mode``."""
    planar_share: float
    """Share of upland cells steeper than 15° whose 5×5 window a least-squares plane
    explains with R² > 0.99."""
    slope_p50: float
    """Median upland slope."""

    def as_dict(self) -> dict[str, float]:
        """The measures by name (for reports)."""
        return dataclasses.asdict(self)


def plane_r2(h: np.ndarray, dx: float, dy: float | None = None) -> np.ndarray:
    """R² of the least-squares plane through every cell's 5×5 window (edges repeated).

    On the symmetric window the plane's two slopes are independent sums (``Σ u z / Σ u²``),
    so the explained variance is ``(Σ u z)² / Σ u² + (Σ v z)² / Σ v²`` over the window's
    total variance; 1 where the window is exactly flat (a plane too). ``dx``/``dy`` do not
    change R² but keep the signature of the other measures.
    """
    del dx, dy  # R² is scale free
    h = np.asarray(h, dtype=np.float64)
    ny, nx = h.shape
    hp = np.pad(h, 2, mode="edge")
    s1 = np.zeros(h.shape)
    s2 = np.zeros(h.shape)
    su = np.zeros(h.shape)
    sv = np.zeros(h.shape)
    for v in range(-2, 3):
        for u in range(-2, 3):
            d = hp[2 + v : 2 + v + ny, 2 + u : 2 + u + nx] - h  # relative: no cancellation
            s1 += d
            s2 += d * d
            if u:
                su += u * d
            if v:
                sv += v * d
    total = s2 - s1 * s1 / 25.0
    explained = (su * su + sv * sv) / 50.0  # Σ u² = Σ v² = 50 on a 5×5 window
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = explained / total
    return np.where(total > 1e-12, np.minimum(r2, 1.0), 1.0)


def measure_facets(
    h: np.ndarray, dx: float, dy: float | None = None, land: np.ndarray | None = None
) -> FacetMeasures:
    """Slope mode, talus share, planar share and median slope of the upland (issue 25).

    Parameters
    ----------
    h:
        Heights in metres ``(ny, nx)``.
    dx, dy:
        Metres between columns and rows.
    land:
        Bool land; default ``h > 0``. The upland is the land above its lowest height plus
        20 % of its relief.

    Returns
    -------
    FacetMeasures
        nan where there is no upland.
    """
    h = np.asarray(h, dtype=np.float32)
    land = (h > 0) if land is None else np.asarray(land, dtype=bool)
    if not land.any():
        nan = math.nan
        return FacetMeasures(nan, nan, nan, nan)
    hl = h[land]
    lo = float(hl.min())
    upland = land & (h > lo + 0.2 * (float(hl.max()) - lo))
    if not upland.any():
        nan = math.nan
        return FacetMeasures(nan, nan, nan, nan)
    s = slope_degrees(h, dx, dy)
    su = s[upland]
    counts = np.bincount(np.floor(su).astype(np.int64))
    mode = float(np.argmax(counts)) + 0.5
    talus_share = float((np.abs(su - mode) <= 1.5).mean())
    steep = upland & (s > 15.0)
    planar = float((plane_r2(h, dx, dy)[steep] > 0.99).sum() / upland.sum())
    return FacetMeasures(
        slope_mode=mode,
        talus_share=talus_share,
        planar_share=planar,
        slope_p50=float(np.median(su)),
    )
