"""Steps 3-4: mountain walkers and mountain growth on the ``MOUNTAIN_SIZE`` level."""

from __future__ import annotations

import math

import numpy as np

from .grid import NEIGHBOURS as _NEIGHBOURS
from .params import TerrainParams

__all__ = ["grow_mountains", "walk_mountains"]


def walk_mountains(land: np.ndarray, p: TerrainParams, rng: np.random.Generator) -> np.ndarray:
    """Step 3: snake-like walkers that stamp ridge heights (0 where no ridge)."""
    n = land.shape[0]
    ridge = np.zeros(land.shape, dtype=np.float32)
    if p.mountain_seeds == 0:
        return ridge
    # Start only well inside the land (all 8 neighbours land), else anywhere on land.
    lp = np.pad(land, 1)
    inner = land.copy()
    for dy, dx in _NEIGHBOURS:
        inner &= lp[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n]
    cells = np.flatnonzero(inner) if inner.any() else np.flatnonzero(land)
    if cells.size == 0:
        return ridge
    max_steps = max(2, int(round(p.mountain_length * n)))
    max_walkers = 8 * p.mountain_seeds  # child ranges branch a lot: cap the total
    step_h = 0.06
    # Walker state: y, x, heading (radians), height, trend (+1 / -1), steps left.
    walkers: list[tuple[float, float, float, float, float, int]] = []
    starts = cells[rng.integers(0, cells.size, size=p.mountain_seeds)]
    for c in starts:
        walkers.append(
            (
                float(c // n),
                float(c % n),
                float(rng.uniform(0.0, 2.0 * math.pi)),
                float(rng.uniform(0.55, 0.85)),
                1.0 if rng.random() < 0.5 else -1.0,
                max_steps,
            )
        )
    spawned = len(walkers)
    while walkers:
        y, x, heading, h, trend, steps = walkers.pop()
        # Draw this walker's random numbers in one block (fast and deterministic).
        draws = rng.random((steps, 5))
        for s in range(steps):
            iy, ix = int(round(y)), int(round(x))
            if not (0 <= iy < n and 0 <= ix < n) or not land[iy, ix]:
                break  # reached the coast
            if h > ridge[iy, ix]:
                ridge[iy, ix] = h
            r_trend, r_head, r_turn, r_child, r_side = draws[s]
            if r_trend >= p.trend_keep:
                trend = -trend  # the seed: mostly keep rising/falling as last time
            h += trend * step_h
            if h > 1.0 or h < 0.35:
                trend = -trend
                h = min(1.0, max(0.35, h))
            if r_head >= p.heading_keep:
                # Turn 20-60 degrees to a random side: snake-like ridges.
                turn = math.radians(20.0 + 40.0 * r_turn)
                heading += turn if r_side < 0.5 else -turn
            if r_child < p.child_range_chance and spawned < max_walkers:
                spawned += 1
                side = math.pi / 2 if r_side < 0.5 else -math.pi / 2
                child_steps = max(2, int((steps - s) * 0.6))
                # Child ranges start lower than their parent and fall away from it.
                walkers.append((y, x, heading + side, h * 0.8, -1.0, child_steps))
            y += math.sin(heading)
            x += math.cos(heading)
    return ridge


def grow_mountains(
    ridge: np.ndarray, land: np.ndarray, p: TerrainParams, rng: np.random.Generator
) -> np.ndarray:
    """Step 4: grow ranges outwards on land from a start height that drops every pass."""
    n = land.shape[0]
    m = ridge.copy()
    passes = p.mountain_passes
    decay = np.float32(0.88)  # a flank is a little lower than the cells it grew from
    for k in range(passes):
        # The seed: start high and decrease with every pass, so ranges get slopes.
        cap = np.float32(1.0 - (k + 1) / (passes + 1))
        has = m > 0
        hp = np.zeros((n + 2, n + 2), dtype=np.uint8)
        hp[1:-1, 1:-1] = has
        mp = np.zeros((n + 2, n + 2), dtype=np.float32)
        mp[1:-1, 1:-1] = m
        count = np.zeros((n, n), dtype=np.float32)
        hsum = np.zeros((n, n), dtype=np.float32)
        for i, (dy, dx) in enumerate(_NEIGHBOURS):
            weight = np.float32(1.0 if i < 4 else 0.5)  # corners count half, as for land
            count += hp[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n] * weight
            hsum += mp[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n]
        nbr = np.zeros((n, n), dtype=np.float32)
        for dy, dx in _NEIGHBOURS:
            nbr += hp[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n]
        u = rng.random((n, n), dtype=np.float32)
        grow = (u < np.float32(p.mountain_growth) * count / np.float32(3.0)) & land & ~has
        mean = hsum / np.maximum(nbr, 1)
        m = np.where(grow, np.minimum(cap, mean * decay), m).astype(np.float32)
    return m
