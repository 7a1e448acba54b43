"""Materials of the island, built from the node specs in ``node_groups/``."""

from __future__ import annotations

import bpy

from .collections import PREFIX

# Material kind → (material name, spec name).
MATERIALS = {
    "terrain": (f"{PREFIX}Terrain", "CI Terrain"),
    "water": (f"{PREFIX}Water", "CI Water"),
}
# Image texture nodes of each material → the packed image they show. Kept out of the
# specs so every spec builds in an empty file (the images are made here, per island).
IMAGES = {
    "terrain": {"normal_image": f"{PREFIX}Terrain Normal"},
    "water": {
        "img_a": f"{PREFIX}Water Normal A",
        "img_b": f"{PREFIX}Water Normal B",
        "depth_img": f"{PREFIX}Sea Depth",
    },
}


def named_material(name: str, spec_name: str) -> bpy.types.Material:
    """The material ``name`` (made when missing) with its tree built from ``spec_name``.

    A current tree is reused; an unused new material may come from the node cache.

    Parameters
    ----------
    name:
        The material's name in the file.
    spec_name:
        Its spec (a ``"target": "material"`` spec of ``node_groups/``).
    """
    from .. import nodes

    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    return nodes.build_material(spec_name, mat)


def ensure_material(kind: str) -> bpy.types.Material:
    """Return our material of ``kind``, (re)building its node tree from its spec.

    The images the specs name (normal maps) are made first. A material whose tree is
    current is reused as is.

    Parameters
    ----------
    kind:
        A key of :data:`MATERIALS`.
    """
    from . import images

    images.ensure_normal_maps()
    if kind == "water" and bpy.data.images.get(f"{PREFIX}Sea Depth") is None:
        # The real depth image comes with the island (scene.water); a flat one until then.
        import numpy as np

        img = bpy.data.images.new(f"{PREFIX}Sea Depth", 4, 4, alpha=False)
        img.pixels.foreach_set(np.ones(64, np.float32))
    mat = named_material(*MATERIALS[kind])
    for node_name, image_name in IMAGES[kind].items():
        node = mat.node_tree.nodes[node_name]
        if node.image is None or node.image.name != image_name:
            node.image = bpy.data.images[image_name]
    return mat
