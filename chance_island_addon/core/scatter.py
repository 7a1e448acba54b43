"""Scattered vegetation and rocks: placement from the terrain's maps, tint and size.

Pure numpy. Each kind (:data:`KINDS`) draws its own candidates, uniformly over the map at
a rate per hectare, from the island's seed in a stream of its own (changing the density
never changes the terrain, and one kind's share never moves another kind's plants). A
candidate is kept with the probability its kind's mask gives at that spot, read from the
terrain maps: height above the sea, slope, distance to the coast, and wetness from the
``flow`` (drainage) and ``sediment`` maps — plants are denser and greener along gullies.
The kept points are culled against the camera's frusta (:mod:`.frustum`) before Blender
sees them; ``scene/scatter.py`` writes them as a vertex-only mesh that a geometry-nodes
tree instances with the prototypes of :mod:`.plants` (a low-poly stand-in far from the
camera).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import plants
from .params import param, validate_fields
from .terrain import TerrainMaps

__all__ = [
    "ScatterParams",
    "ScatterPoints",
    "KindRule",
    "KINDS",
    "RULES",
    "VARIANTS",
    "MAX_CANDIDATES",
    "scatter_points",
    "sample_grid",
    "sample_grid_max",
    "wetness",
    "prototype_index",
    "standin_index",
    "prototype_seed",
    "icosphere",
]

KINDS = ("rock", "bush", "palm", "broadleaf", "conifer", "grass")
"""Instance kinds, in the order of the ``kind`` attribute (0 = rock, 1 = bush, ...)."""

TREES = ("palm", "broadleaf", "conifer")

VARIANTS = 4
"""Prototype variants per kind."""

MAX_CANDIDATES = 400_000
"""Candidates over all kinds are capped here (a large map is thinned, not refused)."""

icosphere = plants.icosphere


@dataclasses.dataclass(frozen=True)
class KindRule:
    """Where a kind grows and how big it is (see :data:`RULES`).

    Attributes
    ----------
    rate:
        Candidates per hectare at density 1 and share 1.
    size:
        ``(low, high)`` bounding radius of an instance in metres (about the height of a
        plant, the radius of a rock).
    max_slope:
        Steepest ground it stands on, degrees.
    sink:
        How deep it is set into the ground, fraction of its size, plus ``foot`` times the
        slope (a wide base on a slope must not float on the downhill side).
    foot:
        Base radius as a fraction of the size.
    colour:
        Linear RGB of the foliage (of the stone, for rocks) on average ground.
    lush:
        Linear RGB it tends to where the ground is wet.
    """

    rate: float
    size: tuple[float, float]
    max_slope: float
    sink: float
    foot: float
    colour: tuple[float, float, float]
    lush: tuple[float, float, float]


RULES: dict[str, KindRule] = {
    "rock": KindRule(60.0, (0.5, 3.0), 90.0, 0.3, 0.6, (0.16, 0.14, 0.115), (0.12, 0.12, 0.11)),
    "bush": KindRule(
        150.0, (1.0, 2.2), 32.0, 0.08, 0.45, (0.09, 0.17, 0.035), (0.04, 0.15, 0.025)
    ),
    "palm": KindRule(150.0, (9.0, 14.0), 20.0, 0.02, 0.04, (0.16, 0.26, 0.05), (0.1, 0.24, 0.04)),
    "broadleaf": KindRule(
        320.0, (9.0, 16.0), 32.0, 0.02, 0.05, (0.085, 0.185, 0.035), (0.04, 0.165, 0.025)
    ),
    "conifer": KindRule(
        450.0, (12.0, 22.0), 40.0, 0.02, 0.04, (0.035, 0.105, 0.045), (0.022, 0.1, 0.04)
    ),
    "grass": KindRule(900.0, (0.5, 0.9), 30.0, 0.05, 0.3, (0.2, 0.25, 0.06), (0.1, 0.24, 0.04)),
}
"""Per-kind placement and look rules (sizes for a map of realistic scale, in metres).

The trees' greens are a little lighter than their leaves' own albedo: a branched crown of
leaf clusters shades most of itself (the blobs before had no inside), and at a few samples
the light it lets through its gaps is lost."""


def _share(kind: str, label: str, default: float = 1.0) -> float:
    return param(
        default,
        label,
        f"How many {label.lower()} relative to the default mix (0: none)",
        minimum=0.0,
        maximum=10.0,
        soft_max=4.0,
        cli=f"scatter-{kind}",
    )


@dataclasses.dataclass(frozen=True)
class ScatterParams:
    """Vegetation and rocks: how dense, which species, which random draw."""

    enabled: bool = param(True, "Scatter", "Scatter trees, shrubs, grass and rocks", cli="scatter")
    density: float = param(
        1.0,
        "Density",
        "Scale of every kind's candidates per hectare (the terrain's masks keep some)",
        minimum=0.0,
        maximum=20.0,
        soft_max=5.0,
        cli="scatter-density",
    )
    rocks: float = _share("rocks", "Rocks")
    shrubs: float = _share("shrubs", "Shrubs")
    palms: float = _share("palms", "Palms")
    broadleaf: float = _share("broadleaf", "Broadleaf Trees")
    conifers: float = _share("conifers", "Conifers")
    grass: float = _share("grass", "Grass Tufts")
    seed: int = param(
        0,
        "Scatter Seed",
        "Another draw of the same vegetation (0 follows the island's seed)",
        minimum=0,
        maximum=2**31 - 1,
        cli="scatter-seed",
    )
    standin_distance: float = param(
        150.0,
        "Stand-in Distance",
        "Beyond this many plant sizes from the camera a low-poly stand-in is drawn",
        minimum=1.0,
        maximum=100000.0,
        soft_max=1000.0,
    )
    clearance: float = param(
        1.0,
        "Shore Clearance",
        "Lowest height above sea level an instance stands at (keeps the waves off them)",
        unit="LENGTH",
        minimum=0.0,
        maximum=100.0,
    )

    def __post_init__(self) -> None:
        validate_fields(self)

    def share(self, kind: str) -> float:
        """The mix share of ``kind`` (one of :data:`KINDS`)."""
        return float(
            {
                "rock": self.rocks,
                "bush": self.shrubs,
                "palm": self.palms,
                "broadleaf": self.broadleaf,
                "conifer": self.conifers,
                "grass": self.grass,
            }[kind]
        )


@dataclasses.dataclass(frozen=True)
class ScatterPoints:
    """Scattered instances.

    Attributes
    ----------
    positions:
        ``(n, 3)`` float32, world metres (the instance's base, set into the ground).
    kind:
        ``(n,)`` int32 index into :data:`KINDS`.
    rotation:
        ``(n, 3)`` float32 XYZ Euler radians.
    scale:
        ``(n,)`` float32 uniform scale of the unit-size prototype (metres).
    variant:
        ``(n,)`` int32 prototype variant, ``0 .. VARIANTS - 1``.
    colour:
        ``(n, 3)`` float32 linear RGB tint of the foliage (of the stone, for rocks).
    """

    positions: np.ndarray
    kind: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray
    variant: np.ndarray
    colour: np.ndarray

    def __len__(self) -> int:
        return int(self.kind.size)

    @property
    def radii(self) -> np.ndarray:
        """Bounding-sphere radius of each instance (prototypes fit in a unit sphere)."""
        return self.scale.astype(float)

    def subset(self, keep: np.ndarray) -> ScatterPoints:
        """The instances where ``keep`` is True."""
        return ScatterPoints(
            *(getattr(self, f.name)[keep] for f in dataclasses.fields(ScatterPoints))
        )

    def counts(self) -> dict[str, int]:
        """Instances per kind."""
        n = np.bincount(self.kind, minlength=len(KINDS))
        return {k: int(c) for k, c in zip(KINDS, n, strict=True)}


def prototype_index(kind: np.ndarray, variant: np.ndarray) -> np.ndarray:
    """Index of each instance's full prototype in the instancing order (kind-major)."""
    return (np.asarray(kind) * VARIANTS + np.asarray(variant)).astype(np.int32)


def prototype_seed(seed: int, scatter_seed: int = 0) -> int:
    """The seed of the island's plant shapes (:func:`.plants.prototype`), from its seed
    and the scatter seed: another scatter draw grows other trees of the same forms."""
    return int(np.random.default_rng([seed, scatter_seed, 0x7EE5]).integers(0, 2**31))


def standin_index(kind: np.ndarray) -> np.ndarray:
    """Index of each instance's stand-in: after all full prototypes, one per kind."""
    return (len(KINDS) * VARIANTS + np.asarray(kind)).astype(np.int32)


def _cell_corners(maps: TerrainMaps, n: int, xy: np.ndarray):
    """Lower-left grid cell ``(i0, j0)`` of world points ``xy`` and their fractions in it."""
    u = (xy[:, 0] + maps.params.extent / 2) / maps.cell_size
    v = (xy[:, 1] + maps.params.extent / 2) / maps.cell_size
    i0 = np.clip(np.floor(u).astype(int), 0, n - 2)
    j0 = np.clip(np.floor(v).astype(int), 0, n - 2)
    return i0, j0, np.clip(u - i0, 0.0, 1.0), np.clip(v - j0, 0.0, 1.0)


def sample_grid(maps: TerrainMaps, grid: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Bilinear sample of a ``[iy, ix]`` map at world points ``xy`` ``(n, 2)``."""
    i0, j0, fu, fv = _cell_corners(maps, grid.shape[0], xy)
    g = grid
    return (
        g[j0, i0] * (1 - fu) * (1 - fv)
        + g[j0, i0 + 1] * fu * (1 - fv)
        + g[j0 + 1, i0] * (1 - fu) * fv
        + g[j0 + 1, i0 + 1] * fu * fv
    )


def sample_grid_max(maps: TerrainMaps, grid: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Largest of the four ``[iy, ix]`` grid points around each world point ``xy`` ``(n, 2)``.

    For keep-off rules: a point on a terrain face with any wet corner counts as wet, where
    the bilinear sample would let it stand half a cell from the water's edge.
    """
    i0, j0, _, _ = _cell_corners(maps, grid.shape[0], xy)
    g = grid
    return np.maximum(
        np.maximum(g[j0, i0], g[j0, i0 + 1]), np.maximum(g[j0 + 1, i0], g[j0 + 1, i0 + 1])
    )


def wetness(flow: np.ndarray | None, sediment: np.ndarray | None) -> np.ndarray | float:
    """0 (dry slope) .. 1 (gully floor, sediment fan) from the drainage maps.

    ``flow`` is log10 of the drainage area in m²: from 10² m² (a hillside) to 10⁴ m²
    (a gully draining a hectare) the wetness rises from 0 to 1; half a metre of
    sediment counts as wet too. Without maps, 0.3 everywhere.
    """
    if flow is None:
        return 0.3
    wet = np.clip((flow - 2.0) / 2.0, 0.0, 1.0)
    if sediment is not None:
        wet = np.maximum(wet, np.clip(sediment / 0.5, 0.0, 1.0))
    return wet


def _band(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """0 below ``lo`` rising linearly to 1 at ``hi`` (falling when ``hi < lo``)."""
    return np.clip((x - lo) / (hi - lo), 0.0, 1.0)


def _groves(rng: np.random.Generator, extent: float, xy: np.ndarray, cell: float) -> np.ndarray:
    """Smooth value noise 0..1 at ``xy``, features about ``cell`` metres across."""
    g = max(int(extent / cell) + 2, 3)
    out = np.zeros(len(xy))
    for octave, weight in ((1, 0.7), (2, 0.3)):
        n = (g - 1) * octave + 1
        grid = rng.random((n, n))
        u = (xy[:, 0] / extent + 0.5) * (n - 1)
        v = (xy[:, 1] / extent + 0.5) * (n - 1)
        i = np.clip(np.floor(u).astype(int), 0, n - 2)
        j = np.clip(np.floor(v).astype(int), 0, n - 2)
        fu = u - i
        fv = v - j
        fu = fu * fu * (3 - 2 * fu)
        fv = fv * fv * (3 - 2 * fv)
        out += weight * (
            grid[j, i] * (1 - fu) * (1 - fv)
            + grid[j, i + 1] * fu * (1 - fv)
            + grid[j + 1, i] * (1 - fu) * fv
            + grid[j + 1, i + 1] * fu * fv
        )
    return out


def _masks(kind: str, m: dict[str, np.ndarray], beach: float) -> np.ndarray:
    """Acceptance 0..1 of ``kind``'s candidates from the sampled maps ``m``.

    With land cover (``m["forest"]``, ``m["stone"]``: rock or scree, ``core/landcover.py``)
    trees grow only in the forest, up to its treeline, and rocks lie on rock and scree;
    without it the older height and slope bands stand in for them.
    """
    rel, slope, coast, wet, grove = m["rel"], m["slope"], m["coast"], m["wet"], m["grove"]
    forest, stone = m.get("forest"), m.get("stone")
    deg = np.degrees(np.arctan(slope))
    if kind == "rock":
        shore = 0.35 * (coast < 1.5 * beach)
        if stone is not None:
            return np.clip(np.maximum(stone, shore), 0, 1) * 0.8
        steep = _band(deg, 22.0, 45.0)
        high = _band(rel, 0.55, 0.8)
        return np.clip(np.maximum.reduce([steep, high, shore]), 0, 1) * 0.8
    if kind == "palm":
        band = 2.5 * beach
        return _band(coast, band, 0.4 * band) * (coast > 3.0) * _band(rel, 0.25, 0.12) * 0.9
    if kind == "broadleaf":
        lowland = _band(coast, 0.8 * beach, 2.0 * beach) * _band(rel, 0.35, 0.2)
        if forest is not None:
            lowland = lowland * forest
        return lowland * _band(grove, 0.35, 0.6) * (0.45 + 0.55 * wet)
    if kind == "conifer":
        if forest is not None:
            upland = _band(rel, 0.15, 0.35) * forest
        else:
            upland = _band(rel, 0.12, 0.3) * _band(rel, 0.8, 0.62)
        return upland * _band(grove, 0.3, 0.55) * (0.5 + 0.5 * wet)
    if kind == "bush":
        ground = _band(coast, 0.5 * beach, 1.2 * beach) * _band(rel, 0.7, 0.5)
        if stone is not None:
            ground = ground * (1.0 - stone)
        return ground * (0.2 + 0.8 * wet)
    if kind == "grass":
        ground = _band(coast, 0.8 * beach, 1.5 * beach) * _band(rel, 0.6, 0.4)
        if stone is not None:
            ground = ground * (1.0 - stone)
        return ground * (0.25 + 0.75 * wet)
    raise ValueError(f"unknown scatter kind {kind!r}")


def scatter_points(
    maps: TerrainMaps,
    p: ScatterParams,
    seed: int,
    beach_width: float | None = None,
    cover: dict[str, np.ndarray] | None = None,
) -> ScatterPoints:
    """Place rocks, shrubs, grass tufts and trees on ``maps``.

    Every kind draws ``density * share * rate`` candidates per hectare (:data:`RULES`)
    uniformly over the map and keeps each with the probability of its mask:

    - palms: within 2.5 beach widths of the coast, low, on gentle ground;
    - broadleaf trees: the lowland beyond the beach, in groves;
    - conifers: higher ground (a fifth to four fifths of the highest peak), in groves;
    - shrubs and grass tufts: land above the sand, below the high ground;
    - rocks: slopes steeper than ~22°, cliffs, high ground, and a few on the beaches.

    Vegetation is denser and greener where the ground is wet (:func:`wetness`), nothing
    stands on ground steeper than its kind allows (``max_slope``), and nothing lower
    than ``clearance`` above the sea.

    Parameters
    ----------
    maps:
        The terrain (``flow`` and ``sediment`` are used when present).
    p:
        Scatter settings.
    seed:
        The island's seed (a separate stream is derived from it and ``p.seed``).
    beach_width:
        Width of the beach in metres (default the terrain's ``beach_width``).
    cover:
        Optional land cover and wet ground on the terrain's grid (``forest``, ``rock``,
        ``scree``, ``wet``: ``core/landcover.py``, ``core/rivers.py``): trees only in the
        forest, up to its treeline, and off the wet banks; rocks on rock and scree; nothing
        in a river or lake (``wet`` 1) and plants greener along the banks.

    Returns
    -------
    ScatterPoints
    """
    rng = np.random.default_rng([seed, p.seed, 0x5CA77E2])
    extent = maps.params.extent
    beach = max(float(maps.params.beach_width if beach_width is None else beach_width), 5.0)
    top = max(float(maps.heights.max()), 1e-6)
    hectares = extent**2 / 1e4
    counts = np.array(
        [p.density * p.share(k) * RULES[k].rate * hectares for k in KINDS], dtype=float
    )
    total = counts.sum()
    if total > MAX_CANDIDATES:
        counts *= MAX_CANDIDATES / total
    counts = np.round(counts).astype(int)
    groves = rng.integers(0, 2**31, size=len(KINDS))
    wet_all = wetness(maps.flow, maps.sediment)
    cover = cover or {}
    if "wet" in cover:
        wet_all = np.maximum(wet_all, cover["wet"])
    stone_all = None
    if "rock" in cover:
        stone_all = np.maximum(cover["rock"], cover.get("scree", 0.0))
    out = []
    for k, kind in enumerate(KINDS):
        rule = RULES[kind]
        count = int(counts[k])
        sub = np.random.default_rng([seed, p.seed, 0x5CA77E2, k])
        xy = (sub.random((count, 2)) - 0.5) * extent * (1 - 2 / maps.params.size)
        size = sub.random(count)
        draw = sub.random(count)
        # Water never carries anything: drop it before the costlier masks.
        on_land = sample_grid(maps, maps.land, xy) > 0.99
        if "wet" in cover:  # rivers and lakes carry nothing either
            on_land &= sample_grid(maps, cover["wet"], xy) < 0.99
        xy, size, draw = xy[on_land], size[on_land], draw[on_land]
        count = len(xy)
        height = sample_grid(maps, maps.heights, xy)
        slope = sample_grid(maps, maps.slope, xy)
        wet = (
            sample_grid(maps, wet_all, xy)
            if isinstance(wet_all, np.ndarray)
            else np.full(count, wet_all)
        )
        m = {
            "height": height,
            "rel": height / top,
            "slope": slope,
            "coast": sample_grid(maps, maps.coast_distance, xy),
            "wet": wet,
            "grove": _groves(np.random.default_rng(groves[k]), extent, xy, 60.0),
        }
        if "forest" in cover:
            # The least forested corner of the face: a bilinear sample would let trees
            # half a cell past the treeline, metres higher on steep carved slopes.
            m["forest"] = -sample_grid_max(maps, -cover["forest"], xy)
        if stone_all is not None:
            m["stone"] = sample_grid(maps, stone_all, xy)
        lo, hi = rule.size
        size = lo + (hi - lo) * size**1.5
        sink = size * (rule.sink + rule.foot * np.minimum(slope, 1.0))
        z = height - sink
        accept = _masks(kind, m, beach)
        if kind in TREES and "wet" in cover:
            # Trees keep off the wet banks (meadow, shrubs and grass grow there), so the
            # crowns never roof a river over: judged by the wettest corner of the face a
            # tree stands on, since a crown spans more than the half cell between a
            # bilinear sample and the water (cells are 4-8 m at 128²-256²).
            accept = accept * (1.0 - _band(sample_grid_max(maps, cover["wet"], xy), 0.2, 0.5))
        ok = (slope <= math.tan(math.radians(min(rule.max_slope, 89.0)))) & (z > p.clearance)
        keep = ok & (draw < accept)
        n = int(keep.sum())
        tilt = 0.25 if kind == "rock" else 0.04
        rotation = np.column_stack(
            [sub.normal(0, tilt, n), sub.normal(0, tilt, n), sub.random(n) * 2 * np.pi]
        )
        # Tint: the kind's colour, greener where wet, each instance its own shade.
        w = wet[keep][:, None]
        base = np.asarray(rule.colour) * (1 - w) + np.asarray(rule.lush) * w
        shade = 0.75 + 0.5 * sub.random((n, 1))
        hue = 1 + 0.12 * sub.normal(size=(n, 3))
        colour = np.clip(base * shade * hue, 0.0, 1.0)
        out.append(
            ScatterPoints(
                np.column_stack([xy[keep], z[keep]]).astype(np.float32),
                np.full(n, k, dtype=np.int32),
                rotation.astype(np.float32),
                size[keep].astype(np.float32),
                sub.integers(0, VARIANTS, n).astype(np.int32),
                colour.astype(np.float32),
            )
        )
    return ScatterPoints(
        *(
            np.concatenate([getattr(o, f.name) for o in out])
            for f in dataclasses.fields(ScatterPoints)
        )
    )
