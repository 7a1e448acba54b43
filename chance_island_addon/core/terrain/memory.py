"""Memory estimate of a generation, and the refusal of sizes that would not fit."""

from __future__ import annotations

import contextlib
import importlib
import os
from collections.abc import Iterator

from .grid import BASE_SIZE, zoom_levels

__all__ = ["TerrainTooLargeError", "check_memory", "estimate_memory_bytes", "small_pages"]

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


def _hugepage_switch():
    """numpy's switch of its huge-page advice for new arrays, or None where it has none."""
    for name in ("numpy._core.multiarray", "numpy.core.multiarray"):
        try:
            module = importlib.import_module(name)
        except ImportError:
            continue
        switch = getattr(module, "_set_madvise_hugepage", None)
        if switch is not None:
            return switch
    return None


@contextlib.contextmanager
def small_pages() -> Iterator[None]:
    """Within the block, numpy does not ask the kernel for huge pages for large arrays.

    A generation allocates and frees many short-lived arrays of tens of MB at large sizes;
    with huge-page advice (numpy's default on Linux) the kernel compacts memory to find a
    free 2 MiB page for each first touch, which at 4096² cost 7-12 s of system time against
    about 1 s with ordinary pages (the user time is the same). The previous setting comes
    back afterwards; where numpy has no such switch nothing changes.
    """
    switch = _hugepage_switch()
    previous = switch(False) if switch is not None else None
    try:
        yield
    finally:
        if switch is not None:
            switch(bool(previous))
