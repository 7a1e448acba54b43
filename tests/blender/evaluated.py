"""Reading evaluated geometry back in the bpy tests."""

from __future__ import annotations

import bpy
import numpy as np

from chance_island_addon.scene import collections


def sea_attributes(scene, frame: int, names) -> dict[str, np.ndarray]:
    """Point attributes ``names`` of the evaluated sea at ``frame``, float32 by name.

    Vector attributes come back ``(n, 3)``, scalars ``(n,)``.
    """
    scene.frame_set(frame)
    sea = collections.find_object(scene, "sea")
    ev = sea.evaluated_get(bpy.context.evaluated_depsgraph_get())
    me = ev.to_mesh()
    out = {}
    for name in names:
        attr = me.attributes[name]
        vector = attr.data_type == "FLOAT_VECTOR"
        a = np.empty(len(attr.data) * (3 if vector else 1), np.float32)
        attr.data.foreach_get("vector" if vector else "value", a)
        out[name] = a.reshape(-1, 3) if vector else a
    ev.to_mesh_clear()
    return out
