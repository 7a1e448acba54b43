"""Builders that write the island into ``bpy.data`` (never ``bpy.ops``)."""
