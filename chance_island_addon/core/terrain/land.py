"""Steps 1-2: the seeder, the land growth pass and the zoom stack (DESIGN.md §3).

The island's outline is grown on a coarse ``BASE_SIZE`` grid, then refined by a zoom
stack that doubles the resolution and jitters the coast; pass counts never grow with
the map size.
"""

from __future__ import annotations

import numpy as np

from .grid import NEIGHBOURS as _NEIGHBOURS

__all__ = ["growth_pass", "growth_pass_reference", "edge_falloff", "seed_land", "zoom"]


def _growth_table(chance: float, bias: float) -> np.ndarray:
    """Growth probability for every (width, depth, corner, lean) count combination.

    Index ``cw * 45 + cd * 15 + cg * 3 + lean`` with ``cw`` (E/W land, 0..2), ``cd``
    (N/S land, 0..2), ``cg`` (corner land, 0..4) and ``lean`` 0 (tie), 1 (more
    width-leaning neighbours) or 2 (more depth-leaning). A table makes the vectorised
    pass and the reference loop agree bit for bit.
    """
    table = np.zeros(135, dtype=np.float32)
    for cw in range(3):
        for cd in range(3):
            for cg in range(5):
                base = (cw + cd + 0.5 * cg) / 6.0
                for lean in range(3):
                    # The seed: a width-leaning neighbourhood with a high width count
                    # grows more easily, likewise for depth.
                    extra = cw / 2.0 if lean == 1 else cd / 2.0 if lean == 2 else 0.0
                    p = chance * base + bias * extra if base > 0 else 0.0
                    table[cw * 45 + cd * 15 + cg * 3 + lean] = min(1.0, p)
    return table


def growth_pass(
    land: np.ndarray,
    direction: np.ndarray,
    rng: np.random.Generator,
    *,
    chance: float = 0.4,
    bias: float = 0.5,
    falloff: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run one synchronous land growth pass over the whole grid (vectorised).

    For every water cell, land among its 8 neighbours is counted: N/S neighbours in a
    depth counter, E/W in a width counter, corners in a generic counter, and the land
    neighbours' direction values in a direction counter. The chance of becoming land
    is ``chance * (width + depth + corners / 2) / 6`` plus ``bias * width / 2`` when
    width-leaning neighbours are the majority (``bias * depth / 2`` for depth-leaning).
    New land inherits the mean direction of its land neighbours. Outside the grid is
    water.

    Parameters
    ----------
    land:
        Bool ``(ny, nx)``, True on land.
    direction:
        Float32 ``(ny, nx)`` direction values in [0, 1) (meaningful on land only).
    rng:
        Random generator; exactly one ``rng.random(land.shape, dtype=np.float32)`` draw.
    chance, bias:
        Growth chance of a fully surrounded cell and the directional extra chance.
    falloff:
        Optional ``(fy, fx)`` float32 1-D factors multiplied into the chance (rows,
        columns), used to keep land away from the border.

    Returns
    -------
    tuple of numpy.ndarray
        The new ``(land, direction)``; the inputs are not modified.
    """
    ny, nx = land.shape
    u = rng.random(land.shape, dtype=np.float32)
    # Only water cells with a land neighbour can grow (any other cell has no land to
    # count, so its chance is 0): find them, then count their neighbours by gathering
    # at them alone. The cost follows the coast, not the area.
    lp = np.zeros((ny + 2, nx + 2), dtype=bool)
    lp[1:-1, 1:-1] = land
    near = np.zeros((ny, nx), dtype=bool)
    for dy, dx in _NEIGHBOURS:
        near |= lp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]
    near &= ~land
    cy, cx = np.nonzero(near)
    del near
    new_land = land.copy()
    new_dir = direction.astype(np.float32, copy=True)
    if not cy.size:
        return new_land, new_dir
    w = nx + 2
    c = (cy + 1) * w + (cx + 1)
    lf = lp.ravel().view(np.uint8)
    wp = np.zeros((ny + 2, nx + 2), dtype=bool)
    wp[1:-1, 1:-1] = land & (direction < 0.5)
    wf = wp.ravel().view(np.uint8)
    dp = np.zeros((ny + 2, nx + 2), dtype=np.float32)
    np.multiply(direction, land, out=dp[1:-1, 1:-1])
    df = dp.ravel()
    off = [dy * w + dx for dy, dx in _NEIGHBOURS]
    cd = lf[c + off[0]] + lf[c + off[1]]
    cw = lf[c + off[2]] + lf[c + off[3]]
    cg = lf[c + off[4]] + lf[c + off[5]]
    cg += lf[c + off[6]]
    cg += lf[c + off[7]]
    total = cd + cw
    total += cg
    nw = wf[c + off[0]]
    dsum = df[c + off[0]]
    for k in range(1, 8):
        nw += wf[c + off[k]]
        dsum += df[c + off[k]]
    # lean: 1 where width-leaning neighbours are the majority, 2 where depth-leaning.
    nw2 = nw * np.uint8(2)
    idx = (nw2 > total).view(np.uint8) + (nw2 < total).view(np.uint8) * np.uint8(2)
    idx += cg * np.uint8(3)
    idx += cd * np.uint8(15)
    idx += cw * np.uint8(45)
    p = _growth_table(chance, bias)[idx]
    if falloff is not None:
        fy, fx = falloff
        p *= fy[cy]
        p *= fx[cx]
    grow = u[cy, cx] < p
    # Mean direction of the land neighbours (total > 0 at every candidate).
    inherited = dsum / np.maximum(total, 1).astype(np.float32)
    gy, gx = cy[grow], cx[grow]
    new_land[gy, gx] = True
    new_dir[gy, gx] = inherited[grow]
    return new_land, new_dir


def growth_pass_reference(
    land: np.ndarray,
    direction: np.ndarray,
    rng: np.random.Generator,
    *,
    chance: float = 0.4,
    bias: float = 0.5,
    falloff: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run one land growth pass with plain Python loops (the same rule as :func:`growth_pass`).

    Deliberately unoptimised: it exists to check :func:`growth_pass` and to measure the
    vectorised speed-up in the benchmark. It draws the same random numbers, so given
    equal generators both return equal arrays.

    Parameters
    ----------
    land, direction, rng, chance, bias, falloff:
        As for :func:`growth_pass`.

    Returns
    -------
    tuple of numpy.ndarray
        The new ``(land, direction)``.
    """
    ny, nx = land.shape
    u = rng.random(land.shape, dtype=np.float32)
    table = _growth_table(chance, bias)
    new_land = land.copy()
    new_dir = direction.astype(np.float32, copy=True)
    for iy in range(ny):
        for ix in range(nx):
            if land[iy, ix]:
                continue
            counts = [0] * 8
            width_leaning = 0
            dsum = np.float32(0.0)
            for k, (dy, dx) in enumerate(_NEIGHBOURS):
                y, x = iy + dy, ix + dx
                if 0 <= y < ny and 0 <= x < nx and land[y, x]:
                    counts[k] = 1
                    width_leaning += bool(direction[y, x] < 0.5)
                    dsum = np.float32(dsum + np.float32(direction[y, x]))
            cd = counts[0] + counts[1]
            cw = counts[2] + counts[3]
            cg = counts[4] + counts[5] + counts[6] + counts[7]
            total = cd + cw + cg
            lean = 1 if 2 * width_leaning > total else 2 if 2 * width_leaning < total else 0
            p = table[cw * 45 + cd * 15 + cg * 3 + lean]
            if falloff is not None:
                p = np.float32(np.float32(p * falloff[0][iy]) * falloff[1][ix])
            if u[iy, ix] < p:
                new_land[iy, ix] = True
                new_dir[iy, ix] = np.float32(dsum / np.float32(max(total, 1)))
    return new_land, new_dir


def edge_falloff(n: int, margin: float) -> np.ndarray:
    """1-D growth factor: 0 within ``margin`` of the border, ramping to 1 further in."""
    x = (np.arange(n, dtype=np.float64) + 0.5) / n  # 0..1 across the map
    edge = np.minimum(x, 1.0 - x)  # distance to the nearer border, fraction of width
    ramp = 0.25  # soft and wide, so the coast neither runs straight nor squares off
    return np.clip((edge - margin) / ramp, 0.0, 1.0).astype(np.float32)


def seed_land(
    n: int, count: int, margin: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Step 1: plant ``count`` land points with random direction values near the centre."""
    land = np.zeros((n, n), dtype=bool)
    direction = np.zeros((n, n), dtype=np.float32)
    # Seeds cluster in the central 70 % of the allowed area so they merge into one
    # dominant landmass; the growth falloff keeps the margin clear.
    half = 0.7 * (0.5 - margin)
    pos = rng.uniform(0.5 - half, 0.5 + half, size=(count, 2))
    d = rng.random(count, dtype=np.float32)
    ij = np.clip((pos * n).astype(np.int64), 0, n - 1)
    land[ij[:, 0], ij[:, 1]] = True
    direction[ij[:, 0], ij[:, 1]] = d
    return land, direction


def zoom(
    land: np.ndarray, direction: np.ndarray, jitter: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Double the resolution and jitter the coast (a cell copies a random 4-neighbour).

    Only cells that have a 4-neighbour of the other kind can change, and those all
    lie in coarse cells on the coast, so the random draws and the copying are done
    for those cells alone: the cost follows the coast length, not the area.
    """
    ny, nx = land.shape
    # Each cell becomes a 2x2 block: two repeats (contiguous copies) are cheaper than four
    # strided writes.
    big_l = np.repeat(np.repeat(land, 2, axis=1), 2, axis=0)
    big_d = np.repeat(np.repeat(direction.astype(np.float32, copy=False), 2, axis=1), 2, axis=0)
    if jitter <= 0.0:
        return big_l, big_d
    lp = np.pad(land, 1, mode="edge")
    coarse_edge = np.zeros(land.shape, dtype=bool)
    for dy, dx in _NEIGHBOURS[:4]:
        coarse_edge |= lp[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx] != land
    cy, cx = np.nonzero(coarse_edge)
    # The four fine cells of every coast cell, in a fixed (deterministic) order.
    fy = (2 * cy[:, None] + np.array([0, 0, 1, 1])).ravel()
    fx = (2 * cx[:, None] + np.array([0, 1, 0, 1])).ravel()
    # One draw decides both whether a cell jitters (r < jitter) and which neighbour it
    # copies (r / jitter is uniform on [0, 1) given r < jitter).
    r = rng.random(fy.size)
    sel = r < jitter
    fy, fx = fy[sel], fx[sel]
    k = np.minimum((r[sel] * (4.0 / jitter)).astype(np.int64), 3)
    offsets = np.array(_NEIGHBOURS[:4], dtype=np.int64)
    sy = np.clip(fy + offsets[k, 0], 0, 2 * ny - 1)
    sx = np.clip(fx + offsets[k, 1], 0, 2 * nx - 1)
    # Gather all sources before writing: the jitter is synchronous.
    src_l = big_l[sy, sx]
    src_d = big_d[sy, sx]
    big_l[fy, fx] = src_l
    big_d[fy, fx] = src_d
    return big_l, big_d
