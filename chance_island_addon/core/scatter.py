"""Scattered rocks and low vegetation: placement from the terrain masks, and their meshes.

Pure numpy. Points are drawn with the seed's ``numpy.random.Generator`` (a stream of
its own, so changing the density never changes the terrain), accepted by masks of
slope and height, and culled against the camera's frusta (:mod:`.frustum`) before
Blender sees them. ``scene/scatter.py`` writes them as a vertex-only mesh that a
geometry-nodes tree instances.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .params import param, validate_fields
from .terrain import TerrainMaps

__all__ = [
    "ScatterParams",
    "ScatterPoints",
    "KINDS",
    "scatter_points",
    "sample_grid",
    "rock_mesh",
    "bush_mesh",
    "icosphere",
]

KINDS = ("rock", "bush")
"""Instance kinds, in the order of the ``kind`` attribute (0 = rock, 1 = bush)."""


@dataclasses.dataclass(frozen=True)
class ScatterParams:
    """Rocks on steep or high ground, bushes on gentle green land."""

    enabled: bool = param(True, "Scatter", "Scatter rocks and low vegetation", cli="scatter")
    density: float = param(
        1.0,
        "Density",
        "Candidate props per square one hundredth of the map wide (the masks keep some)",
        minimum=0.0,
        maximum=50.0,
        soft_max=10.0,
        cli="scatter-density",
    )
    rock_size: float = param(
        0.004,
        "Rock Size",
        "Typical rock diameter as a fraction of the map width",
        minimum=0.0001,
        maximum=0.05,
    )
    bush_size: float = param(
        0.005,
        "Bush Size",
        "Typical bush diameter as a fraction of the map width",
        minimum=0.0001,
        maximum=0.05,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


@dataclasses.dataclass(frozen=True)
class ScatterPoints:
    """Scattered instances.

    Attributes
    ----------
    positions:
        ``(n, 3)`` float32, world metres (on the terrain surface).
    kind:
        ``(n,)`` int32 index into :data:`KINDS`.
    rotation:
        ``(n, 3)`` float32 XYZ Euler radians.
    scale:
        ``(n,)`` float32 uniform scale of the unit-size prototype (metres).
    """

    positions: np.ndarray
    kind: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray

    def __len__(self) -> int:
        return int(self.kind.size)

    @property
    def radii(self) -> np.ndarray:
        """Bounding-sphere radius of each instance (prototypes fit in a unit sphere)."""
        return self.scale.astype(float)

    def subset(self, keep: np.ndarray) -> ScatterPoints:
        """The instances where ``keep`` is True."""
        return ScatterPoints(
            self.positions[keep], self.kind[keep], self.rotation[keep], self.scale[keep]
        )


def sample_grid(maps: TerrainMaps, grid: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Bilinear sample of a ``[iy, ix]`` map at world points ``xy`` ``(n, 2)``."""
    n = grid.shape[0]
    u = (xy[:, 0] + maps.params.extent / 2) / maps.cell_size
    v = (xy[:, 1] + maps.params.extent / 2) / maps.cell_size
    i0 = np.clip(np.floor(u).astype(int), 0, n - 2)
    j0 = np.clip(np.floor(v).astype(int), 0, n - 2)
    fu = np.clip(u - i0, 0.0, 1.0)
    fv = np.clip(v - j0, 0.0, 1.0)
    g = grid
    return (
        g[j0, i0] * (1 - fu) * (1 - fv)
        + g[j0, i0 + 1] * fu * (1 - fv)
        + g[j0 + 1, i0] * (1 - fu) * fv
        + g[j0 + 1, i0 + 1] * fu * fv
    )


def scatter_points(maps: TerrainMaps, p: ScatterParams, seed: int) -> ScatterPoints:
    """Place rocks and bushes on ``maps``.

    ``density * 100**2`` candidates are spread uniformly over the map; each becomes
    a rock with probability ``rock_mask`` or else a bush with ``bush_mask``:

    - rocks: steep ground (slope above ~0.35) or high ground (over 55 % of the highest
      peak), never under water;
    - bushes: land a little above the beach, below the snow, on gentle slopes.

    Parameters
    ----------
    maps:
        The terrain.
    p:
        Scatter settings.
    seed:
        The island's seed (a separate stream is derived from it).

    Returns
    -------
    ScatterPoints
    """
    rng = np.random.default_rng([seed, 0x5CA77E2])
    extent = maps.params.extent
    count = int(round(p.density * 100**2))
    xy = (rng.random((count, 2)) - 0.5) * extent * (1 - 2 / maps.params.size)
    height = sample_grid(maps, maps.heights, xy)
    slope = sample_grid(maps, maps.slope, xy)
    land = sample_grid(maps, maps.land, xy)
    top = max(float(maps.heights.max()), 1e-6)
    rel = height / top
    on_land = (land > 0.99) & (height > 0.015 * top)
    rock_mask = np.clip((slope - 0.25) / 0.3, 0, 1) + np.clip((rel - 0.55) / 0.2, 0, 1)
    rock_mask = np.where(on_land, np.clip(rock_mask, 0, 1) * 0.9, 0.0)
    bush_mask = np.where(
        on_land & (rel > 0.03) & (rel < 0.6),
        np.clip(1 - slope / 0.45, 0, 1) * np.clip((0.6 - rel) / 0.15, 0, 1),
        0.0,
    )
    draw = rng.random(count)
    is_rock = draw < rock_mask
    is_bush = ~is_rock & (rng.random(count) < bush_mask)
    keep = is_rock | is_bush
    kind = np.where(is_rock, 0, 1).astype(np.int32)
    size = np.where(is_rock, p.rock_size, p.bush_size) * extent
    scale = size * (0.6 + 0.8 * rng.random(count)) / 2.0  # radius of a unit-radius prototype
    rotation = np.column_stack(
        [rng.normal(0, 0.15, count), rng.normal(0, 0.15, count), rng.random(count) * 2 * np.pi]
    )
    # Sunk by a fifth of the size so rocks sit in the ground on the bilinear surface.
    z = height - np.where(is_rock, 0.35, 0.15) * scale
    positions = np.column_stack([xy, z])
    return ScatterPoints(
        positions[keep].astype(np.float32),
        kind[keep],
        rotation[keep].astype(np.float32),
        scale[keep].astype(np.float32),
    )


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: ``(verts (n, 3), triangles (m, 3))``, ``subdivisions`` times split."""
    t = (1 + 5**0.5) / 2
    verts = np.array(
        [
            [-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0],
            [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
            [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1],
        ],
        dtype=float,
    )  # fmt: skip
    faces = np.array(
        [
            [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
            [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
            [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
            [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
        ]
    )  # fmt: skip
    verts = list(verts / np.linalg.norm(verts, axis=1, keepdims=True))
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def mid(a: int, b: int, cache: dict = cache) -> int:
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        faces = np.array(new)
    return np.array(verts), faces


def rock_mesh(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A lumpy, flattened rock inside the unit sphere: ``(verts (n, 3), triangles (m, 3))``."""
    verts, faces = icosphere(1)
    rng = np.random.default_rng([seed, 0x20C4])
    verts = verts * (0.75 + 0.25 * rng.random((len(verts), 1)))
    verts[:, 2] *= 0.6
    return verts / np.linalg.norm(verts, axis=1).max(), faces


def bush_mesh() -> tuple[np.ndarray, np.ndarray]:
    """A low bush of three squashed lobes inside the unit sphere."""
    lobes = []
    faces = []
    base, tri = icosphere(1)
    for k, (x, y, r) in enumerate([(-0.35, -0.1, 0.55), (0.35, -0.05, 0.5), (0.0, 0.35, 0.5)]):
        v = base * r
        v[:, 2] = v[:, 2] * 0.8 + 0.3
        v[:, :2] += (x, y)
        faces.append(tri + k * len(base))
        lobes.append(v)
    verts = np.concatenate(lobes)
    return verts / np.linalg.norm(verts, axis=1).max(), np.concatenate(faces)
