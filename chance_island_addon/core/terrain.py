"""Island heightmap generation (the seed's section 4.3, made exact in DESIGN.md §3).

Pure numpy. All randomness comes from one ``numpy.random.Generator`` made from
``TerrainParams.seed``.

Conventions
-----------
- Arrays are indexed ``[iy, ix]``; ``iy`` grows along +Y and ``ix`` along +X.
- The map is ``extent`` metres wide, centred on the origin; cell spacing is
  ``extent / (size - 1)``.
- Heights are metres relative to sea level: water covers every cell with height <= 0.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from .params import param, validate_fields

ProgressFn = Callable[[float, str], None]
"""Called as ``progress(fraction_done, stage_name)``; fraction in [0, 1]."""


@dataclasses.dataclass(frozen=True)
class TerrainParams:
    """Every knob of the terrain generator, validated on construction."""

    size: int = param(
        256, "Size", "Heightmap cells per side", minimum=16, maximum=8192, soft_max=4096
    )
    seed: int = param(1, "Seed", "Random seed: the same seed gives the same island",
                      minimum=0, maximum=2**31 - 1)
    extent: float = param(1000.0, "Extent", "Width of the whole map", unit="LENGTH",
                          minimum=10.0, maximum=100000.0)
    height_scale: float = param(120.0, "Height Scale", "Height of the highest peak",
                                unit="LENGTH", minimum=0.0, maximum=10000.0)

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

    @property
    def cell_size(self) -> float:
        """Distance between neighbouring cells in metres."""
        return self.params.extent / (self.params.size - 1)


def generate_terrain(params: TerrainParams, progress: ProgressFn | None = None) -> TerrainMaps:
    """Generate an island heightmap.

    Parameters
    ----------
    params:
        Validated terrain parameters.
    progress:
        Optional callback for long work.

    Returns
    -------
    TerrainMaps
        Heights and derived maps.
    """
    raise NotImplementedError
