"""Whitecaps out at sea: white patches on the crests that grow with the wind (Monahan's
coverage), none in a calm, measured on real renders read back as pixels."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from evaluated import sea_attributes  # noqa: E402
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


def _whitecaps(px: np.ndarray) -> np.ndarray:
    """Pixels that are whitecaps: bright and grey against the sea around them (the
    weakest channel over four times the image's median of it, and saturation under 0.45;
    the sea is a saturated blue)."""
    lo, hi = px.min(axis=2), px.max(axis=2)
    sea = np.median(lo)
    return (lo > 4.0 * sea + 0.02) & ((hi - lo) / np.maximum(hi, 1e-6) < 0.45)


def _whitecap_share(px: np.ndarray) -> float:
    """Share of pixels that are whitecaps (:func:`_whitecaps`)."""
    return float(_whitecaps(px).mean())


def _crest_height(scene, white: np.ndarray) -> float:
    """Mean height of the sea under the whitecap pixels, in standard deviations of the
    sea's height in view (the evaluated surface's vertex nearest each pixel's centre)."""
    from mathutils import kdtree

    co = sea_attributes(scene, scene.frame_current, ["position"])["position"]
    cx, cy = scene.camera.location.x, scene.camera.location.y
    pixel = SPAN / WIDTH
    view = (np.abs(co[:, 0] - cx) < SPAN / 2 + 10) & (np.abs(co[:, 1] - cy) < SPAN / 2 + 10)
    co = co[view]
    tree = kdtree.KDTree(len(co))
    for i, (x, y, _) in enumerate(co):
        tree.insert((x, y, 0.0), i)
    tree.balance()
    rows, cols = np.nonzero(white)  # rows bottom-up, as Blender reads the image
    x = cx + (cols + 0.5 - WIDTH / 2) * pixel
    y = cy + (rows + 0.5 - HEIGHT / 2) * pixel
    z = co[:, 2] - co[:, 2].mean()
    under = np.array([z[tree.find((a, b, 0.0))[1]] for a, b in zip(x, y, strict=True)])
    return float(under.mean() / z.std())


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
    Ocean's share, 1.9 % and 3.9 %, as the grid's cells (squares). The white pixels lie
    on the crests: the sea under them over a sigma above its mean. Broken (whitecaps 0,
    live): under 0.5 %."""
    scene = clean_scene
    shares, crests = {}, {}
    for wind, fetch in ((0.0, 100.0), (8.0, 100.0), (18.0, 400.0)):
        _sea_patch(scene, wind, fetch)
        px = render_cycles(scene, tmp_path / f"caps_{wind:.0f}.png", samples=4, seed=1)
        shares[wind] = _whitecap_share(px[..., :3])
    crests["shelf"] = _crest_height(scene, _whitecaps(px[..., :3]))
    scene.camera.location.x = DEEP
    px = render_cycles(scene, tmp_path / "caps_deep.png", samples=4, seed=1)
    shares["deep"] = _whitecap_share(px[..., :3])
    crests["deep"] = _crest_height(scene, _whitecaps(px[..., :3]))
    # On the crests: the sea under the white pixels stands high (measured 1.54 and 1.65
    # sigma; caps fed from the far waves' noise instead: -0.2, anywhere).
    assert crests["shelf"] > 1.0 and crests["deep"] > 1.0, crests
    assert shares[0.0] < 0.005, shares
    assert shares[8.0] < 0.02, shares  # the default shot: a few caps at most
    assert shares[0.0] <= shares[8.0] < shares[18.0], shares
    assert 0.02 <= shares[18.0] <= 0.12 and 0.02 <= shares["deep"] <= 0.12, shares
    # Broken: no whitecaps (live setting): the rough sea loses its white patches.
    scene.chance_island.water.whitecaps = 0.0
    px = render_cycles(scene, tmp_path / "caps_off.png", samples=4, seed=1)
    off = _whitecap_share(px[..., :3])
    assert off < 0.005, (off, shares)
