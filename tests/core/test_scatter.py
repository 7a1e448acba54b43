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


def _components(faces: np.ndarray, n_verts: int) -> np.ndarray:
    """Connected-component label of every vertex (vertices joined by faces)."""
    label = np.arange(n_verts)
    while True:
        low = label[faces].min(axis=1)
        new = label.copy()
        np.minimum.at(new, faces.ravel(), np.repeat(low, 3))
        new = new[new]  # pointer jumping: labels settle in a few rounds
        if np.array_equal(new, label):
            return label
        label = new


def _parts(m: plants.Prototype, slot: int) -> list[np.ndarray]:
    """Vertex indices of each connected part made of ``slot``'s faces."""
    faces = m.faces[m.slots == slot]
    label = _components(faces, len(m.verts))
    used = np.unique(faces)
    return [used[label[used] == g] for g in np.unique(label[used])]


def _thickness(v: np.ndarray) -> float:
    """The smallest spread of a part's vertices (a tube's radius, about)."""
    return float(np.linalg.svd(v - v.mean(axis=0), compute_uv=False)[-1] / len(v) ** 0.5)


@pytest.mark.parametrize("variant", range(4))
def test_broadleaf_has_branch_orders_and_clustered_leaves(variant):
    m = plants.prototype("broadleaf", variant, seed=3)
    stems = _parts(m, plants.WOOD)
    # A trunk, first-order branches and their twigs: each stem is a tube of its own.
    assert len(stems) >= 1 + 7 + 7 * 4
    thick = np.array([_thickness(m.verts[s]) for s in stems])
    trunk = int(np.argmax([np.ptp(m.verts[s, 2]) for s in stems]))
    assert m.verts[stems[trunk], 2].min() < 0.02
    order = np.sort(thick)
    # Three generations, thinner each: the trunk, the branches (the thickest eighth of
    # the rest), the twigs.
    assert thick[trunk] > 1.2 * order[-len(stems) // 8 - 1] > 1.44 * np.median(order)
    # Every stem but the trunk starts on another stem (a branch grows from its parent).
    all_wood = np.concatenate(stems)
    for k, s in enumerate(stems):
        if k == trunk:
            continue
        others = np.setdiff1d(all_wood, s)
        foot = m.verts[s[:3]].mean(axis=0)  # about the first ring's centre
        assert np.linalg.norm(m.verts[others] - foot, axis=1).min() < 0.08
    # Leaves in many separate clusters held out on the twigs, each its own shade.
    clusters = _parts(m, plants.FOLIAGE)
    assert len(clusters) >= 40
    centres = np.array([m.verts[c].mean(axis=0) for c in clusters])
    gap = np.linalg.norm(centres[:, None] - m.verts[all_wood][None], axis=2).min(axis=1)
    assert np.median(gap) < 0.05
    shades = np.array([m.shade[c].mean() for c in clusters])
    assert np.all([np.ptp(m.shade[c]) == 0 for c in clusters])
    assert len(np.unique(shades)) == len(clusters) and np.std(shades) > 0.12
    # Crowns spread: wider than a third of the tree's height.
    leaf = m.verts[np.concatenate(clusters)]
    assert np.ptp(leaf[:, 0]) > 0.4 and np.ptp(leaf[:, 1]) > 0.4


@pytest.mark.parametrize("variant", range(4))
def test_palm_fronds_arch_and_carry_leaflets(variant):
    m = plants.prototype("palm", variant, seed=3)
    leaf = np.unique(m.faces[m.slots == plants.FOLIAGE])
    trunk = _parts(m, plants.WOOD)[0]
    crown = m.verts[trunk][np.argmax(m.verts[trunk, 2])]
    # One shade per frond: the fronds are told apart by it.
    fronds = [leaf[m.shade[leaf] == s] for s in np.unique(m.shade[leaf])]
    assert len(fronds) >= 9
    leaflets = _parts(m, plants.FOLIAGE)
    assert len(leaflets) >= 20 * len(fronds)  # pairs of leaflets, apart from the rachis
    bends, reaches = [], []
    for f in fronds:
        v = m.verts[f]
        reach = np.linalg.norm(v[:, :2] - crown[:2], axis=1)
        inner, outer = reach < reach.max() / 3, reach > 2 * reach.max() / 3
        rise = [np.degrees(np.arctan(np.polyfit(reach[k], v[k, 2], 1)[0])) for k in (inner, outer)]
        # Its heading falls from the crown to its tip: an arch, not a straight spoke.
        bends.append(rise[0] - rise[1])
        reaches.append(reach.max())
    assert min(bends) > 5.0 and np.median(bends) > 25.0, np.round(bends)
    assert np.median(reaches) > 0.2
    # The trunk is curved: its middle is off the line from its foot to its top.
    t = m.verts[trunk]
    foot, top = t[np.argmin(t[:, 2])], t[np.argmax(t[:, 2])]
    mid = t[np.abs(t[:, 2] - (foot[2] + top[2]) / 2) < 0.05].mean(axis=0)
    line = foot + (top - foot) * (mid[2] - foot[2]) / (top[2] - foot[2])
    assert (mid - line)[0] > 0.015  # bowed out towards +x, the way it leans


@pytest.mark.parametrize("variant", range(4))
def test_conifer_tiers_are_irregular_whorls(variant):
    m = plants.prototype("conifer", variant, seed=3)
    stems = _parts(m, plants.WOOD)
    trunk = int(np.argmax([np.ptp(m.verts[s, 2]) for s in stems]))
    feet = np.array([m.verts[s[:3], 2].mean() for k, s in enumerate(stems) if k != trunk])
    tiers, per_tier = np.unique(np.round(feet, 4), return_counts=True)
    assert len(tiers) >= 5 and per_tier.max() >= 4  # whorls of several branches
    gaps = np.diff(tiers)
    assert gaps.std() / gaps.mean() > 0.12  # unevenly spaced, not a regular stack
    sprays = _parts(m, plants.FOLIAGE)
    assert len(sprays) >= 4 * len(tiers)
    # Lower tiers spread wider (the crown tapers), with noise from branch to branch.
    reach = np.array([np.linalg.norm(m.verts[s, :2], axis=1).max() for s in sprays])
    height = np.array([m.verts[s, 2].mean() for s in sprays])
    low, high = height < np.median(height), height >= np.median(height)
    assert reach[low].mean() > 1.3 * reach[high].mean()
    assert np.std(reach[low]) > 0.1 * reach[low].mean()


def test_variants_differ_and_stay_in_budget():
    assert scatter.VARIANTS >= 4
    for kind in scatter.TREES:
        fulls = [plants.prototype(kind, v, seed=3) for v in range(scatter.VARIANTS)]
        assert len({np.round(m.verts[:200], 3).tobytes() for m in fulls}) == len(fulls)
        assert all(600 <= len(m) <= 4000 for m in fulls), [len(m) for m in fulls]
        assert len(plants.prototype(kind, 0, True, seed=3)) <= 100
    # The island's seed draws other plants of the same forms; the same seed, the same.
    a, b = plants.prototype("broadleaf", 1, seed=3), plants.prototype("broadleaf", 1, seed=4)
    assert not np.array_equal(a.verts[:50], b.verts[:50])
    again = plants.BUILDERS["broadleaf"](1, False, np.random.default_rng([3, 1, 0, 7]))
    np.testing.assert_array_equal(
        again.verts,
        plants.BUILDERS["broadleaf"](1, False, np.random.default_rng([3, 1, 0, 7])).verts,
    )
