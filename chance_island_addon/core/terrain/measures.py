"""How real a relief is: the statistics DESIGN.md §3b compares with a real DEM.

Pure numpy. Every measure takes heights in metres and the cell spacing, so a generated
map and a real elevation model (different sizes, different spacings) compare directly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .erosion import fill_depressions

__all__ = ["ReliefMeasures", "measure_relief", "slope_degrees"]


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
    outlet = water.copy()
    outlet[0, :] = outlet[-1, :] = True
    outlet[:, 0] = outlet[:, -1] = True
    filled = fill_depressions(h, outlet, eps=0.0)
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
