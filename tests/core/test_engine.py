"""--engine auto: EEVEE on a GPU, Cycles where OpenGL is a software rasteriser."""

from __future__ import annotations

import pytest

from chance_island_addon.core.engine import (
    RenderParams,
    choose_engine,
    software_gl_from_system,
)


def test_auto_follows_the_device():
    assert choose_engine("auto", "SOFTWARE", "llvmpipe (LLVM 15.0.6, 256 bits)").name == "cycles"
    assert "llvmpipe" in choose_engine("auto", "SOFTWARE", "llvmpipe (LLVM 15)").label
    assert choose_engine("auto", "NVIDIA", "NVIDIA H100/PCIe/SSE2").name == "eevee"
    assert choose_engine("auto", "AMD", "AMD Radeon").blender_id == "BLENDER_EEVEE"
    # A device Blender calls unknown but whose renderer is Mesa's software one.
    assert choose_engine("auto", "UNKNOWN", "softpipe").name == "cycles"
    # Blender could not tell (5.0 in background mode): the OS guess decides.
    assert choose_engine("auto", None, software=True).name == "cycles"
    assert choose_engine("auto", None, software=False).name == "eevee"


def test_forced_engines_and_errors():
    for name, ident in (("eevee", "BLENDER_EEVEE"), ("cycles", "CYCLES")):
        for device in ("SOFTWARE", "NVIDIA", None):
            assert choose_engine(name, device).blender_id == ident
    with pytest.raises(ValueError, match="unknown engine"):
        choose_engine("vray", "NVIDIA")
    assert RenderParams().engine == "auto"
    with pytest.raises(ValueError):
        RenderParams(engine="vray")


def test_software_gl_from_the_system():
    none = lambda pattern: []  # noqa: E731
    dri = lambda pattern: ["/dev/dri/renderD128"] if "dri" in pattern else []  # noqa: E731
    nvidia = lambda pattern: ["/dev/nvidia0"] if "nvidia" in pattern else []  # noqa: E731
    assert software_gl_from_system("linux", {}, none)
    assert not software_gl_from_system("linux", {}, dri)
    assert not software_gl_from_system("linux", {}, nvidia)
    assert software_gl_from_system("linux", {"LIBGL_ALWAYS_SOFTWARE": "1"}, dri)
    assert software_gl_from_system("linux", {"GALLIUM_DRIVER": "llvmpipe"}, dri)
    assert not software_gl_from_system("win32", {}, none)
    assert not software_gl_from_system("darwin", {}, none)
