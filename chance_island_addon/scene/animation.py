"""Looping animation without Python: simple-expression drivers and cyclic keyframes.

Both kinds play in a saved .blend without the add-on (no auto-run Python needed) and
loop over the scene's frame range: drivers read ``frame_start``/``frame_end`` through
variables ``fs``/``fe``, keyframed loops end with a key one frame after the last
frame equal to the first and repeat through a Cycles modifier.
"""

from __future__ import annotations

import bpy
import numpy as np
from bpy_extras import anim_utils

from .collections import PREFIX


def set_loop_driver(
    owner: bpy.types.ID, path: str, index: int, expression: str, scene: bpy.types.Scene
) -> bpy.types.FCurve:
    """Drive ``owner.path[index]`` by a simple ``expression`` of ``frame``, ``fs``, ``fe``.

    An existing driver on the same channel is replaced.

    Raises
    ------
    RuntimeError
        When Blender does not accept the expression as a simple expression (it would
        need Python auto-run in a saved file).
    """
    owner.driver_remove(path, index)
    fc = owner.driver_add(path, index)
    drv = fc.driver
    drv.type = "SCRIPTED"
    for name, prop in (("fs", "frame_start"), ("fe", "frame_end")):
        var = drv.variables.new()
        var.name = name
        var.type = "SINGLE_PROP"
        var.targets[0].id_type = "SCENE"
        var.targets[0].id = scene
        var.targets[0].data_path = prop
    drv.expression = expression
    # Drivers come with a default Generator modifier on a new F-curve; the value must
    # be the expression alone.
    for mod in list(fc.modifiers):
        fc.modifiers.remove(mod)
    if not drv.is_simple_expression:
        raise RuntimeError(f"not a simple expression: {expression!r}")
    return fc


def clear_animation(ob: bpy.types.ID) -> None:
    """Remove drivers and the action of ``ob``, freeing the action when unused."""
    ad = ob.animation_data
    if ad is None:
        return
    action = ad.action
    ob.animation_data_clear()
    if action is not None and action.users == 0:
        bpy.data.actions.remove(action)


def keyframe_loop(
    ob: bpy.types.Object,
    path: str,
    values: np.ndarray,
    frame_start: int,
    frame_end: int,
) -> None:
    """Key ``ob.path`` through ``values`` (``(m, k)``) evenly over the frame range, looping.

    Key ``j`` sits at ``frame_start + j * L / m`` with ``L = frame_end - frame_start + 1``,
    plus a key at ``frame_start + L`` (the frame after the last) equal to the first, so
    the loop closes exactly; a Cycles modifier repeats it and gives cycle-aware smooth
    handles across the seam.
    """
    values = np.asarray(values, dtype=float)
    m, k = values.shape
    length = frame_end - frame_start + 1
    frames = frame_start + np.arange(m + 1) * (length / m)
    closed = np.vstack([values, values[:1]])
    ad = ob.animation_data or ob.animation_data_create()
    action = ad.action
    name = f"{PREFIX}{ob.name.removeprefix(PREFIX)} Loop"
    if action is None:
        action = bpy.data.actions.get(name) or bpy.data.actions.new(name)
        ad.action = action
    if ad.action_slot is None:
        slot = action.slots[0] if len(action.slots) else action.slots.new("OBJECT", ob.name)
        ad.action_slot = slot
    bag = anim_utils.action_ensure_channelbag_for_slot(action, ad.action_slot)
    for i in range(k):
        old = bag.fcurves.find(path, index=i)
        if old is not None:
            bag.fcurves.remove(old)
        fc = bag.fcurves.new(path, index=i)
        fc.keyframe_points.add(m + 1)
        co = np.column_stack([frames, closed[:, i]]).ravel()
        fc.keyframe_points.foreach_set("co", co)
        fc.keyframe_points.foreach_set("interpolation", [2] * (m + 1))  # BEZIER
        for kp in fc.keyframe_points:
            kp.handle_left_type = kp.handle_right_type = "AUTO_CLAMPED"
        fc.modifiers.new("CYCLES")
        fc.update()
