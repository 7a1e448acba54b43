"""Memory estimate of a generation, and the refusal of sizes that would not fit."""

from __future__ import annotations

import os

from .grid import BASE_SIZE, zoom_levels

__all__ = ["TerrainTooLargeError", "check_memory", "estimate_memory_bytes"]

# Bytes per cell of the peak working set: tracemalloc measured about 40 B/cell at
# 2048² (160 MiB) and 4096² (640 MiB); 56 leaves a 40 % margin for allocator slack.
_BYTES_PER_CELL = 56
_FIXED_BYTES = 64 * 2**20


class TerrainTooLargeError(ValueError, MemoryError):
    """A size whose working arrays would not fit into this machine's memory.

    A ``ValueError`` (so front ends report it like any bad parameter) and a
    ``MemoryError`` (so callers can tell it apart).
    """


# ---------------------------------------------------------------------------
# Memory
# ---------------------------------------------------------------------------


def estimate_memory_bytes(size: int) -> int:
    """Estimate the peak memory :func:`generate_terrain` needs for ``size`` cells per side.

    Parameters
    ----------
    size:
        Cells per side of the heightmap.

    Returns
    -------
    int
        Bytes of the peak working set (output arrays included), slightly pessimistic.
    """
    # The coarse stages are tiny; everything that scales lives at full resolution, and
    # the largest zoom level (up to 2x the size per side) holds only two small masks.
    top = BASE_SIZE << zoom_levels(max(int(size), 1))
    cells = max(size * size, top * top // 2)
    return int(_FIXED_BYTES + _BYTES_PER_CELL * cells)


def _physical_memory_bytes() -> int | None:
    """Total physical memory from ``os.sysconf``, or None where it is not available."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(size: int) -> None:
    need = estimate_memory_bytes(size)
    have = _physical_memory_bytes()
    if have is not None and need > have:
        raise TerrainTooLargeError(
            f"TerrainParams.size = {size}: needs about {need / 2**30:.1f} GiB of memory, "
            f"but this machine has {have / 2**30:.1f} GiB; choose a smaller size"
        )
