"""Blender UI: properties, operators and panels. Thin: they call ``api``."""

from __future__ import annotations

import bpy

from . import auto_update, export, operators, panel, presets, props

_MODULES = (props, operators, panel, presets, export)


def register() -> None:
    """Register the classes of every ui module in order, then the scene property."""
    for module in _MODULES:
        for cls in module.CLASSES:
            bpy.utils.register_class(cls)
    props.register_properties()
    auto_update.start()
    for menu, draw in operators.ADD_MENUS:
        getattr(bpy.types, menu).append(draw)


def unregister() -> None:
    """Undo :func:`register` in reverse order."""
    for menu, draw in reversed(operators.ADD_MENUS):
        getattr(bpy.types, menu).remove(draw)
    auto_update.stop()
    props.unregister_properties()
    operators.RUNNING.runner = None
    try:
        bpy.types.STATUSBAR_HT_header.remove(operators.draw_status_progress)
    except ValueError:
        pass
    for module in reversed(_MODULES):
        for cls in reversed(module.CLASSES):
            bpy.utils.unregister_class(cls)
