"""Which render engine a render uses: ``auto`` picks EEVEE on a GPU, Cycles without one.

Pure stdlib (no bpy): the decision is a function of what the add-on learnt about the
machine's OpenGL device (``compat.gpu_device_type`` asks Blender) and, when Blender
cannot tell (pip's ``bpy`` 5.0 in background mode has no GPU module), of what the
operating system shows. Why: EEVEE rasterises on OpenGL; with only a software
rasteriser (Mesa llvmpipe/softpipe, what headless render machines have) it took 2.1x as
long as Cycles on the CPU for a comparable 960x540 image, while on a real GPU it is the
faster engine by far.
"""

from __future__ import annotations

import dataclasses
import glob
import os
import sys
from collections.abc import Callable, Mapping

from .params import param, validate_fields

__all__ = [
    "RenderParams",
    "ENGINE_IDS",
    "EngineChoice",
    "software_gl_from_system",
    "choose_engine",
]

ENGINE_IDS = {"eevee": "BLENDER_EEVEE", "cycles": "CYCLES"}
"""Our engine names → Blender's ``scene.render.engine`` identifiers."""

VIEWPORT_MIN = 16
"""Fewest vertices per side of the viewport's lighter terrain."""

SOFTWARE_DRIVERS = ("llvmpipe", "softpipe", "swrast", "lavapipe")
"""Mesa's software rasterisers (a ``GALLIUM_DRIVER`` naming one forces software GL)."""


@dataclasses.dataclass(frozen=True)
class RenderParams:
    """How the island renders."""

    engine: str = param(
        "auto",
        "Engine",
        "Render engine: EEVEE where a GPU renders it, Cycles on the CPU (denoised) where "
        "only software OpenGL exists",
        choices=(
            ("auto", "Auto", "EEVEE on a GPU, Cycles on the CPU without one"),
            ("eevee", "EEVEE", "Always EEVEE (slow on software OpenGL)"),
            ("cycles", "Cycles", "Always Cycles on the CPU, denoised"),
        ),
        live=True,
        cli="engine",
    )
    viewport_resolution: int = param(
        1024,
        "Viewport Resolution",
        "Most vertices per side of the terrain the 3D viewport shows (a lighter copy of a "
        "larger island); renders use every vertex. 0 shows every vertex",
        minimum=0,
        maximum=8192,
        live=True,
        cli="viewport-resolution",
    )

    def __post_init__(self) -> None:
        validate_fields(self)
        if 0 < self.viewport_resolution < VIEWPORT_MIN:
            raise ValueError(
                f"RenderParams.viewport_resolution = {self.viewport_resolution}: 0 (every "
                f"vertex) or at least {VIEWPORT_MIN}"
            )


@dataclasses.dataclass(frozen=True)
class EngineChoice:
    """The engine a render will use, and why (for the panel and the log)."""

    name: str  # "eevee" or "cycles"
    reason: str

    @property
    def blender_id(self) -> str:
        """``scene.render.engine`` value."""
        return ENGINE_IDS[self.name]

    @property
    def label(self) -> str:
        """One short line: ``"Cycles (CPU, denoised): software OpenGL (llvmpipe)"``."""
        engine = "EEVEE" if self.name == "eevee" else "Cycles (CPU, denoised)"
        return f"{engine}: {self.reason}"


def software_gl_from_system(
    platform: str | None = None,
    environ: Mapping[str, str] | None = None,
    exists: Callable[[str], list[str]] | None = None,
) -> bool:
    """Best guess, from the OS alone, that OpenGL here is a software rasteriser.

    Used only where Blender cannot report its GPU. On Linux a hardware OpenGL driver
    needs a DRM render node (``/dev/dri/renderD*``) or the NVIDIA device files; Mesa's
    ``LIBGL_ALWAYS_SOFTWARE`` / ``GALLIUM_DRIVER=llvmpipe`` force software. Elsewhere
    (Windows, macOS) a desktop always has a GPU driver: assume hardware.

    Parameters
    ----------
    platform, environ, exists:
        ``sys.platform``, ``os.environ`` and ``glob.glob`` (parameters for tests).
    """
    platform = sys.platform if platform is None else platform
    environ = os.environ if environ is None else environ
    exists = glob.glob if exists is None else exists
    if environ.get("LIBGL_ALWAYS_SOFTWARE", "") not in ("", "0", "false"):
        return True
    if environ.get("GALLIUM_DRIVER", "").lower() in SOFTWARE_DRIVERS:
        return True
    if not platform.startswith("linux"):
        return False
    return not (exists("/dev/dri/renderD*") or exists("/dev/nvidia[0-9]*"))


def choose_engine(
    requested: str, device_type: str | None, renderer: str = "", software: bool | None = None
) -> EngineChoice:
    """The engine for a ``requested`` setting on this machine.

    Parameters
    ----------
    requested:
        ``"auto"``, ``"eevee"`` or ``"cycles"``.
    device_type:
        Blender's ``gpu.platform.device_type_get()`` (``"SOFTWARE"``, ``"NVIDIA"``,
        ``"AMD"``, ``"INTEL"``, ``"APPLE"`` ...), or None when Blender could not say.
    renderer:
        ``gpu.platform.renderer_get()`` when known (names the device in the reason).
    software:
        With ``device_type`` None: the OS-level guess (:func:`software_gl_from_system`).

    Returns
    -------
    EngineChoice

    Raises
    ------
    ValueError
        For an unknown ``requested``.
    """
    if requested in ENGINE_IDS:
        return EngineChoice(requested, "chosen in the settings")
    if requested != "auto":
        raise ValueError(f"unknown engine {requested!r} (auto, eevee or cycles)")
    name = renderer.split("(")[0].strip() or (device_type or "").lower()
    if device_type is not None:
        is_software = device_type.upper() == "SOFTWARE" or any(
            d in renderer.lower() for d in SOFTWARE_DRIVERS
        )
        if is_software:
            return EngineChoice("cycles", f"software OpenGL ({name or 'no GPU'})")
        return EngineChoice("eevee", f"GPU ({name})")
    if software:
        return EngineChoice("cycles", "no GPU device found")
    return EngineChoice("eevee", "GPU assumed")
