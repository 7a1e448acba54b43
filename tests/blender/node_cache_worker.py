"""One island build in its own process, for the node-cache tests (test_node_cache.py).

    python node_cache_worker.py CHECKOUT OUT.json

Imports the add-on from CHECKOUT, builds a small island with the node cache that
``CHANCE_ISLAND_NODE_CACHE`` names, exports every tree built from a spec, then builds the
same island again with the cache off in an empty file and exports those: OUT.json holds
both (``cached``, ``fresh``) and the cache's counters.
"""

from __future__ import annotations

import json
import os
import sys


def stamped_trees(bpy, nodes) -> dict:
    """Every tree built from a spec in this file, exported as a spec, by datablock."""
    out = {}
    for coll in (bpy.data.node_groups, bpy.data.materials, bpy.data.worlds):
        for datablock in coll:
            tree = getattr(datablock, "node_tree", None) or datablock
            if tree is not None and tree.get(nodes.STAMP_NAME):
                spec = nodes.export_tree(tree)
                for node in spec["nodes"].values():  # images are set per island
                    node.get("props", {}).pop("image", None)
                out[f"{type(datablock).__name__} {datablock.name}"] = spec
    return out


def main(checkout: str, out_path: str) -> None:
    sys.path.insert(0, checkout)
    import bpy

    import chance_island_addon
    from chance_island_addon import api, node_cache, nodes
    from chance_island_addon.core.island import IslandParams

    assert os.path.dirname(nodes.spec_dir()) == os.path.abspath(checkout), nodes.spec_dir()
    chance_island_addon.register()
    params = IslandParams.from_values({"terrain": {"size": 32, "erosion_iterations": 0}})
    bpy.ops.wm.read_homefile(use_empty=True)
    api.generate_island(bpy.context.scene, params)
    cached = stamped_trees(bpy, nodes)
    stats = dict(node_cache.STATS)
    os.environ[node_cache.ENV] = "off"
    bpy.ops.wm.read_homefile(use_empty=True)
    api.generate_island(bpy.context.scene, params)
    fresh = stamped_trees(bpy, nodes)
    with open(out_path, "w") as fh:
        json.dump({"cached": cached, "fresh": fresh, "stats": stats}, fh, default=str)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
