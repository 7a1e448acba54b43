"""Record the defaults of every node type the shipped specs use (run on Blender 5.0.1).

Usage::

    .venv-5.0.1/bin/python scripts/snapshot_node_defaults.py tests/blender/data/node_defaults.json

The spec format's defaults are Blender 5.0's: ``tests/blender/test_nodes.py`` compares the
running Blender's new nodes (after ``core.node_spec.REFERENCE_DEFAULTS``) with this record,
so a default that changes in a later Blender fails a test instead of changing a spec's
meaning silently.
"""

from __future__ import annotations

import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


def main() -> int:
    """Write the record to the path given on the command line."""
    args = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    # Without an argument, sys.argv[-1] would be this script itself: refuse.
    if len(args) != 1 or not args[0].endswith(".json"):
        print("usage: snapshot_node_defaults.py OUTPUT.json", file=sys.stderr)
        return 2
    import bpy

    from chance_island_addon.core import node_spec as ns
    from chance_island_addon.nodes import new_node_defaults, spec_dir

    used: set[tuple[str, str]] = set()
    for path in ns.list_specs(spec_dir()):
        spec = ns.load_spec(path)
        used.update((spec["tree_type"], n["bl_idname"]) for n in spec["nodes"].values())
    record: dict[str, dict] = {"blender": ".".join(map(str, bpy.app.version)), "nodes": {}}
    for tree_type, bl_idname in sorted(used):
        tree = bpy.data.node_groups.new(".snapshot", tree_type)
        record["nodes"][f"{tree_type}/{bl_idname}"] = new_node_defaults(tree, bl_idname)
        bpy.data.node_groups.remove(tree)
    with open(args[0], "w", encoding="utf-8") as fh:
        json.dump(record, fh, indent=1, sort_keys=True)
        fh.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
