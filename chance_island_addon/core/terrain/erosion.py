"""Erosion: relief in equilibrium between uplift and stream power, solved level by level.

Heights come from an *uplift* field (ranges where the walkers walked, rising inland,
none at the shore) and stream-power incision ``dh/dt = U - K A^m S`` (m = 0.5, n = 1)
run to steady state, as Cordonnier et al. (2016) build large terrains: with a fixed
drainage tree the steady state is local, ``S = U / (K A^m)``, so one sweep up the tree
from the sea integrates the heights; the surface is then routed again and the sweep
repeated until the network settles (a few passes). This is Braun & Willett's (2013)
implicit step with an infinite time step: nothing to keep stable, no transient to wait
for. Hillslopes cap ``S`` by nonlinear creep's own steady state (Roering, Kirchner &
Dietrich 1999; :func:`hillslope_slope`): convex at the divides, approaching a critical
slope (which may vary from cell to cell) without reaching it; linear diffusion passes
round the crests between sweeps.

The solve runs on the zoom stack: first on a 64² grid (where the uplift is also
calibrated so the relief reaches the height scale), then at every doubling up to the
map's own resolution, each level starting from the previous level's heights upsampled,
with the level's own uplift detail, so the same seed carves the same large valleys at
every size and each level adds gullies at its own cell size. Routing (:mod:`.flow`) is
linear in the cells.
"""

from __future__ import annotations

import math

import numpy as np

from ..raster import bounding_box
from .flow import FlowStack, accumulate, fill_levels, outlets, route
from .grid import NEIGHBOURS, box_sum

__all__ = [
    "cut_gullies",
    "diffuse",
    "fill_depressions",
    "hillslope_slope",
    "incise",
    "integrate_steady_state",
    "solve_steady_state",
    "thermal_erosion",
]

M_EXPONENT = 0.5
"""Drainage-area exponent of the stream-power law (m / n = 0.5, the usual value)."""
_MIN_SLOPE = 2e-3  # every cell drops at least this much per metre: nothing is flat
_DIST = np.array([math.hypot(dy, dx) for dy, dx in NEIGHBOURS], dtype=np.float32)
_COLLAPSE_MARGIN = 5.0  # degrees above the talus angle where faces collapse
_STRIP_CELLS = 1 << 15  # cells per strip of rows in the collapse passes


def fill_depressions(h: np.ndarray, outlet: np.ndarray) -> np.ndarray:
    """The lowest surface >= ``h`` from which every cell drains to an ``outlet`` cell.

    Exact priority-flood levels in linear work (:func:`.flow.fill_levels`): the basin
    graph's minimum spanning tree gives every basin the highest pass on its way out.

    Parameters
    ----------
    h:
        Float heights ``(ny, nx)``.
    outlet:
        Bool, where water leaves the map (the sea, the border).

    Returns
    -------
    numpy.ndarray
        Filled heights (float32); equal to ``h`` wherever ``h`` already drains.
    """
    box = bounding_box(~outlet, 1)
    if box is None:
        return h.astype(np.float32, copy=True)
    out = h.astype(np.float32, copy=True)
    out[box] = fill_levels(out[box], outlet[box])
    return out


def hillslope_slope(beta: np.ndarray) -> np.ndarray:
    """Steady-state slope of a nonlinear-creep hillslope, as a fraction of ``S_c``.

    Roering, Kirchner & Dietrich (1999): the flux ``q = D S / (1 - (S / S_c)²)`` carries
    what the uplift adds upslope, ``q = U x``; with ``β = U x / (D S_c)`` the slope solves
    ``β (1 - r²) = r`` for ``r = S / S_c``: ``r = 2β / (1 + sqrt(1 + 4β²))`` (the stable
    root). ``r ≈ β`` near the divide (linear creep, a parabolic crest), 0.62 at ``β = 1``,
    and it tends to 1 without reaching it, so no face stands at one angle.

    Parameters
    ----------
    beta:
        ``β`` per cell (>= 0); float32 stays float32, anything else becomes float64.

    Returns
    -------
    numpy.ndarray
        ``r`` per cell, in ``[0, 1)``.
    """
    beta = np.asarray(beta)
    if beta.dtype != np.float32:
        beta = beta.astype(np.float64)
    one, four = beta.dtype.type(1.0), beta.dtype.type(4.0)
    r = beta * beta
    r *= four
    r += one
    np.sqrt(r, out=r)
    r += one
    np.divide(beta + beta, r, out=r)
    return r


def integrate_steady_state(
    stack: FlowStack,
    base: np.ndarray,
    uplift: np.ndarray,
    area: np.ndarray,
    cell: float,
    erodibility: float,
    talus_slope: float | np.ndarray,
    area0: float = 0.0,
    min_slope: float = _MIN_SLOPE,
    hill_area: float = 0.0,
    hill_length: float = 0.0,
) -> np.ndarray:
    """Heights of the stream-power steady state on a fixed drainage tree.

    ``S_i = min(U_i / (K (A_i + A_0)^m), talus)`` (at least a small drainage slope) integrated
    from the roots (which keep their ``base`` height) up the tree, one level at a time.
    With ``hill_area`` ``A_h`` the cap is ``talus · min(1, (A_h / (A_i + A_0))^m)``: no channel
    draining more than a hillslope is steeper than a talus face draining ``A_h``.

    Parameters
    ----------
    stack:
        The flow stack the heights are built on.
    base:
        Heights of the roots (the sea's level), the grid's shape.
    uplift:
        Uplift rate per cell (metres per unit time, any unit: the result is linear in it).
    area:
        Drainage area in m² (rain-weighted), the grid's shape.
    cell:
        Metres between neighbouring cells.
    erodibility:
        ``K`` of the stream-power law.
    talus_slope:
        Steepest slope (rise over run) a face keeps, one value or one per cell; ``inf``
        for none. With ``hill_length`` it is the critical slope ``S_c`` of the hillslope
        law, which faces approach but never reach.
    area0:
        m² added to every drainage area: below it a hillside is about as steep as a
        channel head, so divides do not steepen without end as the cells shrink.
    min_slope:
        Least slope of every cell (rise over run), so nothing is flat and every cell
        drains to its receiver.
    hill_area:
        ``A_h`` in m² (0: no such cap). Stock & Dietrich's (2003) colluvial valleys: above
        the hillslope scale the slope falls with the drainage area even where the uplift
        would hold it at the talus slope.
    hill_length:
        ``L`` in metres (0: a hard cap at ``talus_slope``). The hillslope's own steady
        state under nonlinear creep (:func:`hillslope_slope`): a cell whose water comes
        from ``x = (A_i + A_0) / cell`` metres upslope is no steeper than the slope that
        carries ``U x`` downhill, convex at the divides (``S ≈ S_c x / L``), steepening
        towards ``S_c`` far from them. ``β = x / L``: the creep's ``D`` is taken in
        proportion to the uplift, so ``L = D S_c / U`` is one length everywhere (with
        ``β`` growing with ``U`` the ranges' hillslopes alone would steepen, and the
        carving measures fell below the tests' bounds).

    Returns
    -------
    numpy.ndarray
        Float32 heights, the grid's shape.
    """
    order = stack.order
    # The slopes cell by cell in the grid's own order (contiguous), then one gather into
    # the stack's order.
    a = area.ravel().copy()
    a += area0
    s = uplift.ravel().astype(np.float64)
    s /= erodibility * a**M_EXPONENT
    if hill_length > 0.0:
        # float32 is plenty for a cap (the heights are integrated in float64).
        cap = hillslope_slope((a * (1.0 / (cell * hill_length))).astype(np.float32))
        cap *= np.ravel(talus_slope)
    else:
        cap = np.broadcast_to(np.asarray(talus_slope, dtype=np.float64).ravel(), s.shape)
    if hill_area > 0.0:
        cap = cap * np.sqrt(np.minimum(hill_area / a, 1.0))
    np.minimum(s, np.ravel(cap), out=s)
    del a, cap
    np.maximum(s, min_slope, out=s)
    s *= stack.distance
    s *= cell
    s = s.take(order)
    hs = base.ravel().take(order).astype(np.float64)
    b, rp = stack.bounds.tolist(), stack.recpos  # Python ints: cheaper to slice with
    for k in range(1, len(b) - 1):
        lo, hi = b[k], b[k + 1]
        np.add(hs.take(rp[lo:hi]), s[lo:hi], out=hs[lo:hi])  # take: cheaper than []
    out = np.empty(hs.size, dtype=np.float32)
    out[order] = hs
    return out.reshape(stack.shape)


def incise(
    h: np.ndarray,
    stack: FlowStack,
    area: np.ndarray,
    gully_area: float,
    head_area: float = 0.0,
    where: np.ndarray | None = None,
) -> np.ndarray:
    """One implicit stream-power step without uplift: channels cut into the faces.

    Braun & Willett's (2013) implicit step ``h_i' = (h_i + F_i h_r') / (1 + F_i)`` with
    ``F_i = ((A_i - A_c)^+ / A_g)^m / d_i`` (``d_i`` the step to the receiver in cells),
    solved from the sea up the tree. A cell sinks towards its receiver's new height by
    ``F / (1 + F)`` of its height above it: cells draining much more than ``A_c + A_g``
    follow their receivers down (gullies), cells draining less than ``A_c`` (crests, spurs)
    keep their height, and no cell ends below its receiver (no new pits).

    Parameters
    ----------
    h:
        Heights in metres, the grid's shape.
    stack:
        The flow stack of ``h``.
    area:
        Drainage area in m², the grid's shape.
    gully_area:
        ``A_g`` in m²: the drainage above ``A_c`` where ``F`` is 1.
    head_area:
        ``A_c`` in m²: the least drainage that cuts (a gully's head).
    where:
        Optional bool (or 0..1) cells that cut; the others keep their height.

    Returns
    -------
    numpy.ndarray
        Float32 heights, the grid's shape.
    """
    order = stack.order
    # F cell by cell in the grid's own order (contiguous), then one gather.
    f = np.maximum(area.ravel() - head_area, 0.0)
    f /= gully_area
    np.sqrt(f, out=f)  # M_EXPONENT = 0.5
    f /= stack.distance
    if where is not None:
        f *= where.ravel()
    f = f.take(order)
    f[: stack.bounds[1]] = 0.0  # the roots keep their height
    hs = h.ravel().take(order).astype(np.float64)
    g = 1.0 / (1.0 + f)
    hs *= g
    f *= g
    b, rp = stack.bounds.tolist(), stack.recpos  # Python ints: cheaper to slice with
    for k in range(1, len(b) - 1):
        lo, hi = b[k], b[k + 1]
        hs[lo:hi] += f[lo:hi] * hs.take(rp[lo:hi])
    out = np.empty(hs.size, dtype=np.float32)
    out[order] = hs
    return out.reshape(stack.shape)


def cut_gullies(
    h: np.ndarray,
    land: np.ndarray,
    rain: np.ndarray,
    cell: float,
    gully_area: float,
    head_area: float,
    passes: int,
    jitter: np.ndarray | None = None,
    where: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Route, accumulate and :func:`incise` ``passes`` times (a short transient).

    Each pass routes the surface the last one left, so a gully that cut deeper captures
    its neighbours' water and grows, as rills do on a fresh face.

    Parameters
    ----------
    h:
        Start heights (metres, 0 at the coast).
    land:
        Bool cells that may cut; everything else (and the border) is the sea.
    rain:
        Rain per cell (1 = the mean).
    cell:
        Metres between neighbouring cells.
    gully_area, head_area, where:
        See :func:`incise`.
    passes:
        Route-and-incise passes (at least one).
    jitter:
        Optional uint8 per-cell bytes that randomise ties between receivers.

    Returns
    -------
    tuple
        Float32 heights and float64 drainage area in m² of the last routing.
    """
    outlet = outlets(~land)
    weight = rain.astype(np.float32) * np.float32(cell * cell)
    area = weight.astype(np.float64)
    for _ in range(max(1, passes)):
        stack = route(h, outlet, jitter)
        area = accumulate(stack, weight)
        h = incise(h, stack, area, gully_area, head_area, where)
    return h, area


def diffuse(h: np.ndarray, land: np.ndarray, passes: int, rate: float = 0.2) -> np.ndarray:
    """Linear hillslope diffusion: ``passes`` explicit steps of ``rate`` × the Laplacian.

    Rounds crests and fills hollows a little (the material creeps downslope); only land
    cells change, so the coast stays the base level. ``rate`` <= 0.25 is stable.
    """
    if passes <= 0:
        return h
    h = h.astype(np.float32, copy=True)
    ny, nx = h.shape
    k = np.float32(rate)
    for _ in range(passes):
        hp = np.pad(h, 1, mode="edge")
        lap = hp[0:ny, 1 : nx + 1] + hp[2:, 1 : nx + 1]
        lap += hp[1 : ny + 1, 0:nx]
        lap += hp[1 : ny + 1, 2:]
        lap -= np.float32(4.0) * h
        lap *= k
        h += np.where(land, lap, np.float32(0.0))
    return h


def solve_steady_state(
    h: np.ndarray,
    uplift: np.ndarray,
    land: np.ndarray,
    rain: np.ndarray,
    cell: float,
    erodibility: float,
    talus_slope: float | np.ndarray,
    sweeps: int,
    jitter: np.ndarray | None = None,
    diffusion: int = 1,
    area0: float = 0.0,
    target: float | None = None,
    rough: np.ndarray | None = None,
    min_slope: float = _MIN_SLOPE,
    hill_length: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, float, FlowStack]:
    """Route, accumulate, integrate the steady state; ``sweeps`` times.

    Parameters
    ----------
    h:
        Start heights (metres, 0 at the coast); their drainage seeds the network.
    uplift:
        Uplift per cell (0 off land).
    land:
        Bool cells that erode; everything else (and the border) is the sea at 0.
    rain:
        Rain per cell (1 = the mean); the drainage area is ``rain × cell²`` summed.
    cell:
        Metres between neighbouring cells.
    erodibility, talus_slope:
        See :func:`integrate_steady_state`.
    sweeps:
        Routing and integration passes (the network settles in a few).
    jitter:
        Optional uint8 per-cell bytes that randomise ties between receivers.
    diffusion:
        Diffusion passes after each sweep (0: none).
    area0:
        See :func:`integrate_steady_state`.
    target:
        Optional highest height: after each sweep ``K`` is scaled by the ratio of the
        highest height to it (the steady state is nearly linear in ``1 / K``), so the
        next sweep reaches it.
    min_slope, hill_length:
        See :func:`integrate_steady_state`.
    rough:
        Optional heights added to the surface the sweeps route on (not to the result),
        fading to nothing by the last sweep: the network branches at their scale.

    Returns
    -------
    tuple
        Float32 heights (0 off land), float64 drainage area in m² (the grid's shape),
        the ``K`` of the last sweep and the flow stack the last sweep integrated on.
    """
    outlet = outlets(~land)
    base = np.zeros(h.shape, dtype=np.float32)
    weight = rain.astype(np.float32) * np.float32(cell * cell)
    h = np.where(outlet, np.float32(0.0), h).astype(np.float32)
    area = weight.astype(np.float64)
    sweeps = max(1, sweeps)
    for i in range(sweeps):
        if rough is not None and i < sweeps - 1:
            stack = route(h + np.float32(1.0 - i / (sweeps - 1)) * rough, outlet, jitter)
        else:
            stack = route(h, outlet, jitter)
        area = accumulate(stack, weight)
        h = integrate_steady_state(
            stack,
            base,
            uplift,
            area,
            cell,
            erodibility,
            talus_slope,
            area0,
            min_slope,
            hill_length=hill_length,
        )
        h = diffuse(h, ~outlet, diffusion)
        if target is not None and (top := float(h.max())) > 0.0:
            erodibility *= top / target
    return h, area, erodibility, stack


def blur(a: np.ndarray, r: int) -> np.ndarray:
    """Box mean over ``(2r+1)²`` cells (edges repeated)."""
    return box_sum(a, r) / np.float32((2 * r + 1) ** 2)


def talus(angle_deg: float) -> float:
    """Rise over run of a slope of ``angle_deg`` degrees."""
    return math.tan(math.radians(angle_deg))


def _neighbour_min(h: np.ndarray) -> np.ndarray:
    ny, nx = h.shape
    hp = np.pad(h, 1, constant_values=np.inf)
    m = np.full(h.shape, np.inf, dtype=np.float32)
    for dy, dx in NEIGHBOURS:
        np.minimum(m, hp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx], out=m)
    return m


def thermal_erosion(
    h: np.ndarray,
    mask: np.ndarray,
    cell: float,
    talus_deg: float,
    iterations: int,
    collapse_passes: int | None = None,
    collapse_deg: np.ndarray | None = None,
) -> np.ndarray:
    """Relax slopes steeper than the talus angle.

    Two parts. First ``iterations`` passes of talus creep: towards every lower
    8-neighbour, a cell sheds half its height in excess of the talus slope (split eight
    ways), keeping the volume. Creep only moves the ends of a long steep face, so then
    the faces that are still too steep collapse: a cell is lowered to at most the talus
    slope above its lowest neighbour, repeated until no face exceeds it (the debris is
    carried off, as rockfall into the streams would).

    Parameters
    ----------
    h:
        Heights in metres.
    mask:
        Bool cells that may erode (land).
    cell:
        Metres between neighbouring cells.
    talus_deg:
        Steepest stable slope in degrees.
    iterations:
        Creep passes (0: collapse only).
    collapse_passes:
        Most collapse passes (default: until no face is too steep). A few passes trim
        single steep cells; a long face needs as many passes as it has cells.
    collapse_deg:
        Optional steepest angle per cell (degrees, ``h``'s shape) where faces collapse,
        for rock whose strength varies; default ``talus_deg`` + 5° everywhere.

    Returns
    -------
    numpy.ndarray
        The relaxed heights (float32).
    """
    h = h.astype(np.float32, copy=True)
    box = bounding_box(mask, 2)
    if box is None:
        return h
    if box != (slice(0, h.shape[0]), slice(0, h.shape[1])):
        # Only mask cells give material away, and it lands at most one cell off them.
        part = None if collapse_deg is None else collapse_deg[box]
        h[box] = thermal_erosion(
            h[box], mask[box], cell, talus_deg, iterations, collapse_passes, part
        )
        return h
    ny, nx = h.shape
    tan_t = math.tan(math.radians(talus_deg))
    limits = [np.float32(tan_t * cell * d) for d in _DIST]
    gain = np.zeros((ny + 2, nx + 2), dtype=np.float32)
    for _ in range(iterations):
        hp = np.pad(h, 1, mode="edge")
        gain.fill(0.0)
        loss = np.zeros_like(h)
        for k, (dy, dx) in enumerate(NEIGHBOURS):
            nb = hp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]
            move = h - nb
            move -= limits[k]
            np.maximum(move, 0.0, out=move)
            move *= np.float32(0.5 / 8.0)
            move[~mask] = 0.0
            loss += move
            gain[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx] += move
        h -= loss
        h += gain[1:-1, 1:-1]
    # Collapse: h <= min over neighbours of (their height + rise), to a fixed point. The
    # rise is a few degrees above the talus angle: creep shapes the faces (rounded), the
    # collapse only trims what creep leaves too steep (its planes would read as facets).
    tan_c = math.tan(math.radians(min(talus_deg + _COLLAPSE_MARGIN, 89.0)))
    limits = [np.float32(tan_c * cell * d) for d in _DIST]
    hp = np.full((ny + 2, nx + 2), np.inf, dtype=np.float32)
    # The four axis neighbours share one rise, the four diagonal ones another, and
    # min(a + r, b + r) is min(a, b) + r exactly (rounding keeps the order): the cap is
    # min(lowest axis neighbour + r1, lowest diagonal neighbour + r2).
    rise1, rise2 = limits[0], limits[4]  # NEIGHBOURS: the axis ones first, then diagonals
    if collapse_deg is not None:
        # The rise of the cell being capped: its own rock's angle.
        rise1 = np.tan(np.radians(np.minimum(collapse_deg, 89.0))).astype(np.float32)
        rise1 *= np.float32(cell)
        rise2 = rise1 * np.float32(math.sqrt(2.0))
    # Each pass reads the heights as they were at its start (hp) and runs on strips of
    # rows whose temporaries stay in the cache.
    rows = max(1, _STRIP_CELLS // max(nx, 1))
    side = np.empty((min(rows, ny) + 2, nx), dtype=np.float32)
    cap = np.empty((min(rows, ny), nx), dtype=np.float32)
    tmp = np.empty_like(cap)
    over = np.empty(cap.shape, dtype=bool)
    for _ in range(ny + nx if collapse_passes is None else collapse_passes):
        hp[1:-1, 1:-1] = h
        changed = False
        for y0 in range(0, ny, rows):
            y1 = min(ny, y0 + rows)
            m = y1 - y0
            c, t, o, sd = cap[:m], tmp[:m], over[:m], side[: m + 2]
            # sd[i]: the lower of the left and right neighbours on padded row y0 + i.
            np.minimum(hp[y0 : y1 + 2, :-2], hp[y0 : y1 + 2, 2:], out=sd)
            np.minimum(sd[:-2], sd[2:], out=t)  # the diagonals
            t += rise2 if collapse_deg is None else rise2[y0:y1]
            np.minimum(hp[y0:y1, 1:-1], hp[y0 + 2 : y1 + 2, 1:-1], out=c)  # above, below
            np.minimum(c, sd[1:-1], out=c)  # and left, right
            c += rise1 if collapse_deg is None else rise1[y0:y1]
            np.minimum(c, t, out=c)
            np.greater(h[y0:y1], c, out=o)
            o &= mask[y0:y1]
            if o.any():
                np.copyto(h[y0:y1], c, where=o)
                changed = True
        if not changed:
            break
    return h
