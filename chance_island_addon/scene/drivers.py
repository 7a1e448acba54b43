"""Simple-expression drivers: animation that plays in a saved .blend without Python.

Blender evaluates *simple expressions* (arithmetic, comparisons, the maths functions,
``frame`` and driver variables) itself, with no Python and no auto-run. Everything the
island animates with drivers goes through :func:`set_driver`, which refuses any other.
"""

from __future__ import annotations

from collections.abc import Sequence

import bpy


def set_driver(
    owner: bpy.types.ID,
    path: str,
    index: int,
    expression: str,
    variables: Sequence[tuple[str, bpy.types.ID, str]] = (),
) -> bpy.types.FCurve:
    """Drive ``owner.path[index]`` (``index`` -1 for a scalar) by a simple expression.

    An existing driver on the same channel is replaced, so calling this again with new
    values (a live setting changed) leaves exactly one driver.

    Parameters
    ----------
    owner:
        The ID that holds the property (object, light, world node tree ...).
    path:
        RNA path from ``owner``, e.g. ``"rotation_euler"`` or
        ``'nodes["sky"].sun_elevation'``.
    index:
        Array index, or -1.
    expression:
        The expression; it must be a simple expression.
    variables:
        ``(name, id, data_path)`` single-property variables.

    Raises
    ------
    ValueError
        If Blender would need Python to evaluate the expression.
    """
    try:
        owner.driver_remove(path, index)
    except TypeError:
        pass
    fc = owner.driver_add(path, index)
    drv = fc.driver
    drv.type = "SCRIPTED"
    for name, target, data_path in variables:
        var = drv.variables.new()
        var.name = name
        var.type = "SINGLE_PROP"
        var.targets[0].id_type = target.id_type
        var.targets[0].id = target
        var.targets[0].data_path = data_path
    drv.expression = expression
    if not drv.is_simple_expression:
        owner.driver_remove(path, index)
        raise ValueError(f"not a simple expression (would need Python): {expression}")
    # A new driver F-curve comes with a default Generator modifier: the value must be the
    # expression alone.
    for mod in list(fc.modifiers):
        fc.modifiers.remove(mod)
    return fc
