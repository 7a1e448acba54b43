"""Vegetation and rocks: where each kind grows, how it varies, its meshes (no bpy)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from terrain_maps import maps as terrain_maps

from chance_island_addon.core import plants, scatter


@pytest.fixture(scope="module")
def maps():
    return terrain_maps(size=128, seed=1)


@pytest.fixture(scope="module")
def pts(maps):
    return scatter.scatter_points(maps, scatter.ScatterParams(), 1)


def _at(maps, grid, pts):
    return scatter.sample_grid(maps, grid, pts.positions[:, :2].astype(float))


def _of(pts, kind):
    return pts.subset(pts.kind == scatter.KINDS.index(kind))


def test_every_kind_is_placed_and_nothing_stands_in_the_sea(maps, pts):
    counts = pts.counts()
    assert all(counts[k] >= 20 for k in scatter.KINDS), counts
    assert counts["grass"] > counts["broadleaf"] > counts["palm"]
    clearance = scatter.ScatterParams().clearance
    assert pts.positions[:, 2].min() > clearance
    assert _at(maps, maps.heights, pts).min() > clearance
    assert _at(maps, maps.land, pts).min() > 0.99


def test_palms_on_the_beach_band_conifers_above_broadleaf(maps, pts):
    beach = maps.params.beach_width
    palms = _of(pts, "palm")
    assert _at(maps, maps.coast_distance, palms).max() < 2.5 * beach
    coast_all = _at(maps, maps.coast_distance, pts)
    assert np.median(coast_all) > 2.5 * beach  # the band is a narrow part of the land
    conifer = _at(maps, maps.heights, _of(pts, "conifer"))
    broad = _at(maps, maps.heights, _of(pts, "broadleaf"))
    assert conifer.mean() > broad.mean() + 10.0


def test_nothing_steeper_than_its_kind_allows(maps, pts):
    slope = np.degrees(np.arctan(_at(maps, maps.slope, pts)))
    for k, kind in enumerate(scatter.KINDS):
        s = slope[pts.kind == k]
        assert s.max() <= scatter.RULES[kind].max_slope + 1e-3, kind
    # Rocks do stand on the cliffs and steep faces that plants avoid.
    assert slope[pts.kind == 0].max() > 40.0


def test_denser_and_greener_along_gullies():
    # Seed 2: the carved seed-1 island at 128² has too little gentle, dry lowland (19
    # cells) to compare; seed 2 has 47 dry and 86 wet such cells.
    maps = terrain_maps(size=128, seed=2)
    pts = scatter.scatter_points(maps, scatter.ScatterParams(), 1)
    n = maps.params.size
    wet = scatter.wetness(maps.flow, maps.sediment)
    top = maps.heights.max()
    # Comparable ground apart from the water: lowland beyond the beach, gentle slopes.
    base = (
        (maps.land > 0.99)
        & (maps.heights < 0.2 * top)
        & (maps.coast_distance > 3 * maps.params.beach_width)
        & (maps.slope < np.tan(np.radians(20)))
    )
    wet_cells, dry_cells = base & (wet > 0.6), base & (wet < 0.05)
    assert wet_cells.sum() > 30 and dry_cells.sum() > 30
    veg = np.isin(pts.kind, [scatter.KINDS.index(k) for k in ("bush", "grass", "broadleaf")])
    ij = np.rint((pts.positions[:, :2] + maps.params.extent / 2) / maps.cell_size).astype(int)
    ij = np.clip(ij, 0, n - 1)
    per_cell = np.zeros((n, n))
    np.add.at(per_cell, (ij[veg, 1], ij[veg, 0]), 1)
    wet_density = per_cell[wet_cells].mean()
    dry_density = per_cell[dry_cells].mean()
    assert wet_density > 1.5 * dry_density
    # Greener: the share of green in the foliage tint rises with the wetness.
    c = pts.colour[veg]
    green = c[:, 1] / c.sum(axis=1)
    w = _at(maps, wet, pts)[veg]
    assert green[w > 0.6].mean() > green[w < 0.05].mean()


def test_variants_sizes_rotations_and_tints_vary(pts):
    for kind in scatter.KINDS:
        sub = _of(pts, kind)
        assert set(np.unique(sub.variant)) == set(range(scatter.VARIANTS)), kind
        lo, hi = scatter.RULES[kind].size
        assert lo <= sub.scale.min() and sub.scale.max() <= hi
        assert np.std(sub.scale) > 0.1 * (hi - lo)
        assert np.std(sub.rotation[:, 2]) > 1.0  # turned all round
        assert np.std(sub.colour, axis=0).max() > 0.005
    trees = np.isin(pts.kind, [scatter.KINDS.index(k) for k in scatter.TREES])
    assert pts.scale[trees].min() > 5 * pts.scale[pts.kind == scatter.KINDS.index("grass")].max()
    # Plants stand upright, rocks lie tilted.
    assert np.abs(pts.rotation[trees, :2]).max() < 0.3
    assert np.abs(pts.rotation[pts.kind == 0, :2]).std() > 0.1


def test_seed_and_mix_are_settings(maps, pts):
    again = scatter.scatter_points(maps, scatter.ScatterParams(), 1)
    for f in dataclasses.fields(scatter.ScatterPoints):
        np.testing.assert_array_equal(getattr(pts, f.name), getattr(again, f.name))
    other = scatter.scatter_points(maps, scatter.ScatterParams(seed=5), 1)
    assert not np.array_equal(other.positions[:50], pts.positions[:50])
    assert other.counts()["grass"] == pytest.approx(pts.counts()["grass"], rel=0.15)
    no_palms = scatter.scatter_points(maps, scatter.ScatterParams(palms=0.0, conifers=3.0), 1)
    counts = no_palms.counts()
    assert counts["palm"] == 0
    assert counts["conifer"] == pytest.approx(3 * pts.counts()["conifer"], rel=0.2)
    # One kind's share never moves another kind's plants.
    np.testing.assert_array_equal(_of(no_palms, "grass").positions, _of(pts, "grass").positions)
    with pytest.raises(ValueError, match="palms"):
        scatter.ScatterParams(palms=-1.0)


def test_prototype_indices_and_standins():
    kind = np.repeat(np.arange(len(scatter.KINDS)), scatter.VARIANTS)
    variant = np.tile(np.arange(scatter.VARIANTS), len(scatter.KINDS))
    full = scatter.prototype_index(kind, variant)
    far = scatter.standin_index(np.arange(len(scatter.KINDS)))
    np.testing.assert_array_equal(
        np.sort(np.concatenate([full, far])),
        np.arange(len(scatter.KINDS) * (scatter.VARIANTS + 1)),
    )
    for kind in scatter.KINDS:
        fulls = [plants.prototype(kind, v) for v in range(scatter.VARIANTS)]
        standin = plants.prototype(kind, 0, True)
        assert len(standin) * 4 <= min(len(m) for m in fulls), kind
        # Variants differ in shape.
        assert len({np.round(m.verts, 3).tobytes() for m in fulls}) == scatter.VARIANTS, kind


def test_trees_have_a_trunk_under_a_canopy():
    for kind in scatter.TREES:
        for standin in (False, True):
            m = plants.prototype(kind, 1, standin)
            wood = np.unique(m.faces[m.slots == plants.WOOD])
            leaf = np.unique(m.faces[m.slots == plants.FOLIAGE])
            assert len(wood) and len(leaf), kind
            assert m.verts[wood, 2].min() < 0.02  # the trunk reaches the ground
            assert m.verts[leaf, 2].mean() > m.verts[wood, 2].mean(), kind
            assert m.verts[leaf, 2].min() > 0.1, kind  # the canopy is held up by the trunk
    palm = plants.prototype("palm", 0)
    trunk = palm.verts[np.unique(palm.faces[palm.slots == plants.WOOD])]
    assert trunk[trunk[:, 2] > 0.8 * trunk[:, 2].max(), 0].mean() > 0.1  # a leaning trunk
    conifer = plants.prototype("conifer", 0)
    leaf = conifer.verts[np.unique(conifer.faces[conifer.slots == plants.FOLIAGE])]
    top, low = leaf[leaf[:, 2] > 0.8], leaf[leaf[:, 2] < 0.3]
    assert np.abs(top[:, :2]).max() < np.abs(low[:, :2]).max()  # a cone: narrow at the top
