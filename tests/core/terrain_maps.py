"""Terrain maps shared by the core tests, generated once per parameter set per session."""

from __future__ import annotations

from chance_island_addon.core.terrain import TerrainMaps, TerrainParams, generate_terrain

_cache: dict[tuple, TerrainMaps] = {}


def maps(**kw) -> TerrainMaps:
    """Generate (once per parameter set in this test session)."""
    key = tuple(sorted(kw.items()))
    if key not in _cache:
        _cache[key] = generate_terrain(TerrainParams(**kw))
    return _cache[key]
