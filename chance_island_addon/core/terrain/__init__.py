"""Island heightmap generation (the seed's section 4.3, DESIGN.md §3 and §3b).

Pure numpy and the standard library (never bpy or mathutils). All randomness comes
from one ``numpy.random.Generator`` made from ``TerrainParams.seed`` and passed down
explicitly, so the same parameters give bit-identical arrays.

Conventions
-----------
- Arrays are indexed ``[iy, ix]``; ``iy`` grows along +Y and ``ix`` along +X.
- The map is ``extent`` metres wide, centred on the origin; cell spacing is
  ``extent / (size - 1)``.
- Heights are metres relative to sea level: water covers every cell with height <= 0.

One module per stage, each readable and testable alone:

- :mod:`.land`: steps 1-2, the seeder, the land growth pass and the zoom stack;
- :mod:`.mountains`: steps 3-4, the walkers and mountain growth;
- :mod:`.relief`: shores, shelf, cliffs, and the uplift (ranges, lowland) from those masks;
- :mod:`.flow`: O(n) flow routing: receivers, sinks joined by their lowest passes, the
  flow stack and the drainage area;
- :mod:`.erosion`: the stream-power steady state against the uplift, creep, talus;
- :mod:`.carve`: that steady state solved level by level up the zoom stack;
- :mod:`.derived`: slope, coast distance, coastline dimension;
- :mod:`.measures`: how real the relief is (slope statistics, hypsometry, depressions,
  valley fraction, channel concavity, contour sinuosity, spectrum);
- :mod:`.generate`: :func:`generate_terrain`, the entry point that runs them in order.
"""

from __future__ import annotations

from .derived import coast_box_dimension, coast_distance
from .generate import generate_terrain
from .grid import BASE_SIZE, MOUNTAIN_SIZE, REFERENCE_SIZE, RELIEF_SIZE
from .land import growth_pass, growth_pass_reference
from .memory import TerrainTooLargeError, estimate_memory_bytes
from .params import ProgressFn, TerrainMaps, TerrainParams

__all__ = [
    "BASE_SIZE",
    "MOUNTAIN_SIZE",
    "REFERENCE_SIZE",
    "RELIEF_SIZE",
    "ProgressFn",
    "TerrainMaps",
    "TerrainParams",
    "TerrainTooLargeError",
    "coast_box_dimension",
    "coast_distance",
    "estimate_memory_bytes",
    "generate_terrain",
    "growth_pass",
    "growth_pass_reference",
]
