"""Fixtures for tests that drive pip's bpy in one process."""

from __future__ import annotations

import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

bpy = pytest.importorskip("bpy")

# The node cache (chance_island_addon.node_cache) of this test session lives in a fresh
# folder, never in the user's: a stale or foreign cache cannot change what tests see, and
# command-line tests started from here (subprocesses) share it.
if "CHANCE_ISLAND_NODE_CACHE" not in os.environ:
    import tempfile

    os.environ["CHANCE_ISLAND_NODE_CACHE"] = tempfile.mkdtemp(prefix="ci_node_cache_")


@pytest.fixture(scope="session")
def addon():
    """Register the add-on once for the whole session (survives read_homefile)."""
    import chance_island_addon

    chance_island_addon.register()
    yield chance_island_addon
    chance_island_addon.unregister()


@pytest.fixture
def clean_scene(addon):
    """An empty file with the add-on registered; returns the scene."""
    from islands import empty_scene

    scene = empty_scene(64, 48)
    scene.view_settings.view_transform = "Standard"
    return scene


@pytest.fixture
def small_island(clean_scene):
    """Build an island in the empty scene: ``small_island(sky={...})`` → ``Island``.

    The 64², seed 3 island (``size=``, ``seed=`` and every part's settings as keywords);
    see ``islands.small_island``, which a module's own helper calls directly.
    """
    import functools

    from islands import small_island as build

    return functools.partial(build, clean_scene)
