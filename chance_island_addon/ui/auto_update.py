"""Auto Update: a changed setting rebuilds the island from the panel, once per burst of edits.

A setting that needs a regeneration calls :func:`request` from its update callback. That
only notes the scene and (re)starts a ``bpy.app.timers`` timer: the rebuild itself runs
from the timer, outside the property's call stack, once no edit came for :data:`DELAY`
seconds (dragging a slider is one rebuild, not one per step), and never while a
generation runs. It calls :func:`api.update_island`, which reruns only the stages the
change reaches.

Undo: the edit pushed its own undo step before the rebuild (the new value beside the old
island). The rebuild pushes none: Ctrl+Z then goes back past that step to the value and
island before the edit, both consistent. A redo lands on the edit's step; the redo (and
undo) handler schedules a check that rebuilds when the island differs from the settings.
"""

from __future__ import annotations

import time

import bpy

DELAY = 0.25
"""Seconds without an edit before the island is rebuilt."""

_pending: dict[str, float] = {}
"""Scene name → time of its latest edit still waiting for a rebuild."""


def request(scene: bpy.types.Scene) -> None:
    """Schedule a rebuild of ``scene``'s island (its Auto Update on, an island built).

    Called from the update callback of every regenerating setting (``ui/props.py``).
    """
    settings = getattr(scene, "chance_island", None)
    if settings is None or not settings.auto_update:
        return
    if not bpy.app.timers.is_registered(_tick):
        _pending.clear()  # a loaded file dropped the timer: those scenes are gone
        bpy.app.timers.register(_tick, first_interval=DELAY)
    _pending[scene.name] = time.monotonic()


def pending() -> list[str]:
    """Names of the scenes waiting for a rebuild."""
    return list(_pending)


def stop() -> None:
    """Remove the undo handlers and forget every waiting rebuild (the add-on's unregister)."""
    for name in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if _after_undo in handlers:
            handlers.remove(_after_undo)
    cancel()


def cancel() -> None:
    """Forget every waiting rebuild and stop the timer."""
    _pending.clear()
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)


def _tick() -> float | None:
    # Timer callback: the seconds until the next call, None to stop.
    return run_due(time.monotonic())


def run_due(now: float) -> float | None:
    """Rebuild every scene whose last edit is :data:`DELAY` seconds before ``now``.

    Returns
    -------
    float or None
        Seconds until the next scene is due (the timer's next interval); None when no
        scene waits.
    """
    from .operators import RUNNING

    if RUNNING.runner is not None:  # a generation runs: wait for it to end
        return DELAY if _pending else None
    for name, edited in list(_pending.items()):
        if now - edited < DELAY:
            continue
        scene = bpy.data.scenes.get(name)
        if scene is not None and _editing(scene):
            _pending[name] = now  # an island object in Edit Mode: after the user leaves it
            continue
        del _pending[name]
        if scene is not None and scene.chance_island.auto_update:
            rebuild(scene)
    if not _pending:
        return None
    return max(0.01, DELAY - (now - max(_pending.values())))


def _editing(scene: bpy.types.Scene) -> bool:
    # Mesh data in Edit Mode is the edit-mesh's: a rebuild would be lost or clash with it.
    from ..scene import collections

    root = collections.island_root(scene, create=False)
    return root is not None and any(ob.mode != "OBJECT" for ob in root.all_objects)


def flush() -> None:
    """Rebuild every waiting scene now (tests, and scripts without an event loop)."""
    run_due(time.monotonic() + DELAY)


def rebuild(scene: bpy.types.Scene) -> bool:
    """Bring the island of ``scene`` up to its settings (only what changed).

    Returns
    -------
    bool
        Whether anything was rebuilt: False without an island, with unchanged settings
        or with an invalid value (printed; the island is kept).
    """
    from .. import api
    from ..scene import collections
    from . import props

    if collections.island_root(scene, create=False) is None:
        return False  # Auto Update refreshes an island; Generate makes the first one
    try:
        params = props.read_params(scene)
        last = api.last_build(scene)
        if last is not None and not api.changed_parts(last[0], params):
            return False  # e.g. the Generate operator storing the values it built
        report = api.update_island(scene, params)
    except (ValueError, MemoryError, api.GenerationError) as err:
        print(f"Chance Island: Auto Update: {err}")
        return False
    api.apply_look(scene)
    print(f"Chance Island: Auto Update: {report.summary()}")
    return True


@bpy.app.handlers.persistent
def _after_undo(scene, *args) -> None:
    # An undo or redo may land on an edit's own step, pushed before its rebuild ran (the
    # new value beside the island of the old one): schedule a check, which rebuilds only
    # when the settings and the island differ. It pushes no step, so redo stays possible.
    from .. import api

    # Only an island whose build is known can be compared (else a full generation would
    # run after every undo of a loaded file).
    if isinstance(scene, bpy.types.Scene) and api.last_build(scene) is not None:
        request(scene)


_HANDLERS = ("undo_post", "redo_post")


def start() -> None:
    """Install the undo and redo handlers (the add-on's register)."""
    for name in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if _after_undo not in handlers:
            handlers.append(_after_undo)
