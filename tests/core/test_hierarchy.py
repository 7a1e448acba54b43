"""Tests of local/world/normal matrices (seed eqs 10-13), hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest

from chance_island_addon.core.hierarchy import (
    euler_xyz_matrix,
    normal_matrix,
    transform_normals,
    transform_points,
    trs_matrix,
    world_matrices,
    world_normal_matrices,
)

Q = np.pi / 2


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_euler_single_axes():
    np.testing.assert_allclose(euler_xyz_matrix([0, 0, Q]) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(euler_xyz_matrix([Q, 0, 0]) @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(euler_xyz_matrix([0, Q, 0]) @ [0, 0, 1], [1, 0, 0], atol=1e-12)


def test_euler_xyz_order_by_hand():
    # X applied first, then Y: x -> -z, y -> x, z -> -y (worked out on paper).
    m = euler_xyz_matrix([Q, Q, 0])
    np.testing.assert_allclose(m, [[0, 1, 0], [0, 0, -1], [-1, 0, 0]], atol=1e-12)
    # X then Z: x -> y, y -> z, z -> x
    m = euler_xyz_matrix([Q, 0, Q])
    np.testing.assert_allclose(m, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-12)


def test_euler_matches_rz_ry_rx_batched():
    rng = np.random.default_rng(0)
    e = rng.uniform(-np.pi, np.pi, (20, 3))
    got = euler_xyz_matrix(e)
    assert got.shape == (20, 3, 3)
    for angles, m in zip(e, got, strict=True):
        np.testing.assert_allclose(m, _rz(angles[2]) @ _ry(angles[1]) @ _rx(angles[0]))
        np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(m) == pytest.approx(1.0)


def test_trs_orders_differ_only_with_nonuniform_scale():
    t, r, s = [1, 2, 3], [0, 0, Q], [2, 1, 1]
    tsr = trs_matrix(t, r, s)  # seed: T S R
    trs = trs_matrix(t, r, s, order="TRS")  # Blender: T R S
    # Blender: scale x by 2 in the object's axes, then rotate: x -> (0, 2, 0)
    np.testing.assert_allclose(trs[:3, 0], [0, 2, 0], atol=1e-12)
    # Seed: rotate x to y, then scale the world x by 2: y is untouched
    np.testing.assert_allclose(tsr[:3, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(tsr[:3, 1], [-2, 0, 0], atol=1e-12)
    for m in (tsr, trs):
        np.testing.assert_allclose(m[:3, 3], t)
        np.testing.assert_allclose(m[3], [0, 0, 0, 1])
    np.testing.assert_allclose(trs_matrix(t, r, 1.5), trs_matrix(t, r, 1.5, order="TRS"))
    # explicit products
    T = np.eye(4)
    T[:3, 3] = t
    R = np.eye(4)
    R[:3, :3] = euler_xyz_matrix(r)
    S = np.diag([2.0, 1, 1, 1])
    np.testing.assert_allclose(tsr, T @ S @ R, atol=1e-12)
    np.testing.assert_allclose(trs, T @ R @ S, atol=1e-12)
    with pytest.raises(ValueError, match="order"):
        trs_matrix(t, r, s, order="RST")


def test_world_matrices_chain_by_hand():
    # root at (10,0,0) turned 90 deg about Z; child 1 m along its x; grandchild scaled 2
    # and 1 m along its own x.
    locals_ = [
        trs_matrix([10, 0, 0], [0, 0, Q], 1),
        trs_matrix([1, 0, 0], [0, 0, 0], 2),
        trs_matrix([1, 0, 0], [0, 0, 0], 1),
    ]
    world = world_matrices([None, 0, 1], locals_)
    origin = np.zeros(3)
    np.testing.assert_allclose(transform_points(world[0], origin), [10, 0, 0], atol=1e-12)
    np.testing.assert_allclose(transform_points(world[1], origin), [10, 1, 0], atol=1e-12)
    # the child's scale 2 doubles the grandchild's offset, rotated onto +y
    np.testing.assert_allclose(transform_points(world[2], origin), [10, 3, 0], atol=1e-12)
    np.testing.assert_allclose(world[2], locals_[0] @ locals_[1] @ locals_[2])


def test_world_matrices_parent_after_child_and_forest():
    rng = np.random.default_rng(2)
    locals_ = trs_matrix(
        rng.normal(size=(5, 3)), rng.normal(size=(5, 3)), rng.uniform(0.5, 2, (5, 3))
    )
    parents = [2, None, 1, 0, None]  # 1 -> 2 -> 0 -> 3, and 4 alone
    world = world_matrices(parents, locals_)
    np.testing.assert_allclose(world[3], locals_[1] @ locals_[2] @ locals_[0] @ locals_[3])
    np.testing.assert_allclose(world[4], locals_[4])


def test_world_matrices_errors():
    eye = np.stack([np.eye(4)] * 3)
    with pytest.raises(ValueError, match="cycle"):
        world_matrices([1, 2, 0], eye)
    with pytest.raises(ValueError, match="cycle"):
        world_matrices([None, 1, None], eye)
    with pytest.raises(ValueError, match="index"):
        world_matrices([None, 5, None], eye)
    with pytest.raises(ValueError, match="shape"):
        world_matrices([None, 0], eye)


def test_normal_matrix_non_uniform_scale_by_hand():
    m = trs_matrix([5, 5, 5], [0, 0, 0], [2, 1, 1])
    nm = normal_matrix(m)
    np.testing.assert_allclose(nm, np.diag([0.5, 1, 1]))
    # a 45 degree plane: tangent (1,-1,0), normal (1,1,0)
    tangent = m[:3, :3] @ [1, -1, 0]
    normal = transform_normals(nm, np.array([1, 1, 0]) / np.sqrt(2))
    assert np.dot(tangent, normal) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(np.linalg.norm(normal), 1.0)
    np.testing.assert_allclose(normal, np.array([0.5, 1, 0]) / np.linalg.norm([0.5, 1, 0]))
    # pure rotation: the normal matrix is the rotation itself
    r = trs_matrix([0, 0, 0], [0.3, -0.2, 1.1], 1)
    np.testing.assert_allclose(normal_matrix(r), r[:3, :3], atol=1e-12)


def test_world_normal_matrices_equation_13():
    rng = np.random.default_rng(5)
    locals_ = trs_matrix(
        rng.normal(size=(6, 3)), rng.normal(size=(6, 3)), rng.uniform(0.5, 2, (6, 3))
    )
    parents = [None, 0, 1, 1, 3, None]
    wn = world_normal_matrices(parents, locals_)
    np.testing.assert_allclose(wn, normal_matrix(world_matrices(parents, locals_)), atol=1e-10)
    # normals stay perpendicular to transformed tangents through the whole chain
    w = world_matrices(parents, locals_)
    t, n = np.array([1.0, -2, 0.5]), np.array([2.0, 1, 0])
    assert np.dot(t, n) == 0
    for i in range(6):
        assert np.dot(w[i, :3, :3] @ t, wn[i] @ n) == pytest.approx(0.0, abs=1e-9)


def test_gimbal_reach_holds_every_node_over_the_loop():
    """The still-camera culling sphere holds every ring and sphere at every phase."""
    from chance_island_addon.core import gimbal, staging, terrain
    from chance_island_addon.core.hierarchy import trs_matrix

    maps = terrain.generate_terrain(terrain.TerrainParams(size=64, seed=3))
    bounds = staging.island_bounds(maps)
    p = gimbal.HierarchyParams(rings=4, pulse=0.5)
    nodes = gimbal.gimbal_nodes(p, bounds, maps)
    reach = gimbal.gimbal_reach(nodes)
    names = [n.name for n in nodes]
    parents = [names.index(n.parent) if n.parent else None for n in nodes]
    centre = np.array(nodes[0].location)
    farthest = 0.0
    for phase in np.linspace(0.0, 1.0, 97):
        locals_ = []
        for n in nodes:
            rot, scale = np.array(n.rotation, float), n.scale
            for c in n.channels:
                if c.path == "rotation_euler":
                    rot[c.index] = c.value(phase)
                else:
                    scale = float(c.value(phase))
            locals_.append(trs_matrix(np.array(n.location), rot, scale, order="TRS"))
        world = world_matrices(parents, np.array(locals_))
        for n, m in zip(nodes, world, strict=True):
            if n.kind == "sphere":
                # A unit sphere scaled by m: its farthest point from the centre.
                d = np.linalg.norm(m[:3, 3] - centre) + np.linalg.norm(m[:3, 0])
            elif n.kind == "ring":
                a = np.linspace(0, 2 * np.pi, 64)
                pts = np.stack([np.cos(a), np.sin(a), 0 * a], 1) * n.radius
                d = np.linalg.norm(pts @ m[:3, :3].T + m[:3, 3] - centre, axis=1).max() + n.tube
            else:
                continue
            farthest = max(farthest, d)
    assert farthest <= reach * (1 + 1e-9)
    # Tight enough to cull with: within a few per cent of the true farthest reach.
    assert reach <= farthest * 1.1
