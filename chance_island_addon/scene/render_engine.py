"""The render engine of the island's scene: ``auto`` resolves to EEVEE or Cycles here.

The machine's GPU is probed once per process (:func:`engine_choice`); the choice is
written to ``scene.render.engine`` when the island is built and whenever the setting
changes (a live setting), and the Render panel shows it.
"""

from __future__ import annotations

import bpy

from .. import compat
from ..core import engine as core_engine
from ..core.engine import EngineChoice, RenderParams

_DEVICE: list[tuple[str | None, str, bool]] = []

CYCLES_SCENE_SETTINGS = {
    # An open-air scene: sky, sun and a sea. Light that bounces more than four times or
    # through caustics adds nothing visible here and costs CPU time per sample.
    "max_bounces": 4,
    "diffuse_bounces": 2,
    "glossy_bounces": 2,
    "transmission_bounces": 4,
    "caustics_reflective": False,
    "caustics_refractive": False,
    # A handful of lamps and small glowing meshes: Cycles' light tree costs more to
    # traverse than it saves here. Off, the default 960x540 render took 15 s instead of
    # 19 s at golden hour and at night, with a mean pixel difference of 0.002.
    "use_light_tree": False,
}
"""The ``scene.cycles`` settings Cycles renders the island with, beyond device and
denoiser, where they differ from Blender's defaults (benchmarks and tests reset exactly
these to compare with Blender's own Cycles)."""


def gpu_probe() -> tuple[str | None, str, bool]:
    """``(device type, renderer, OS software guess)``, probed once per process."""
    if not _DEVICE:
        if core_engine.software_gl_from_system():
            # No GPU device file at all (or Mesa forced to software): OpenGL can only be
            # a software rasteriser, and asking Blender (gpu.init) would cost 0.1 s.
            _DEVICE.append((None, "", True))
        else:
            device, renderer = compat.gpu_device()
            _DEVICE.append((device, renderer, False))
    return _DEVICE[0]


def engine_choice(requested: str) -> EngineChoice:
    """The engine a render with setting ``requested`` (auto, eevee, cycles) uses here."""
    device, renderer, software = gpu_probe()
    return core_engine.choose_engine(requested, device, renderer, software)


def apply_render(scene: bpy.types.Scene, params: RenderParams) -> EngineChoice:
    """Set the scene's engine from ``params``; Cycles renders on the CPU, denoised.

    Returns
    -------
    EngineChoice
        What was chosen and why.
    """
    choice = engine_choice(params.engine)
    scene.render.engine = choice.blender_id
    if choice.name == "cycles":
        cyc = scene.cycles
        cyc.device = "CPU"
        # Few samples (the island's default is 16) need the denoiser to look clean; its
        # fast prefilter and quality keep it a small part of a CPU render.
        cyc.use_denoising = True
        cyc.denoiser = "OPENIMAGEDENOISE"
        for name, value in (("denoising_prefilter", "FAST"), ("denoising_quality", "BALANCED")):
            if hasattr(cyc, name):
                setattr(cyc, name, value)
        for name, value in CYCLES_SCENE_SETTINGS.items():
            setattr(cyc, name, value)
    scene["ci_engine_reason"] = choice.label
    return choice
