"""Rivers, lakes and land cover (core/rivers.py, core/landcover.py): golden values on small
fixed grids (a synthetic valley, a closed basin), properties on a generated island."""

from __future__ import annotations

import numpy as np
import pytest
from terrain_maps import maps as terrain_maps

from chance_island_addon.core.landcover import CoverParams, land_cover
from chance_island_addon.core.raster import box_mean, dilate, labels
from chance_island_addon.core.rivers import RiverParams, fill_levels, river_maps
from chance_island_addon.core.scatter import KINDS, ScatterParams, scatter_points

CELL = 2.0


def valley(n: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """A V valley along +x draining to a sea at ``ix < 4``; its floor is the row ``iy = 16``.

    Drainage area: every floor cell drains ``30 (n - ix)`` cells, every other cell itself.
    """
    iy, ix = np.mgrid[0:n, 0:n]
    h = np.where(ix < 4, -2.0, 0.25 * (ix - 3.5) + 0.4 * np.abs(iy - 16)).astype(np.float32)
    area = np.where((iy == 16) & (ix >= 4), 30.0 * (n - ix) * CELL**2, CELL**2)
    return h, np.log10(area).astype(np.float32)


def basin(n: int = 24) -> np.ndarray:
    """A plateau 4 m high in a sea, with a closed 6 × 6 pit 1 m high in its middle."""
    h = np.full((n, n), 4.0, np.float32)
    h[:3], h[-3:], h[:, :3], h[:, -3:] = -1.0, -1.0, -1.0, -1.0
    h[9:15, 9:15] = 1.0
    return h


VALLEY = RiverParams(catchment=0.05, width=4.0, max_width=8.0, depth=0.5, banks=6.0)


def test_valley_river_runs_down_its_floor_to_the_sea():
    h, flow = valley()
    r = river_maps(h, flow, CELL, VALLEY)
    iy, ix = np.nonzero(r.channel)
    # Every floor cell from the shore to the one whose drainage falls below the threshold
    # (0.05 of 896 land cells x 4 m² = 179 m²: 30 (32 - ix) 4 m² >= 179 up to ix = 30).
    assert set(iy) == {16}
    assert ix.min() == 4 and ix.max() == 30 and len(ix) == 27
    # The level: depth over the floor, easing to the sea level at the mouth.
    assert r.level[16, 20] == pytest.approx(h[16, 20] + 0.5)
    assert r.level[16, 4] == pytest.approx(h[16, 4] + 0.5 * h[16, 4] / 0.5)
    # Width: about 4 m (one cell either side) at the top, 8 m (2 cells) near the mouth.
    assert r.water[:, 30].sum() == 3
    assert r.water[:, 10].sum() == 5
    # The banks take the lowest level of the channel within its reach (2 cells here).
    assert r.level[17, 20] == pytest.approx(h[16, 18] + 0.5)
    # The river reaches the sea, and ends there: no water beyond one cell off the shore.
    assert r.water[16, 3] and r.level[16, 3] == 0.0
    assert not r.water[:, :3].any()
    # Wet banks: 1 at the water, falling over 6 m (3 cells) beyond it, dry further out.
    assert r.wet[16, 20] == 1.0
    assert r.wet[13, 30] == pytest.approx(1 - 2 / 3, abs=1e-6)  # 2 cells from the water
    assert r.wet[10, 28] == 0.0
    assert r.lakes == 0


def test_rivers_off_or_without_flow_give_no_water():
    h, flow = valley()
    off = river_maps(h, flow, CELL, RiverParams(enabled=False))
    assert not off.water.any() and not off.channel.any() and (off.wet == 0).all()
    dry = river_maps(h, None, CELL, VALLEY)
    assert not dry.channel.any()


def test_catchment_sets_how_many_rivers():
    m = terrain_maps(size=128, seed=3)
    counts = [
        river_maps(m.heights, m.flow, m.cell_size, RiverParams(catchment=c)).channel.sum()
        for c in (0.002, 0.01, 0.05)
    ]
    assert counts[0] > counts[1] > counts[2]


def test_a_channel_that_never_reaches_the_sea_is_dropped():
    h, flow = valley()
    # A second high-drainage line on the valley side, ending before the shore.
    flow = flow.copy()
    flow[6, 12:20] = 5.0
    r = river_maps(h, flow, CELL, VALLEY)
    assert not r.channel[6].any()
    assert r.channel[16].sum() == 27


def test_basin_becomes_a_flat_lake_at_its_spill_level():
    h = basin()
    r = river_maps(h, None, CELL, RiverParams(lake_min_area=100.0, lake_min_depth=1.0))
    assert r.lakes == 1
    np.testing.assert_array_equal(r.lake_levels, [4.0])
    assert r.lake.sum() == 36 and r.lake[9:15, 9:15].all()
    # The surface covers the pit and its shore ring, flat at the spill level.
    assert r.water.sum() == 64
    np.testing.assert_array_equal(r.level[r.water], 4.0)
    # Nothing on the sea.
    assert not (r.water & (h <= 0)).any()


@pytest.mark.parametrize(
    "change",
    [{"lakes": False}, {"lake_min_depth": 3.5}, {"lake_min_area": 200.0}],
)
def test_basins_too_small_or_lakes_off_give_no_lake(change):
    p = RiverParams(**{"lake_min_area": 100.0, "lake_min_depth": 1.0, **change})
    r = river_maps(basin(), None, CELL, p)
    assert r.lakes == 0 and not r.water.any()


def test_fill_levels_raise_a_pit_to_its_lowest_pass():
    h = np.array(
        [
            [0, 0, 0, 0, 0],
            [0, 5, 3, 5, 0],
            [0, 5, 1, 5, 0],
            [0, 5, 5, 5, 0],
            [0, 0, 0, 0, 0],
        ],
        float,
    )
    outlet = h == 0
    level = fill_levels(h, outlet)
    assert level[2, 2] == 3.0  # through the pass of 3 at (1, 2)
    np.testing.assert_array_equal(level[h != 1], h[h != 1])


def test_labels_and_dilate_on_a_small_mask():
    mask = np.array(
        [
            [1, 1, 0, 0, 0],
            [0, 0, 1, 0, 1],
            [0, 0, 0, 0, 1],
            [1, 0, 0, 0, 0],
        ],
        bool,
    )
    lab = labels(mask)
    # 8-connected: the diagonal step joins (0, 1) and (1, 2).
    np.testing.assert_array_equal(
        lab,
        [[0, 0, -1, -1, -1], [-1, -1, 0, -1, 1], [-1, -1, -1, -1, 1], [2, -1, -1, -1, -1]],
    )
    assert dilate(mask, 1).sum() == 19  # all but (3, 2)
    assert labels(np.zeros((3, 3), bool)).max() == -1


def test_labels_join_a_long_winding_chain():
    mask = np.zeros((40, 40), bool)
    mask[::2, :] = True  # rows, joined alternately at the right and the left end
    mask[1::4, -1] = True
    mask[3::4, 0] = True
    assert labels(mask).max() == 0


def test_river_params_are_validated():
    with pytest.raises(ValueError, match="catchment"):
        RiverParams(catchment=0.0)
    with pytest.raises(ValueError, match="lake_min_depth"):
        RiverParams(lake_min_depth=-1.0)


def test_box_mean_is_a_clamped_square_mean():
    a = np.arange(25, dtype=float).reshape(5, 5)
    assert box_mean(a, 1)[2, 2] == pytest.approx(a[1:4, 1:4].mean())
    assert box_mean(a, 1)[0, 0] == pytest.approx(np.pad(a, 1, mode="edge")[0:3, 0:3].mean())
    assert box_mean(a, 3)[4, 1] == pytest.approx(np.pad(a, 3, mode="edge")[4:11, 1:8].mean())


def _cover(size=128, seed=1, **kw):
    m = terrain_maps(size=size, seed=seed)
    return m, land_cover(m.heights, m.slope, m.cell_size, CoverParams(**kw), flow=m.flow)


def test_rock_share_rises_with_slope_and_forest_stops_at_the_treeline():
    m, c = _cover()
    p = CoverParams()
    land = m.heights > 0
    deg = np.degrees(np.arctan(m.slope))
    # A tropical island's cover: no bare rock on ground a forest holds, but for a few
    # crests between steep flanks in the upper half of the relief (carved uplands have
    # some: 0.1-1.2 % of the gentle ground at 128²-512²).
    gentle = land & (deg < p.forest_slope - 12)
    assert c.rock[gentle & (m.heights < 0.5 * m.heights.max())].max() < 0.01
    assert (c.rock[gentle] > 0.05).mean() < 0.02
    # Faces: a plane whose columns steepen from 0 to 70 degrees is rock from rock_slope on.
    ramp = np.tan(np.radians(np.linspace(0.0, 70.0, 71, dtype=np.float32)))
    faces = land_cover(np.full((8, 71), 30.0, np.float32), np.tile(ramp, (8, 1)), 8.0, p)
    rock_by_degree = faces.rock[4]
    assert np.all(np.diff(rock_by_degree) >= 0.0)
    assert rock_by_degree[: int(p.rock_slope) - 5].max() == 0.0
    assert rock_by_degree[int(p.rock_slope) + 5 :].min() == 1.0
    # Forest and scrub hold slopes up to 45-55 degrees.
    assert faces.forest[4, :46].min() > 0.95 and faces.forest[4, 56:].max() == 0.0
    # The treeline in metres above the sea: by default above this island's summits...
    top = float(m.heights.max())
    assert p.treeline_height > top
    assert c.forest[land & (deg < 30) & (m.heights > 0.5 * top)].mean() > 0.95
    # ... and where a preset puts it below them, no forest above it on any ground.
    low = CoverParams(treeline_height=0.6 * top, treeline_drop_height=0.1 * top)
    c_low = land_cover(m.heights, m.slope, m.cell_size, low, flow=m.flow)
    assert c_low.forest[m.heights > 0.6 * top].max() == 0.0
    assert c_low.forest[land & (m.heights < 0.4 * top) & (deg < 15)].mean() > 0.9
    # Lower on steep ground: on the 30 m high ramp, a treeline at 40 m dropping 10 m at
    # 45 degrees leaves gentle ground forested and steep ground bare.
    drop = CoverParams(treeline_height=40.0, treeline_drop_height=10.0, forest_slope=80.0)
    ramp_cover = land_cover(np.full((8, 71), 30.0, np.float32), np.tile(ramp, (8, 1)), 8.0, drop)
    assert ramp_cover.forest[4, :15].min() == 1.0
    assert ramp_cover.forest[4, 45:50].max() == 0.0
    assert c.forest[land & (m.heights < 0.3 * top) & (deg < 15)].mean() > 0.9
    # Scree lies below a rock face and never on it: a 25 degree slope under a 60 degree
    # face 40 m high, 4 m cells.
    cell, n = 4.0, 60
    grade = np.where(np.arange(n) < 40, np.tan(np.radians(25.0)), np.tan(np.radians(60.0)))
    h = np.tile(np.cumsum(grade * cell)[:, None], (1, 24)).astype(np.float32)
    cliff = land_cover(h, np.tile(grade[:, None], (1, 24)).astype(np.float32), cell, p)
    assert cliff.rock[45:55].min() == 1.0
    assert cliff.scree[37:40].min() > 0.9  # within reach below the face
    assert cliff.scree[:34].max() == 0.0  # beyond the reach
    assert cliff.scree[cliff.rock > 0.5].max() == 0.0


def test_gullies_keep_their_soil():
    # A 62 degree face with a gully down its middle column.
    n = 16
    h = np.tile(np.linspace(10.0, 60.0, n, dtype=np.float32)[:, None], (1, n))
    slope = np.full((n, n), np.tan(np.radians(62.0)), np.float32)
    flow = np.full((n, n), 1.5, np.float32)
    flow[:, 8] = 3.8
    with_flow = land_cover(h, slope, 4.0, CoverParams(), flow=flow)
    without = land_cover(h, slope, 4.0, CoverParams())
    assert with_flow.rock[:, 8].max() < 0.2
    assert with_flow.rock[:, 3].min() == without.rock[:, 8].min() == 1.0


def test_no_cover_band_follows_height_alone():
    # Along a contour band of the mountains, cover must vary with the ground (slope,
    # crests), not be one colour: a horizontal band would have the same cover all round.
    # 512²: its carved faces are steep enough to be bare in places (the 256² map of this
    # seed holds forest everywhere, as a tropical island's hills do).
    # (Issue 25: since the faces no longer pile up at 40-46°, the band that holds bare
    # faces in places lies higher, 0.55-0.6 of the peak: rock std 0.25, as 0.45-0.5 had
    # before; 0.45-0.5 now holds 2.7 % rock, std 0.145.)
    m, c = _cover(size=512)
    rel = m.heights / m.heights.max()
    band = (rel > 0.55) & (rel < 0.6)
    assert c.rock[band].std() > 0.2


def test_only_the_steepest_crests_are_bare():
    # Two ridges of the same height 40 m above a plain, 2 m cells: a knife edge with 53
    # degree flanks (a forest holds them below the crest) is bare along its crest, a
    # rounded one (flanks up to 25 degrees) keeps its soil, as a forested tropical range
    # does.
    cell, n = 2.0, 96
    x = (np.arange(n, dtype=np.float32) - n / 2) * cell
    sharp = np.maximum(40.0 - np.abs(x) * np.tan(np.radians(53.0)), 0.0)
    round_ = 40.0 * np.exp(-((x / 45.0) ** 2))
    for profile, bare in ((sharp, True), (round_, False)):
        h = np.tile((profile + 1.0)[None, :], (24, 1)).astype(np.float32)
        from chance_island_addon.core.terrain.derived import slope

        c = land_cover(h, slope(h, cell), cell, CoverParams())
        ridge = c.rock[4:20, n // 2 - 3 : n // 2 + 3]
        assert bool(ridge.mean() > 0.4) is bare and (bare or ridge.max() < 0.05), ridge.mean()
        assert c.rock[4:20, n // 2 + 11 : n // 2 + 14].max() < 0.1  # the flanks below


def test_above_the_treeline_rock_comes_at_gentler_slopes():
    # The 30 m high ramp from 0 to 70 degrees: a treeline at 10 m (an alpine island's,
    # in metres) puts it above; bare from 40 degrees there, from rock_slope below it.
    ramp = np.tan(np.radians(np.linspace(0.0, 70.0, 71, dtype=np.float32)))
    h, slope = np.full((8, 71), 30.0, np.float32), np.tile(ramp, (8, 1))
    tropical = land_cover(h, slope, 8.0, CoverParams())
    alpine = land_cover(h, slope, 8.0, CoverParams(treeline_height=10.0))
    assert tropical.rock[4, :50].max() == 0.0
    assert alpine.rock[4, 45:].min() == 1.0 and alpine.rock[4, :35].max() == 0.0


def test_snow_lies_above_the_snowline_in_metres():
    m = terrain_maps(size=128, seed=1)
    top = float(m.heights.max())
    # The default: a tropical island has no snow, however high its peak is relative to
    # the rest of it.
    assert land_cover(m.heights, m.slope, m.cell_size, CoverParams()).snow.max() == 0.0
    p = CoverParams(snowline=0.7 * top)
    c = land_cover(m.heights, m.slope, m.cell_size, p, flow=m.flow)
    deg = np.degrees(np.arctan(m.slope))
    assert c.snow[m.heights < 0.7 * top - 7].max() == 0.0
    gentle_high = (m.heights > 0.7 * top + 7) & (deg < 30)
    assert gentle_high.any() and c.snow[gentle_high].min() > 0.95
    assert np.all(c.forest + c.snow <= 1.0 + 1e-6)  # no forest in the snow
    assert c.forest[c.snow > 0.99].max() < 0.01


def test_scatter_trees_stop_at_the_treeline():
    m = terrain_maps(size=128, seed=1)
    p = CoverParams(treeline_height=0.5 * float(m.heights.max()), treeline_drop_height=0.0)
    c = land_cover(m.heights, m.slope, m.cell_size, p, flow=m.flow)
    cover = {"forest": c.forest, "rock": c.rock, "scree": c.scree}
    p = ScatterParams(density=3.0)
    trees = [KINDS.index(k) for k in ("broadleaf", "conifer")]
    top = m.heights.max()

    def tree_heights(pts):
        keep = np.isin(pts.kind, trees)
        return pts.positions[keep, 2] / top

    with_cover = tree_heights(scatter_points(m, p, 1, cover=cover))
    without = tree_heights(scatter_points(m, p, 1))
    assert len(with_cover) > 100
    assert with_cover.max() < 0.5
    assert (without > 0.5).sum() > 20  # the old height bands let trees higher


def test_scatter_keeps_rivers_clear_and_rocks_on_rock():
    # Bare rock from 30 degrees: this 128² island's slopes hold forest by default.
    m, c = _cover(size=128, rock_slope=30.0)
    r = river_maps(m.heights, m.flow, m.cell_size, RiverParams())
    assert r.channel.any()
    cover = {"forest": c.forest, "rock": c.rock, "scree": c.scree, "wet": r.wet}
    pts = scatter_points(m, ScatterParams(density=3.0), 1, cover=cover)
    ij = np.round((pts.positions[:, :2] + m.params.extent / 2) / m.cell_size).astype(int)
    under = r.water & (np.nan_to_num(r.level, nan=-1e9) > m.heights + 0.05)
    # Instances may stand on a dry ring cell of the surface, never in a channel or under
    # water (the nearest cell may be wet where the instance itself stands just beside it).
    assert not r.channel[ij[:, 1], ij[:, 0]].any()
    assert under[ij[:, 1], ij[:, 0]].mean() < 0.002
    rocks = pts.kind == KINDS.index("rock")
    stone = np.maximum(c.rock, c.scree)[ij[:, 1], ij[:, 0]]
    assert stone[rocks].mean() > 3 * stone[~rocks].mean()
    # No tree on a wet bank: the crowns would roof the river over. Not even on a face with
    # one wet corner (a bilinear sample lets trees stand half a cell from the water).
    trees = np.isin(pts.kind, [KINDS.index(k) for k in ("palm", "broadleaf", "conifer")])
    assert r.wet[ij[trees, 1], ij[trees, 0]].max() < 0.5
    i0, j0 = np.floor((pts.positions[trees, :2] + m.params.extent / 2) / m.cell_size).astype(int).T
    corners = [r.wet[j0 + dj, i0 + di] for dj in (0, 1) for di in (0, 1)]
    assert np.max(corners) < 0.5
    assert (r.wet[ij[~trees, 1], ij[~trees, 0]] > 0.5).any()  # shrubs and grass may


def test_dilate_matches_a_direct_window_at_any_radius():
    rng = np.random.default_rng(4)
    mask = rng.random((23, 31)) > 0.93
    for r in (1, 2, 5, 12):
        padm = np.pad(mask, r)
        grown = np.array(
            [
                [padm[y : y + 2 * r + 1, x : x + 2 * r + 1].any() for x in range(31)]
                for y in range(23)
            ]
        )
        np.testing.assert_array_equal(dilate(mask, r), grown)


def test_channels_are_the_drainage_above_the_threshold_unwidened():
    # The terrain's drainage is its own, full-resolution routing: every course above the
    # threshold is 8-connected down to the sea, so the channel is exactly those cells (a
    # closing, as the dotted drainage of a coarser grid once needed, filled the corners
    # of bends and confluences: 220 cells here instead of 206).
    m = terrain_maps(size=256, seed=1)
    land = m.heights > 0
    threshold = RiverParams().catchment * land.sum() * m.cell_size**2
    above = land & (m.flow >= np.float32(np.log10(threshold)))
    r = river_maps(m.heights, m.flow, m.cell_size, RiverParams())
    assert r.channel.any()
    np.testing.assert_array_equal(r.channel, above)


def test_cover_reads_slopes_on_the_hillside_scale():
    # A 20 degree hillside at 1 m cells with a gully 2 cells wide and 3 m deep cut down
    # it (its walls are 56 degrees cell by cell) and a 60 degree face 20 m across: the
    # face is rock, the gully's walls keep their soil as a 4 m map of the hill would.
    from chance_island_addon.core.landcover import HILLSIDE_SCALE
    from chance_island_addon.core.terrain.derived import slope

    cell, n = 1.0, 96
    y = np.arange(n, dtype=np.float32)[:, None] * cell
    h = np.tile(20.0 + y * np.float32(np.tan(np.radians(20.0))), (1, n))
    h[:, 30:32] -= 3.0  # the gully
    face = slice(60, 80)
    h[:, face] += (np.arange(20, dtype=np.float32) * np.tan(np.radians(60.0)))[None, :]
    h[:, 80:] += 20 * np.tan(np.radians(60.0))
    c = land_cover(h, slope(h, cell), cell, CoverParams())
    assert HILLSIDE_SCALE >= 4 * cell
    assert c.rock[10:80, 30:32].max() < 0.05  # the gully walls
    assert c.rock[10:80, 64:76].min() > 0.95  # the face
    assert c.rock[10:80, 5:25].max() == 0.0  # the hillside


def test_only_faces_of_some_size_shed_scree():
    # A 25 degree slope, 4 m cells, with a 60 degree step two cells high part way up: rock,
    # but too small a face to shed an apron of scree below it.
    from chance_island_addon.core.landcover import FACE_SIZE

    cell, n = 4.0, 60
    grade = np.where((np.arange(n) >= 40) & (np.arange(n) < 42), 60.0, 25.0)
    grade = np.tan(np.radians(grade))
    h = np.tile(np.cumsum(grade * cell)[:, None], (1, 24)).astype(np.float32)
    c = land_cover(h, np.tile(grade[:, None], (1, 24)).astype(np.float32), cell, CoverParams())
    assert 2 * cell < FACE_SIZE
    assert c.rock[40:42].min() == 1.0
    assert c.scree.max() == 0.0


def test_alpine_peaks_reach_its_snowline_and_the_default_has_none():
    from chance_island_addon.core.presets import apply_cover_preset, apply_preset
    from chance_island_addon.core.terrain import TerrainParams, generate_terrain

    for name, snowy in (("Alpine", True), ("Default", False)):
        m = generate_terrain(apply_preset(TerrainParams(size=128, seed=1), name))
        p = apply_cover_preset(CoverParams(), name)
        c = land_cover(m.heights, m.slope, m.cell_size, p, flow=m.flow)
        land = m.heights > 0
        # Alpine: white summits (a few per cent of the land), bare rock above the
        # treeline; the default: forest to the summits, no snow.
        assert bool(c.snow[land].mean() > 0.01) is snowy, (name, c.snow[land].mean())
        assert bool(m.heights.max() > p.snowline + 10.0) is snowy
        assert bool(m.heights.max() > p.treeline_height) is snowy
