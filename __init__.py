"""Extension entry point: Blender loads this file beside blender_manifest.toml."""

# Only as a package (the installed extension) is there a parent to import from; test
# runners that import this file on its own, outside a package, get an empty module.
if __package__:
    from .chance_island_addon import register, unregister  # noqa: F401
