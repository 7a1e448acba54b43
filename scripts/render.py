"""Build a Chance Island scene from the command line and render it.

Run either way (same flags)::

    blender -b --factory-startup --python-exit-code 1 --python scripts/render.py -- ARGS
    .venv/bin/python scripts/render.py ARGS

Exit codes: 0 done, 2 bad arguments or an output that exists (without --overwrite),
1 a failure while building or rendering.
"""

from __future__ import annotations

import argparse
import gc
import os
import shutil
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from chance_island_addon.core.engines import ENGINES, check_format  # noqa: E402
from chance_island_addon.core.island import PARTS, IslandParams  # noqa: E402
from chance_island_addon.core.params import field_specs  # noqa: E402
from chance_island_addon.core.presets import (  # noqa: E402
    preset_cover_values,
    preset_names,
    preset_values,
)

DEFAULT_OUTPUT = os.path.join("renders", "island.png")
MAX_FRAME = 1048574  # Blender's largest frame number (MAXFRAME)


class CliError(Exception):
    """A problem with the arguments or the outputs: one line, exit code 2."""


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a bad argument in one line and exits with code 2."""

    def error(self, message: str):  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message}\n")


def _flag(part: str, name: str, spec) -> str:
    if spec.cli:
        return f"--{spec.cli}"
    return "--" + (name if part == "terrain" else f"{part}-{name}").replace("_", "-")


def _dest(part: str, name: str) -> str:
    return f"{part}__{name}"


def _preset_name(text: str) -> str:
    """argparse type of --preset: a built-in preset name, any case."""
    for name in preset_names():
        if name.lower() == text.strip().lower():
            return name
    raise argparse.ArgumentTypeError(
        f"unknown preset {text!r} (choose from {', '.join(preset_names())})"
    )


def parse_export_size(text: str | None, source: int) -> int | None:
    """``None`` → None (keep), ``"unity"`` → next 2^n+1 of ``source``, ``"513"`` → 513."""
    from chance_island_addon.core.engines import unity_terrain_size

    if text is None:
        return None
    if text.strip().lower() == "unity":
        try:
            return unity_terrain_size(source)
        except ValueError as err:
            raise CliError(f"--export-size unity: {err} (--export-engine unity)") from None
    try:
        size = int(text)
    except ValueError:
        raise CliError(f"--export-size {text!r}: expected a whole number or 'unity'") from None
    if not 2 <= size <= 16385:
        raise CliError(f"--export-size {text!r}: allowed range is 2..16385")
    return size


def _choice_case(choices: list[str] | None):
    """Accept a choice in any letter case (``--shading phong`` for ``PHONG``)."""

    def convert(text: str) -> str:
        for choice in choices or ():
            if text.lower() == choice.lower():
                return choice
        return text

    return convert


def build_parser() -> argparse.ArgumentParser:
    """The argument parser: fixed flags plus one flag per parameter of every part."""
    parser = OneLineParser(
        prog="render.py",
        description="Build a Chance Island scene and render it (PNG).",
    )
    out = parser.add_argument_group("output")
    out.add_argument(
        "--render-output",
        metavar="PATH",
        default=DEFAULT_OUTPUT,
        help=f"image to write (.png, .jpg or .exr); #### becomes the frame number "
        f"(default {DEFAULT_OUTPUT})",
    )
    out.add_argument(
        "--render-frame",
        metavar="F[..L]",
        default=None,
        help="frame to render, or an inclusive range such as 1..48",
    )
    out.add_argument("--resolution", metavar="WxH", default="960x540", help="default 960x540")
    out.add_argument(
        "--samples", type=int, default=16, metavar="N", help="render samples (default 16)"
    )
    out.add_argument("--save-blend", metavar="PATH", help="save the built scene as a .blend")
    out.add_argument(
        "--export-heightmap",
        metavar="PATH",
        help="write the heightmap; format by extension: .png (16-bit), .r16/.raw (16-bit "
        "little-endian), .exr (32-bit float); the height range goes to PATH.json",
    )
    # --- engine exports and presets (issue 6): flags that map to no single parameter ---
    out.add_argument(
        "--export-splat",
        metavar="PATH",
        help="write the splat map: RGBA PNG of sand, grass, rock and snow weights",
    )
    out.add_argument(
        "--export-engine",
        metavar="NAME",
        type=str.lower,
        choices=ENGINES,
        help="shape the heightmap export for an engine: unity (RAW, 33..4097 a side, larger "
        "maps split into <name>_<x>_<z> tiles), unreal (its landscape sizes, PNG or RAW), "
        "godot (half-float EXR or RAW); the sidecar says what to enter in its importer",
    )
    out.add_argument(
        "--export-size",
        metavar="N|unity",
        help="samples per side of the exported maps: a number, or 'unity' for the next "
        "2^n+1 (default: the heightmap size)",
    )
    parser.add_argument(
        "--preset",
        metavar="NAME",
        type=_preset_name,
        help=f"terrain preset, applied before the other flags: {', '.join(preset_names())}",
    )
    out.add_argument("--overwrite", action="store_true", help="replace existing output files")
    out.add_argument("--no-render", action="store_true", help="build, save and export only")

    add_effects_flags(parser)
    for part, cls in PARTS.items():
        group = parser.add_argument_group(f"{part} parameters")
        for f, spec in field_specs(cls):
            kwargs = {"dest": _dest(part, f.name), "default": None}
            default = f.default
            rng = ""
            if spec.minimum is not None or spec.maximum is not None:
                rng = f", {spec.minimum:g}..{spec.maximum:g}"
            help_text = f"{spec.description} (default {default!r}{rng})"
            if isinstance(default, bool):
                group.add_argument(
                    _flag(part, f.name, spec),
                    action=argparse.BooleanOptionalAction,
                    help=help_text,
                    **kwargs,
                )
                continue
            if isinstance(default, str):
                choices = [c[0] for c in spec.choices] or None
                if spec.subtype == "FILE_PATH":
                    kwargs["metavar"] = "PATH"
                group.add_argument(
                    _flag(part, f.name, spec),
                    type=_choice_case(choices),
                    choices=choices,
                    help=help_text,
                    **kwargs,
                )
                continue
            group.add_argument(
                _flag(part, f.name, spec),
                type=type(default),
                metavar="N",
                help=help_text,
                **kwargs,
            )
    return parser


def parse_frames(text: str | None) -> list[int] | None:
    """``"7"`` → [7]; ``"1..48"`` → [1, …, 48]; None → None (the scene's current frame)."""
    if text is None:
        return None
    try:
        if ".." in text:
            first, last = (int(x) for x in text.split("..", 1))
        else:
            first = last = int(text)
    except ValueError:
        raise CliError(f"--render-frame {text!r}: expected F or F..L with whole numbers") from None
    if first < 0 or last < first or last > MAX_FRAME:
        raise CliError(f"--render-frame {text!r}: need 0 <= F <= L <= {MAX_FRAME}")
    return list(range(first, last + 1))


def parse_resolution(text: str) -> tuple[int, int]:
    """``"960x540"`` → (960, 540), each side 4..16384."""
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise CliError(f"--resolution {text!r}: expected WxH, e.g. 960x540") from None
    if not (4 <= w <= 16384 and 4 <= h <= 16384):
        raise CliError(f"--resolution {text!r}: each side must be 4..16384 pixels")
    return w, h


def island_params(args: argparse.Namespace) -> IslandParams:
    """Parameters from the flags; unset flags keep their defaults. Raises CliError."""
    values = {}
    for part, cls in PARTS.items():
        values[part] = {}
        if part == "terrain" and getattr(args, "preset", None):
            values[part].update(preset_values(args.preset))
        if part == "cover" and getattr(args, "preset", None):
            values[part].update(preset_cover_values(args.preset))
        for f, _ in field_specs(cls):
            value = getattr(args, _dest(part, f.name))
            if value is not None:
                values[part][f.name] = value
    try:
        apply_effects_list(args, values)
        return IslandParams.from_values(values)
    except ValueError as err:
        # Name the flag the user typed ("--camera-lens: CameraParams.lens = 7.0: ...").
        text = str(err)
        for part, cls in PARTS.items():
            for f, spec in field_specs(cls):
                if text.startswith(f"{cls.__name__}.{f.name} = "):
                    text = f"{_flag(part, f.name, spec)}: {text}"
        raise CliError(text) from None


def frame_path(pattern: str, frame: int, many: bool) -> str:
    """Output path of ``frame``: #### → zero-padded frame; several frames need a number."""
    if "#" in pattern:
        width = pattern.count("#")
        start = pattern.index("#")
        return pattern[:start] + str(frame).zfill(width) + pattern[start + width :]
    if many:
        root, ext = os.path.splitext(pattern)
        return f"{root}_{frame:04d}{ext or '.png'}"
    return pattern


def check_writable(path: str, overwrite: bool, flag: str = "output") -> str:
    """Absolute path if it may be written; CliError when it exists or its folder cannot hold it.

    ``flag`` names the option in the messages (e.g. ``--save-blend``).
    """
    if not path or not path.strip():
        raise CliError(f"{flag}: empty path, expected a file path")
    path = os.path.abspath(path)
    if os.path.isdir(path):
        raise CliError(f"{flag}: {path} is a folder, expected a file path")
    if os.path.exists(path) and not overwrite:
        raise CliError(f"{flag}: {path} exists (pass --overwrite to replace it)")
    folder = os.path.dirname(path)
    probe = folder
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise CliError(f"{flag}: cannot write {path}: {probe} is not a writable folder")
    # Write a file there, as the output will be: os.access answers yes to root for any
    # folder (/proc, a read-only mount), and the failure would only show after the build
    # and the render.
    try:
        fd, tmp = tempfile.mkstemp(prefix=".chance_island_probe_", dir=probe)
    except OSError as err:
        reason = err.strerror or str(err)
        raise CliError(
            f"{flag}: cannot write {path}: {probe} is not a writable folder ({reason})"
        ) from None
    os.close(fd)
    os.remove(tmp)
    return path


def configure_render(scene, params: IslandParams, samples: int, resolution: tuple[int, int]):
    """Engine (``--engine``, ``auto`` by default), samples and resolution for the render.

    Returns
    -------
    EngineChoice
        The engine used and why (``auto``: EEVEE on a GPU, Cycles without one).
    """

    from chance_island_addon.scene.render_engine import apply_render

    choice = apply_render(scene, params.render)
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.use_file_extension = False
    # Farm-friendly files: no wall-clock or machine metadata, so a frame's bytes depend
    # only on the scene (the same on every worker).
    for flag in ("date", "time", "render_time", "memory", "hostname"):
        setattr(scene.render, f"use_stamp_{flag}", False)
    if choice.name == "eevee":
        scene.eevee.taa_render_samples = samples
        # Anisotropic texture filtering is pathologically slow on software OpenGL (Mesa
        # llvmpipe, what headless render machines usually have): a 160x90 frame of the
        # island took minutes with it, seconds without. A preference in 5.0, also a scene
        # setting from 5.2 on (compat knows where).
        from chance_island_addon import compat

        compat.set_anisotropic_filtering(scene, "FILTER_0")
    else:
        scene.cycles.samples = samples
    return choice


IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".exr": "OPEN_EXR"}
"""Output formats by the extension of --render-output (anything else: PNG)."""


def set_image_format(scene, path: str) -> None:
    """PNG, JPEG (quality 80: small files for documentation) or EXR, from ``path``."""
    settings = scene.render.image_settings
    settings.file_format = IMAGE_FORMATS.get(os.path.splitext(path)[1].lower(), "PNG")
    if settings.file_format == "JPEG":
        settings.color_mode = "RGB"
        settings.quality = 80


def render_frame(bpy, scene, frame: int, path: str) -> None:
    """Render one frame to ``path`` through a temporary file, so failures leave nothing."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = f"{path}.partial{os.path.splitext(path)[1] or '.png'}"
    set_image_format(scene, path)
    scene.frame_set(frame)
    scene.render.filepath = tmp
    try:
        bpy.ops.render.render(write_still=True, scene=scene.name)
        if not os.path.exists(tmp):
            raise RuntimeError(f"Blender wrote no image for frame {frame}")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


# ---------------------------------------------------------------------------------------
# Post effects: flags that do not map onto one parameter, and the motion trail's frames.
# --effects bloom,sepia sets every effect toggle at once (unlisted ones off; "none" turns
# all off); a single toggle flag such as --no-effects-bloom given as well still wins.
# The trail blends earlier rendered frames: each run starts with an empty history, a
# range is rendered in order, and a single still first renders its trail_length - 1
# earlier frames into the history (not to the output), so the still shows a full trail.


def add_effects_flags(parser: argparse.ArgumentParser) -> None:
    """The ``--effects`` flag."""
    from chance_island_addon.core.post import EFFECT_TOGGLES

    parser.add_argument_group("effects").add_argument(
        "--effects",
        metavar="LIST",
        default=None,
        help=f"comma-separated effects to turn on ({', '.join(EFFECT_TOGGLES)}), or none",
    )


def apply_effects_list(args: argparse.Namespace, values: dict) -> None:
    """Turn ``--effects`` into the effect toggles (ValueError for an unknown name)."""
    if args.effects is None:
        return
    from chance_island_addon.core.post import parse_effects_list

    for name, on in parse_effects_list(args.effects).items():
        if getattr(args, _dest("effects", name)) is None:
            values["effects"][name] = on


def trail_preroll(params: IslandParams, frames: list[int | None]) -> list[int]:
    """Frames to render into the trail history before a single still (else none)."""
    effects = params.effects
    if effects.motion_blur != "trail" or len(frames) != 1:
        return []
    return [f for f in range(frames[0] - effects.trail_length + 1, frames[0]) if f >= 0]


def render_trail_preroll(bpy, scene, params: IslandParams, frame: int, folder: str) -> None:
    """Render the still's earlier frames so its trail has a history (files discarded)."""
    from chance_island_addon import api

    for f in trail_preroll(params, [frame]):
        scene.frame_set(f)
        api.prepare_frame(scene)
        render_frame(bpy, scene, f, os.path.join(folder, f"preroll_{f:04d}.png"))
        print(f"render.py: trail history frame {f}")


# ---------------------------------------------------------------------------------------


def main(argv: list[str]) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    maps = None
    try:
        params = island_params(args)
        if params.heightmap.file:
            params, maps = imported_island(params)
        resolution = parse_resolution(args.resolution)
        if args.samples < 1 or args.samples > 4096:
            raise CliError(f"--samples {args.samples}: allowed range is 1..4096")
        frames = parse_frames(args.render_frame)
        outputs = []
        if not args.no_render:
            many = frames is not None and len(frames) > 1
            for frame in frames or [None]:
                path = frame_path(args.render_output, frame or 1, many)
                outputs.append((frame, check_writable(path, args.overwrite, "--render-output")))
        blend = None
        if args.save_blend is not None:
            blend = check_writable(args.save_blend, args.overwrite, "--save-blend")
        heightmap = None
        if args.export_heightmap is not None:
            heightmap = check_writable(args.export_heightmap, args.overwrite, "--export-heightmap")
        exports = check_exports(args, params, heightmap)
    except CliError as err:
        print(f"render.py: error: {err}", file=sys.stderr)
        return 2

    try:
        return _run(args, params, resolution, outputs, blend, heightmap, exports, maps)
    except (ValueError, MemoryError) as err:
        print(f"render.py: error: {err}", file=sys.stderr)
        return 2
    except Exception as err:  # a build or render failure: clear message, non-zero exit
        print(f"render.py: failed: {type(err).__name__}: {err}", file=sys.stderr)
        return 1


def imported_island(params: IslandParams):
    """Settings and terrain maps of ``--heightmap-file`` (read here, before any build).

    The terrain's size and extent become the file's, so the export flags are checked
    against them; CliError when the file cannot be dressed.
    """
    from chance_island_addon.heightmap_io import imported_island as read

    try:
        return read(params)
    except (ValueError, ImportError) as err:
        raise CliError(f"--heightmap-file: {err}") from None


def check_exports(args, params: IslandParams, heightmap: str | None) -> dict:
    """Validate the export flags before anything is built; CliError on a problem."""
    from chance_island_addon.core.export import heightmap_format, sidecar_path

    out: dict = {"size": parse_export_size(args.export_size, params.terrain.size)}
    engine = getattr(args, "export_engine", None)
    if engine and not heightmap:
        raise CliError(f"--export-engine {engine}: give the heightmap's --export-heightmap PATH")
    if heightmap:
        try:
            out["format"] = heightmap_format(heightmap)
        except ValueError as err:
            raise CliError(f"--export-heightmap: {err}") from None
        try:
            check_format(engine, out["format"])
        except ValueError as err:
            raise CliError(f"--export-engine {engine}: {err}") from None
        out["engine"] = engine
        out["sidecar"] = check_writable(
            sidecar_path(heightmap), args.overwrite, "--export-heightmap (sidecar)"
        )
    if args.export_splat is not None:
        out["splat"] = check_writable(args.export_splat, args.overwrite, "--export-splat")
        if not args.export_splat.lower().endswith(".png"):
            raise CliError(f"--export-splat {args.export_splat!r}: the splat map is a .png")
    return out


WORKER_PRODUCTS = ("maps", "sea", "waters", "scatter")
"""What the worker process sends, in this order: the heightmap, the sea grid's maps, the
rivers and land cover, the scatter points (each numpy only; the sea and the scatter only
when that part is on)."""

ARENA_BYTES = (64, 48)
"""Shared memory reserved for the worker's arrays: bytes per heightmap cell (the maps 28,
the rivers and land cover 31 with the snow, the scatter points up to 4) and per sea-grid
vertex (40)."""


def _arena(params: IslandParams):
    """Anonymous shared memory for the worker's arrays, mapped before it forks (or None).

    Only reserved: pages are made as the worker writes them. Where it cannot be mapped
    (no ``fork``, a strict overcommit policy) the arrays go through the pipe instead, as
    does any array that would not fit.
    """
    import mmap

    if not hasattr(mmap, "MAP_SHARED"):
        return None
    per_cell, per_vertex = ARENA_BYTES
    nbytes = (
        per_cell * params.terrain.size**2 + per_vertex * params.water.resolution**2 + (16 << 20)
    )
    try:
        return mmap.mmap(-1, nbytes, flags=mmap.MAP_SHARED | getattr(mmap, "MAP_NORESERVE", 0))
    except (OSError, ValueError, OverflowError):
        return None


class _WorkerChannel:
    """The worker's side: each result's pickle on the pipe, its arrays in the arena.

    The arrays are copied once, into shared memory the parent maps too, and the parent
    reads them there (:func:`_receive`): never through the pipe, which both processes
    copied (60 MB at 1024^2) while the parent waited. An array that does not fit goes
    through the pipe after the pickle.
    """

    def __init__(self, conn, arena) -> None:
        self.conn, self.arena, self.offset = conn, arena, 0

    def send(self, kind: str, value, seconds: float) -> None:
        """Send ``value`` (a result named ``kind``, computed in ``seconds``)."""
        import pickle

        buffers: list = []
        data = pickle.dumps(value, protocol=5, buffer_callback=buffers.append)
        places, piped = [], []
        for buffer in buffers:
            raw = buffer.raw()
            start = -(-self.offset // 64) * 64  # cache-line aligned
            if self.arena is not None and start + raw.nbytes <= len(self.arena):
                self.arena[start : start + raw.nbytes] = raw
                self.offset = start + raw.nbytes
                places.append((start, raw.nbytes))
            else:
                places.append((-1, raw.nbytes))
                piped.append(raw)
        self.conn.send((kind, (data, places), seconds))
        for raw in piped:
            self.conn.send_bytes(raw)


def _receive(conn, arena):
    """``(kind, value, seconds)`` of the next :meth:`_WorkerChannel.send` on ``conn``
    (or of an error, or the end); arrays from ``arena`` are views of it, never copies."""
    import pickle

    import numpy as np

    kind, value, seconds = conn.recv()
    if kind in ("error", "end"):
        return kind, value, seconds
    data, places = value
    buffers = []
    view = memoryview(arena) if arena is not None else None
    for start, size in places:
        if start >= 0:
            buffers.append(view[start : start + size])
        else:  # through the pipe: read into memory numpy owns
            buffer = np.empty(size, np.uint8)
            conn.recv_bytes_into(buffer)
            buffers.append(buffer)
    return kind, pickle.loads(data, buffers=buffers), seconds


def _heightmap_worker(params, conn, arena) -> None:
    """Worker process: compute the heightmap of ``params`` (an IslandParams) and send it
    back on ``conn``, then what else of the island is numpy only, in the order the island
    needs it (:data:`WORKER_PRODUCTS`): it overlaps Blender's start-up and the island's
    steps in the parent process.
    """
    channel = _WorkerChannel(conn, arena)
    stage = "maps"
    try:
        from chance_island_addon.core import water
        from chance_island_addon.core.landcover import cover_layers, waters_and_cover
        from chance_island_addon.core.scatter import scatter_points
        from chance_island_addon.core.terrain import generate_terrain

        t0 = time.perf_counter()
        maps = generate_terrain(params.terrain)
        channel.send(stage, maps, time.perf_counter() - t0)
        if params.water.enabled:
            stage, t0 = "sea", time.perf_counter()
            grid = water.sea_grid(
                maps.heights, maps.coast_distance, maps.params.extent, params.water
            )
            channel.send(stage, grid, time.perf_counter() - t0)
        stage, t0 = "waters", time.perf_counter()
        waters = waters_and_cover(maps, params.rivers, params.cover)
        channel.send(stage, waters, time.perf_counter() - t0)
        if params.scatter.enabled:
            stage, t0 = "scatter", time.perf_counter()
            points = scatter_points(
                maps,
                params.scatter,
                params.terrain.seed,
                params.terrain.beach_width,
                cover=cover_layers(*waters),
            )
            channel.send(stage, points, time.perf_counter() - t0)
        conn.send(("end", None, 0.0))
    except BaseException as err:  # handed to the parent
        conn.send(("error", (stage, err), 0.0))
    finally:
        conn.close()


class HeightmapWorker:
    """The parent's side of the worker process: its results, taken by name.

    Parameters
    ----------
    process:
        The worker (``multiprocessing.Process``).
    conn:
        The pipe's reading end.
    arena:
        The shared memory its arrays are in (None: all through the pipe).
    """

    def __init__(self, process, conn, arena) -> None:
        self.process, self.conn, self.arena = process, conn, arena
        self._results: dict[str, tuple] = {}
        self._open = True

    def take(self, kind: str):
        """The worker's result ``kind`` (one of :data:`WORKER_PRODUCTS`): ``(value, seconds)``.

        Reads on until it comes; None when it never does (the worker skipped it, failed
        or died: the island computes it itself). An error of the heightmap itself (bad
        settings, too large for the memory) is raised here as in this process.
        """
        while kind not in self._results and self._open:
            try:
                got, value, seconds = _receive(self.conn, self.arena)
            except (EOFError, OSError) as err:
                print(f"render.py: the heightmap worker failed ({err!r}); computing the rest here")
                self._close()
                break
            if got == "end":
                self._close()
            elif got == "error":
                self._close()
                stage, err = value
                if stage == "maps":
                    raise err
                print(f"render.py: the heightmap worker failed at its {stage} ({err!r})")
            else:
                self._results[got] = (value, seconds)
        return self._results.pop(kind, None)

    def _close(self) -> None:
        self._open = False
        self.conn.close()
        self.process.join()

    def stop(self) -> None:
        """End the worker when the build no longer needs it (it failed, or is done)."""
        if self.process.is_alive():
            self.process.terminate()


def start_heightmap_worker(params) -> HeightmapWorker | None:
    """Start computing the heightmap in a worker process, to overlap Blender's start-up.

    ``import bpy`` takes most of a second on one core; the heightmap (numpy, no bpy)
    takes about as long at 1024² and can use another core meanwhile. Inside the
    ``blender`` binary (bpy is already up), with ``CHANCE_ISLAND_HEIGHTMAP_WORKER=0``, or
    where no worker process can start, there is nothing to overlap: None, and the island
    computes its heightmap itself as before.
    """
    if "bpy" in sys.modules or os.environ.get("CHANCE_ISLAND_HEIGHTMAP_WORKER") == "0":
        return None
    import multiprocessing

    # fork on Linux: the worker starts at once with numpy and the core already imported
    # (it runs numpy only: no BLAS, no bpy, no threads of its own), and shares the arena.
    # spawn elsewhere (everything through the pipe).
    fork = sys.platform.startswith("linux")
    arena = _arena(params) if fork else None
    sys.stdout.flush()  # a forked worker must not print our buffered lines a second time
    sys.stderr.flush()
    try:
        context = multiprocessing.get_context("fork" if fork else "spawn")
        parent, child = context.Pipe(duplex=False)
        process = context.Process(
            target=_heightmap_worker,
            args=(params, child, arena),
            name="ci-heightmap",
            daemon=True,
        )
        process.start()
        child.close()
        return HeightmapWorker(process, parent, arena)
    except (OSError, RuntimeError, ValueError, AttributeError, TypeError) as err:
        print(f"render.py: no heightmap worker ({err}); computing it in this process")
        return None


def empty_factory_file(bpy) -> None:
    """Start from an empty file with Blender's factory settings.

    pip's ``bpy`` starts with them already (``bpy.app.factory_startup``) and this script
    changes no preference before: only the file needs emptying (0.01 s, against 0.05 s
    for resetting preferences that are the factory ones; the saved island is the same).
    Inside the ``blender`` binary the user's preferences are loaded, and are reset so
    every machine builds the same island.
    """
    if bpy.app.factory_startup:
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    else:
        bpy.ops.wm.read_factory_settings(use_empty=True)


def _run(
    args, params: IslandParams, resolution, outputs, blend, heightmap, exports=None, maps=None
) -> int:
    # Blender's start-up and the build make hundreds of thousands of Python objects and
    # leave almost no reference cycles: the cyclic collector's passes over them cost about
    # 0.05 s of CPU at 1024² for nothing. Off until the renders start.
    gc.disable()
    try:
        return _build_and_render(
            args, params, resolution, outputs, blend, heightmap, exports, maps
        )
    finally:
        gc.enable()


def _build_and_render(
    args, params, resolution, outputs, blend, heightmap, exports, maps=None
) -> int:
    # An imported heightmap (``maps``) is read already: no worker to overlap it.
    worker = start_heightmap_worker(params) if maps is None else None
    import bpy

    import chance_island_addon
    from chance_island_addon import api, compat
    from chance_island_addon.core.export import export_splat_file
    from chance_island_addon.engine_export import export_heightmap, export_splat_layers
    from chance_island_addon.scene.render_engine import gpu_probe
    from chance_island_addon.ui import props

    t_start = time.perf_counter()
    empty_factory_file(bpy)
    if not hasattr(bpy.types.Scene, "chance_island"):
        chance_island_addon.register()
    scene = bpy.context.scene
    choice = configure_render(scene, params, args.samples, resolution)
    print(f"render.py: engine {choice.label}")
    props.write_params(scene, params)
    history = tempfile.mkdtemp(prefix="ci_trail_")
    scene["ci_trail_dir"] = history  # a fresh trail history for this run

    computed: dict[str, float] = {}
    maps_source = maps
    if worker is not None:
        # The terrain's grid needs no heightmap: built while the worker still computes it,
        # and so are the island's parts that need none (api.PREPARE_STEPS); the worker's
        # other results are handed to the steps that use them, which wait for each when
        # they need it (or compute it when it never comes).
        from chance_island_addon.scene import rivers, scatter, terrain_mesh, water

        terrain_mesh.prepare_grid(params.terrain.size)

        def taken(kind: str, label: str):
            def source():
                result = worker.take(kind)
                if result is None:
                    return None
                computed[label] = result[1]
                return result[0]

            return source

        def maps_source():
            maps = taken("maps", "heightmap")()
            if maps is not None:
                rivers.prime(maps, params, taken("waters", "rivers and land cover"))
                water.prime(maps, params.water, taken("sea", "sea grid"))
                scatter.prime(maps, params, taken("scatter", "scatter points"))
            return maps

    try:
        report = api.generate_island(scene, params, maps=maps_source)
    finally:
        if worker is not None:
            worker.stop()  # everything taken, or the build failed before it took it all
    api.apply_look(scene)
    terrain = params.terrain
    print(
        f"render.py: seed {terrain.seed}, size {terrain.size}x{terrain.size}, "
        f"land {report.land_fraction:.1%}"
    )
    waited = None
    if "heightmap" in computed:
        waited = report.timings["heightmap"]
        report.timings["heightmap"] = computed["heightmap"]
    for stage, seconds in report.timings.items():
        where = ""
        if waited is not None and stage == "heightmap":
            where = f" (worker process, while Blender started; waited for it {waited:.3f} s)"
            others = [f"{k} {v:.3f} s" for k, v in computed.items() if k != "heightmap"]
            if others:
                where += f"; its {', '.join(others)}"
        print(f"render.py: {stage}: {seconds:.3f} s{where}")

    exports = exports or {}
    # --- frustum culling for the frames actually rendered (hierarchy issue) ---------
    # generate_island culled for the scene's whole frame range (what a saved .blend
    # plays); rendering only some frames lets culling skip more.
    if outputs:
        rendered = [scene.frame_current if frame is None else frame for frame, _ in outputs]
        print(f"render.py: {api.cull_for_frames(scene, rendered).summary()}")
    elif report.culling is not None:
        print(f"render.py: {report.culling.summary()}")
    # --- end of culling block ----------------------------------------------------------

    if heightmap:
        written, info = export_heightmap(
            heightmap,
            report.maps.heights,
            extent=terrain.extent,
            seed=terrain.seed,
            size=exports.get("size"),
            engine=exports.get("engine"),
        )
        lo, hi = info["min_height_m"], info["max_height_m"]
        scale = (
            f"0 = {lo:.3f} m, {info['value_max']} = {hi:.3f} m (linear)"
            if "value_max" in info
            else f"metres as 32-bit float, {lo:.3f}..{hi:.3f} m"
        )
        tiles = f", {len(written) - 1} tiles" if "tiles" in info else ""
        print(
            f"render.py: heightmap {heightmap} ({info['format']}, "
            f"{info['width']}x{info['height']}{tiles}, {scale}; range in {heightmap}.json)"
        )
    if exports.get("splat"):
        from chance_island_addon.scene import rivers

        maps = report.maps
        weights = export_splat_file(
            exports["splat"],
            maps.heights,
            maps.slope,
            exports.get("size"),
            coast_distance=maps.coast_distance,
            beach_width=maps.params.beach_width,
            rock_cover=rivers.waters(maps, params)[1].rock,  # the material's rock
            snow_cover=rivers.waters(maps, params)[1].snow,  # and snow
        )
        layers = export_splat_layers(exports["splat"], weights)
        print(
            f"render.py: splat map {exports['splat']} (RGBA = sand, grass, rock, snow; "
            f"each also alone: {', '.join(os.path.basename(f) for f in layers)})"
        )
    if blend:
        os.makedirs(os.path.dirname(blend), exist_ok=True)
        # A file never saved has no relative paths to remap; the remap would still tag
        # every datablock with a path, and the save then evaluates the sea once more.
        remap = bool(bpy.data.filepath)
        bpy.ops.wm.save_as_mainfile(
            filepath=blend, check_existing=False, copy=True, relative_remap=remap
        )
        print(f"render.py: saved {blend}")
    if outputs and gpu_probe()[0] is None:
        # No GPU here: the compositor runs on the CPU in any case; asking for a GPU context
        # first only prints three "EGL Error (0x3009)" lines (the saved .blend keeps the
        # GPU compositor, for a machine that has one).
        compat.set_compositor_device(scene, "CPU")
    # Renders may run long: the collector is back for them, without a first pass over
    # everything made so far (it lives as long as the scene: frozen, never scanned).
    gc.freeze()
    gc.enable()
    if outputs:
        first = scene.frame_current if outputs[0][0] is None else outputs[0][0]
        if len(outputs) == 1:
            render_trail_preroll(bpy, scene, params, first, history)
    for frame, path in outputs:
        t0 = time.perf_counter()
        frame = scene.frame_current if frame is None else frame
        scene.frame_set(frame)
        api.prepare_frame(scene)
        render_frame(bpy, scene, frame, path)
        print(
            f"render.py: rendered {path} ({choice.name}, {resolution[0]}x{resolution[1]}, "
            f"{args.samples} samples) in {time.perf_counter() - t0:.1f} s"
        )
    shutil.rmtree(history, ignore_errors=True)
    print(f"render.py: total {time.perf_counter() - t_start:.1f} s")
    return 0


def cli_args(argv: list[str]) -> list[str]:
    """The script's own arguments: after ``--`` when present.

    Inside the ``blender`` binary ``bpy`` is already imported and ``sys.argv`` holds
    Blender's own arguments, so without ``--`` none of them are ours.
    """
    if "--" in argv:
        return argv[argv.index("--") + 1 :]
    if "bpy" in sys.modules:
        return []
    return argv[1:]


if __name__ == "__main__":
    code = main(cli_args(sys.argv))
    sys.stdout.flush()
    if code:
        sys.exit(code)
