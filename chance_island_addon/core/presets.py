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

import builtins
import dataclasses
import types
from typing import Any

from .landcover import CoverParams
from .params import field_specs
from .terrain import TerrainParams

__all__ = [
    "COVER_DEFINE",
    "COVER_FIELDS",
    "COVER_PRESETS",
    "KEPT_FIELDS",
    "PRESETS",
    "PRESET_DEFINE",
    "apply_cover_preset",
    "apply_preset",
    "apply_preset_values",
    "PRESET_PARTS",
    "preset_cover_values",
    "preset_names",
    "preset_script",
    "preset_values",
    "read_preset_script",
]

KEPT_FIELDS = ("seed", "size")
"""Terrain fields a preset never changes."""

PRESET_DEFINE = "settings = bpy.context.scene.chance_island.terrain"
"""The line a preset script starts with; ``settings.<field> = value`` lines follow."""

COVER_DEFINE = "cover = bpy.context.scene.chance_island.cover"
"""The preset script's second line: ``cover.<field> = value`` lines follow."""

COVER_FIELDS = ("treeline_height", "treeline_drop_height", "snowline")
"""Land-cover fields a preset sets (:class:`~.landcover.CoverParams`): the heights of the
treeline and the snow belong to the kind of island; the slopes that hold soil do not."""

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
    # carves the uplift along the ranges into sharp crests and deep valleys; 3.5 (1.6
    # before the final dome, 2.5 with the hard talus cap) lets the peaks reach about
    # 150 m at 256²-512² (seed 1: 153 / 156 m; valley fraction 0.38 / 0.39, channel
    # concavity 0.34 / 0.33, upland slope mode 52.5° / 55.5°).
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
        "erosion_strength": 3.5,
        "talus_angle": 52.0,
    },
}
"""Preset name → TerrainParams overrides (fields not named take their defaults)."""


_ALPINE_SCALE = PRESETS["Alpine"].get("height_scale", TerrainParams().height_scale)

COVER_PRESETS: dict[str, dict[str, Any]] = {
    # The peaks (about half the height scale: 100-115 m at 256², seeds 1, 4, 7) rise above
    # the treeline and into lasting snow: forest to a quarter of the height scale, snow
    # from 0.36 of it, so the highest tenth of the land is white. Shares of the preset's
    # own height scale, so the belts follow its peaks if the scale changes.
    "Alpine": {
        "treeline_height": float(round(0.25 * _ALPINE_SCALE)),
        "treeline_drop_height": float(round(0.06 * _ALPINE_SCALE)),
        "snowline": float(round(0.36 * _ALPINE_SCALE)),
    },
}
"""Preset name → CoverParams overrides of :data:`COVER_FIELDS` (others: defaults, a
tropical island's cover)."""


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


def preset_cover_values(name: str) -> dict[str, Any]:
    """Every land-cover field of preset ``name`` (:data:`COVER_FIELDS`, defaults filled in).

    Raises
    ------
    ValueError
        When ``name`` is not a built-in preset.
    """
    key = _lookup(name)
    defaults = CoverParams()
    return {f: COVER_PRESETS.get(key, {}).get(f, getattr(defaults, f)) for f in COVER_FIELDS}


def apply_cover_preset(params: CoverParams, name: str) -> CoverParams:
    """``params`` with the treeline and snowline heights of preset ``name``."""
    return dataclasses.replace(params, **preset_cover_values(name))


PRESET_PARTS = ("terrain", "cover")
"""The setting groups a preset script may set (``settings`` is the terrain's, ``cover``
the land cover's)."""


class _Settings:
    """Stands in for ``scene.chance_island.<part>`` while a preset script runs.

    Assignments are recorded, never stored; reading a field gives the value assigned so far
    (or the current one), so scripts that compute a value from another still run.
    """

    def __init__(self, part: str, current: Any) -> None:
        object.__setattr__(self, "_part", part)
        object.__setattr__(self, "_current", current)
        object.__setattr__(self, "_fields", {f.name for f, _ in field_specs(type(current))})
        object.__setattr__(self, "assigned", {})

    def __setattr__(self, name: str, value: Any) -> None:
        if name not in self._fields:
            raise AttributeError(f"the {self._part} settings have no {name!r}")
        self.assigned[name] = value

    def __getattr__(self, name: str) -> Any:
        if name not in self._fields:
            raise AttributeError(f"the {self._part} settings have no {name!r}")
        return self.assigned.get(name, getattr(self._current, name))


def read_preset_script(
    script: str, current: dict[str, Any], filename: str = "<preset>"
) -> dict[str, dict[str, Any]]:
    """The values a preset script (as ``AddPresetBase`` writes it) assigns, by part.

    The script runs against a stand-in for the scene's settings (``import bpy`` inside it
    gives one whose ``context.scene.chance_island.terrain`` and ``.cover`` record what is
    set), so a script that fails half way has stored nothing; :func:`apply_preset_values`
    then checks every value before any of them is stored.

    Parameters
    ----------
    script:
        The preset file's text.
    current:
        Part name (:data:`PRESET_PARTS`) → the settings before the preset (what the script
        reads for a field it has not set): a ``TerrainParams`` and a ``CoverParams``.
    filename:
        For tracebacks.

    Returns
    -------
    dict
        Part name → {field name → value}, in the order the script assigned them.

    Raises
    ------
    Exception
        Whatever the script raised (an unknown field: ``AttributeError``).
    """
    stand_ins = {part: _Settings(part, params) for part, params in current.items()}
    scene = types.SimpleNamespace(chance_island=types.SimpleNamespace(**stand_ins))
    fake_bpy = types.SimpleNamespace(context=types.SimpleNamespace(scene=scene))
    real_import = builtins.__import__

    def guarded_import(name, globals=None, locals=None, fromlist=(), level=0):
        if name == "bpy" or name.startswith("bpy."):
            if name != "bpy" or fromlist:
                raise ImportError(f"a terrain preset may only use 'import bpy', not {name!r}")
            return fake_bpy
        return real_import(name, globals, locals, fromlist, level)

    namespace = {
        "__builtins__": dict(vars(builtins), __import__=guarded_import),
        "__name__": "__chance_island_preset__",
        "__file__": filename,
    }
    exec(compile(script, filename, "exec"), namespace)
    return {part: dict(s.assigned) for part, s in stand_ins.items()}


def apply_preset_values(params: Any, values: dict[str, Any]) -> Any:
    """``params`` (a settings dataclass) with ``values`` set, all or none.

    Raises
    ------
    ValueError
        Naming the first value that is not valid (out of range, not finite, wrong type,
        unknown field): then nothing is to be stored.
    """
    names = {f.name for f, _ in field_specs(type(params))}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ValueError(f"the settings have no {', '.join(map(repr, unknown))}")
    return dataclasses.replace(params, **values)


def preset_script(name: str) -> str:
    """The Blender preset script of preset ``name`` (what the preset menu executes)."""
    lines = ["import bpy", "", PRESET_DEFINE, COVER_DEFINE, ""]
    for field, value in preset_values(name).items():
        lines.append(f"settings.{field} = {value!r}")
    for field, value in preset_cover_values(name).items():
        lines.append(f"cover.{field} = {value!r}")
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
    for key, overrides in COVER_PRESETS.items():
        if key not in PRESETS or set(overrides) - set(COVER_FIELDS):
            raise ValueError(f"cover preset {key!r} names bad fields or no preset")
        CoverParams(**overrides)


_check_presets()
