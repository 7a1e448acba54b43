"""Scene settings, generated from the core parameter dataclasses.

One ``PropertyGroup`` per island part (``core.island.PARTS``), all under
``Scene.chance_island``, so every setting is saved in the .blend. Labels, tooltips,
ranges and defaults come from the dataclass field specs: there is one definition.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import bpy

from ..core.island import PARTS, IslandParams
from ..core.params import ParamSpec, field_specs

_UNITS = {"LENGTH", "ROTATION", "TIME", "VELOCITY", "ACCELERATION", "POWER", "TEMPERATURE"}


def bpy_property(f: dataclasses.Field, spec: ParamSpec, update=None, default: Any = None):
    """Return the ``bpy.props`` definition for one dataclass field.

    Parameters
    ----------
    f:
        The dataclass field (its default gives the property type).
    spec:
        The field's :class:`~chance_island_addon.core.params.ParamSpec`.
    update:
        Optional update callback (live settings).
    default:
        Override of the default value.
    """
    value = f.default if default is None else default
    kw: dict[str, Any] = {"name": spec.label, "description": spec.description, "default": value}
    if update is not None:
        kw["update"] = update
    if isinstance(value, bool):
        return bpy.props.BoolProperty(**kw)
    if isinstance(value, str):
        if spec.choices:
            return bpy.props.EnumProperty(items=list(spec.choices), **kw)
        return bpy.props.StringProperty(subtype=spec.subtype, **kw)
    bounds = {}
    if spec.minimum is not None:
        bounds["min"] = spec.minimum
    if spec.maximum is not None:
        bounds["max"] = spec.maximum
    if spec.soft_max is not None:
        bounds["soft_max"] = spec.soft_max
    if isinstance(value, int):
        return bpy.props.IntProperty(**{k: int(v) for k, v in bounds.items()}, **kw)
    if spec.unit in _UNITS:
        kw["unit"] = spec.unit
    return bpy.props.FloatProperty(**bounds, **kw)


def _live_update(part: str):
    def update(self, context):
        from .. import api

        api.apply_live(self.id_data, part)

    return update


def _regenerating_update(self, context) -> None:
    # Only schedules: the rebuild runs from a timer, outside this callback (Auto Update).
    from . import auto_update

    auto_update.request(self.id_data)


def _part_group(part: str, cls: type) -> type:
    annotations = {}
    for f, spec in field_specs(cls):
        update = _live_update(part) if spec.live else _regenerating_update
        annotations[f.name] = bpy_property(f, spec, update)
    return type(
        f"CHANCE_ISLAND_PG_{part}",
        (bpy.types.PropertyGroup,),
        {"__annotations__": annotations, "__doc__": f"Chance Island {part} settings"},
    )


PART_GROUPS = {part: _part_group(part, cls) for part, cls in PARTS.items()}

CHANCE_ISLAND_PG_settings = type(
    "CHANCE_ISLAND_PG_settings",
    (bpy.types.PropertyGroup,),
    {
        "__annotations__": {
            **{part: bpy.props.PointerProperty(type=group) for part, group in PART_GROUPS.items()},
            "auto_update": bpy.props.BoolProperty(
                name="Auto Update",
                description="Rebuild the island when a setting changes (only the parts "
                "the change reaches)",
                default=False,
            ),
        },
        "__doc__": "All Chance Island settings of a scene",
    },
)

CLASSES = (*PART_GROUPS.values(), CHANCE_ISLAND_PG_settings)


def register_properties() -> None:
    """Attach the settings to every scene as ``Scene.chance_island``."""
    bpy.types.Scene.chance_island = bpy.props.PointerProperty(type=CHANCE_ISLAND_PG_settings)


def unregister_properties() -> None:
    """Remove ``Scene.chance_island`` (saved values stay in the .blend's ID properties)."""
    del bpy.types.Scene.chance_island


def read_params(scene: bpy.types.Scene) -> IslandParams:
    """Validated :class:`IslandParams` from the scene's settings.

    Raises
    ------
    ValueError
        Naming the first invalid parameter.
    """
    settings = scene.chance_island
    values = {}
    for part, cls in PARTS.items():
        group = getattr(settings, part)
        values[part] = {f.name: getattr(group, f.name) for f, _ in field_specs(cls)}
    return IslandParams.from_values(values)


def write_params(scene: bpy.types.Scene, params: IslandParams) -> None:
    """Store ``params`` in the scene's settings (so the .blend remembers them).

    Live update callbacks are not triggered for values that do not change.
    """
    settings = scene.chance_island
    for part, cls in PARTS.items():
        group = getattr(settings, part)
        record = params.parts[part]
        for f, _ in field_specs(cls):
            value = getattr(record, f.name)
            if getattr(group, f.name) != value:
                setattr(group, f.name, value)
