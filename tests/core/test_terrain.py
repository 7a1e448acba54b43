"""Tests of the terrain generator (core/terrain.py); no bpy, small grids, fast."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from terrain_maps import maps

from chance_island_addon.core import terrain
from chance_island_addon.core.params import field_specs
from chance_island_addon.core.raster import labels as raster_labels
from chance_island_addon.core.terrain import (
    TerrainMaps,
    TerrainParams,
    TerrainTooLargeError,
    coast_box_dimension,
    coast_distance,
    estimate_memory_bytes,
    generate_terrain,
    growth_pass,
    growth_pass_reference,
)

REPO = Path(__file__).resolve().parents[2]

# sha256 of ``heights.tobytes()`` for TerrainParams(size=64, seed=7) with the default
# parameters. Any change to the algorithm, its defaults or the order of random draws
# changes this value: update it deliberately (and say so in the commit), never to make
# an accidental change pass.
GOLDEN_64_SEED_7 = "49a44ab40237fe772109f5cbe2534d05830b4281881cd50c24201c46b86e26cf"


def heights_hash(m: TerrainMaps) -> str:
    return hashlib.sha256(m.heights.tobytes()).hexdigest()


# --- shape and conventions -------------------------------------------------------


@pytest.mark.parametrize("size", [16, 64, 100, 256])
def test_shapes_dtypes_and_ranges(size: int) -> None:
    m = maps(size=size, seed=3)
    for name in ("heights", "slope", "land", "mountain", "coast_distance", "flow", "sediment"):
        a = getattr(m, name)
        assert a.shape == (size, size), name
        assert a.dtype == np.float32, name
        assert np.isfinite(a).all(), name
    assert m.cell_size == pytest.approx(1000.0 / (size - 1))
    assert (m.slope >= 0).all()
    assert set(np.unique(m.land)) <= {0.0, 1.0}
    np.testing.assert_array_equal(m.land, (m.heights > 0).astype(np.float32))
    assert (m.mountain >= 0).all() and (m.mountain <= 1).all()
    # Coast distance is signed like the land mask.
    assert (m.coast_distance[m.land > 0] > 0).all()
    assert (m.coast_distance[m.land == 0] < 0).all()


def test_an_island_without_land_stays_finite() -> None:
    # One seed cell that never grows makes an islet a few cells wide and a metre high;
    # the highest sea level floods it, so nothing of the map is land.
    m = maps(size=64, seed=1, land_seeds=1, land_passes=0, zoom_growth_passes=0, sea_level=0.5)
    assert (m.land == 0).all() and (m.heights <= 0).all()
    for name in ("heights", "slope", "land", "mountain", "coast_distance", "flow", "sediment"):
        assert np.isfinite(getattr(m, name)).all(), name


def test_highest_peak_reaches_height_scale_where_the_talus_allows() -> None:
    # Steep faces allowed: the top is stretched to (nearly) height_scale.
    m = maps(size=256, seed=2, height_scale=150.0, talus_angle=70.0)
    assert 0.75 * 150.0 < m.heights.max() <= 150.0
    # A few high ridge cells, not a high plateau: snow only on the top peaks.
    high = (m.heights > 0.7 * m.heights.max()).mean()
    assert 0.0005 < high < 0.05


def test_the_talus_angle_can_keep_a_peak_below_height_scale() -> None:
    # An island too small to carry the height at the talus angle keeps a lower top
    # (stretching it would steepen every face beyond the talus angle again).
    low = maps(size=256, seed=2, height_scale=150.0, talus_angle=30.0).heights.max()
    high = maps(size=256, seed=2, height_scale=150.0, talus_angle=70.0).heights.max()
    assert 0.25 * 150.0 < low < 0.8 * high


def test_progress_is_called_in_order() -> None:
    calls: list[tuple[float, str]] = []
    generate_terrain(TerrainParams(size=64, seed=1), lambda f, s: calls.append((f, s)))
    fractions = [f for f, _ in calls]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0
    assert all(0.0 <= f <= 1.0 for f in fractions)
    # In order: every report is at least as far as the one before.
    assert all(b >= a for a, b in zip(fractions, fractions[1:], strict=False))
    assert all(isinstance(s, str) and s for _, s in calls)
    stages = [s for _, s in calls]
    assert stages.index("seeding land") < stages.index("seeding mountains")
    assert stages.index("seeding mountains") < stages.index("carving valleys at 64")
    assert stages.index("carving valleys at 256") < stages.index("done")
    assert len(calls) >= 6


# --- determinism ------------------------------------------------------------------


def test_deterministic_in_process() -> None:
    a = generate_terrain(TerrainParams(size=128, seed=11))
    b = generate_terrain(TerrainParams(size=128, seed=11))
    for name in ("heights", "slope", "land", "mountain", "coast_distance"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    c = generate_terrain(TerrainParams(size=128, seed=12))
    assert not np.array_equal(a.heights, c.heights)


def test_deterministic_across_processes() -> None:
    code = (
        "import hashlib\n"
        "from chance_island_addon.core.terrain import TerrainParams, generate_terrain\n"
        "m = generate_terrain(TerrainParams(size=96, seed=5))\n"
        "print(hashlib.sha256(m.heights.tobytes()).hexdigest())\n"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO), PYTHONHASHSEED="random")
    out = [
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
        ).stdout.strip()
        for _ in range(2)
    ]
    assert out[0] == out[1] == heights_hash(maps(size=96, seed=5))


def test_golden_checksum() -> None:
    # See GOLDEN_64_SEED_7: changing the algorithm changes this checksum.
    assert heights_hash(maps(size=64, seed=7)) == GOLDEN_64_SEED_7


# --- island properties --------------------------------------------------------------


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5, 6, 7, 8])
def test_border_is_open_water(seed: int) -> None:
    h = maps(size=192, seed=seed).heights
    band = max(2, 192 // 32)  # the margin keeps land well away, not just off the edge
    for edge in (h[:band], h[-band:], h[:, :band], h[:, -band:]):
        assert (edge <= 0).all()


def test_border_is_water_even_with_low_sea_level() -> None:
    h = maps(size=128, seed=4, sea_level=-0.05).heights
    assert (h[0] <= 0).all() and (h[-1] <= 0).all()
    assert (h[:, 0] <= 0).all() and (h[:, -1] <= 0).all()


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5, 6, 7, 8])
def test_land_fraction_and_one_dominant_landmass(seed: int) -> None:
    m = maps(size=192, seed=seed)
    land = m.heights > 0
    assert 0.12 < land.mean() < 0.45
    labels = raster_labels(land)
    _, counts = np.unique(labels[labels >= 0], return_counts=True)
    counts = np.sort(counts)[::-1]
    assert counts[0] >= 0.75 * land.sum(), "one dominant landmass"
    # Islets are fine; many sizeable islands are not the seed's look.
    assert (counts >= 0.005 * land.size).sum() <= 4


def test_more_land_passes_give_more_land() -> None:
    small = (maps(size=128, seed=3, land_passes=8).heights > 0).mean()
    large = (maps(size=128, seed=3, land_passes=20).heights > 0).mean()
    assert large > small * 1.3


def test_shape_does_not_depend_on_size() -> None:
    # The shape is grown on a fixed coarse grid: a 128 map and a 512 map of one seed
    # are the same island (compared at 128 by majority of each 4x4 block).
    a = maps(size=128, seed=6).heights > 0
    b = (maps(size=512, seed=6).heights > 0).reshape(128, 4, 128, 4).mean(axis=(1, 3)) > 0.5
    assert (a == b).mean() > 0.97


@pytest.mark.parametrize("seed", [1, 5, 9])
def test_mountains_only_on_land(seed: int) -> None:
    m = maps(size=192, seed=seed)
    assert (m.mountain > 0).any()
    assert (m.heights[m.mountain > 0] > 0).all()
    assert (m.mountain[m.heights <= 0] == 0).all()


def test_no_mountain_seeds_gives_a_low_island() -> None:
    m = maps(size=128, seed=2, mountain_seeds=0)
    assert (m.heights > 0).mean() > 0.1
    assert m.heights.max() < 0.5 * 120.0
    assert (m.mountain == 0).all()


def test_smoothing_lowers_the_maximum_slope() -> None:
    # The seed's smoothing (eq. 9) softens the skeleton the valleys are cut in: its
    # heights and its uplift, on the relief grid.
    from chance_island_addon.core.terrain.relief import compose_relief

    n = 256
    yy, xx = np.mgrid[0:n, 0:n]
    land = np.hypot(yy - n / 2, xx - n / 2) < n / 3
    ranges = np.zeros((n, n), dtype=np.float32)
    ranges[100:156, 126:130] = 1.0  # a sharp-edged range
    out = {}
    for passes in (0, 3):
        p = TerrainParams(smooth_passes=passes)
        r = compose_relief(land, np.zeros_like(land), ranges, p, np.random.default_rng(1))
        g = np.hypot(*np.gradient(r.heights - r.base))
        u = np.hypot(*np.gradient(r.uplift))
        out[passes] = (float(g.max()), float(u.max()))
    assert out[3][0] < 0.8 * out[0][0]
    assert out[3][1] < 0.8 * out[0][1]


@pytest.mark.parametrize("seed", [1, 2])
def test_coast_dimension_is_natural(seed: int) -> None:
    d = coast_box_dimension(maps(size=512, seed=seed).land)
    assert 1.1 <= d <= 1.4


def test_coast_box_dimension_of_simple_shapes() -> None:
    n = 256
    yy, xx = np.mgrid[0:n, 0:n]
    disk = (yy - n / 2) ** 2 + (xx - n / 2) ** 2 < (n / 3) ** 2
    assert coast_box_dimension(disk) == pytest.approx(1.0, abs=0.08)
    rng = np.random.default_rng(0)
    noise = rng.random((n, n)) < 0.5  # coast everywhere: fills the plane
    assert coast_box_dimension(noise) > 1.8
    assert math.isnan(coast_box_dimension(np.zeros((n, n), dtype=bool)))


# --- coast distance -----------------------------------------------------------------


def test_coast_distance_approximates_euclidean() -> None:
    n = 129
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float64)
    r = np.hypot(yy - 64, xx - 64)
    land = r < 40
    d = coast_distance(land, cell_size=2.0)
    # Exact: the coast runs at about r = 40 (between the last land and first water cell).
    exact = (40.0 - r) * 2.0
    # Away from the pixelated coast (where half a cell is a large relative error) the
    # 3x3 chamfer metric is within 8 % of Euclidean.
    far = np.abs(exact) > 20.0
    rel = np.abs(d[far] - exact[far]) / np.abs(exact[far])
    assert rel.max() < 0.08
    assert np.median(rel) < 0.05
    assert (np.sign(d) == np.where(land, 1, -1)).all()
    # Next to the coast a cell is half a cell (1 m) away.
    assert d[64, 64 + 39] == pytest.approx(1.0)


def test_coast_distance_without_a_coast() -> None:
    assert np.isposinf(coast_distance(np.ones((8, 8), dtype=bool))).all()
    assert np.isneginf(coast_distance(np.zeros((8, 8), dtype=bool))).all()


# --- growth pass ----------------------------------------------------------------------


@pytest.mark.parametrize("with_falloff", [False, True])
def test_vectorised_growth_pass_equals_reference(with_falloff: bool) -> None:
    setup = np.random.default_rng(42)
    n = 23
    land = setup.random((n, n)) < 0.3
    direction = setup.random((n, n), dtype=np.float32)
    falloff = None
    if with_falloff:
        falloff = (
            setup.random(n, dtype=np.float32),
            setup.random(n, dtype=np.float32),
        )
    for chance, bias in ((0.4, 0.5), (1.0, 1.0), (0.1, 0.0)):
        fast = growth_pass(
            land, direction, np.random.default_rng(9), chance=chance, bias=bias, falloff=falloff
        )
        slow = growth_pass_reference(
            land, direction, np.random.default_rng(9), chance=chance, bias=bias, falloff=falloff
        )
        np.testing.assert_array_equal(fast[0], slow[0])
        np.testing.assert_array_equal(fast[1], slow[1])
        if chance >= 0.4:
            assert fast[0].sum() > land.sum() + 5  # it did grow: the comparison means something
        assert (fast[0] >= land).all()  # land never turns to water


def test_growth_pass_follows_direction() -> None:
    # A width-leaning row of land grows sideways (E/W) more than up and down.
    n = 41
    grown_x = grown_y = 0
    for d, seed in ((0.2, 1), (0.8, 1)):
        land = np.zeros((n, n), dtype=bool)
        land[20, 10:31] = True
        direction = np.full((n, n), d, dtype=np.float32)
        new, _ = growth_pass(land, direction, np.random.default_rng(seed), chance=0.3, bias=1.0)
        ends = int(new[20, :10].sum() + new[20, 31:].sum())
        sides = int(new[19].sum() + new[21].sum())
        if d < 0.5:
            grown_x = ends
            sides_w = sides
        else:
            grown_y = sides
            ends_d = ends
    assert grown_x == 2  # both row ends (E/W count 1 plus bias 1/2 >= certain)
    assert ends_d <= 2 and grown_y > sides_w


# --- validation and memory ------------------------------------------------------------


def _bad_values(f: dataclasses.Field, spec) -> list[object]:
    bad: list[object] = ["text", None]
    if isinstance(f.default, bool):
        return [1, "yes"]
    if spec.minimum is not None:
        bad.append(spec.minimum - 1 if isinstance(f.default, int) else spec.minimum - 1e-3)
    if spec.maximum is not None:
        bad.append(spec.maximum + 1 if isinstance(f.default, int) else spec.maximum + 1e-3)
    bad += [math.nan, math.inf, True]
    if isinstance(f.default, int):
        bad.append(1.5)
    return bad


CASES = [
    (f.name, value) for f, spec in field_specs(TerrainParams) for value in _bad_values(f, spec)
]


@pytest.mark.parametrize(("name", "value"), CASES, ids=[f"{n}={v!r}" for n, v in CASES])
def test_every_validation_error_names_the_field(name: str, value: object) -> None:
    with pytest.raises(ValueError, match=rf"TerrainParams\.{name} = "):
        TerrainParams(**{name: value})


def test_bound_errors_give_the_range() -> None:
    with pytest.raises(ValueError, match=r"land_passes = 41: allowed range is \[0, 40\]"):
        TerrainParams(land_passes=41)


def test_every_field_is_documented_and_bounded() -> None:
    required = {
        "size",
        "seed",
        "extent",
        "height_scale",
        "land_seeds",
        "land_passes",
        "mountain_seeds",
        "mountain_passes",
        "child_range_chance",
        "smooth_passes",
        "smooth_range",
        "sea_level",
    }
    specs = {f.name: (f, s) for f, s in field_specs(TerrainParams)}
    assert required <= specs.keys()
    for name, (f, s) in specs.items():
        assert type(f.default) in (bool, int, float, str), name
        assert s.label and s.description.strip(), name
        if type(f.default) in (int, float):
            assert s.minimum is not None and s.maximum is not None, name
            assert s.minimum <= f.default <= s.maximum, name
    TerrainParams()  # the defaults are valid


def test_integral_floats_are_accepted_for_int_fields() -> None:
    assert TerrainParams(size=64.0).size == 64


def test_memory_estimate() -> None:
    assert estimate_memory_bytes(1024) < estimate_memory_bytes(2048) < estimate_memory_bytes(4096)
    # DESIGN.md §8: 4096² must fit in 1.5 GB (the estimate is a little pessimistic).
    assert estimate_memory_bytes(4096) <= 1.5e9


def test_too_large_sizes_are_refused_with_the_estimate(monkeypatch) -> None:
    monkeypatch.setattr(terrain.memory, "_physical_memory_bytes", lambda: 2**30)
    need = estimate_memory_bytes(8192)
    with pytest.raises(TerrainTooLargeError) as info:
        generate_terrain(TerrainParams(size=8192))
    msg = str(info.value)
    assert "TerrainParams.size = 8192" in msg
    assert f"{need / 2**30:.1f} GiB" in msg
    assert isinstance(info.value, ValueError)
    # Small sizes still work on the same (pretend) small machine.
    generate_terrain(TerrainParams(size=32))


def test_generation_asks_for_no_huge_pages_and_restores_the_setting() -> None:
    # Huge-page advice made the kernel compact memory at the first touch of every large
    # temporary (7-12 s of system time at 4096²): a generation runs without it, and the
    # caller's setting comes back afterwards.
    from chance_island_addon.core.terrain import memory

    switch = memory._hugepage_switch()
    if switch is None:
        pytest.skip("this numpy has no huge-page switch")

    def current() -> bool:
        state = switch(False)
        switch(state)
        return bool(state)

    seen: list[bool] = []
    before = switch(True)
    try:
        terrain.generate_terrain(
            terrain.TerrainParams(size=64), progress=lambda f, s: seen.append(current())
        )
        assert seen and not any(seen)
        assert current() is True
    finally:
        switch(before)
