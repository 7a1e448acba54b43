"""Pure-Python core of Chance Island: numpy and the standard library only, never bpy."""
