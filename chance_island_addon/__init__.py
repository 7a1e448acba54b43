"""Chance Island: a procedural island scene for Blender.

Importing this package does not import bpy, so ``chance_island_addon.core`` can be
used and tested without Blender; the Blender parts load in :func:`register`.
"""

from __future__ import annotations


def register() -> None:
    """Register every Blender class and property of the add-on."""
    from . import assets, ui
    from .scene import compositor

    ui.register()
    compositor.register_handlers()
    assets.register()


def unregister() -> None:
    """Undo :func:`register` in reverse order."""
    from . import assets, ui
    from .scene import compositor

    assets.unregister()
    compositor.unregister_handlers()
    ui.unregister()
