"""Benchmark of the DESIGN.md §8 targets, each with a reference measured in the same run.

Usage::

    .venv/bin/python scripts/bench.py [--json] [--quick]
        [--only scatter|process|relief|erosion|sea|live] [--base PATH] [--ant PATH]

Absolute times on shared machines vary by ±20 %: compare the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

from chance_island_addon.core import terrain  # noqa: E402

_PEAK_SCRIPT = """
import sys, time, tracemalloc, resource
sys.path.insert(0, {root!r})
from chance_island_addon.core import terrain


def high_water_bytes():
    # VmHWM restarts at exec; ru_maxrss would include the parent's peak, inherited at fork.
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


rss0 = high_water_bytes()
if {trace}:
    tracemalloc.start()
t = time.perf_counter()
c = time.process_time()
terrain.generate_terrain(terrain.TerrainParams(size={size}))
cpu = time.process_time() - c
dt = time.perf_counter() - t
_, peak = tracemalloc.get_traced_memory()
print(dt, peak, high_water_bytes() - rss0, cpu)
"""


def best_of(fn, repeat: int) -> float:
    """Smallest wall time of ``repeat`` calls (the least disturbed by other load)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_heightmap(sizes: list[int]) -> list[dict]:
    """generate_terrain at each size; reference: the pure-Python growth pass."""
    rows = []
    for size in sizes:
        params = terrain.TerrainParams(size=size)
        repeat = 3 if size <= 1024 else 1
        seconds = best_of(lambda p=params: terrain.generate_terrain(p), repeat)
        rows.append({"work": "heightmap", "size": size, "seconds": seconds})
    # The vectorised growth pass against the plain-loop version of the same rule.
    n = 192
    rng = np.random.default_rng(0)
    land = np.zeros((n, n), dtype=bool)
    land[n // 3 : 2 * n // 3, n // 3 : 2 * n // 3] = True
    direction = rng.random((n, n)).astype(np.float32)
    fast = best_of(lambda: terrain.growth_pass(land, direction, np.random.default_rng(1)), 5)
    slow = best_of(
        lambda: terrain.growth_pass_reference(land, direction, np.random.default_rng(1)), 1
    )
    rows.append(
        {
            "work": "growth pass (numpy)",
            "size": n,
            "seconds": fast,
            "reference": "pure-Python pass",
            "reference_seconds": slow,
        }
    )
    return rows


def bench_peak_memory(size: int, trace: bool = True) -> dict:
    """Time and peak memory of one generation at ``size``, in a fresh process without bpy.

    With ``trace`` the peak is tracemalloc's (which slows the run down); without it the
    traced peak is 0 and the times are those of a plain run.
    """
    out = subprocess.run(
        [sys.executable, "-c", _PEAK_SCRIPT.format(root=ROOT, size=size, trace=trace)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    seconds, traced, rss, cpu = float(out[0]), int(out[1]), int(out[2]), float(out[3])
    return {
        "work": "heightmap peak memory",
        "size": size,
        "seconds": seconds,
        "cpu_seconds": cpu,
        "peak_bytes": traced,
        "rss_growth_bytes": rss,
    }


def _mesh_times(size: int) -> dict:
    import bpy

    from chance_island_addon.scene import terrain_mesh
    from chance_island_addon.scene.terrain import point_data as terrain_point_data

    maps = terrain.generate_terrain(terrain.TerrainParams(size=size))
    point_data = terrain_point_data(maps)
    bpy.ops.wm.read_homefile(use_empty=True)
    t0 = time.perf_counter()
    me = terrain_mesh.build_grid_mesh("bench", size)
    terrain_mesh.write_heights(me, maps.heights, 1000.0, point_data)
    cold = time.perf_counter() - t0
    regen = best_of(lambda: terrain_mesh.write_heights(me, maps.heights, 1000.0, point_data), 3)
    t0 = time.perf_counter()
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=size - 1, y_subdivisions=size - 1)
    return {"cold": cold, "regen": regen, "ref": time.perf_counter() - t0}


def bench_mesh(sizes: list[int]) -> list[dict]:
    """Terrain mesh cold and regenerating; reference: ``primitive_grid_add`` of the same size."""
    rows = []
    for size in sizes:
        t = _mesh_times(size)
        for work, key in (("terrain mesh cold", "cold"), ("terrain mesh regenerate", "regen")):
            rows.append(
                {
                    "work": work,
                    "size": size,
                    "seconds": t[key],
                    "reference": "primitive_grid_add",
                    "reference_seconds": t["ref"],
                }
            )
    return rows


def bench_scene() -> dict:
    """Whole scene build at the default settings, in an empty file."""
    import bpy

    import chance_island_addon
    from chance_island_addon import api
    from chance_island_addon.core.island import IslandParams

    if not hasattr(bpy.types.Scene, "chance_island"):
        chance_island_addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    params = IslandParams.from_values({})
    t0 = time.perf_counter()
    api.generate_island(bpy.context.scene, params)
    seconds = time.perf_counter() - t0
    return {"work": "whole scene build", "size": params.terrain.size, "seconds": seconds}


def bench_scatter() -> dict:
    """The scatter step alone (candidates, prototypes, points) in a default scene."""
    import bpy

    import chance_island_addon
    from chance_island_addon import api
    from chance_island_addon.core.island import IslandParams
    from chance_island_addon.scene import scatter

    if not hasattr(bpy.types.Scene, "chance_island"):
        chance_island_addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    params = IslandParams.from_values({})
    scene = bpy.context.scene
    api.generate_island(scene, params)
    maps = scatter.maps_from_terrain(scene)
    seconds = best_of(lambda: scatter.build_scatter(scene, params, maps), 3)
    counts = scatter.candidates(scene, maps).counts()
    return {
        "work": "scatter build",
        "size": params.terrain.size,
        "seconds": seconds,
        "instances": sum(counts.values()),
        "note": ", ".join(f"{n} {k}" for k, n in counts.items()),
    }


def bench_culling(quick: bool) -> list[dict]:
    """Frustum culling: scatter instances and render time with and without it.

    A coast flight (the camera sees part of the island) rendered for a few frames in
    Cycles at a tiny size; the same scene with ``culling`` off is the reference.
    """
    import bpy

    import chance_island_addon
    from chance_island_addon import api
    from chance_island_addon.core.island import IslandParams

    if not hasattr(bpy.types.Scene, "chance_island"):
        chance_island_addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    from chance_island_addon.core.scatter import ScatterParams

    # The vegetation at its default density (trees, shrubs, grass tufts, rocks).
    density = ScatterParams().density
    size, frames = (64, [1, 2]) if quick else (256, [1, 12, 24])
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1 if quick else 4
    scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = (64, 36) if quick else (160, 90)
    results = {}
    for culling in (True, False):
        params = IslandParams.from_values(
            {
                "terrain": {"size": size},
                "camera": {"move": "coast", "culling": culling},
                "scatter": {"density": density},
            }
        )
        api.generate_island(scene, params)
        t0 = time.perf_counter()
        report = api.cull_for_frames(scene, frames)
        cull_seconds = time.perf_counter() - t0
        t0 = time.perf_counter()
        for frame in frames:
            scene.frame_set(frame)
            bpy.ops.render.render(write_still=False)
        results[culling] = (report, (time.perf_counter() - t0) / len(frames), cull_seconds)
    on, off = results[True], results[False]
    return [
        {
            "work": f"render culled ({on[0].instances_kept} inst.)",
            "size": size,
            "seconds": on[1],
            "reference": f"unculled ({off[0].instances_kept} inst.)",
            "reference_seconds": off[1],
            "instances": on[0].instances_kept,
            "instances_reference": off[0].instances_kept,
            "objects_culled": len(on[0].objects_culled),
            "frames": len(frames),
            "density": density,
        },
        {
            "work": "culling pass",
            "size": size,
            "seconds": on[2],
            "note": on[0].summary(),
        },
    ]


def bench_relief(quick: bool) -> list[dict]:
    """The relief-and-erosion targets of DESIGN.md §8 as ratios measured in this run.

    1. The whole heightmap (relief and erosion included) at N = 1024 against Blender's own
       ``primitive_grid_add`` of the same size in the same process (target <= 1.0x).
    2. The heightmap at 4N = 4096 in a fresh process against the N = 1024 time (target
       <= 20x; O(N²) would be 16x), with its peak memory (target <= 1.5 GB) from a second,
       traced process (the time is the better of two plain fresh processes). Both rows also
       give the CPU time (``time.process_time``), which other load on a shared machine
       disturbs less than the wall time.
    """
    import bpy

    n, big = (256, 1024) if quick else (1024, 4096)
    params = terrain.TerrainParams(size=n)
    terrain.generate_terrain(params)  # warm caches and imports
    walls, cpus = [], []
    for _ in range(3):
        t, c = time.perf_counter(), time.process_time()
        terrain.generate_terrain(params)
        cpus.append(time.process_time() - c)
        walls.append(time.perf_counter() - t)
    heightmap, heightmap_cpu = min(walls), min(cpus)
    bpy.ops.wm.read_homefile(use_empty=True)

    def grid() -> None:
        bpy.ops.mesh.primitive_grid_add(x_subdivisions=n - 1, y_subdivisions=n - 1)

    reference = best_of(grid, 2)
    bpy.ops.wm.read_homefile(use_empty=True)
    # The time in plain fresh processes (tracemalloc would slow down only this side of
    # the ratio), the better of two as the 1024² side is the best of three; the peak
    # memory in a traced one.
    runs = [bench_peak_memory(big, trace=False) for _ in range(2)]
    plain = {
        "seconds": min(r["seconds"] for r in runs),
        "cpu_seconds": min(r["cpu_seconds"] for r in runs),
    }
    large = bench_peak_memory(big)
    return [
        {
            "work": "relief heightmap / grid_add",
            "size": n,
            "seconds": heightmap,
            "cpu_seconds": heightmap_cpu,
            "ratio": heightmap / reference,
            "note": (
                f"primitive_grid_add {reference:.3f} s -> ratio {heightmap / reference:.2f}x "
                f"(target <= 1.0x); CPU {heightmap_cpu:.3f} s"
            ),
        },
        {
            "work": f"relief heightmap {big}/{n}",
            "size": big,
            "seconds": plain["seconds"],
            "cpu_seconds": plain["cpu_seconds"],
            "ratio": plain["seconds"] / heightmap,
            "peak_bytes": large["peak_bytes"],
            "rss_growth_bytes": large["rss_growth_bytes"],
            "note": (
                f"{plain['seconds'] / heightmap:.1f}x the {n} time (target <= 20x; by CPU "
                f"{plain['cpu_seconds']:.2f} s, {plain['cpu_seconds'] / heightmap_cpu:.1f}x), "
                f"peak {large['peak_bytes'] / 2**30:.2f} GiB traced, "
                f"RSS +{large['rss_growth_bytes'] / 2**30:.2f} GiB (target 1.5 GB)"
            ),
        },
    ]


# ---------------------------------------------------------------------------------------
# One rerouted erosion step against fastscapelib (the C++ reference), same surface.


def erosion_surface(size: int) -> np.ndarray:
    """The default island at ``size`` with its sea falling gently to the map's border.

    Both routers then drain every cell to the border (no outlet mask to translate); the
    sea floor follows the coast distance, so it has no pits of its own.
    """
    m = terrain.generate_terrain(terrain.TerrainParams(size=size))
    h = np.where(m.heights > 0, m.heights, 0.01 * m.coast_distance)
    return h.astype(np.float64)


def ours_erosion_step(h: np.ndarray, cell: float) -> np.ndarray:
    """Route (receivers, sinks, stack), accumulate and one stream-power solve."""
    from chance_island_addon.core.terrain.erosion import integrate_steady_state
    from chance_island_addon.core.terrain.flow import accumulate, route

    outlet = np.zeros(h.shape, dtype=bool)
    outlet[0, :] = outlet[-1, :] = outlet[:, 0] = outlet[:, -1] = True
    stack = route(h.astype(np.float32), outlet)
    area = accumulate(stack, np.full(h.shape, cell * cell, dtype=np.float32))
    uplift = np.full(h.shape, 1e-3, dtype=np.float32)
    return integrate_steady_state(stack, h, uplift, area, cell, 1e-4, 1.0)


def bench_erosion_step(sizes: list[int], repeat: int = 3) -> list[dict]:
    """One rerouted erosion step, ours beside fastscapelib's, at each size (best of 3).

    fastscapelib 0.2.2 (Python 3.11 only) is an optional measuring reference: single
    flow router, MST sink resolver, SPL eroder (m = 0.5, n = 1), one update_routes +
    accumulate + erode. Target: ours <= 3x fastscapelib at every size.
    """
    try:
        import fastscapelib as fs
    except ImportError:
        fs = None
    rows = []
    for size in sizes:
        h = erosion_surface(size)
        cell = 1000.0 / (size - 1)
        ours = best_of(lambda h=h, c=cell: ours_erosion_step(h, c), repeat)
        row = {"work": "erosion step", "size": size, "seconds": ours}
        if fs is None:
            row["note"] = "fastscapelib: not installed (the 5.0.1 environment has it)"
        else:
            grid = fs.RasterGrid.from_length(
                [size, size], [1000.0, 1000.0], fs.NodeStatus.FIXED_VALUE
            )
            graph = fs.FlowGraph(grid, [fs.SingleFlowRouter(), fs.MSTSinkResolver()])
            eroder = fs.SPLEroder(graph, 1e-4, 0.5, 1.0)

            def theirs(h=h, graph=graph, eroder=eroder) -> None:
                filled = graph.update_routes(h)
                area = graph.accumulate(1.0)
                eroder.erode(filled, area, 1.0)

            ref = best_of(theirs, repeat)
            row.update(
                reference="fastscapelib 0.2.2",
                reference_seconds=ref,
                ratio=ours / ref,
                note=f"{ours / ref:.2f}x fastscapelib {ref:.4f} s (target <= 3x)",
            )
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------
# The frame (issue 11): the whole island process against Blender's own grid, still-camera
# culling, and the default (auto) engine against Cycles at the same samples.

_GRID_PROCESS = """
import sys, bpy
n = {size}
bpy.ops.mesh.primitive_grid_add(x_subdivisions=n - 1, y_subdivisions=n - 1, size=2)
bpy.ops.wm.save_as_mainfile(filepath={path!r}, check_existing=False)
"""


def _process_seconds(args: list[str], env: dict | None = None) -> float:
    return _process_times(args, env)[0]


def _process_times(args: list[str], env: dict | None = None) -> tuple[float, float]:
    """Wall seconds of a fresh process, and the CPU seconds it and its children used.

    The CPU time (user + system, the heightmap worker's included) moves far less than the
    wall time with the other load of a shared machine.
    """
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True, cwd=ROOT, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _process_env(tmp: str) -> dict:
    """The environment of the process rows: a user's, with a node cache of this run.

    Python writes its bytecode (a user's installed add-on has it compiled), here under
    ``tmp`` so nothing lands in the checkout; the node cache starts empty in ``tmp``.
    """
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = os.path.join(tmp, "pycache")
    env["CHANCE_ISLAND_NODE_CACHE"] = os.path.join(tmp, "node_cache")
    return env


def bench_frame(quick: bool) -> list[dict]:
    """Rows of issue 11, each with its reference measured in the same run."""
    return [*bench_island_process(quick), *_bench_still_culling_and_engine(quick)]


def bench_island_process(quick: bool) -> list[dict]:
    """The whole island process (generate, mesh, save) against a process making Blender's grid."""
    import tempfile

    rows = []
    size = 256 if quick else 1024
    with tempfile.TemporaryDirectory() as tmp:
        grid = [sys.executable, "-c", _GRID_PROCESS.format(size=size, path=f"{tmp}/g.blend")]
        isl = [
            sys.executable,
            os.path.join(ROOT, "scripts", "render.py"),
            "--size",
            str(size),
            "--no-render",
            "--overwrite",
            "--save-blend",
            f"{tmp}/i.blend",
        ]
        env = _process_env(tmp)
        # The very first island on a machine builds the node cache (and the bytecode).
        first_s = _process_seconds(isl, env)
        # Interleaved, best of five each: the least disturbed run of both (first-touch
        # page faults on a shared machine swing a run by a second).
        times = {"grid": [], "island": []}
        cpu = {"grid": [], "island": []}
        for _ in range(2 if quick else 5):
            for name, args in (("grid", grid), ("island", isl)):
                wall, used = _process_times(args, env)
                times[name].append(wall)
                cpu[name].append(used)
    island_s, grid_s = min(times["island"]), min(times["grid"])
    island_cpu, grid_cpu = min(cpu["island"]), min(cpu["grid"])
    median = sorted(times["island"])[len(times["island"]) // 2]
    median_grid = sorted(times["grid"])[len(times["grid"]) // 2]
    rows.append(
        {
            "work": "island process (build+save)",
            "size": size,
            "seconds": island_s,
            "reference": "grid_add process",
            "reference_seconds": grid_s,
            "ratio": island_s / grid_s,
            "note": f"{island_s / grid_s:.2f}x a process making Blender's grid and saving it "
            f"({grid_s:.2f} s), medians {median / median_grid:.2f}x; CPU (with the heightmap "
            f"worker's) {island_cpu:.2f} s against {grid_cpu:.2f} s "
            f"({island_cpu / grid_cpu:.2f}x); "
            f"first island on the machine (empty node cache) {first_s:.2f} s; target <= 0.6x, "
            "at most 1.0x",
        }
    )
    return rows


def _bench_still_culling_and_engine(quick: bool) -> list[dict]:
    import bpy

    import chance_island_addon
    from chance_island_addon import api
    from chance_island_addon.core.island import IslandParams
    from chance_island_addon.scene.render_engine import CYCLES_SCENE_SETTINGS, apply_render

    if not hasattr(bpy.types.Scene, "chance_island"):
        chance_island_addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    rows = []
    cull = {}
    for move in ("still", "coast"):
        api.generate_island(scene, IslandParams.from_values({"camera": {"move": move}}))
        t0 = time.perf_counter()
        report = api.cull_for_frames(scene)
        cull[move] = (time.perf_counter() - t0, report)
    rows.append(
        {
            "work": "culling, still camera",
            "size": 256,
            "seconds": cull["still"][0],
            "reference": f"coast flight ({cull['coast'][1].frames} frames)",
            "reference_seconds": cull["coast"][0],
            "note": f"{cull['still'][1].summary()}; coast flight {cull['coast'][0]:.3f} s",
        }
    )
    # The default render: --engine auto on this machine, against Cycles without denoising
    # at the same samples (what the issue compares with), the same scene.
    api.generate_island(scene, IslandParams.from_values({}))
    api.apply_look(scene)
    w, h, samples = (160, 90, 4) if quick else (960, 540, 16)
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    timings = {}
    # The reference first: it pays the cold start (BVH, images) the default then reuses
    # less of than it would if it went second; each once, the same scene.
    for label in ("cycles", "auto"):
        if label == "auto":
            choice = apply_render(scene, IslandParams.from_values({}).render)
        else:  # Blender's own Cycles settings, on the CPU, without the denoiser
            scene.render.engine = "CYCLES"
            cyc = scene.cycles
            for name in CYCLES_SCENE_SETTINGS:
                setattr(cyc, name, type(cyc).bl_rna.properties[name].default)
            cyc.device = "CPU"
            cyc.use_denoising = False
        scene.eevee.taa_render_samples = samples
        scene.cycles.samples = samples
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=False)
        timings[label] = time.perf_counter() - t0
    rows.append(
        {
            "work": "default render (auto)",
            "size": 256,
            "seconds": timings["auto"],
            "reference": "Cycles CPU, no denoise",
            "reference_seconds": timings["cycles"],
            "note": f"{choice.label}; {w}x{h}, {samples} samples: "
            f"{timings['auto'] / timings['cycles']:.2f}x Cycles ({timings['cycles']:.1f} s)",
        }
    )
    return rows


_BUILD_RENDER_SCRIPT = """
import json, sys, time
sys.path.insert(0, {root!r})
import bpy
import chance_island_addon
from chance_island_addon import api
from chance_island_addon.core.island import IslandParams
from chance_island_addon.scene.render_engine import apply_render
chance_island_addon.register()
bpy.ops.wm.read_homefile(use_empty=True)
scene = bpy.context.scene
params = IslandParams.from_values({{}})
t0 = time.perf_counter()
api.generate_island(scene, params)
build = time.perf_counter() - t0
api.apply_look(scene)
apply_render(scene, params.render)
scene.render.resolution_x, scene.render.resolution_y = {w}, {h}
scene.render.resolution_percentage = 100
scene.cycles.samples = {samples}
scene.eevee.taa_render_samples = {samples}
t0, c0 = time.perf_counter(), time.process_time()
bpy.ops.render.render(write_still=False)
render, render_cpu = time.perf_counter() - t0, time.process_time() - c0
print("CI_BENCH " + json.dumps({{"build": build, "render": render, "render_cpu": render_cpu}}))
"""


def _build_and_render(root: str, quick: bool) -> dict:
    """Scene build and default render (engine auto) of the add-on in ``root``, in a fresh
    process (its own imports, node cache as the user has it)."""
    w, h, samples = (160, 90, 4) if quick else (960, 540, 16)
    script = _BUILD_RENDER_SCRIPT.format(root=root, w=w, h=h, samples=samples)
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    ).stdout
    line = next(x for x in out.splitlines() if x.startswith("CI_BENCH "))
    return {**json.loads(line.split(" ", 1)[1]), "w": w, "h": h, "samples": samples}


def bench_build_and_render(base: str | None, quick: bool, rounds: int = 2) -> list[dict]:
    """Scene build and default render rows beside the same rows of another checkout
    (``base``: e.g. the commit before a change), interleaved, best of ``rounds``."""
    roots = {"this tree": ROOT, **({"base": base} if base else {})}
    runs = {k: [] for k in roots}
    for _ in range(rounds):
        for label, root in roots.items():
            runs[label].append(_build_and_render(root, quick))
    metrics = ("build", "render", "render_cpu")
    best = {k: {m: min(r[m] for r in v) for m in metrics} for k, v in runs.items()}
    r0 = runs["this tree"][0]
    rows = []
    for metric, work in (("build", "scene build (process)"), ("render", "default render")):
        row = {
            "work": work,
            "size": 256,
            "seconds": best["this tree"][metric],
            "note": f"{r0['w']}x{r0['h']}, {r0['samples']} samples, engine auto"
            if metric == "render"
            else "generate_island at the defaults in a fresh process",
        }
        if base:
            row["reference"] = f"base {os.path.basename(base.rstrip('/'))}"
            row["reference_seconds"] = best["base"][metric]
            ratio = row["seconds"] / row["reference_seconds"]
            row["note"] += f"; {ratio:.2f}x the base ({row['reference_seconds']:.2f} s)"
            if metric == "render":
                # CPU seconds of the render's own threads: what a shared, loaded machine
                # disturbs least (wall time there varies by +-30 %).
                cpu, cpu_ref = best["this tree"]["render_cpu"], best["base"]["render_cpu"]
                row["note"] += f"; CPU {cpu:.1f} s against {cpu_ref:.1f} s ({cpu / cpu_ref:.2f}x)"
        rows.append(row)
    return rows


def _sines_group(n_waves: int, seed: int = 0):
    """A geometry-nodes sea of ``n_waves`` sine trains drawn from a JSONSWAP-like
    spread (the geometry-nodes equivalent of a spectral sea, for the cost comparison)."""
    import bpy

    rng = np.random.default_rng(seed)
    g = bpy.data.node_groups.new("bench sines", "GeometryNodeTree")
    g.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    g.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = g.nodes, g.links
    gi, go = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    pos, xyz = nodes.new("GeometryNodeInputPosition"), nodes.new("ShaderNodeSeparateXYZ")
    time_n = nodes.new("GeometryNodeInputSceneTime")
    links.new(pos.outputs[0], xyz.inputs[0])
    total = None
    lam_p = 52.0
    for _ in range(n_waves):
        lam = lam_p * float(np.exp(rng.normal(0.0, 0.5)))
        ang = float(rng.normal(0.0, 0.6))
        k = 2 * np.pi / lam
        amp = 0.3 * (lam / lam_p) ** 1.5 / np.sqrt(n_waves)
        mx = nodes.new("ShaderNodeMath")
        mx.operation = "MULTIPLY"
        mx.inputs[1].default_value = k * np.cos(ang)
        links.new(xyz.outputs[0], mx.inputs[0])
        mxy = nodes.new("ShaderNodeMath")
        mxy.operation = "MULTIPLY_ADD"
        mxy.inputs[1].default_value = k * np.sin(ang)
        links.new(xyz.outputs[1], mxy.inputs[0])
        links.new(mx.outputs[0], mxy.inputs[2])
        mt = nodes.new("ShaderNodeMath")
        mt.operation = "MULTIPLY_ADD"
        mt.inputs[1].default_value = -float(np.sqrt(9.81 * k))
        links.new(time_n.outputs["Seconds"], mt.inputs[0])
        links.new(mxy.outputs[0], mt.inputs[2])
        sn = nodes.new("ShaderNodeMath")
        sn.operation = "SINE"
        links.new(mt.outputs[0], sn.inputs[0])
        ma = nodes.new("ShaderNodeMath")
        ma.operation = "MULTIPLY"
        ma.inputs[1].default_value = float(amp)
        links.new(sn.outputs[0], ma.inputs[0])
        if total is None:
            total = ma
        else:
            add = nodes.new("ShaderNodeMath")
            add.operation = "ADD"
            links.new(total.outputs[0], add.inputs[0])
            links.new(ma.outputs[0], add.inputs[1])
            total = add
    comb = nodes.new("ShaderNodeCombineXYZ")
    links.new(total.outputs[0], comb.inputs["Z"])
    setp = nodes.new("GeometryNodeSetPosition")
    links.new(gi.outputs[0], setp.inputs["Geometry"])
    links.new(comb.outputs[0], setp.inputs["Offset"])
    links.new(setp.outputs[0], go.inputs[0])
    return g


def bench_sea_models(quick: bool) -> list[dict]:
    """The sea's wave model per frame on the default sea grid: the two Ocean modifiers
    (with CI Sea Waves) against geometry-nodes sums of sine trains of the same grid, and
    each one's spectrum on a 400 m patch (strongest bin, share of bins for 90 %)."""
    import bpy

    import chance_island_addon
    from chance_island_addon import api
    from chance_island_addon.core import water as core_water
    from chance_island_addon.core.island import IslandParams
    from chance_island_addon.scene import collections
    from chance_island_addon.scene import water as water_scene

    if not hasattr(bpy.types.Scene, "chance_island"):
        chance_island_addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    params = IslandParams.from_values({"terrain": {"extent": 500.0}})
    api.generate_island(scene, params)
    sea = collections.find_object(scene, "sea")
    n = params.water.resolution
    axis = water_scene.sea_axis(n, params.terrain.extent).astype(float)
    patch = np.abs(axis - 700.0) <= 200.0
    rows_y = np.abs(axis) <= 200.0

    def per_frame(frames) -> tuple[float, tuple[float, float]]:
        t = []
        z = None
        for f in frames:
            t0 = time.perf_counter()
            scene.frame_set(f)
            ev = sea.evaluated_get(bpy.context.evaluated_depsgraph_get())
            co = np.empty(len(ev.data.vertices) * 3, np.float32)
            ev.data.attributes["position"].data.foreach_get("vector", co)
            t.append(time.perf_counter() - t0)
            z = co.reshape(n, n, 3)[..., 2]
        # The patch on the grid's own (nearly even) vertices there.
        return float(np.median(t)), core_water.spectral_concentration(z[np.ix_(rows_y, patch)])

    frames = list(range(2, 6 if quick else 12))
    # Only the sea changes between frames here: the rest of the scene is still.
    for ob in scene.objects:
        if ob is not sea and ob.animation_data is not None:
            ob.animation_data_clear()
    ocean_t, ocean_spec = per_frame(frames)
    saved = [(m.name, m.show_viewport) for m in sea.modifiers]
    for m in sea.modifiers:
        m.show_viewport = False
    rows = []
    for waves in (3, 64) if quick else (3, 64, 256):
        group = _sines_group(waves)
        mod = sea.modifiers.new("bench sines", "NODES")
        mod.node_group = group
        t, spec = per_frame(frames)
        sea.modifiers.remove(mod)
        bpy.data.node_groups.remove(group)
        rows.append(
            {
                "work": f"sea: {waves} GN sines",
                "size": n,
                "seconds": t,
                "note": f"per frame; spectrum: strongest bin {spec[0]:.3f}, 90 % in "
                f"{spec[1]:.1%} of bins",
            }
        )
    for name, shown in saved:
        sea.modifiers[name].show_viewport = shown
    rows.insert(
        0,
        {
            "work": "sea: 2 Ocean + CI Sea Waves",
            "size": n,
            "seconds": ocean_t,
            "note": f"per frame; spectrum: strongest bin {ocean_spec[0]:.3f}, 90 % in "
            f"{ocean_spec[1]:.1%} of bins",
        },
    )
    return rows


ANT_DEFAULT = "/tmp/ant"
"""Folder holding A.N.T. Landscape's ``ant_landscape/`` package (from the public
blender-addons repository; never part of this project): ``--ant`` or
``CHANCE_ISLAND_ANT`` override it. Without it the A.N.T. columns are left empty."""


def _load_ant(root: str | None):
    """Register A.N.T. Landscape from ``root`` (None when it is not there)."""
    import importlib

    import bpy

    root = root or os.environ.get("CHANCE_ISLAND_ANT", ANT_DEFAULT)
    if not os.path.isdir(os.path.join(root, "ant_landscape")):
        return None
    if root not in sys.path:
        sys.path.insert(0, root)
    ant = importlib.import_module("ant_landscape")
    if not hasattr(bpy.types.Object, "ant_landscape"):
        ant.register()
    return ant


def _ant_times(size: int, repeat: int) -> tuple[float, float]:
    """Best wall seconds of A.N.T.'s landscape at ``size``² vertices: the operator its
    Auto Refresh re-executes on each change (a new seed each call), and its Refresh
    operator (recompute the heights of the landscape in place)."""
    import bpy

    def add(seed: int) -> None:
        bpy.ops.mesh.landscape_add(
            subdivision_x=size, subdivision_y=size, random_seed=seed, refresh=True
        )

    times = []
    for seed in range(repeat):
        for ob in list(bpy.context.scene.objects):
            bpy.data.objects.remove(ob)
        t0 = time.perf_counter()
        add(seed + 1)
        times.append(time.perf_counter() - t0)
    ob = bpy.context.scene.objects[-1]
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    refresh = []
    for seed in range(repeat):
        ob.ant_landscape.random_seed = seed + 10
        t0 = time.perf_counter()
        bpy.ops.mesh.ant_landscape_refresh()
        refresh.append(time.perf_counter() - t0)
    return min(times), min(refresh)


def bench_live(quick: bool, ant_root: str | None = None) -> list[dict]:
    """Live preview (issue 28 item 5): one setting changed on a built 256² island.

    A terrain change goes through ``api.update_island`` (heightmap and the steps that
    read it), a scatter or sea change likewise (their steps only); a look change is the
    property's own update callback (``api.LIVE_APPLIERS``), then a depsgraph update.
    Best of N, each call a new value. Reference: A.N.T. Landscape's refresh in the same
    process (:func:`_ant_times`), when ``ant_landscape`` is found.
    """
    import bpy

    import chance_island_addon
    from chance_island_addon import api
    from chance_island_addon.ui import props

    if not hasattr(bpy.types.Scene, "chance_island"):
        chance_island_addon.register()
    repeat = 3 if quick else 5
    size = 256
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    props.write_params(scene, props.read_params(scene).replace("terrain", size=size))
    base = props.read_params(scene)
    api.generate_island(scene, base)

    def rebuild_row(work: str, part: str, field: str, values: list) -> dict:
        stages: set[str] = set()
        times = []
        for value in values[:repeat]:
            params = base.replace(part, **{field: value})
            kept = api.last_build(scene)[1]
            t0 = time.perf_counter()
            report = api.update_island(scene, params)
            times.append(time.perf_counter() - t0)
            stages = set(report.timings) - {"mesh"}
            if report.maps is kept:  # the heightmap given, not recomputed
                stages.discard("heightmap")
        api.update_island(scene, base)
        return {
            "work": work,
            "size": size,
            "seconds": min(times),
            "note": f"{field}: " + ", ".join(sorted(stages)),
        }

    def look_row(work: str, part: str, field: str, values: list) -> dict:
        group = getattr(scene.chance_island, part)
        times, evaluated = [], []
        for value in values[:repeat]:
            t0 = time.perf_counter()
            setattr(group, field, value)
            times.append(time.perf_counter() - t0)
            bpy.context.view_layer.update()
            evaluated.append(time.perf_counter() - t0)
        return {
            "work": work,
            "size": size,
            "seconds": min(times),
            "note": f"{field}; with the depsgraph update {min(evaluated):.3f} s",
        }

    rows = [
        rebuild_row(
            "live terrain change", "terrain", "height_scale", [100.0, 110.0, 130.0, 140.0, 150.0]
        ),
        rebuild_row("live terrain seed change", "terrain", "seed", [2, 3, 4, 5, 6]),
        rebuild_row("live scatter change", "scatter", "density", [0.5, 0.6, 0.7, 0.8, 0.9]),
        rebuild_row("live sea change", "water", "resolution", [256, 320, 448, 256, 320]),
    ]
    scene.chance_island.effects.bloom = True
    rows += [
        look_row("live time of day", "sky", "time_of_day", [8.0, 9.5, 11.0, 14.0, 17.0]),
        look_row("live effect value", "effects", "bloom_strength", [0.5, 0.7, 0.9, 1.1, 1.3]),
    ]
    ant = _load_ant(ant_root)
    if ant is None:
        for row in rows:
            row["note"] += " (A.N.T. not found: --ant PATH)"
        return rows
    bpy.ops.wm.read_homefile(use_empty=True)
    add, refresh = _ant_times(size, repeat)
    for row in rows:
        # A.N.T. has no parts: each of its changes re-executes the whole operator.
        row["reference"] = "A.N.T. landscape_add"
        row["reference_seconds"] = add
        row["note"] += f"; A.N.T. add {add:.3f} s, its Refresh {refresh:.3f} s"
    return rows


TARGETS = {
    ("heightmap", 1024): 0.5,
    ("heightmap", 4096): 8.0,
    ("terrain mesh cold", 1024): 0.25,
    ("terrain mesh regenerate", 1024): 0.03,
    ("whole scene build", None): 3.0,
    ("live terrain change", 256): 0.15,
    ("live terrain seed change", 256): 0.15,
    ("live time of day", 256): 0.03,
    ("live effect value", 256): 0.03,
}


def main(argv: list[str]) -> int:
    """Run the benchmark and print a table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--quick", action="store_true", help="small sizes only (a smoke run)")
    parser.add_argument(
        "--only",
        choices=("scatter", "process", "relief", "erosion", "sea", "live"),
        help="only these rows: scatter = scene build, scatter build, culled/unculled render; "
        "process = the whole 1024² island process against the grid process; relief = the "
        "heightmap against primitive_grid_add and 4096² against 1024²; erosion = one "
        "rerouted erosion step beside fastscapelib's at 256²-2048²; sea = the sea's wave "
        "models per frame, scene build and default render (beside --base); live = one "
        "setting changed on a built 256² island (terrain, scatter, sea, time of day, an "
        "effect) beside A.N.T. Landscape's refresh (--ant)",
    )
    parser.add_argument(
        "--ant",
        metavar="PATH",
        help=f"folder holding A.N.T. Landscape's ant_landscape/ (default {ANT_DEFAULT} or "
        "$CHANCE_ISLAND_ANT); the live rows' reference",
    )
    parser.add_argument(
        "--base",
        metavar="PATH",
        help="with --only sea: another checkout of the add-on (e.g. `git archive` of the "
        "commit before a change) whose scene build and default render run beside ours",
    )
    args = parser.parse_args(argv)
    hm_sizes = [256, 512] if args.quick else [256, 512, 1024, 2048, 4096]
    mesh_sizes = [256, 512] if args.quick else [256, 512, 1024, 2048]

    if args.only == "scatter":
        rows = [bench_scene(), bench_scatter(), *bench_culling(args.quick)]
    elif args.only == "process":
        rows = bench_island_process(args.quick)
    elif args.only == "relief":
        rows = bench_relief(args.quick)
    elif args.only == "erosion":
        rows = bench_erosion_step([256, 512] if args.quick else [256, 512, 1024, 2048])
    elif args.only == "live":
        rows = bench_live(args.quick, args.ant)
    elif args.only == "sea":
        rows = [*bench_sea_models(args.quick), *bench_build_and_render(args.base, args.quick)]
    else:
        rows = bench_heightmap(hm_sizes)
        peak_size = 512 if args.quick else 4096
        rows.append(bench_peak_memory(peak_size))
        rows.extend(bench_mesh(mesh_sizes))
        rows.append(bench_scene())
        rows.append(bench_scatter())
        rows.extend(bench_culling(args.quick))
        rows.extend(bench_relief(args.quick))
        rows.extend(bench_erosion_step([256, 512] if args.quick else [256, 512, 1024, 2048]))
        rows.extend(bench_frame(args.quick))
        rows.extend(bench_live(args.quick, args.ant))
    for row in rows:
        target = TARGETS.get((row["work"], row["size"]), TARGETS.get((row["work"], None)))
        if target is not None:
            row["target_seconds"] = target
        if "reference_seconds" in row:
            row["speedup"] = row["reference_seconds"] / row["seconds"]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'work':28} {'size':>6} {'time':>10} {'target':>8}  reference (same run)")
    for row in rows:
        target = f"{row['target_seconds']:.2f} s" if "target_seconds" in row else ""
        ref = ""
        if "reference_seconds" in row:
            ref = (
                f"{row['reference']} {row['reference_seconds']:.3f} s "
                f"-> {row['speedup']:.1f}x faster"
            )
        if "peak_bytes" in row:
            ref = (
                f"peak {row['peak_bytes'] / 2**30:.2f} GiB traced, "
                f"RSS +{row['rss_growth_bytes'] / 2**30:.2f} GiB (target 1.5 GB)"
            )
        if "note" in row:
            ref = row["note"]
        print(f"{row['work']:28} {row['size']:>6} {row['seconds']:>8.3f} s {target:>8}  {ref}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
