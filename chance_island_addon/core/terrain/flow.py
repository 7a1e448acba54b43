"""Flow routing in O(n): receivers, sinks joined by their lowest passes, the flow stack.

Everything a stream-power step needs, vectorised with numpy and linear in the cells:

1. **Receivers** (:func:`receivers`): steepest descent to one of the 8 neighbours (D8).
   An optional per-cell jitter of the drops spreads the choice among nearly-equal
   downhill neighbours, so flow on a plane does not run in one of eight straight lines.
2. **Sinks** (:func:`resolve_sinks`, Cordonnier et al. 2019): the cells without a lower
   neighbour split the grid into basins; every pair of touching basins is joined by its
   lowest pass (the lower of the highest cells of each adjacent cell pair), a minimum
   spanning tree of that basin graph (Borůvka's algorithm: each component takes its
   cheapest edge, components merge by pointer jumping, about log2(basins) rounds) says
   where each basin spills, and the path from the pass back to the basin's pit is
   reversed ("carving"), so water crosses the pass to the sea. The same tree gives the
   exact depression fill (:func:`fill_levels`): a cell's fill level is the highest pass on
   its basin's way to the sea.
3. **Stack** (:func:`flow_stack`): cells ordered by their number of steps to the outlet,
   built breadth first from the outlets through a donor list (one counting sort), so
   a cell's receiver is always in the level before it. Sweeps then run level by level
   over contiguous slices: one Python turn per *level* (the longest flow path), never
   one per cell.
4. **Accumulation** (:func:`accumulate`): one ``np.bincount`` per level into the level
   below (never ``np.add.at`` on an aliased target, which copies the whole array).

Arrays are flat (``iy * nx + ix``) int32 indices; every function works on any
rectangular grid.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .grid import NEIGHBOURS

__all__ = [
    "FlowStack",
    "accumulate",
    "basins",
    "fill_levels",
    "flow_stack",
    "outlets",
    "receivers",
    "resolve_sinks",
    "route",
]

_DIST = np.array([math.hypot(dy, dx) for dy, dx in NEIGHBOURS], dtype=np.float32)
_INV_DIST = (1.0 / _DIST).astype(np.float32)
# Drop weight of a jitter byte: 1 to 1.5.
_JITTER_WEIGHT = np.arange(256, dtype=np.float32) * np.float32(0.5 / 255.0) + np.float32(1.0)
# Per direction k, the weight of every cell byte j: that of the byte (j (2k + 37) + 61 k)
# modulo 256.
_JITTER_TABLES = [
    _JITTER_WEIGHT[(np.arange(256) * (2 * k + 37) + 61 * k) % 256] for k in range(len(NEIGHBOURS))
]
_DIST_OR_ONE = np.append(_DIST, np.float32(1.0))
_STRIP_CELLS = 1 << 15  # cells per strip of rows in :func:`receivers`
# The four "forward" neighbour directions: every 8-neighbour pair of cells once.
_PAIRS = ((0, 1), (1, 0), (1, 1), (1, -1))


def _offsets(nx: int) -> np.ndarray:
    return np.array([dy * nx + dx for dy, dx in NEIGHBOURS], dtype=np.int32)


def receivers(
    h: np.ndarray, outlet: np.ndarray, jitter: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Steepest-descent (D8) receiver of every cell.

    Parameters
    ----------
    h:
        Float heights ``(ny, nx)``.
    outlet:
        Bool, cells that drain off the map (the sea, the border): their own receiver.
    jitter:
        Optional uint8 ``(ny, nx)`` per-cell random bytes. Each neighbour's drop is
        weighted by ``1 + 0.5 * u`` with ``u`` in [0, 1) drawn from the byte and the
        direction, so between nearly-equal downhill neighbours the choice is random
        (no straight D8 streaks on planes) while clearly steeper ones still win.

    Returns
    -------
    tuple of numpy.ndarray
        Flat int32 receivers (a cell without a lower neighbour is its own: a pit or an
        outlet) and float32 distances to them in cells (1 for roots).
    """
    ny, nx = h.shape
    h = h.astype(np.float32, copy=False)
    hp = np.pad(h, 1, constant_values=np.inf)
    which = np.empty((ny, nx), dtype=np.int8)
    ju = None if jitter is None else jitter.astype(np.uint8, copy=False)
    # Strips of rows small enough that the temporaries stay in the cache: memory traffic,
    # not arithmetic, is what makes a whole-grid pass per direction slow on large maps.
    rows = max(1, _STRIP_CELLS // max(nx, 1))
    cells = min(ny, rows) * nx
    best = np.empty(cells, dtype=np.float32)
    drop = np.empty(cells, dtype=np.float32)
    better = np.empty(cells, dtype=bool)
    w = np.empty(cells, dtype=np.float32)
    for y0 in range(0, ny, rows):
        y1 = min(ny, y0 + rows)
        m = (y1 - y0, nx)
        b_ = best[: m[0] * nx].reshape(m)
        d_ = drop[: m[0] * nx].reshape(m)
        g_ = better[: m[0] * nx].reshape(m)
        w_ = w[: m[0] * nx].reshape(m)
        wh = which[y0:y1]
        hs = h[y0:y1]
        b_.fill(0.0)
        wh.fill(-1)
        for k, (dy, dx) in enumerate(NEIGHBOURS):
            np.subtract(hs, hp[1 + y0 + dy : 1 + y1 + dy, 1 + dx : 1 + dx + nx], out=d_)
            if _DIST[k] != 1.0:  # (a product with 1 changes nothing)
                d_ *= _INV_DIST[k]
            if ju is not None:
                # A different byte per direction from the cell's one (multiply and add
                # modulo 256), its weight from a table made for that direction.
                np.take(_JITTER_TABLES[k], ju[y0:y1], out=w_)
                d_ *= w_
            # In place: no temporaries, and no boolean-index scatter (a masked copy is
            # several times cheaper); best = max(best, drop) is the same as copying where
            # better, the drops being finite or -inf.
            np.greater(d_, b_, out=g_)
            np.maximum(b_, d_, out=b_)
            np.copyto(wh, np.int8(k), where=g_)
    which[outlet] = -1
    # Roots (which = -1) read the last entry of each table: no offset, distance 1.
    code = which.ravel().astype(np.intp)
    rec = np.arange(ny * nx, dtype=np.int32)
    rec += np.append(_offsets(nx), np.int32(0))[code]
    dist = _DIST_OR_ONE[code]
    return rec, dist


@dataclasses.dataclass(frozen=True)
class FlowStack:
    """Cells ordered by levels (steps to their outlet), the order the sweeps run in.

    ``order[bounds[k]:bounds[k + 1]]`` are the cells ``k`` steps from their outlet;
    ``recpos`` is each sorted cell's receiver as a position in ``order`` (always in the
    previous level; roots point at themselves).
    """

    receiver: np.ndarray
    """Flat int32 receiver of every cell (itself for outlets)."""
    distance: np.ndarray
    """Float32 cells from each cell to its receiver (1 for outlets)."""
    order: np.ndarray
    recpos: np.ndarray
    bounds: np.ndarray
    shape: tuple[int, int]

    @property
    def levels(self) -> int:
        """Number of levels (the longest flow path in cells, plus one)."""
        return len(self.bounds) - 1


def flow_stack(rec: np.ndarray, dist: np.ndarray, shape: tuple[int, int]) -> FlowStack:
    """Order the cells breadth first from the roots (cells that are their own receiver).

    The donors of every cell come from one counting sort of the receivers; each level
    is the concatenation of the donors of the level before (a ragged gather).

    Parameters
    ----------
    rec:
        Flat int receivers; every cell must reach a root.
    dist:
        Flat distances to the receivers.
    shape:
        The grid's shape.

    Returns
    -------
    FlowStack
        The stack. Cells on a cycle (never reaching a root) would be missing: receivers
        from :func:`receivers` and :func:`resolve_sinks` never have cycles.
    """
    n = rec.size
    idx = np.arange(n, dtype=np.int32)
    root = rec == idx
    donors = np.flatnonzero(~root).astype(np.int32)
    r = rec.take(donors)
    # Counting sort of the donors by receiver (stable: donors stay in index order).
    donors = donors[np.argsort(r, kind="stable")]
    count = np.bincount(r, minlength=n).astype(np.int32)
    start = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(count, out=start[1:])
    level = np.flatnonzero(root).astype(np.int32)
    parts = [level]
    sizes = [level.size]
    # Each cell's receiver as a position in the order: the roots are their own, and the
    # children of a level inherit their parent's position (no inverse permutation).
    ramp = idx  # 0, 1, 2, ...: positions and run offsets are slices of it
    rparts = [ramp[: level.size]]
    # Only cells with donors have children: most roots are the sea, which has none.
    has = count[level] > 0
    pos = ramp[: level.size][has]
    level = level[has]
    c = count[level]
    first = start[level]
    # Each donor's own child count and first child, in the donors' order: a level's
    # children are runs of consecutive donors, so these reads stay in the cache (reading
    # count[level] and start[level] by cell would jump across the whole grid).
    dcount = count.take(donors)
    dstart = start.take(donors)
    done = sizes[0]
    while c.size:
        # Children of each cell of the level are donors[first[i]:first[i] + c[i]].
        # (Array methods: the np.* wrappers cost a microsecond a call, and this loop
        # turns once per level.)
        ends = c.cumsum()
        total = int(ends[-1])
        if total == 0:
            break
        first -= ends
        first += c
        shift = first.repeat(c)
        shift += ramp[:total]
        parts.append(donors.take(shift))  # take: about half the cost of [] here
        rparts.append(pos.repeat(c))
        sizes.append(total)
        pos = ramp[done : done + total]
        done += total
        c = dcount.take(shift)
        first = dstart.take(shift)
    order = np.concatenate(parts)
    recpos = np.concatenate(rparts)
    bounds = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=bounds[1:])
    return FlowStack(
        receiver=rec, distance=dist, order=order, recpos=recpos, bounds=bounds, shape=shape
    )


def accumulate(stack: FlowStack, weight: np.ndarray) -> np.ndarray:
    """Sum of ``weight`` over every cell upstream of each cell, itself included.

    With ``weight`` = cell area this is the drainage area. One sweep from the farthest
    level to the outlets; each level adds into the one below with one ``np.bincount``.

    Returns
    -------
    numpy.ndarray
        Float64, the grid's shape.
    """
    acc = weight.ravel().take(stack.order).astype(np.float64)
    b, rp = stack.bounds.tolist(), stack.recpos  # Python ints: cheaper to slice with
    for k in range(len(b) - 2, 0, -1):
        s, e, p = b[k], b[k + 1], b[k - 1]
        acc[p:s] += np.bincount(rp[s:e] - p, weights=acc[s:e], minlength=s - p)
    out = np.empty_like(acc)
    out[stack.order] = acc
    return out.reshape(stack.shape)


def basins(rec: np.ndarray) -> np.ndarray:
    """The root (pit or outlet) every cell drains to, by pointer jumping."""
    ptr = rec.copy()
    while True:
        nxt = ptr.take(ptr)
        if np.array_equal(nxt, ptr):
            return ptr
        ptr = nxt


def _basin_edges(
    h: np.ndarray, label: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Lowest pass between every pair of touching basins.

    Returns the two basins (``lu < lv``), the pass height and the two cells of each
    pass (``cu`` in ``lu``, ``cv`` in ``lv``), one edge per basin pair.
    """
    ny, nx = h.shape
    lab = label.reshape(ny, nx)
    hf = h.ravel()
    ids = np.arange(ny * nx, dtype=np.int32).reshape(ny, nx)
    lus, lvs, cus, cvs = [], [], [], []
    for dy, dx in _PAIRS:
        y0, y1 = 0, ny - dy
        x0, x1 = max(0, -dx), nx - max(0, dx)
        a = lab[y0:y1, x0:x1]
        b = lab[y0 + dy : y1 + dy, x0 + dx : x1 + dx]
        diff = a != b
        if not diff.any():
            continue
        lus.append(a[diff])
        lvs.append(b[diff])
        cus.append(ids[y0:y1, x0:x1][diff])
        cvs.append(ids[y0 + dy : y1 + dy, x0 + dx : x1 + dx][diff])
    if not lus:
        e = np.zeros(0, dtype=np.int32)
        return e, e, np.zeros(0, dtype=np.float32), e, e
    lu = np.concatenate(lus)
    lv = np.concatenate(lvs)
    cu = np.concatenate(cus)
    cv = np.concatenate(cvs)
    swap = lu > lv
    lu, lv = np.where(swap, lv, lu), np.where(swap, lu, lv)
    cu, cv = np.where(swap, cv, cu), np.where(swap, cu, cv)
    w = np.maximum(hf[cu], hf[cv])
    # The lowest pass of each basin pair (ties: the first cell pair, for determinism).
    nodes = int(lv.max()) + 1
    key = lu.astype(np.int64) * nodes + lv
    if nodes * nodes < 2**31 and w.dtype == np.float32:
        # Basin pair and pass height in one int64 (the float's bits made to sort as the
        # float does; + 0.0 turns -0.0 into 0.0, which compare equal): one key less to
        # sort by, the same order.
        bits = (w + np.float32(0.0)).view(np.uint32).astype(np.int64)
        bits = np.where(bits >= 2**31, (2**32 - 1) - bits, bits + 2**31)
        o = np.lexsort((cu, (key << 32) | bits))
    else:
        o = np.lexsort((cu, w, key))
    key = key[o]
    first = np.ones(o.size, dtype=bool)
    first[1:] = key[1:] != key[:-1]
    o = o[first]
    return lu[o], lv[o], w[o], cu[o], cv[o]


def _spanning_tree(nodes: int, lu: np.ndarray, lv: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Indices of the edges of a minimum spanning forest (Borůvka, vectorised).

    Edges are ordered by ``(w, index)``, a strict total order, so the tree is unique and
    the components' choices never close a cycle.
    """
    comp = np.arange(nodes, dtype=np.int64)
    rank = np.empty(w.size, dtype=np.int64)
    rank[np.argsort(w, kind="stable")] = np.arange(w.size)
    chosen = []
    alive = np.arange(w.size)
    while alive.size:
        cu, cv = comp[lu[alive]], comp[lv[alive]]
        keep = cu != cv
        alive, cu, cv = alive[keep], cu[keep], cv[keep]
        if not alive.size:
            break
        # The cheapest edge leaving every component.
        ends = np.concatenate([cu, cv])
        ranks = np.concatenate([rank[alive], rank[alive]])
        # By end, then rank: the (end, rank) pairs are unique, so one sort of a combined
        # key gives the same order.
        o = np.argsort(ends * np.int64(w.size) + ranks)
        e_sorted = ends[o]
        head = np.ones(o.size, dtype=bool)
        head[1:] = e_sorted[1:] != e_sorted[:-1]
        pick = o[head]
        edge = np.concatenate([alive, alive])[pick]
        src = e_sorted[head]
        dst = np.concatenate([cv, cu])[pick]
        chosen.append(np.unique(edge))
        # Merge: every component points at the one across its edge; of a pair that chose
        # each other, the smaller stays a root. Then pointer jumping to the roots.
        parent = np.arange(nodes, dtype=np.int64)
        parent[src] = dst
        mutual = parent[parent[src]] == src
        parent[src[mutual & (src < dst)]] = src[mutual & (src < dst)]
        while True:
            nxt = parent[parent]
            if np.array_equal(nxt, parent):
                break
            parent = nxt
        comp = parent[comp]
    if not chosen:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.concatenate(chosen))


def _sink_tree(
    h: np.ndarray, rec: np.ndarray, outlet: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, list] | None:
    """The basin graph's spanning tree, oriented towards the sea.

    Returns None without pits; else per-cell basin node (0 = the sea), and for every
    pit basin node: its parent node, the pass height, the pass cell inside it, the
    cell across the pass; and the nodes level by level from the sea outwards.
    """
    n = rec.size
    idx = np.arange(n, dtype=np.int32)
    pit = (rec == idx) & ~outlet.ravel()
    if not pit.any():
        return None
    root = basins(rec)
    # Node numbers: 0 for every outlet (one sea), 1.. for the pits.
    node_of = np.zeros(n, dtype=np.int32)
    pits = np.flatnonzero(pit)
    node_of[pits] = np.arange(1, pits.size + 1, dtype=np.int32)
    label = node_of[root]
    lu, lv, w, cu, cv = _basin_edges(h, label)
    nodes = pits.size + 1
    tree = _spanning_tree(nodes, lu, lv, w)
    lu, lv, w, cu, cv = lu[tree], lv[tree], w[tree], cu[tree], cv[tree]
    # Orient from the sea outwards, breadth first over the tree's edges.
    parent = np.full(nodes, -1, dtype=np.int64)
    pass_h = np.zeros(nodes, dtype=np.float32)
    inner = np.zeros(nodes, dtype=np.int32)
    across = np.zeros(nodes, dtype=np.int32)
    seen = np.zeros(nodes, dtype=bool)
    seen[0] = True
    levels = []
    todo = np.ones(lu.size, dtype=bool)
    while todo.any():
        a, b = seen[lu] & todo, seen[lv] & todo
        out_v = a & ~seen[lv]  # lu known: lv hangs below it
        out_u = b & ~seen[lu]
        if not (out_u.any() or out_v.any()):
            break  # edges left belong to nothing the sea reaches (cannot happen)
        kid = np.concatenate([lv[out_v], lu[out_u]])
        parent[kid] = np.concatenate([lu[out_v], lv[out_u]])
        pass_h[kid] = np.concatenate([w[out_v], w[out_u]])
        inner[kid] = np.concatenate([cv[out_v], cu[out_u]])
        across[kid] = np.concatenate([cu[out_v], cv[out_u]])
        seen[kid] = True
        todo &= ~(out_u | out_v)
        levels.append(kid)
    return label, parent, pass_h, inner, across, levels


def resolve_sinks(
    h: np.ndarray, rec: np.ndarray, dist: np.ndarray, outlet: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Receivers without pits: each basin drains over its lowest pass on the way to the sea.

    Parameters
    ----------
    h:
        Float heights ``(ny, nx)``.
    rec, dist:
        Flat receivers and distances from :func:`receivers`.
    outlet:
        Bool outlets (the sea): every cell ends up draining to one of them.

    Returns
    -------
    tuple of numpy.ndarray
        New receivers and distances: the path from each pit to its pass is reversed and
        the pass cell drains across the pass, so every cell reaches an outlet through
        8-neighbours only.
    """
    st = _sink_tree(h, rec, outlet)
    if st is None:
        return rec, dist
    _, parent, _, inner, across, _ = st
    ny, nx = h.shape
    rec = rec.copy()
    dist = dist.copy()
    kids = np.flatnonzero(parent >= 0)
    # Reverse every pit-to-pass path at once: walk each path from its pass cell to its
    # pit, pointing every cell at the one walked from.
    cur = inner[kids].astype(np.int32)
    prev = across[kids].astype(np.int32)
    old = rec.copy()
    while cur.size:
        nxt = old[cur]
        rec[cur] = prev
        dy = np.abs(cur // nx - prev // nx)
        dx = np.abs(cur % nx - prev % nx)
        dist[cur] = np.where((dy + dx) == 2, np.float32(math.sqrt(2.0)), np.float32(1.0))
        going = nxt != cur
        prev, cur = cur[going], nxt[going]
    return rec, dist


def fill_levels(h: np.ndarray, outlet: np.ndarray) -> np.ndarray:
    """The priority-flood fill of ``h``: the lowest surface >= ``h`` draining to ``outlet``.

    Exact without a per-cell priority queue: a cell's fill level is the highest pass
    on its basin's way to the sea through the basin graph's minimum spanning tree (the
    minimax path), or its own height if higher.

    Returns
    -------
    numpy.ndarray
        Float32 filled heights (flats stay flat: no drainage slope is added).
    """
    h = h.astype(np.float32, copy=False)
    rec, _ = receivers(h, outlet)
    st = _sink_tree(h, rec, outlet)
    if st is None:
        return h.copy()
    label, parent, pass_h, _, _, levels = st
    spill = np.full(parent.size, -np.inf, dtype=np.float32)
    # From the sea outwards: a basin spills at its own pass or its parent's spill.
    for kid in levels:
        spill[kid] = np.maximum(pass_h[kid], spill[parent[kid]])
    level = spill[label].reshape(h.shape)
    return np.maximum(h, level)


def outlets(water: np.ndarray) -> np.ndarray:
    """Where water leaves a grid: the cells of ``water`` (the sea) and the grid's border.

    Parameters
    ----------
    water:
        Bool ``(ny, nx)``; not changed.

    Returns
    -------
    numpy.ndarray
        A new bool array, the outlet mask of :func:`route` and :func:`fill_levels`.
    """
    out = np.array(water, dtype=bool)
    out[0, :] = out[-1, :] = True
    out[:, 0] = out[:, -1] = True
    return out


def route(h: np.ndarray, outlet: np.ndarray, jitter: np.ndarray | None = None) -> FlowStack:
    """Receivers, sinks resolved, and the flow stack of a surface in one call.

    Parameters
    ----------
    h:
        Float heights ``(ny, nx)``.
    outlet:
        Bool cells where water leaves (the sea, the border).
    jitter:
        Optional uint8 per-cell bytes for :func:`receivers`.

    Returns
    -------
    FlowStack
        Every cell drains to an outlet.
    """
    rec, dist = receivers(h, outlet, jitter)
    rec, dist = resolve_sinks(h, rec, dist, outlet)
    return flow_stack(rec, dist, h.shape)
