"""scripts/render.py as a user runs it: a real process, real files read back."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap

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
    # Without a GPU the compositor is not sent to look for one (EGL's errors on the terminal).
    assert "EGL Error" not in proc.stdout + proc.stderr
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


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux's /proc")
def test_cli_refuses_an_unwritable_output_folder_before_building(tmp_path):
    """/proc takes no files, though ``os.access`` says root may write there."""
    blend = tmp_path / "kept" / "island.blend"
    proc = run_cli(
        "--size", "32", "--save-blend", str(blend), "--render-output", "/proc/island.png",
        timeout=60,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert "--render-output: cannot write /proc/island.png: /proc is not a writable folder" in (
        proc.stderr
    )
    assert "seed" not in proc.stdout  # refused before the build
    assert not tmp_path.joinpath("kept").exists()
    # A folder that takes files passes, and its probe file is gone again.
    proc = run_cli("--size", "32", "--save-blend", str(blend), "--no-render", timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in blend.parent.iterdir()) == ["island.blend"]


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


def _terrain_attributes(
    blend, names=("position",), mesh: str = "CI Terrain"
) -> dict[str, np.ndarray]:
    with bpy.data.libraries.load(str(blend)) as (src, dst):
        dst.meshes = [name for name in src.meshes if name == mesh]
    me = dst.meshes[0]
    out = {}
    for name in names:
        attr = me.attributes[name]
        width = 3 if attr.data_type == "FLOAT_VECTOR" else 1
        dtype = np.int32 if attr.data_type == "INT" else np.float32
        values = np.empty(len(me.vertices) * width, dtype=dtype)
        attr.data.foreach_get("vector" if width == 3 else "value", values)
        out[name] = values.reshape(-1, 3) if width == 3 else values
    bpy.data.meshes.remove(me)
    return out


# render.py run as __main__ with the island's numpy-only computations counted when this
# process makes them (the forked worker counts in its own copy): a result the worker
# handed over and the build then made again shows here, though the island is the same.
COUNTED = textwrap.dedent(
    """
    import atexit, runpy, sys
    sys.path.insert(0, {root!r})
    from chance_island_addon.core import scatter, water
    made = set()
    for module, name in ((water, "sea_vertex_maps"), (water, "sea_phase"),
                         (water, "wave_gains"), (scatter, "scatter_points")):
        def counted(*a, _real=getattr(module, name), _name=name, **k):
            made.add(_name)
            return _real(*a, **k)
        setattr(module, name, counted)
    atexit.register(lambda: print("computed here:", sorted(made), flush=True))
    sys.argv = [{script!r}] + sys.argv[1:]
    runpy.run_path({script!r}, run_name="__main__")
    """
).format(root=ROOT, script=SCRIPT)
HERE = ["scatter_points", "sea_phase", "sea_vertex_maps", "wave_gains"]


def run_cli_counted(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", COUNTED, *args], capture_output=True, text=True, timeout=300,
        cwd=ROOT, env=None if env is None else {**os.environ, **env},
    )  # fmt: skip


def test_cli_heightmap_worker_gives_the_same_island(tmp_path):
    """The heightmap computed in a worker process while Blender starts is the island's own."""
    args = ("--size", "48", "--seed", "4", "--no-render")
    worker = run_cli_counted(*args, "--save-blend", str(tmp_path / "w.blend"))
    local = run_cli_counted(
        *args,
        "--save-blend",
        str(tmp_path / "l.blend"),
        env={"CHANCE_ISLAND_HEIGHTMAP_WORKER": "0"},
    )
    assert worker.returncode == 0, worker.stderr
    assert local.returncode == 0, local.stderr
    assert re.search(r"heightmap: [\d.]+ s \(worker process", worker.stdout), worker.stdout
    assert "worker process" not in local.stdout
    counted = {"worker": worker.stdout, "local": local.stdout}

    from chance_island_addon.core.terrain import TerrainParams, generate_terrain

    expected = generate_terrain(TerrainParams(size=48, seed=4)).heights.reshape(-1)
    bpy.ops.wm.read_homefile(use_empty=True)
    for blend in ("w.blend", "l.blend"):
        np.testing.assert_array_equal(_terrain_positions(tmp_path / blend)[:, 2], expected)
    # The rivers and land cover, the sea grid's maps and the scatter points come from the
    # worker too, each in a message of its own, and are the island's own.
    for label in ("sea grid", "rivers and land cover", "scatter points"):
        assert re.search(rf"its .*{label} [\d.]+ s", worker.stdout), (label, worker.stdout)
    for mesh, names, some in (
        ("CI Terrain", ("rock", "scree", "forest", "wet", "flow"), ("forest", "wet")),
        ("CI Sea", ("ci_depth", "ci_shelter", "ci_phase", "ci_window", "ci_wave_gain"), ()),
        ("CI Scatter Points", ("position", "kind", "scale"), ("position", "scale")),
    ):
        local = _terrain_attributes(tmp_path / "l.blend", names, mesh)
        for name, values in _terrain_attributes(tmp_path / "w.blend", names, mesh).items():
            np.testing.assert_array_equal(values, local[name], err_msg=f"{mesh} {name}")
        assert all(np.count_nonzero(local[name]) for name in some or names), mesh
    # ... and used as they came: none of them made again in the island's own process.
    assert f"computed here: {HERE}" in counted["local"], counted["local"]
    assert "computed here: []" in counted["worker"], counted["worker"]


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


def _render_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("render_cli", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the arena needs fork")
@pytest.mark.filterwarnings("ignore:This process .* is multi-threaded")
def test_worker_results_come_through_shared_memory_or_the_pipe_in_any_order(capsys):
    import multiprocessing

    render = _render_module()
    from chance_island_addon.core.island import IslandParams

    small_island = IslandParams.from_values({"terrain": {"size": 32}, "water": {"resolution": 32}})
    arena = render._arena(small_island)  # 16 MB and a little: the big array does not fit
    small = {"a": np.arange(10.0), "b": np.ones((3, 4), np.float32)}
    big = np.arange(5_000_000, dtype=np.float32)
    context = multiprocessing.get_context("fork")

    def start(*messages):
        parent, child = context.Pipe(duplex=False)

        def target():
            channel = render._WorkerChannel(child, arena)
            for kind, value in messages:
                if kind == "error":
                    child.send(("error", value, 0.0))
                else:
                    channel.send(kind, value, 0.25)
            child.close()

        process = context.Process(target=target, daemon=True)
        process.start()
        child.close()
        return render.HeightmapWorker(process, parent, arena)

    worker = start(("maps", small), ("sea", big), ("error", ("waters", ValueError("no rivers"))))
    sea, seconds = worker.take("sea")  # read on past the maps, which are kept
    np.testing.assert_array_equal(sea, big)
    assert seconds == 0.25
    maps, _ = worker.take("maps")
    shared = np.frombuffer(arena, np.uint8)
    for name, values in small.items():
        np.testing.assert_array_equal(maps[name], values)
        assert np.shares_memory(maps[name], shared), name  # a view of the arena, no copy
    assert not np.shares_memory(sea, shared)  # too big for it: through the pipe
    # A failure after the heightmap: that result never comes, the island makes its own.
    assert worker.take("waters") is None and worker.take("scatter") is None
    assert "failed at its waters (ValueError('no rivers'))" in capsys.readouterr().out
    assert not worker.process.is_alive()
    # A failure of the heightmap itself is raised, as it would be in this process.
    worker = start(("error", ("maps", MemoryError("too large"))))
    with pytest.raises(MemoryError, match="too large"):
        worker.take("maps")
