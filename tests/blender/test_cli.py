"""scripts/render.py as a user runs it: a real process, real files read back."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from pixels import image_pixels  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "render.py")


def run_cli(
    *args: str, timeout: float = 300, env: dict | None = None
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, SCRIPT, *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env=None if env is None else {**os.environ, **env},
    )


def load_pixels(path: str, non_color: bool = False) -> np.ndarray:
    return image_pixels(path, non_color)


def test_cli_renders_island_visible_against_sea(tmp_path):
    """The default engine (auto): Cycles where OpenGL is software, EEVEE on a GPU."""
    from chance_island_addon.scene.render_engine import engine_choice

    out = tmp_path / "island.png"
    proc = run_cli(
        "--size",
        "64",
        "--seed",
        "11",
        "--samples",
        "2",
        "--resolution",
        "160x90",
        "--render-output",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert "seed 11" in proc.stdout and str(out) in proc.stdout
    expected = engine_choice("auto")  # the same probe, in this process on the same machine
    assert f"render.py: engine {expected.label}" in proc.stdout
    assert f"({expected.name}, 160x90, 2 samples)" in proc.stdout
    px = load_pixels(str(out))
    assert px.shape == (90, 160, 4)
    # Sea and sky are blue-dominant; sand, grass, rock and snow are not.
    land = (px[..., 0] > px[..., 2] + 0.02).mean()
    sea = (px[..., 2] > px[..., 0] + 0.02).mean()
    assert land > 0.03, f"no land visible ({land:.1%} of pixels)"
    assert sea > 0.10, f"no sea or sky visible ({sea:.1%} of pixels)"


def test_cli_does_not_overwrite_without_flag(tmp_path):
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    proc = run_cli(
        "--size", "32", "--render-output", str(out), "--no-render", "--export-heightmap", str(out)
    )
    assert proc.returncode == 2
    assert "exists" in proc.stderr and "--overwrite" in proc.stderr
    assert out.read_bytes() == b"precious"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--size", "-5"], "size"),
        (["--size", "abc"], "invalid int value"),
        (["--seed", "1.5"], "invalid int value"),
        (["--engine", "vray"], "invalid choice"),
        (["--resolution", "12by7"], "--resolution"),
        (["--samples", "0"], "--samples"),
        (["--render-frame", "9..3"], "--render-frame"),
        (["--smooth-passes", "100000"], "smooth_passes"),
        (["--no-such-flag"], "unrecognized arguments"),
    ],
)
def test_cli_bad_arguments_exit_2_with_one_line(args, message):
    proc = run_cli(*args, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert message in lines[0]
    assert "Traceback" not in proc.stderr


def test_cli_exports_16_bit_heightmap_that_reads_back(tmp_path):
    hm = tmp_path / "height.png"
    blend = tmp_path / "island.blend"
    proc = run_cli(
        "--size",
        "48",
        "--seed",
        "4",
        "--no-render",
        "--export-heightmap",
        str(hm),
        "--save-blend",
        str(blend),
    )
    assert proc.returncode == 0, proc.stderr
    assert blend.exists()
    with open(hm, "rb") as fh:
        head = fh.read(33)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    assert head[24] == 16 and head[25] == 0  # bit depth 16, greyscale
    match = re.search(r"0 = (-?[\d.]+) m, 65535 = (-?[\d.]+) m", proc.stdout)
    assert match, proc.stdout
    low, high = float(match.group(1)), float(match.group(2))

    from chance_island_addon.core.terrain import TerrainParams, generate_terrain

    heights = generate_terrain(TerrainParams(size=48, seed=4)).heights
    assert low == pytest.approx(heights.min(), abs=1e-3)
    assert high == pytest.approx(heights.max(), abs=1e-3)
    px = load_pixels(str(hm), non_color=True)
    # Image row 0 (bottom in Blender's pixel order) is the map's south edge (iy = 0).
    stored = px[..., 0].astype(np.float64) * 65535.0
    metres = low + stored / 65535.0 * (high - low)
    step = (high - low) / 65535.0
    np.testing.assert_allclose(metres, heights, atol=step * 1.01)


def _terrain_positions(blend) -> np.ndarray:
    return _terrain_attributes(blend)["position"]


def _terrain_attributes(blend, names=("position",)) -> dict[str, np.ndarray]:
    with bpy.data.libraries.load(str(blend)) as (src, dst):
        dst.meshes = [name for name in src.meshes if name == "CI Terrain"]
    me = dst.meshes[0]
    out = {}
    for name in names:
        attr = me.attributes[name]
        width = 3 if attr.data_type == "FLOAT_VECTOR" else 1
        values = np.empty(len(me.vertices) * width, dtype=np.float32)
        attr.data.foreach_get("vector" if width == 3 else "value", values)
        out[name] = values.reshape(-1, 3) if width == 3 else values
    bpy.data.meshes.remove(me)
    return out


def test_cli_heightmap_worker_gives_the_same_island(tmp_path):
    """The heightmap computed in a worker process while Blender starts is the island's own."""
    args = ("--size", "48", "--seed", "4", "--no-render")
    worker = run_cli(*args, "--save-blend", str(tmp_path / "w.blend"))
    local = run_cli(
        *args,
        "--save-blend",
        str(tmp_path / "l.blend"),
        env={"CHANCE_ISLAND_HEIGHTMAP_WORKER": "0"},
    )
    assert worker.returncode == 0, worker.stderr
    assert local.returncode == 0, local.stderr
    assert re.search(r"heightmap: [\d.]+ s \(worker process", worker.stdout), worker.stdout
    assert "worker process" not in local.stdout

    from chance_island_addon.core.terrain import TerrainParams, generate_terrain

    expected = generate_terrain(TerrainParams(size=48, seed=4)).heights.reshape(-1)
    bpy.ops.wm.read_homefile(use_empty=True)
    for blend in ("w.blend", "l.blend"):
        np.testing.assert_array_equal(_terrain_positions(tmp_path / blend)[:, 2], expected)
    # The rivers and land cover come from the worker in a message of their own.
    names = ("rock", "scree", "forest", "wet", "flow")
    local = _terrain_attributes(tmp_path / "l.blend", names)
    for name, values in _terrain_attributes(tmp_path / "w.blend", names).items():
        np.testing.assert_array_equal(values, local[name], err_msg=name)
    assert np.count_nonzero(local["forest"]) and np.count_nonzero(local["wet"])


def test_cli_takes_arguments_after_double_dash_as_blender_passes_them(tmp_path):
    # `blender -b --python scripts/render.py -- ARGS` hands the script Blender's whole
    # argv; only what follows "--" is ours. The venv form accepts the same spelling.
    hm = tmp_path / "h.png"
    proc = run_cli(
        "--", "--size", "32", "--seed", "3", "--no-render", "--export-heightmap", str(hm)
    )
    assert proc.returncode == 0, proc.stderr
    assert hm.exists() and "seed 3, size 32x32" in proc.stdout


def test_cli_args_split_for_blender_binary():
    import importlib.util

    spec = importlib.util.spec_from_file_location("render_cli", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    argv = [
        "blender",
        "-b",
        "--factory-startup",
        "--python",
        "scripts/render.py",
        "--",
        "--seed",
        "7",
    ]
    assert module.cli_args(argv) == ["--seed", "7"]
    # Inside Blender (bpy imported) without "--": Blender's own arguments are not ours.
    assert module.cli_args(["blender", "-b", "--python", "scripts/render.py"]) == []
