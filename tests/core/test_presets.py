"""Terrain presets: valid, complete, and each a measurably different island."""

from __future__ import annotations

import os

import numpy as np
import pytest

from chance_island_addon.core import presets
from chance_island_addon.core.landcover import CoverParams
from chance_island_addon.core.params import field_specs
from chance_island_addon.core.terrain import TerrainParams, generate_terrain

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHIPPED = os.path.join(ROOT, "chance_island_addon", "presets", "terrain")
REQUIRED = ("Default", "Archipelago", "Volcanic", "Atoll", "Alpine")


def regions(mask: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """4-connected labels of ``mask`` and the size of every region (plain BFS)."""
    n, m = mask.shape
    labels = np.zeros(mask.shape, dtype=np.int32)
    sizes: list[int] = []
    for start in zip(*np.nonzero(mask), strict=True):
        if labels[start]:
            continue
        sizes.append(0)
        label = len(sizes)
        labels[start] = label
        stack = [start]
        while stack:
            y, x = stack.pop()
            sizes[-1] += 1
            for yy, xx in ((y + 1, x), (y - 1, x), (y, x + 1), (y, x - 1)):
                if 0 <= yy < n and 0 <= xx < m and mask[yy, xx] and not labels[yy, xx]:
                    labels[yy, xx] = label
                    stack.append((yy, xx))
    return labels, sizes


def island_stats(name: str, seed: int) -> dict[str, float]:
    maps = generate_terrain(presets.apply_preset(TerrainParams(size=128, seed=seed), name))
    land = maps.heights > 0
    _, sizes = regions(land)
    water_labels, water_sizes = regions(~land)
    edge = np.concatenate(
        [water_labels[0], water_labels[-1], water_labels[:, 0], water_labels[:, -1]]
    )
    open_sea = set(edge.tolist())
    lagoon = sum(s for i, s in enumerate(water_sizes, 1) if i not in open_sea)
    return {
        "land": float(land.mean()),
        "landmasses": sum(1 for s in sizes if s >= 8),
        "lagoon": lagoon / land.size,
        "peak": float(maps.heights.max()),
        "mountain": float((maps.mountain > 0.5).mean() / max(land.mean(), 1e-9)),
        "slope_median": float(np.median(maps.slope[land])) if land.any() else 0.0,
        "crests": crest_fraction(maps.heights, maps.heights > 2.0),
    }


def crest_fraction(h: np.ndarray, land: np.ndarray) -> float:
    """Share of land cells higher than both neighbours along x or y: crest lines.

    Ridged relief has crests everywhere; one smooth cone or pyramid has a few.
    """
    crest = np.zeros_like(h, dtype=bool)
    crest[1:-1, :] |= (h[1:-1] > h[:-2]) & (h[1:-1] > h[2:])
    crest[:, 1:-1] |= (h[:, 1:-1] > h[:, :-2]) & (h[:, 1:-1] > h[:, 2:])
    return float(crest[land].mean()) if land.any() else 0.0


@pytest.fixture(scope="module")
def stats():
    return {name: [island_stats(name, seed) for seed in (1, 2, 3)] for name in REQUIRED}


def mean(stats, name, key):
    return float(np.mean([s[key] for s in stats[name]]))


def test_required_presets_exist_and_are_valid():
    assert all(name in presets.preset_names() for name in REQUIRED)
    for name in presets.preset_names():
        params = presets.apply_preset(TerrainParams(seed=77, size=64), name)
        assert (params.seed, params.size) == (77, 64)  # a preset never changes these


def test_preset_values_cover_every_field_but_seed_and_size():
    names = {f.name for f, _ in field_specs(TerrainParams)} - set(presets.KEPT_FIELDS)
    for name in presets.preset_names():
        assert set(presets.preset_values(name)) == names
    # Applying a preset resets what it does not name, whatever was set before.
    tweaked = TerrainParams(land_seeds=60, smooth_passes=9)
    assert presets.apply_preset(tweaked, "Default") == TerrainParams()


def test_preset_lookup_is_case_insensitive_and_unknown_is_clear():
    assert presets.preset_values("atoll") == presets.preset_values("Atoll")
    with pytest.raises(ValueError, match="unknown preset 'Lava'.*Archipelago"):
        presets.preset_values("Lava")


def test_archipelago_has_many_landmasses(stats):
    # The 128² maps here come from the 256² relief level: an islet or two may split off.
    assert mean(stats, "Default", "landmasses") <= 2.0
    assert min(s["landmasses"] for s in stats["Archipelago"]) >= 4


def test_atoll_rings_a_lagoon(stats):
    assert mean(stats, "Default", "lagoon") < 0.01
    assert min(s["lagoon"] for s in stats["Atoll"]) > 0.05
    assert mean(stats, "Atoll", "peak") < 0.5 * mean(stats, "Default", "peak")


def test_volcanic_is_small_and_tall(stats):
    assert mean(stats, "Volcanic", "land") < 0.5 * mean(stats, "Default", "land")

    # Tall for its size: the peak over the island's radius (sqrt of its area), as the
    # talus angle bounds how high a small island can rise.
    def tallness(name):
        return float(np.mean([s["peak"] / np.sqrt(s["land"]) for s in stats[name]]))

    # Both are bounded by the talus angle now (the Default's ranges are carved to it
    # too), so the cone is taller for its size by a smaller factor than the old tents.
    assert tallness("Volcanic") > 1.2 * tallness("Default")


def test_alpine_is_mountainous(stats):
    assert mean(stats, "Alpine", "mountain") > 2.0 * mean(stats, "Default", "mountain")
    # Peaks are bounded by the island's size and the talus angle, not by height_scale, so
    # Alpine reads as alpine by its relief: higher, much steeper, and ridged all over (the
    # earlier faceted pyramid had 0.7x the Default's crests).
    assert mean(stats, "Alpine", "peak") > mean(stats, "Default", "peak")
    assert mean(stats, "Alpine", "slope_median") > 1.5 * mean(stats, "Default", "slope_median")
    assert mean(stats, "Alpine", "crests") >= mean(stats, "Default", "crests")
    assert mean(stats, "Alpine", "land") >= mean(stats, "Default", "land")


def test_presets_pairwise_differ(stats):
    keys = ("land", "landmasses", "lagoon", "peak", "mountain")
    sig = {n: np.array([mean(stats, n, k) for k in keys]) for n in REQUIRED}
    for i, a in enumerate(REQUIRED):
        for b in REQUIRED[i + 1 :]:
            rel = np.abs(sig[a] - sig[b]) / np.maximum(np.abs(sig[a]) + np.abs(sig[b]), 1e-9)
            assert rel.max() > 0.25, (a, b, sig[a], sig[b])


def test_shipped_preset_files_match_core():
    shipped = sorted(f[:-3] for f in os.listdir(SHIPPED) if f.endswith(".py"))
    assert shipped == sorted(presets.preset_names())
    for name in shipped:
        with open(os.path.join(SHIPPED, f"{name}.py"), encoding="utf-8") as fh:
            assert fh.read() == presets.preset_script(name), (
                f"{name}.py is stale: run scripts/write_presets.py"
            )


def test_preset_scripts_read_back_without_blender_and_apply_whole():
    current = {"terrain": TerrainParams(seed=5, size=96), "cover": CoverParams()}
    for name in presets.preset_names():
        values = presets.read_preset_script(presets.preset_script(name), current)
        assert values["terrain"] == presets.preset_values(name)
        assert values["cover"] == presets.preset_cover_values(name)
        terrain = presets.apply_preset_values(current["terrain"], values["terrain"])
        assert terrain == presets.apply_preset(current["terrain"], name)
        cover = presets.apply_preset_values(current["cover"], values["cover"])
        assert cover == presets.apply_cover_preset(current["cover"], name)


def test_preset_values_are_checked_whole_before_any_is_kept():
    parts = {"terrain": TerrainParams(), "cover": CoverParams()}
    current = parts["terrain"]
    script = "import bpy\nsettings = bpy.context.scene.chance_island.terrain\n"
    assert presets.read_preset_script(
        script + "settings.hills = 0.25\nsettings.cliffs = settings.hills * 2\n", parts
    )["terrain"] == {"hills": 0.25, "cliffs": 0.5}
    for line, why in [
        ("settings.erosion_strength = float('nan')", "expected a finite number"),
        ("settings.land_seeds = 2**40", "allowed range"),
        ("settings.height_scale = float('inf')", "finite"),
    ]:
        values = presets.read_preset_script(script + "settings.hills = 0.3\n" + line, parts)
        with pytest.raises(ValueError, match=why):
            presets.apply_preset_values(current, values["terrain"])
    cover = script + "cover = bpy.context.scene.chance_island.cover\ncover.snowline = -5.0\n"
    with pytest.raises(ValueError, match="CoverParams.snowline"):
        presets.apply_preset_values(
            parts["cover"], presets.read_preset_script(cover, parts)["cover"]
        )
    with pytest.raises(AttributeError, match="no 'bogus'"):
        presets.read_preset_script(script + "settings.bogus = 1\n", parts)
    with pytest.raises(ImportError, match="only use 'import bpy'"):
        presets.read_preset_script("import bpy.ops\n", parts)
    with pytest.raises(ValueError, match="no 'bogus'"):
        presets.apply_preset_values(current, {"bogus": 1})
