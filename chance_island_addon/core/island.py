"""The whole island's settings: one params record per part of the scene.

``PARTS`` is the single list of parts. The Blender properties (``ui/props.py``), the
command-line flags (``scripts/render.py``) and the panels are generated from it, so a
new part is added here and in its scene builder, nowhere else.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .dem import HeightmapParams
from .engine import RenderParams
from .gimbal import HierarchyParams
from .landcover import CoverParams
from .params import field_specs, from_mapping
from .post import EffectsParams, MinimapParams
from .rain import RainParams
from .rivers import RiverParams
from .scatter import ScatterParams
from .shading import LightingParams
from .sky import SkyParams
from .staging import CameraParams
from .terrain import TerrainParams
from .water import WaterParams

PARTS: dict[str, type] = {
    "terrain": TerrainParams,
    "heightmap": HeightmapParams,
    "camera": CameraParams,
    "water": WaterParams,
    "rivers": RiverParams,
    "cover": CoverParams,
    "sky": SkyParams,
    "lighting": LightingParams,
    "hierarchy": HierarchyParams,
    "scatter": ScatterParams,
    "rain": RainParams,
    "effects": EffectsParams,
    "minimap": MinimapParams,
    "render": RenderParams,
}
"""Part name → its frozen params dataclass, in panel order."""


@dataclasses.dataclass(frozen=True)
class IslandParams:
    """Settings of every part, each validated by its own dataclass."""

    parts: dict[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = set(self.parts) - set(PARTS)
        if unknown:
            raise ValueError(f"unknown island part(s): {', '.join(sorted(unknown))}")
        for name, cls in PARTS.items():
            value = self.parts.get(name)
            if value is None:
                self.parts[name] = cls()
            elif not isinstance(value, cls):
                raise ValueError(f"island part {name!r} must be {cls.__name__}")

    def __getattr__(self, name: str) -> Any:
        parts = self.__dict__.get("parts", {})
        if name in parts:
            return parts[name]
        raise AttributeError(name)

    @classmethod
    def from_values(cls, values: dict[str, dict[str, Any]]) -> IslandParams:
        """Build from ``{part: {field: value}}``; missing fields take their defaults.

        A camera azimuth given without saying how the camera faces (``--camera-azimuth``
        alone on the command line) is that azimuth: it wins over the default facing,
        which follows the sun.

        Raises
        ------
        ValueError
            From the first invalid field, naming it.
        """
        cam = values.get("camera", {})
        if "azimuth" in cam and "facing" not in cam:
            values = {**values, "camera": {**cam, "facing": "azimuth"}}
        return cls(
            {name: from_mapping(pcls, values.get(name, {})) for name, pcls in PARTS.items()}
        )

    def replace(self, part: str, **changes: Any) -> IslandParams:
        """Return a copy with some fields of one part changed (validated)."""
        new_parts = dict(self.parts)
        new_parts[part] = dataclasses.replace(self.parts[part], **changes)
        return IslandParams(new_parts)


def regenerating_fields(part: str) -> list[str]:
    """Names of the fields of ``part`` that need a regeneration when they change."""
    return [f.name for f, spec in field_specs(PARTS[part]) if not spec.live]
