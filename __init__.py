"""Extension entry point: Blender loads this file beside blender_manifest.toml."""

from .chance_island_addon import register, unregister  # noqa: F401
