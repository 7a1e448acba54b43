"""The relief carved into the uplift, level by level up the zoom stack (DESIGN.md §3b).

:func:`carve` solves the stream-power steady state (:mod:`.erosion`) first on a 64²
grid, then on 128² and 256² (the relief grid), then at every doubling of the land's
zoom stack up to the map's own resolution. Each level starts from the previous level's
heights upsampled, takes the uplift resampled onto its own coast (zero at the shore,
rising over the lowland ramp) with a little noise of its own cell size, and runs a few
sweeps: the large valleys are those of the coarse levels (the same seed gives the same
valleys at every size), and each level adds the gullies of its own cell size. Hillslopes
follow nonlinear creep's steady state (:func:`.erosion.hillslope_slope`): convex at the
divides, steepening towards a critical angle that varies with the rock's strength (a smooth
field and joints from cell to cell) without standing on it. On the finest level and on the
512² level (not on a crater cone) the hillslopes are then cut into: channels sink towards
a hillslope-capped steady state (valleys) and a short transient incision cuts gullies
(:func:`_valleys_and_gullies`); faces steeper than their rock's angle collapse to it.
Maps of 129² to 512² are carved at 512² and averaged down (``generate``).

Random numbers come from generators made from one seed drawn from the island's
generator at a fixed point, one per level, so adding finer levels never changes the
coarser ones.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..raster import bounding_box
from .derived import coast_distance, slope
from .erosion import (
    blur,
    cut_gullies,
    diffuse,
    integrate_steady_state,
    solve_steady_state,
    talus,
    thermal_erosion,
)
from .flow import FlowStack, accumulate, outlets, route
from .grid import RELIEF_SIZE, resample_linear
from .params import ProgressFn, TerrainParams
from .relief import Relief, fbm

__all__ = ["CarveResult", "carve", "cone_drainage"]

COARSEST = 64
"""Cells per side of the first level solved (where the uplift is calibrated)."""
_NOISE = 0.35  # relative uplift noise at each level's own cell size
_ROUGH = 3.0  # start-surface roughness at each level, in cells of relief at the talus slope
_ROUGH_RADIUS = 3  # its correlation radius in cells
_ROUGH_UPTO = 512  # levels up to this size are roughened
_ROUGH_ALL = False
_DIFFUSION = 1  # creep passes after every sweep up to the relief grid (finer: one at the end)
_FINAL_DIFFUSION = 3  # creep passes on the finest level
_FINAL_DIFFUSION_CUT = 1  # when valleys and gullies were cut there (see ``cut`` in carve)
_COLLAPSE_PASSES = 4  # talus collapse passes on the finest level per 512 cells (up to 1024)
# The finest level's valleys: channels draining (extent / _VALLEY_FROM)² (or
# _VALLEY_CELLS cells) to (_VALLEY_FROM / _VALLEY_TO)² times that sink from the steady
# state by up to _VALLEY_DEPTH of its difference from the hillslope-capped steady state
# (hillslopes drain (extent / _HILL_CELLS)²); their walls collapse to the talus angle in
# _VALLEY_COLLAPSE passes.
_HILL_CELLS = 160
_VALLEY_FROM = 300
_VALLEY_TO = 60
_VALLEY_CELLS = 8  # and at least this many cells of the level (coarse maps: fewer, wider)
_VALLEY_DEPTH = 0.9
_VALLEY_COLLAPSE = 8
# Then gullies: _GULLY_PASSES passes of a transient incision on the faces stream power
# alone would hold steeper than their rock's angle, heads at _GULLY_HEAD cells of
# drainage, F = 1 at _GULLY_AREA cells more.
_GULLY_PASSES = 4
_CUT_LEVEL = 512  # a level cut even when finer ones follow
_GULLY_HEAD = 24
_GULLY_AREA = 4
_GULLY_MARGIN = 4  # cells around the faces' box that drain them
_AREA0_CELLS = 256  # hillsides below a cell of a map this size are as steep as its channel heads
_CALIBRATION_DIVISOR = 3  # the calibration's sweeps: a third of the coarsest level's
_COARSE_DIVISOR = 4  # the 128 and 256 levels run this fraction of the coarsest's sweeps
_TOP_SWEEPS = 2
_TOP_FROM = 1 << 30
_FLOOR_SWEEPS = 2  # sweeps on every level finer than the relief grid
# Hillslopes: nonlinear creep (erosion.hillslope_slope) whose slope reaches 0.62 of the
# critical slope _HILL_LENGTH_SHARE of the extent below a divide; the critical angle is
# the talus angle ± _STRENGTH_SPREAD degrees, varying with the rock's strength (a smooth
# field of _STRENGTH_OCTAVES octaves), so no one angle holds the faces everywhere.
_HILL_LENGTH_SHARE = 0.02
_JOINT_SPREAD = 1.0  # joints: cell-to-cell strength noise (std about 0.6 of _STRENGTH_SPREAD, ~4°)
_STRENGTH_SPREAD = 10.0
_STRENGTH_OCTAVES = 4
_FINER_DROP = 3.0  # degrees off the critical angle per doubling of the level above 512²
_FINER_UPTO = 1.0  # for this many doublings at most (finer levels take that of 1024²)


@dataclasses.dataclass(frozen=True)
class CarveResult:
    """The carved relief on the finest level solved (``size`` per side)."""

    excess: np.ndarray
    """Metres above the shore profile (0 at the coast and at sea)."""
    area: np.ndarray
    """Drainage area in m² (rain-weighted)."""
    sediment: np.ndarray
    """Metres of alluvium on valley floors and fans."""
    land: np.ndarray
    """Bool land of the finest level."""
    coast_cells: np.ndarray
    """Signed distance to that land's coast in cells (positive on land)."""


def _block_mean(a: np.ndarray, f: int) -> np.ndarray:
    n = a.shape[0] // f
    return a.reshape(n, f, n, f).mean(axis=(1, 3), dtype=np.float32)


def _sweeps(p: TerrainParams, size: int) -> int:
    """Sweeps at one level: the full count on the coarsest, fewer above it."""
    if size <= COARSEST:
        return p.erosion_iterations
    if size <= RELIEF_SIZE:
        return max(1, p.erosion_iterations // _COARSE_DIVISOR)
    return max(1, min(_TOP_SWEEPS if size >= _TOP_FROM else _FLOOR_SWEEPS, p.erosion_iterations))


def carve(
    relief: Relief,
    lands: dict[int, np.ndarray],
    rain: np.ndarray,
    p: TerrainParams,
    seed: int,
    progress: ProgressFn | None = None,
) -> CarveResult:
    """Carve the uplift of ``relief`` level by level up to the finest land in ``lands``.

    Parameters
    ----------
    relief:
        The relief grid's skeleton, uplift and shore data (``RELIEF_SIZE``).
    lands:
        Bool land (lagoon already flooded) of every zoom level finer than the relief
        grid, by size.
    rain:
        Rain per cell on the relief grid (mean about ``rainfall``).
    p:
        Parameters (``erosion_strength``, ``erosion_iterations``, ``talus_angle``,
        ``height_scale``, ``beach_width``, ``extent``).
    seed:
        Seed of the per-level generators.
    progress:
        Optional ``progress(fraction, stage)`` (fractions 0.35 to 0.5).

    Returns
    -------
    CarveResult
        On the finest level.
    """
    land256 = relief.distance > 0
    sizes = [COARSEST, 2 * COARSEST, RELIEF_SIZE] + sorted(s for s in lands if s > RELIEF_SIZE)
    skeleton = relief.heights - relief.base
    steep = talus(p.talus_angle)
    uplift = relief.uplift
    # The rock's strength, -1..1 on the relief grid (its own generator: the levels' draws
    # stay as they were), and the hillslope length in metres.
    strength = np.float32(2.0) * fbm(
        RELIEF_SIZE, _STRENGTH_OCTAVES, np.random.default_rng([seed, 7])
    ) - np.float32(1.0)
    hill_length = _HILL_LENGTH_SHARE * p.extent
    # Hillsides below the coarsest level's cell area are as steep as its channel heads.
    area0 = (p.extent / _AREA0_CELLS) ** 2
    target = None
    h = None
    # Valleys and gullies on the finest level (and the 512² one); not on a volcano's cone
    # (cut at its low talus angle, the gullies' walls reached 40-60° and the cone no
    # longer read as one).
    cut = sizes[-1] >= RELIEF_SIZE and p.crater == 0.0
    k = 1.0
    for i, size in enumerate(sizes):
        if progress is not None:
            progress(0.35 + 0.15 * i / len(sizes), f"carving valleys at {size}")
        if size < RELIEF_SIZE:
            f = RELIEF_SIZE // size
            land = _block_mean(land256.astype(np.float32), f) > 0.5
        elif size == RELIEF_SIZE:
            land = land256
        else:
            land = lands[size]
        cell = p.extent / size
        rng = np.random.default_rng([seed, size])
        out = np.zeros((size, size), dtype=np.float32)
        area = np.zeros((size, size), dtype=np.float64)
        box = bounding_box(land, 2)
        if box is None:
            h = out
            continue
        # Everything below is on the land's bounding box (plus two cells of sea).
        shape = (box[0].stop - box[0].start, box[1].stop - box[1].start)
        sub = land[box]
        # The uplift on this level's own coast: none on the beach, the lowland ramp in.
        # The finest level measures the whole map's coast (the map reuses it).
        if size == sizes[-1]:
            d_cells = coast_distance(land, 1.0)
            d = d_cells[box] * np.float32(cell)
        else:
            d = coast_distance(sub, cell)
        ramp = np.clip((d - np.float32(relief.ramp_start)) / np.float32(relief.ramp_width), 0, 1)
        ramp = ramp * ramp * (3.0 - 2.0 * ramp)
        up = uplift[box] if size == RELIEF_SIZE else resample_linear(uplift, size, box)
        # Detail of this level's own cell size: the network branches at every scale.
        noise = blur(rng.random(shape, dtype=np.float32), 1) - np.float32(0.5)
        up = up * ramp * (np.float32(1.0) + np.float32(2.0 * _NOISE) * noise)
        up = np.where(sub, up, np.float32(0.0)).astype(np.float32)
        jitter = rng.integers(0, 256, size=shape, dtype=np.uint8)
        st = strength[box] if size == RELIEF_SIZE else resample_linear(strength, size, box)
        # Joints: the strength varies from cell to cell too (its own generator).
        joints = blur(np.random.default_rng([seed, size, 7]).random(shape, dtype=np.float32), 1)
        joints -= np.float32(0.5)
        # (a 3×3 mean of uniform -0.5..0.5 has a std of 0.096: ×6 makes it 0.58)
        st = st + np.float32(6.0 * _JOINT_SPREAD) * joints
        crit_deg = np.float32(p.talus_angle) + np.float32(_STRENGTH_SPREAD) * st
        if size > _CUT_LEVEL:
            # Slopes measured on finer cells are steeper (the faces between gullies a
            # cell or two apart): the critical angle drops 3° at 1024² so the faces of
            # the same rock stand at about the same angle as at 512² (upland mode 45.5°
            # -> 34.5° with the dome, 38.5° without the drop, seed 2). Finer levels keep
            # 1024²'s: dropping on (9° at 4096²) cost 30 % more CPU there and lowered
            # the peak from 76 to 62 m.
            crit_deg -= np.float32(_FINER_DROP * min(math.log2(size / _CUT_LEVEL), _FINER_UPTO))
        del joints
        crit = np.tan(np.radians(crit_deg))  # float32: the slope cap needs no more
        del st
        r = rain[box] if size == RELIEF_SIZE else resample_linear(rain, size, box)
        if h is None:
            start = _block_mean(skeleton, RELIEF_SIZE // size)[box]
        else:
            start = resample_linear(h, size, box)
            # Bilinear patches are planes a coarse cell wide whose D8 directions are all
            # alike: routed as they are, the coarse grid shows through as rectangles in
            # a hillshade. A 3×3 mean rounds their creases.
            start = blur(start, 1)
        bump = None
        if h is not None and size <= _ROUGH_UPTO:
            # Roughen the upsampled surface by a few cells' worth of relief of this level:
            # its first routing then branches at this level's scale, and the steady state
            # deepens the new tributaries into gullies.
            bump = blur(rng.random(shape, dtype=np.float32), _ROUGH_RADIUS)
            bump -= np.float32(0.5)
            bump *= np.float32(_ROUGH * cell * min(steep, 1.0) / max(bump.std(), 1e-6))
            if not _ROUGH_ALL:
                start = start + bump
        start = np.where(sub, start, np.float32(0.0))
        sweeps = _sweeps(p, size)
        if size == COARSEST:
            # Calibrate: the steady state is linear in 1/K, so solve once with K = 1 and
            # choose K so the highest uplift (1 on a full range) reaches the height scale
            # (at erosion strength 1; a stronger one wears the island lower).
            hb, _, _, _ = solve_steady_state(
                start,
                up,
                sub,
                r,
                cell,
                1.0,
                np.inf,
                max(1, sweeps // _CALIBRATION_DIVISOR),
                jitter,
                area0=area0,
                # K = 1 is arbitrary: a floor in its units would depend on the extent.
                min_slope=1e-9,
            )
            top = float(hb.max())
            target = p.height_scale * max(float(up.max()), 1e-3) / p.erosion_strength
            k = max(top, 1e-6) / target
            start = hb * np.float32(1.0 / k)
        hb, ab, k, stack = solve_steady_state(
            start,
            up,
            sub,
            r,
            cell,
            k,
            crit,
            sweeps,
            jitter,
            _DIFFUSION if size <= RELIEF_SIZE else 0,
            area0,
            None,
            (bump if _ROUGH_ALL and bump is not None else None),
            hill_length=hill_length,
        )
        if cut and (size == sizes[-1] or size == _CUT_LEVEL):
            # The finest level cuts its valleys and gullies (hb was integrated on that
            # stack, without creep), and so does the 512² level, where the default
            # islands are carved: every finer map starts from the same valleys.
            hb, ab = _valleys_and_gullies(
                hb, stack, ab, up, sub, r, cell, k, crit, area0, jitter, p, hill_length
            )
        out[box] = hb
        area[box] = ab
        h = out
    assert h is not None
    # Creep rounds the finest crests once more. Faces left steeper than the talus slope
    # between neighbouring flow paths collapse. On the land's box, like the levels.
    cell = p.extent / h.shape[0]
    sediment = np.zeros_like(h)
    box = bounding_box(land, 2)
    if box is not None:
        rounded = diffuse(h[box], land[box], _FINAL_DIFFUSION_CUT if cut else _FINAL_DIFFUSION)
        # The same slope-trimming reach in metres up to 1024² (the gullies' walls are
        # cells wide: finer maps need more passes); beyond, the cost grows too fast.
        passes = _COLLAPSE_PASSES * (min(max(1, h.shape[0] // 512), 2) if cut else 1)
        h[box] = thermal_erosion(rounded, land[box], cell, p.talus_angle, 0, passes, crit_deg)
        sediment[box] = alluvium(h[box], area[box], cell)
    return CarveResult(excess=h, area=area, sediment=sediment, land=land, coast_cells=d_cells)


def _valleys_and_gullies(
    h: np.ndarray,
    stack: FlowStack,
    area: np.ndarray,
    up: np.ndarray,
    land: np.ndarray,
    rain: np.ndarray,
    cell: float,
    k: float,
    crit: np.ndarray,
    area0: float,
    jitter: np.ndarray,
    p: TerrainParams,
    hill_length: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Deepen a level's valleys and cut gullies into its faces.

    The steady state holds most of the upland on hillslopes near their critical slope:
    faces between the channels (few valleys, no gullies, too smooth a spectrum), which are
    also what carries the peaks. Two steps carve them without lowering the crests:

    1. Valleys: the steady state again on the same drainage tree, with every channel
       draining more than a hillslope no steeper than a talus face draining one (Stock &
       Dietrich's colluvial valleys). Channels (by drainage area) sink part of the way
       to it; crests and spurs, which drain little, keep their height. The walls the
       channels leave steeper than their rock's critical angle collapse to it (V-shaped
       valleys).
    2. Gullies: a few passes of an implicit stream-power step without uplift
       (:func:`.erosion.cut_gullies`) on the faces (where stream power alone would be
       steeper than the rock's angle), each routed anew so the deeper rills capture
       their neighbours.

    Returns
    -------
    tuple
        Heights and the drainage area (m²) of the last routing, on ``h``'s grid.
    """
    hill = integrate_steady_state(
        stack,
        np.zeros(h.shape, dtype=np.float32),
        up,
        area,
        cell,
        k,
        crit,
        area0,
        hill_area=(p.extent / _HILL_CELLS) ** 2,
        hill_length=hill_length,
    )
    # 0 below the valleys' drainage, 1 above it, log-linear between (monotone along
    # the flow, so no cell sinks below its receiver).
    lo = 2.0 * max(math.log(p.extent / _VALLEY_FROM), math.log(_VALLEY_CELLS**0.5 * cell))
    hi = lo + 2.0 * math.log(_VALLEY_FROM / _VALLEY_TO)
    w = np.clip((np.log(area) - lo) / (hi - lo), 0.0, 1.0).astype(np.float32)
    w *= np.float32(_VALLEY_DEPTH)
    h = h - w * (h - hill)
    collapse = np.degrees(np.arctan(crit))  # faces collapse at their rock's own angle
    h = thermal_erosion(h, land, cell, p.talus_angle, 0, _VALLEY_COLLAPSE, collapse)
    # The faces: where stream power alone would be steeper than the rock's angle.
    faces = up / (k * np.sqrt(area + area0)) >= 0.999 * crit
    # Only the faces cut: all passes but the last route them on their own box (plus a
    # margin that drains them), whose border drains like the sea; the water they cut
    # with comes from higher ground, inside it. The last pass routes the whole land, so
    # the drainage returned is that of the surface the map keeps, everywhere.
    weight = faces.astype(np.float32)
    args = (_GULLY_AREA * cell * cell, _GULLY_HEAD * cell * cell)
    win = bounding_box(faces, _GULLY_MARGIN)
    if win is not None and _GULLY_PASSES > 1:
        cut, _ = cut_gullies(
            h[win],
            land[win],
            rain[win],
            cell,
            *args,
            _GULLY_PASSES - 1,
            jitter[win],
            weight[win],
        )
        h = h.copy()
        h[win] = cut
    return cut_gullies(h, land, rain, cell, *args, 1, jitter, weight)


def cone_drainage(
    h: np.ndarray, land: np.ndarray, cell: float, rain: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Drainage area (m², rain-weighted with ``rain``) and valley-floor sediment (m) of a
    finished surface ``h``.

    Used where the heights are built rather than carved (a volcano's cone) or carved on
    a finer grid than the map's: the water is routed on the very surface the map keeps.
    """
    outlet = outlets(~land)
    weight = np.full(h.shape, cell * cell, dtype=np.float32)
    if rain is not None:
        weight *= rain.astype(np.float32)
    area = accumulate(route(h, outlet), weight)
    return area, alluvium(h, area, cell)


_FLOOR_AREA = 1e3  # m² of drainage where a valley floor starts to hold alluvium
_FLOOR_SLOPE = 0.15  # steepest floor that keeps it (about 8.5°)


def alluvium(h: np.ndarray, area: np.ndarray, cell: float) -> np.ndarray:
    """Metres of sediment on valley floors and fans: where much water runs gently.

    Rises by half a metre per tenfold drainage area above ``_FLOOR_AREA`` (at most
    1.5 m) and thins to nothing as the floor steepens to ``_FLOOR_SLOPE``: the stream
    lays down what it can no longer carry (capacity ~ discharge × slope).
    """
    a = np.maximum(area, 1e-6).astype(np.float32)
    depth = np.clip(np.float32(0.5) * (np.log10(a) - np.float32(np.log10(_FLOOR_AREA))), 0, 1.5)
    gentle = np.clip(1.0 - slope(h, cell) / np.float32(_FLOOR_SLOPE), 0.0, 1.0)
    return (depth * gentle).astype(np.float32)


def resample_to(a: np.ndarray, n: int, peak: bool = False) -> np.ndarray:
    """Resample a square level to ``n`` per side (nothing to do when it is ``n``).

    With ``peak``, a smaller map takes the largest value of the cells each of its cells
    covers: a channel one cell wide keeps its drainage (an average would blur it into
    the hillsides).
    """
    m = a.shape[0]
    if m == n:
        return a
    if peak and n < m:
        edges = (np.arange(n) * m) // n
        return np.maximum.reduceat(np.maximum.reduceat(a, edges, axis=0), edges, axis=1)
    return resample_linear(a, n)
