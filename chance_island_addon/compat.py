"""The one place where Blender versions differ (5.0, 5.2 LTS, 5.3).

Every version-dependent call of the add-on goes through a function here, and each picks its
path by *feature* (``hasattr`` on the running Blender), never by a version number: a later
release that keeps a feature keeps working, and builders never branch on versions.

Known differences (``shared/BLENDER5.md`` §11):

- Geometry-nodes modifier inputs: ID properties on the modifier in 5.0 (``mod["Socket_2"]``);
  from 5.2 on, RNA structs under ``mod.properties.inputs`` (``.Socket_2.value``), and the
  modifier has no ID properties at all.
- The GPU module in background mode: 5.0 refuses every ``gpu.platform`` call there; 5.2+
  has ``gpu.init()``, after which ``gpu.platform`` names the OpenGL device (e.g.
  ``SOFTWARE`` / ``llvmpipe`` on a machine without a GPU).
"""

from __future__ import annotations

from typing import Any

import bpy


def modifier_inputs_are_rna(mod: bpy.types.Modifier) -> bool:
    """Whether this Blender keeps geometry-nodes modifier inputs as RNA (5.2+).

    Parameters
    ----------
    mod : bpy.types.Modifier
        A ``NODES`` modifier.

    Returns
    -------
    bool
        True where inputs live under ``mod.properties.inputs``; False where they are the
        modifier's ID properties.
    """
    return hasattr(mod, "properties")


def set_modifier_input(mod: bpy.types.Modifier, identifier: str, value: Any) -> None:
    """Set a geometry-nodes modifier input by its socket identifier.

    Parameters
    ----------
    mod : bpy.types.Modifier
        A ``NODES`` modifier whose group has the input.
    identifier : str
        The interface socket's identifier (``"Socket_2"``), not its name.
    value : Any
        A number, a sequence for vectors and colours, or an ID (object, collection,
        material) for pointer sockets.
    """
    if modifier_inputs_are_rna(mod):
        getattr(mod.properties.inputs, identifier).value = value
    else:
        mod[identifier] = value


def get_modifier_input(mod: bpy.types.Modifier, identifier: str) -> Any:
    """Read a geometry-nodes modifier input by its socket identifier.

    Parameters
    ----------
    mod : bpy.types.Modifier
        A ``NODES`` modifier.
    identifier : str
        The interface socket's identifier.

    Returns
    -------
    Any
        The stored value: a number, an ID, or an array-like for vector sockets.
    """
    if modifier_inputs_are_rna(mod):
        return getattr(mod.properties.inputs, identifier).value
    return mod[identifier]


def modifier_input_path(mod: bpy.types.Modifier, identifier: str) -> str:
    """The RNA path of a modifier input from its object, for drivers and keyframes.

    Parameters
    ----------
    mod : bpy.types.Modifier
        A ``NODES`` modifier on the object that will own the driver.
    identifier : str
        The interface socket's identifier.

    Returns
    -------
    str
        ``modifiers["M"]["Socket_2"]`` (5.0) or
        ``modifiers["M"].properties.inputs.Socket_2.value`` (5.2+).
    """
    name = mod.name.replace("\\", "\\\\").replace('"', '\\"')
    if modifier_inputs_are_rna(mod):
        return f'modifiers["{name}"].properties.inputs.{identifier}.value'
    return f'modifiers["{name}"]["{identifier}"]'


def scene_compositor_tree(scene: bpy.types.Scene) -> bpy.types.NodeTree | None:
    """The compositor node tree a render of this scene runs.

    Parameters
    ----------
    scene : bpy.types.Scene
        The scene.

    Returns
    -------
    bpy.types.NodeTree or None
        5.0/5.2: ``scene.compositing_node_group``; 5.3+: the node group of the scene's
        active compositor effect (``scene.compositor_effects``; the old property is
        deprecated there).
    """
    effects = getattr(scene, "compositor_effects", None)
    if effects is None:
        return scene.compositing_node_group
    active = effects.active
    return active.node_group if active is not None else None


def set_scene_compositor_tree(scene: bpy.types.Scene, tree: bpy.types.NodeTree | None) -> None:
    """Make ``tree`` the compositor node tree of the scene (None: no compositing tree).

    Parameters
    ----------
    scene : bpy.types.Scene
        The scene.
    tree : bpy.types.NodeTree or None
        A ``CompositorNodeTree``. On 5.3+ it goes into the active compositor effect,
        which is made (named "Compositor") when the scene has none.
    """
    effects = getattr(scene, "compositor_effects", None)
    if effects is None:
        scene.compositing_node_group = tree
        return
    active = effects.active
    if active is None:
        if tree is None:
            return
        active = effects.new(name="Compositor")
    active.node_group = tree


def set_anisotropic_filtering(scene: bpy.types.Scene, mode: str) -> None:
    """Set the anisotropic texture filtering that renders of ``scene`` use.

    Software OpenGL (Mesa llvmpipe, what machines without a GPU have) renders EEVEE image
    textures very slowly with it on; ``"FILTER_0"`` turns it off.

    Parameters
    ----------
    scene : bpy.types.Scene
        The scene to render.
    mode : str
        ``"FILTER_0"`` (off), ``"FILTER_2"``, ``"FILTER_4"``, ``"FILTER_8"`` or
        ``"FILTER_16"``.

    Notes
    -----
    5.0 has it only as a preference (``preferences.system``, not saved in the .blend); 5.2+
    also has a per-scene render setting (saved), which its renders read.
    """
    if hasattr(scene.render, "anisotropic_filter"):
        scene.render.anisotropic_filter = mode
    system = bpy.context.preferences.system
    if hasattr(system, "anisotropic_filter"):
        system.anisotropic_filter = mode


def set_compositor_device(scene: bpy.types.Scene, device: str) -> None:
    """Run the compositor of ``scene``'s renders on ``device`` (``"CPU"`` or ``"GPU"``).

    On the GPU (the default of new files) a render without a GPU first asks for a GPU
    context; EGL prints ``EGL Error (0x3009)`` three times on the terminal, and the
    compositor then runs on the CPU anyway. Builds without the setting composite on the CPU.
    """
    if hasattr(scene.render, "compositor_device"):
        scene.render.compositor_device = device


def gpu_device() -> tuple[str | None, str]:
    """The OpenGL device Blender draws and renders EEVEE with, as Blender reports it.

    With a window (the UI) ``gpu.platform`` answers at once. In background mode 5.2+
    needs ``gpu.init()`` first (cheap: ~0.05 s, and EEVEE renders after it as before);
    5.0 has no ``gpu.init`` and refuses ``gpu.platform`` there, so the answer is
    unknown and the caller falls back to the OS (``core.engine.software_gl_from_system``).

    Returns
    -------
    (str or None, str)
        ``gpu.platform.device_type_get()`` (``"SOFTWARE"``, ``"NVIDIA"``, ``"AMD"`` ...)
        and ``renderer_get()``; ``(None, "")`` when Blender cannot tell.
    """
    try:
        import gpu
    except ImportError:
        return None, ""

    def ask() -> tuple[str, str]:
        return gpu.platform.device_type_get(), gpu.platform.renderer_get()

    try:
        return ask()
    except (SystemError, RuntimeError):
        pass
    init = getattr(gpu, "init", None)
    if init is None:
        return None, ""
    try:
        init()
        return ask()
    except Exception:  # no display / EGL at all: Blender cannot tell
        return None, ""


def openimageio():
    """The OpenImageIO Python module that ships with this Blender.

    Inside the ``blender`` binary it is on Blender's own ``sys.path``; pip's ``bpy`` wheel
    carries it in its bundled Python's ``site-packages`` (``bpy/<version>/python/lib/
    python3.x/site-packages/OpenImageIO``), which is not on the interpreter's path. That
    one package is loaded from there by file location, so nothing else of that folder
    (its other modules) shadows the interpreter's own packages.

    Raises
    ------
    ImportError
        When neither place has it.
    """
    import importlib.util
    import sys

    try:
        import OpenImageIO

        return OpenImageIO
    except ImportError:
        pass
    import glob
    import os

    root = bpy.utils.system_resource("PYTHON")
    pattern = os.path.join(root, "lib", "python*", "site-packages", "OpenImageIO", "__init__.py")
    for init in sorted(glob.glob(pattern)):
        spec = importlib.util.spec_from_file_location(
            "OpenImageIO", init, submodule_search_locations=[os.path.dirname(init)]
        )
        module = importlib.util.module_from_spec(spec)
        sys.modules["OpenImageIO"] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules["OpenImageIO"]
            raise
        return module
    raise ImportError(f"this Blender ships no OpenImageIO module (looked under {root})")
