"""Whitecaps out at sea: white patches on the crests that grow with the wind (Monahan's
coverage), none in a calm, measured on real renders read back as pixels."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from pixels import render_cycles  # noqa: E402

from chance_island_addon import api  # noqa: E402
from chance_island_addon.core.island import IslandParams  # noqa: E402
from chance_island_addon.ui import props  # noqa: E402

WIDTH, HEIGHT = 320, 180
SPAN = 480.0
"""Width of the patch of sea seen straight down, m (1.5 m a pixel)."""
SHELF, DEEP = 750.0, 1150.0
"""Its centre's distance from the island's middle, m, on the 1 km map: over the outer
shelf (0.5-1 map widths out, 45-90 m deep, where the 18 m/s sea's 226 m waves feel the
bottom and the refracted swell takes part of them over) and over deep open water
(0.9-1.4 map widths, 95-150 m, the grid's waves in full); no shore foam or surf."""


def _whitecap_share(px: np.ndarray) -> float:
    """Share of pixels that are whitecaps: bright and grey against the sea around them
    (the weakest channel over four times the image's median of it, and saturation under
    0.45; the sea is a saturated blue)."""
    lo, hi = px.min(axis=2), px.max(axis=2)
    sea = np.median(lo)
    white = (lo > 4.0 * sea + 0.02) & ((hi - lo) / np.maximum(hi, 1e-6) < 0.45)
    return float(white.mean())


def _sea_patch(scene, wind: float, fetch: float, out: float = SHELF) -> None:
    values = {
        "terrain": {"size": 64, "seed": 3},
        "water": {"wind_speed": wind, "fetch": fetch},
        "sky": {"time_of_day": 10.0, "animate": False},
    }
    params = IslandParams.from_values(values)
    if scene.camera is not None:
        scene.camera.data.type = "PERSP"  # the build culls the scatter for a perspective view
    props.write_params(scene, params)
    api.generate_island(scene, params)
    scene.frame_set(scene.frame_start)
    for ob in scene.objects:
        if ob.type == "MESH":
            ob.hide_render = ob.get("ci_role") not in ("sea", "sea_far")
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    cam = scene.camera
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = SPAN
    cam.location = (out, 0.0, 300.0)
    cam.rotation_euler = (0.0, 0.0, 0.0)
    cam.data.clip_end = 5000.0


def test_whitecaps_grow_with_the_wind_to_monahans_cover(clean_scene, tmp_path):
    """Open water seen straight down (area-true pixels) at 10 h: the share of whitecap
    pixels is about nothing in a calm, grows with the wind, and at 18 m/s over 400 km
    (Monahan: 7 % of the surface) lies within 2-12 % over the outer shelf and over deep
    water alike (the wind breaks the sea over both). Measured: 0.04 % calm, 0.10 % at the
    default 8 m/s (Monahan 0.5 %), 4.8 % (shelf) and 5.2 % (deep) at 18 m/s. Before, with
    the caps the crests over the threshold at the vertices times the gain and the
    Ocean's share, 1.9 % and 3.9 %, as the grid's cells (squares). Broken (whitecaps 0,
    live): under 0.5 %."""
    scene = clean_scene
    shares = {}
    for wind, fetch in ((0.0, 100.0), (8.0, 100.0), (18.0, 400.0)):
        _sea_patch(scene, wind, fetch)
        px = render_cycles(scene, tmp_path / f"caps_{wind:.0f}.png", samples=4, seed=1)
        shares[wind] = _whitecap_share(px[..., :3])
    scene.camera.location.x = DEEP
    px = render_cycles(scene, tmp_path / "caps_deep.png", samples=4, seed=1)
    shares["deep"] = _whitecap_share(px[..., :3])
    assert shares[0.0] < 0.005, shares
    assert shares[8.0] < 0.02, shares  # the default shot: a few caps at most
    assert shares[0.0] <= shares[8.0] < shares[18.0], shares
    assert 0.02 <= shares[18.0] <= 0.12 and 0.02 <= shares["deep"] <= 0.12, shares
    # Broken: no whitecaps (live setting): the rough sea loses its white patches.
    scene.chance_island.water.whitecaps = 0.0
    px = render_cycles(scene, tmp_path / "caps_off.png", samples=4, seed=1)
    off = _whitecap_share(px[..., :3])
    assert off < 0.005, (off, shares)
