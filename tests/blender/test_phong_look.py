"""The seed's Phong and Gouraud models look finished (issue 25 item 6): their beaches take
the colour the PBR render gives them, not the orange of the low sun alone.

One island (the default preset, seed 0, 256², golden hour 16.5 h, the default camera) is
rendered from the same camera under PBR (the reference), Phong, Gouraud and Phong with
the seed's constant ambient; the beach pixels come from ``land_measures.beach_mask``.
"""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from islands import render_size, small_island  # noqa: E402
from land_measures import beach_mask, hsv, land_masks, luma709  # noqa: E402
from pixels import image_pixels, render_cycles  # noqa: E402

# PBR needs the samples (its noise reads as saturation); the seed's models are emission.
SAMPLES = {"PBR": 32, "PHONG": 4, "GOURAUD": 4, "CONSTANT": 4}


@pytest.fixture(scope="module")
def beaches(addon, tmp_path_factory):
    """Median hue (degrees) and saturation of the beach pixels under each model."""
    folder = tmp_path_factory.mktemp("phong_look")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    small_island(scene, size=256, seed=0, sky={"time_of_day": 16.5, "animate": False})
    render_size(scene, 240, 135)
    mask = beach_mask(scene, folder)
    lit = scene.chance_island.lighting
    out = {"pixels": int(mask.sum())}
    for name, samples in SAMPLES.items():
        lit.ambient_source = "CONSTANT" if name == "CONSTANT" else "SKY"
        lit.shading_model = "PHONG" if name == "CONSTANT" else name
        path = folder / f"{name}.png"
        render_cycles(scene, path, samples=samples, seed=0)
        hue, sat, _ = hsv(image_pixels(path, non_color=True)[..., :3][mask])
        out[name] = (float(np.median(hue)), float(np.median(sat)))
    return out


@pytest.fixture(scope="module")
def highlights(addon, tmp_path_factory):
    """Share of the bare land's pixels brighter than the PBR render's 99th percentile, at
    noon with an 85 mm lens on the peak (seed 7, 512², no plants), per model."""
    folder = tmp_path_factory.mktemp("phong_highlights")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    small_island(
        scene,
        size=512,
        seed=7,
        sky={"time_of_day": 12.0, "animate": False},
        camera={"target": "peak", "lens": 85.0},
        scatter={"enabled": False},
    )
    render_size(scene, 240, 135)
    land, _ = land_masks(scene, folder)
    lit = scene.chance_island.lighting
    specular = lit.specular
    out = {"pixels": int(land.sum())}
    bright = None
    for name, samples in {"PBR": 16, "PHONG": 4, "GOURAUD": 4, "SHINY": 4}.items():
        lit.specular = 0.25 if name == "SHINY" else specular  # the seed's scenes' value
        lit.shading_model = "PHONG" if name == "SHINY" else name
        path = folder / f"{name}.png"
        render_cycles(scene, path, samples=samples, seed=0)
        luma = luma709(image_pixels(path, non_color=True)[..., :3][land])
        bright = np.percentile(luma, 99) if bright is None else bright
        out[name] = float((luma > bright).mean())
    return out


@pytest.mark.parametrize("model", ["PHONG", "GOURAUD"])
def test_golden_hour_beaches_take_the_pbr_colour(beaches, model):
    # Measured on 5.2.4 at 480x270 (PBR at 64 samples), hue / saturation: PBR 35.9 / 0.107,
    # Phong 35.5 / 0.108, Gouraud 35.2 / 0.106; with the seed's constant ambient (main
    # before the sky fill) 33.3 / 0.272: the orange sun alone on the sand.
    assert beaches["pixels"] > 200, beaches  # the beaches are in the frame
    pbr_hue, pbr_sat = beaches["PBR"]
    hue, sat = beaches[model]
    assert abs(sat - pbr_sat) <= 0.04, beaches
    assert abs(hue - pbr_hue) <= 8.0, beaches


@pytest.mark.parametrize("model", ["PHONG", "GOURAUD"])
def test_the_land_is_matte_not_streaked_with_highlights(highlights, model):
    """At the seed's specular 0.25 the sun caught every small ridge facing the half vector
    (white streaks down the hills); the default (a dielectric's 0.04) keeps the land's
    highlights as rare as in the PBR render."""
    h = highlights
    assert h["pixels"] > 5000, h  # the mountain fills the frame
    assert h[model] <= 0.03, h
    assert h["SHINY"] > 2.0 * h[model], h


def test_the_seeds_constant_ambient_stays_available(beaches):
    """``ambient_source = CONSTANT`` is the seed's eq. 6 as written: no sky in it, so the
    golden-hour sand is the sun's orange (more saturated than under the sky's fill)."""
    assert beaches["CONSTANT"][1] > beaches["PHONG"][1] + 0.08, beaches
