"""The relief figures of the README: measures beside a real DEM, and a hillshade.

Usage::

    .venv/bin/python scripts/relief_figures.py --table
    .venv/bin/python scripts/relief_figures.py --hillshade docs/relief_hillshade.jpg \\
        [--old-root DIR [--old-label TEXT]]
    .venv/bin/python scripts/relief_figures.py --scales docs/relief/scales.jpg [--seed 7]

``--table`` prints, for the default island at 256², 512² and 1024² on a few seeds and for
each preset, the carving measures (valley fraction, channel concavity, contour sinuosity at
30/50/70 %, PSD slope), the relief measures (slopes, coast, depressions) and the facet
measures (upland slope mode, talus share, planar share, median), then the same for
matplotlib's real Jacksboro DEM. ``--scales`` draws one island's hillshade at 256², 512²
and 1024² beside the real DEM's. ``--hillshade`` draws the default island (seed 1,
512², its uplands) lit from the north-west at 45°, heights ×3; with ``--old-root`` (a
checkout of an older version of the add-on) that version's island beside it. matplotlib is
needed (a development dependency, never a runtime one).
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _terrain(root: str):
    """The terrain package of the add-on checked out at ``root`` (fresh import)."""
    for name in [m for m in sys.modules if m.startswith("chance_island_addon")]:
        del sys.modules[name]
    sys.path.insert(0, root)
    try:
        return importlib.import_module("chance_island_addon.core.terrain")
    finally:
        sys.path.remove(root)


def _row(label: str, h, cell: float, land=None, dy: float | None = None) -> str:
    from chance_island_addon.core.terrain.measures import (
        contour_sinuosity,
        measure_carving,
        measure_facets,
        measure_relief,
    )

    c = measure_carving(h, land)
    r = measure_relief(h, cell, dy, land=land)
    f = measure_facets(h, cell, dy, land=land)
    lm = (h > 0) if land is None else land
    sin = "/".join(f"{contour_sinuosity(h, lm, s):.1f}" for s in (0.3, 0.5, 0.7))
    coast = (
        "— | —"
        if math.isnan(r.coast_slope_median)
        else f"{r.coast_slope_median:.1f}° | {100 * r.coast_steep_fraction:.0f} %"
    )
    return (
        f"| {label} | {c.valley_fraction:.2f} | {c.channel_concavity:.2f} | {sin} | "
        f"{c.psd_beta:.2f} | {r.slope_median:.1f}° | {r.slope_p95:.1f}° | {coast} | "
        f"{100 * r.depression_fraction:.2f} % | {float(h.max()):.0f} m | "
        f"{f.slope_mode:.1f}° / {f.talus_share:.2f} / {f.planar_share:.3f} / {f.slope_p50:.1f}° |"
    )


def table() -> None:
    """Print the README's relief table (Markdown)."""
    import numpy as np

    sys.path.insert(0, ROOT)
    from chance_island_addon.core import presets
    from chance_island_addon.core.terrain import TerrainParams, generate_terrain

    print(
        "| terrain | valley fraction | channel concavity | sinuosity 30/50/70 % | PSD β | "
        "slope median | slope p95 | coast median | coast > 35° | in depressions | peak | "
        "upland slope mode / talus share / planar share / median |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for size, seeds in ((256, (1, 7)), (512, (1, 2, 3, 4)), (1024, (1, 2, 3))):
        for seed in seeds:
            m = generate_terrain(TerrainParams(size=size, seed=seed))
            print(_row(f"Default {size}² seed {seed}", m.heights, m.cell_size), flush=True)
    for name in presets.preset_names()[1:]:
        m = generate_terrain(presets.apply_preset(TerrainParams(size=512, seed=1), name))
        print(_row(f"{name} 512² seed 1", m.heights, m.cell_size), flush=True)
    from matplotlib import cbook

    data = np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))
    dem = data["elevation"].astype(np.float32)
    dx = float(data["dx"]) * 111_320.0 * math.cos(math.radians(36.6))
    dy = float(data["dy"]) * 111_320.0
    dem = dem - dem.min() + 1.0
    print(_row("real DEM (Jacksboro fault)", dem, dx, np.ones(dem.shape, dtype=bool), dy))


def _shade(h, cell: float):
    import numpy as np
    from matplotlib.colors import LightSource

    return LightSource(azdeg=315, altdeg=45).hillshade(
        np.maximum(h, 0.0), vert_exag=3, dx=cell, dy=cell
    )


def hillshade(out: str, old_root: str | None, old_label: str) -> None:
    """Write the hillshade figure (JPEG) of the default island's uplands, seed 1, 512²."""
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("Chance Island now (seed 1, 512², default)", ROOT)]
    if old_root:
        panels.insert(0, (old_label, old_root))
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), 6.2))
    axes = [axes] if len(panels) == 1 else list(axes)
    for ax, (title, root) in zip(axes, panels, strict=True):
        t = _terrain(root)
        m = t.generate_terrain(t.TerrainParams(size=512, seed=1))
        # The uplands (above 20 % of the top) and a margin: the faces, valleys and gullies.
        ys, xs = np.nonzero(m.heights > 0.2 * m.heights.max())
        box = (
            slice(max(ys.min() - 8, 0), ys.max() + 9),
            slice(max(xs.min() - 8, 0), xs.max() + 9),
        )
        ax.imshow(_shade(m.heights, m.cell_size)[box], cmap="gray")
        ax.set_title(title)
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=80, pil_kwargs={"quality": 85})
    print(f"wrote {out}")


def scales(out: str, seed: int) -> None:
    """Write hillshades of one island at 256², 512² and 1024² beside the real DEM (JPEG).

    The uplands (land above 20 % of the top, plus a margin) of the default island of
    ``seed``, lit from the north-west at 45°, heights ×3, each titled with its facet
    measures (slope mode, talus share, planar share, median upland slope).
    """
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sys.path.insert(0, ROOT)
    from matplotlib import cbook

    from chance_island_addon.core.terrain import TerrainParams, generate_terrain
    from chance_island_addon.core.terrain.measures import measure_facets

    def title(label: str, f) -> str:
        return (
            f"{label}\nmode {f.slope_mode:.1f}°, talus {f.talus_share:.2f}, "
            f"planar {f.planar_share:.3f}, p50 {f.slope_p50:.1f}°"
        )

    fig, axes = plt.subplots(1, 4, figsize=(24, 6.6))
    for ax, size in zip(axes[:3], (256, 512, 1024), strict=True):
        m = generate_terrain(TerrainParams(size=size, seed=seed))
        ys, xs = np.nonzero(m.heights > 0.2 * m.heights.max())
        pad = size // 64
        box = (
            slice(max(ys.min() - pad, 0), ys.max() + pad + 1),
            slice(max(xs.min() - pad, 0), xs.max() + pad + 1),
        )
        ax.imshow(_shade(m.heights, m.cell_size)[box], cmap="gray")
        f = measure_facets(m.heights, m.cell_size)
        ax.set_title(title(f"seed {seed}, {size}², peak {m.heights.max():.0f} m", f))
        ax.axis("off")
    data = np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))
    dem = data["elevation"].astype(np.float32)
    dx = float(data["dx"]) * 111_320.0 * math.cos(math.radians(36.6))
    dy = float(data["dy"]) * 111_320.0
    from matplotlib.colors import LightSource

    shade = LightSource(azdeg=315, altdeg=45).hillshade(dem, vert_exag=3, dx=dx, dy=dy)
    axes[3].imshow(shade, cmap="gray")
    f = measure_facets(dem, dx, dy, land=np.ones(dem.shape, dtype=bool))
    axes[3].set_title(title("real DEM (Jacksboro, 74-93 m cells)", f))
    axes[3].axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=80, pil_kwargs={"quality": 85})
    print(f"wrote {out}")


def main(argv: list[str]) -> int:
    """Parse the arguments and write the figures asked for."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", action="store_true", help="print the measures table")
    parser.add_argument("--hillshade", metavar="OUT", help="write the hillshade JPEG")
    parser.add_argument("--old-root", help="an older checkout to draw beside this one")
    parser.add_argument(
        "--old-label", default="before", help="the title of the older checkout's panel"
    )
    parser.add_argument(
        "--scales", metavar="OUT", help="write hillshades at 256², 512², 1024² and the real DEM"
    )
    parser.add_argument("--seed", type=int, default=7, help="the island of --scales")
    args = parser.parse_args(argv)
    if args.table:
        table()
    if args.hillshade:
        hillshade(args.hillshade, args.old_root, args.old_label)
    if args.scales:
        scales(args.scales, args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
