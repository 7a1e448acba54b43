"""Built-in terrain presets: one place for the panel's preset menu, the CLI and the tests.

A preset is a name and a dict of :class:`~chance_island_addon.core.terrain.TerrainParams`
overrides; every field it does not name takes its default, so applying a preset always
gives the same island style whatever was set before. ``seed`` and ``size`` are never part
of a preset: a preset changes the kind of island, not which one nor its resolution.

The add-on ships each preset as a Blender preset script (``presets/terrain/<Name>.py``,
the format ``bpy.types.AddPresetBase`` writes); those files are generated from this module
by :func:`preset_script` and a test checks they are current.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .params import field_specs
from .terrain import TerrainParams

__all__ = [
    "KEPT_FIELDS",
    "PRESETS",
    "PRESET_DEFINE",
    "apply_preset",
    "preset_names",
    "preset_script",
    "preset_values",
]

KEPT_FIELDS = ("seed", "size")
"""Terrain fields a preset never changes."""

PRESET_DEFINE = "settings = bpy.context.scene.chance_island.terrain"
"""The line a preset script starts with; ``settings.<field> = value`` lines follow."""

PRESETS: dict[str, dict[str, Any]] = {
    # The generator's defaults: one continent with bays, beaches and rolling hills, and a
    # few snaking ranges cut by valleys.
    "Default": {},
    # Many seeds that barely grow: a scatter of low islets with channels between them.
    "Archipelago": {
        "land_seeds": 48,
        "land_passes": 4,
        "land_growth": 0.3,
        "coast_jitter": 1.0,
        "mountain_seeds": 4,
        "mountain_length": 0.12,
        "height_scale": 70.0,
        "hills": 0.35,
        "beach_width": 12.0,
        "cliffs": 0.08,
        "shelf_width": 60.0,
    },
    # A stratovolcano: one round island grown from a single seed, all one cone of uplift
    # that the erosion carves into radial gullies on concave flanks (steepest near the
    # top, at the talus angle), with a summit crater cut into it.
    "Volcanic": {
        "land_seeds": 1,
        "land_passes": 27,
        "land_growth": 0.6,
        "direction_bias": 0.1,
        "coast_jitter": 0.6,
        "mountain_seeds": 1,
        "mountain_length": 0.03,
        "child_range_chance": 0.0,
        "mountain_passes": 16,
        "mountain_growth": 0.8,
        "height_scale": 350.0,
        "ridge_sharpness": 1.3,
        "crater": 0.22,
        "hills": 0.0,
        "beach_width": 8.0,
        "beach_slope": 8.0,
        "cliffs": 0.3,
        "cliff_height": 15.0,
        # The talus angle plus the final stretch give upper flanks of 33-35°.
        "talus_angle": 25.0,
        "smooth_passes": 2,
    },
    # A low ring of land around a shallow lagoon, no mountains, wide beaches and a reef.
    "Atoll": {
        "land_seeds": 4,
        "land_passes": 18,
        "mountain_seeds": 0,
        "height_scale": 25.0,
        "lagoon": 0.72,
        "beach_width": 30.0,
        "beach_slope": 2.5,
        "hills": 0.12,
        "cliffs": 0.0,
        "shelf_width": 80.0,
        "erosion_strength": 0.3,
    },
    # A large island crossed by long, high, branching ranges with sharp crests and deep
    # valleys.
    # Many long ranges and a steep critical angle: stronger erosion than the default
    # carves the uplift along the ranges into sharp crests and deep valleys; 1.6 (2.5
    # with the hard talus cap) lets the peaks reach about 150 m at 256²-512² (134 m at
    # 2.5) with the same carving measures.
    "Alpine": {
        "land_passes": 20,
        "mountain_seeds": 8,
        "mountain_length": 0.8,
        "mountain_passes": 10,
        "child_range_chance": 0.12,
        "height_scale": 220.0,
        "ridge_sharpness": 2.6,
        "hills": 0.12,
        "cliffs": 0.2,
        "cliff_height": 25.0,
        "erosion_strength": 1.6,
        "talus_angle": 52.0,
    },
}
"""Preset name → TerrainParams overrides (fields not named take their defaults)."""


def preset_names() -> list[str]:
    """The built-in preset names, in menu order."""
    return list(PRESETS)


def preset_values(name: str) -> dict[str, Any]:
    """Every preset-controlled terrain field of preset ``name`` (defaults filled in).

    Raises
    ------
    ValueError
        When ``name`` is not a built-in preset (the message lists the names).
    """
    key = _lookup(name)
    values = {}
    for f, _ in field_specs(TerrainParams):
        if f.name in KEPT_FIELDS:
            continue
        values[f.name] = PRESETS[key].get(f.name, f.default)
    return values


def apply_preset(params: TerrainParams, name: str) -> TerrainParams:
    """``params`` with every preset-controlled field taken from preset ``name``.

    ``seed`` and ``size`` are kept from ``params``.
    """
    return dataclasses.replace(params, **preset_values(name))


def preset_script(name: str) -> str:
    """The Blender preset script of preset ``name`` (what the preset menu executes)."""
    lines = ["import bpy", "", PRESET_DEFINE, ""]
    for field, value in preset_values(name).items():
        lines.append(f"settings.{field} = {value!r}")
    return "\n".join(lines) + "\n"


def _lookup(name: str) -> str:
    for key in PRESETS:
        if key.lower() == str(name).lower():
            return key
    raise ValueError(f"unknown preset {name!r}: choose one of {', '.join(PRESETS)}")


def _check_presets() -> None:
    # Fail at import (and so in every test run) if a preset names a field that does not
    # exist or a value out of range: presets can never silently go stale.
    names = {f.name for f, _ in field_specs(TerrainParams)}
    for key, overrides in PRESETS.items():
        unknown = set(overrides) - names
        if unknown or set(overrides) & set(KEPT_FIELDS):
            raise ValueError(f"preset {key!r} names bad fields: {sorted(unknown)}")
        TerrainParams(**overrides)


_check_presets()
