"""The terrain's parameters and its output maps."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..params import param, validate_fields

__all__ = ["ProgressFn", "TerrainMaps", "TerrainParams"]

ProgressFn = Callable[[float, str], None]
"""Called as ``progress(fraction_done, stage_name)``; fraction in [0, 1]."""


@dataclasses.dataclass(frozen=True)
class TerrainParams:
    """Every knob of the terrain generator, validated on construction.

    Pass counts and ranges are measured on fixed grids (``BASE_SIZE`` for the land,
    ``MOUNTAIN_SIZE`` for mountains, ``REFERENCE_SIZE`` for smoothing), so one set of
    parameters gives the same island shape at any ``size``.
    """

    size: int = param(
        256, "Size", "Heightmap cells per side", minimum=16, maximum=8192, soft_max=4096
    )
    seed: int = param(
        1,
        "Seed",
        "Random seed: the same seed gives the same island",
        minimum=0,
        maximum=2**31 - 1,
    )
    extent: float = param(
        1000.0,
        "Extent",
        "Width of the whole map",
        unit="LENGTH",
        minimum=10.0,
        maximum=100000.0,
    )
    height_scale: float = param(
        120.0,
        "Height Scale",
        "Height of the highest peak above the generated zero level",
        unit="LENGTH",
        minimum=1.0,
        maximum=10000.0,
    )
    land_seeds: int = param(
        8,
        "Land Seeds",
        "Number of points the continent grows from (close seeds merge into one landmass)",
        minimum=1,
        maximum=64,
    )
    land_passes: int = param(
        15,
        "Land Passes",
        "Land growth passes on the coarse 32-cell grid: more passes give a larger island",
        minimum=0,
        maximum=40,
    )
    land_growth: float = param(
        0.4,
        "Land Growth",
        "Chance that a water cell fully surrounded by land turns to land in one pass",
        minimum=0.0,
        maximum=1.0,
    )
    direction_bias: float = param(
        0.5,
        "Direction Bias",
        "Extra growth chance along the direction (width or depth) its land neighbours lean to",
        minimum=0.0,
        maximum=1.0,
    )
    margin: float = param(
        0.1,
        "Border Margin",
        "Fraction of the map width at each border where land cannot grow (open sea)",
        minimum=0.02,
        maximum=0.4,
    )
    coast_jitter: float = param(
        0.8,
        "Coast Jitter",
        "Chance per zoom level that a cell copies a random neighbour, roughening the coast",
        minimum=0.0,
        maximum=1.0,
    )
    zoom_growth_passes: int = param(
        1,
        "Zoom Growth Passes",
        "Land growth passes after each doubling of the resolution, adding coastal detail",
        minimum=0,
        maximum=4,
    )
    mountain_seeds: int = param(
        2,
        "Mountain Seeds",
        "Number of mountain ranges started on land (each may branch into child ranges)",
        minimum=0,
        maximum=32,
    )
    mountain_passes: int = param(
        7,
        "Mountain Passes",
        "Mountain growth passes on the 128-cell grid: more passes give wider ranges",
        minimum=0,
        maximum=32,
    )
    mountain_length: float = param(
        0.35,
        "Range Length",
        "Longest walk of one mountain range, as a fraction of the map width",
        minimum=0.01,
        maximum=2.0,
    )
    mountain_growth: float = param(
        0.6,
        "Mountain Growth",
        "Chance that a land cell fully surrounded by mountain turns to mountain per pass",
        minimum=0.0,
        maximum=1.0,
    )
    child_range_chance: float = param(
        0.04,
        "Child Range Chance",
        "Chance per step that a mountain range spawns a child range walking on its own",
        minimum=0.0,
        maximum=0.5,
    )
    trend_keep: float = param(
        0.85,
        "Trend Keep",
        "Chance per step that a range keeps rising or falling as in its last step",
        minimum=0.0,
        maximum=1.0,
    )
    heading_keep: float = param(
        0.8,
        "Heading Keep",
        "Chance per step that a range keeps its heading instead of turning",
        minimum=0.0,
        maximum=1.0,
    )
    smooth_passes: int = param(
        1,
        "Smooth Passes",
        "Smoothing passes, each setting a height to the mean of itself and its neighbours",
        minimum=0,
        maximum=16,
    )
    smooth_range: float = param(
        1.0,
        "Smooth Range",
        "Smoothing radius in cells of a 256-cell map (scaled with the size, at least one)",
        minimum=0.25,
        maximum=16.0,
    )
    lagoon: float = param(
        0.0,
        "Lagoon",
        "Floods this fraction of the island's interior (by distance to the coast), leaving "
        "a ring of land around a shallow lagoon as in an atoll; 0 = off",
        minimum=0.0,
        maximum=0.95,
    )
    sea_level: float = param(
        0.0,
        "Sea Level",
        "Water surface as a fraction of the height scale: raising it floods the lowland",
        minimum=-0.05,
        maximum=0.5,
    )

    # --- relief (DESIGN.md §3b): shores, shelf, hills, cliffs, ranges -------------
    beach_width: float = param(
        20.0,
        "Beach Width",
        "Width of the beach ramp that rises from the waterline before the lowland begins",
        unit="LENGTH",
        minimum=0.0,
        maximum=2000.0,
    )
    beach_slope: float = param(
        4.0,
        "Beach Slope",
        "Slope of the beach and of the sea floor just off it, in degrees",
        minimum=0.5,
        maximum=30.0,
    )
    shelf_width: float = param(
        150.0,
        "Shelf Width",
        "Distance from the shore over which the sea floor falls to the open-sea depth",
        unit="LENGTH",
        minimum=1.0,
        maximum=50000.0,
    )
    sea_depth: float = param(
        40.0,
        "Sea Depth",
        "Depth of the open sea beyond the shelf",
        unit="LENGTH",
        minimum=0.5,
        maximum=5000.0,
    )
    hills: float = param(
        0.22,
        "Hills",
        "Height of the rolling lowland hills, as a fraction of the height scale",
        minimum=0.0,
        maximum=1.0,
    )
    cliffs: float = param(
        0.12,
        "Cliffs",
        "Fraction of the coast, the most exposed headlands first, that ends in a cliff",
        minimum=0.0,
        maximum=1.0,
    )
    cliff_height: float = param(
        10.0,
        "Cliff Height",
        "Height of a full cliff above the waterline",
        unit="LENGTH",
        minimum=0.0,
        maximum=2000.0,
    )
    ridge_sharpness: float = param(
        1.4,
        "Ridge Sharpness",
        "Flank profile of the ranges: 1 gives straight flanks, higher values sharper "
        "crests over concave flanks",
        minimum=0.5,
        maximum=4.0,
    )
    crater: float = param(
        0.0,
        "Crater",
        "A volcano: above 0 the island is one cone with a summit crater of this radius "
        "(a fraction of the cone's); 0 = ranges from the walkers",
        minimum=0.0,
        maximum=0.6,
    )
    # --- erosion ------------------------------------------------------------------
    erosion_strength: float = param(
        1.6,
        "Erosion Strength",
        "Erodibility of the stream-power law against the uplift: higher wears the island "
        "lower with gentler channels (1 lets the uncut steady state reach the height "
        "scale); 0 = no erosion",
        minimum=0.0,
        maximum=10.0,
    )
    erosion_iterations: int = param(
        24,
        "Erosion Iterations",
        "Steady-state sweeps (route the water, integrate the heights) on the coarsest "
        "64-cell level; a quarter of them on 128 and 256, two on every finer level",
        minimum=0,
        maximum=200,
    )
    rainfall: float = param(
        1.0,
        "Rainfall",
        "Rainfall: scales the water every cell sends downhill (more rain, lower relief)",
        minimum=0.0,
        maximum=10.0,
    )
    deposition: float = param(
        0.5,
        "Deposition",
        "Unused by the steady-state erosion (kept for saved settings): valley floors and "
        "fans get their alluvium from drainage and slope",
        minimum=0.0,
        maximum=1.0,
    )
    talus_angle: float = param(
        33.0,
        "Talus Angle",
        "Mean critical slope of the hillslopes in degrees: faces steepen towards it "
        "(±10° with the rock's strength) without standing on it, and collapse above it",
        minimum=5.0,
        maximum=85.0,
    )
    thermal_iterations: int = param(
        16,
        "Thermal Iterations",
        "Unused by the steady-state erosion, which caps faces at the talus angle (kept for "
        "saved settings)",
        minimum=0,
        maximum=64,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


@dataclasses.dataclass(frozen=True)
class TerrainMaps:
    """The generated heightmap and the per-cell data derived from it.

    All arrays are float32 of shape ``(size, size)``.
    """

    params: TerrainParams
    heights: np.ndarray
    """Metres above sea level (negative under water)."""
    slope: np.ndarray
    """Steepness as the gradient magnitude (rise over run, 0 = flat)."""
    land: np.ndarray
    """1 on land, 0 in water (may be fractional at the coast)."""
    mountain: np.ndarray
    """0..1, how much of a cell's height comes from mountain ranges."""
    coast_distance: np.ndarray
    """Metres to the nearest coast, positive on land, negative at sea."""
    flow: np.ndarray | None = None
    """log10 of the drainage area in m² (water from upstream cells); None when unknown."""
    sediment: np.ndarray | None = None
    """Metres of sediment laid down by streams (fans, valley floors); None when unknown."""

    @property
    def cell_size(self) -> float:
        """Distance between neighbouring cells in metres."""
        return self.params.extent / (self.params.size - 1)
