"""Materials of the island, built from the node specs in ``node_groups/``."""

from __future__ import annotations

import bpy

from .collections import PREFIX

# Material kind → (material name, spec name).
MATERIALS = {
    "terrain": (f"{PREFIX}Terrain", "CI Placeholder Terrain"),
    "water": (f"{PREFIX}Water", "CI Placeholder Water"),
}


def ensure_material(kind: str) -> bpy.types.Material:
    """Return our material of ``kind``, (re)building its node tree from its spec.

    Parameters
    ----------
    kind:
        A key of :data:`MATERIALS`.
    """
    from .. import nodes

    name, spec_name = MATERIALS[kind]
    mat = bpy.data.materials.get(name)
    if mat is None:
        mat = bpy.data.materials.new(name)
    nodes.build_material(spec_name, mat)
    return mat
