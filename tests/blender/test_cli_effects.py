"""scripts/render.py: --effects, --motion-blur trail and rain flags as a user runs them."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from pixels import image_pixels  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "render.py")
BASE = ("--size", "40", "--seed", "2", "--engine", "cycles", "--samples", "1")


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, SCRIPT, *BASE, *args], capture_output=True, text=True, timeout=300
    )


def pixels(path) -> np.ndarray:
    return image_pixels(path)


def test_effects_flag_greyscale_and_none(tmp_path):
    grey = run_cli(
        "--resolution",
        "48x32",
        "--effects",
        "greyscale",
        "--render-output",
        str(tmp_path / "g.png"),
    )
    assert grey.returncode == 0, grey.stderr
    px = pixels(tmp_path / "g.png")
    # In 8-bit levels: at most one level apart (the output's dither).
    levels = np.round(px * 255).astype(int)
    assert np.abs(levels[..., 0] - levels[..., 2]).max() <= 1
    assert np.abs(levels[..., 0] - levels[..., 1]).max() <= 1
    plain = run_cli(
        "--resolution", "48x32", "--effects", "none", "--render-output", str(tmp_path / "p.png")
    )
    assert plain.returncode == 0, plain.stderr
    colour = pixels(tmp_path / "p.png")[..., :3]
    assert np.abs(colour[..., 0] - colour[..., 2]).max() > 0.05
    # The grey is the picture's luma (BT.601, the default), not any grey: brightness for
    # brightness the plain render's, pixel by pixel (the view transform bends it a little).
    luma = colour @ np.array([0.299, 0.587, 0.114])
    grey = px[..., :3].mean(axis=-1)
    assert grey.std() > 0.05 and np.corrcoef(grey.ravel(), luma.ravel())[0, 1] > 0.98
    assert abs(grey.mean() - luma.mean()) < 0.03 and np.abs(grey - luma).max() < 0.12


def test_bad_effect_name_is_exit_2(tmp_path):
    proc = run_cli("--effects", "bloom,glow", "--render-output", str(tmp_path / "x.png"))
    assert proc.returncode == 2
    assert "unknown effect 'glow'" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    proc = run_cli("--motion-blur", "smear", "--render-output", str(tmp_path / "x.png"))
    assert proc.returncode == 2


def test_trail_still_prerolls_and_range_renders_in_order(tmp_path):
    still = run_cli(
        "--resolution",
        "32x24",
        "--motion-blur",
        "trail",
        "--render-frame",
        "5",
        "--rain",
        "--rain-intensity",
        "0.2",
        "--minimap",
        "--render-output",
        str(tmp_path / "still.png"),
        "--save-blend",
        str(tmp_path / "still.blend"),
    )
    assert still.returncode == 0, still.stderr
    # trail_length 4: frames 2, 3, 4 go to the history first, only frame 5 is written.
    assert [f"trail history frame {f}" in still.stdout for f in (2, 3, 4)] == [True] * 3
    assert sorted(os.listdir(tmp_path)) == ["still.blend", "still.png"]
    # --rain and --minimap reached the rendered scene: the chain holds the rain layer and
    # the minimap inset besides the trail, and the rain view layer renders.
    from chance_island_addon import compat
    from chance_island_addon.scene import rain as rain_scene

    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "still.blend"))
    scene = bpy.context.scene
    nodes = compat.scene_compositor_tree(scene).nodes
    assert {"Rain Layer", "Minimap Scene", "Trail", "Rain Combine", "Minimap Inset"} <= set(
        nodes.keys()
    )
    assert scene.view_layers[rain_scene.LAYER_NAME].use
    assert nodes["Minimap Scene"].scene is not None
    bpy.ops.wm.read_homefile(use_empty=True)
    os.remove(tmp_path / "still.blend")
    rng = run_cli(
        "--resolution",
        "32x24",
        "--motion-blur",
        "trail",
        "--render-frame",
        "1..2",
        "--render-output",
        str(tmp_path / "r_####.png"),
    )
    assert rng.returncode == 0, rng.stderr
    assert "trail history frame" not in rng.stdout
    assert sorted(os.listdir(tmp_path)) == ["r_0001.png", "r_0002.png", "still.png"]
