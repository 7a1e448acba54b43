"""Tests of the six-plane frustum (seed 4.6, eq 14) against a clip-space reference."""

from __future__ import annotations

import numpy as np
import pytest

from chance_island_addon.core.frustum import (
    PLANE_NAMES,
    Frustum,
    blender_fov_y,
    fov_y_from_fov_x,
)


def _clip_space_inside(points, position, look, up, fov_y, aspect, near, far):
    """Independent reference: gluLookAt view matrix, gluPerspective projection.

    A point is visible when its clip coordinates satisfy -w < x, y, z < w.
    Returns (inside, margin) where margin is how far inside the tightest bound is
    (in normalised device units), so boundary cases can be left out of a comparison.
    """
    f = look / np.linalg.norm(look)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ position
    t = 1.0 / np.tan(fov_y / 2)
    proj = np.zeros((4, 4))
    proj[0, 0] = t / aspect
    proj[1, 1] = t
    proj[2, 2] = (far + near) / (near - far)
    proj[2, 3] = 2 * far * near / (near - far)
    proj[3, 2] = -1.0
    hom = np.concatenate([points, np.ones((len(points), 1))], axis=1)
    clip = hom @ (proj @ view).T
    w = clip[:, 3]
    ndc = clip[:, :3] / np.where(w > 0, w, np.nan)[:, None]
    inside = (w > 0) & np.all(np.abs(ndc) < 1.0, axis=1)
    margin = np.where(w > 0, np.min(1.0 - np.abs(ndc), axis=1), np.inf)
    return inside, margin


def _random_camera(rng):
    position = rng.uniform(-5, 5, 3)
    look = rng.normal(size=3)
    up = rng.normal(size=3)
    return position, look, up


@pytest.mark.parametrize(
    ("fov_y", "aspect"),
    [(np.radians(20), 1.0), (np.radians(50), 16 / 9), (np.radians(90), 0.5), (2.5, 3.0)],
)
def test_points_match_clip_space_reference(fov_y, aspect):
    rng = np.random.default_rng(int(fov_y * 1000) + int(aspect * 10))
    for _ in range(5):
        position, look, up = _random_camera(rng)
        near, far = rng.uniform(0.05, 1.0), rng.uniform(5, 30)
        fr = Frustum.from_camera(position, look, up, fov_y, aspect, near, far)
        # Sample around the camera, densest near the look direction so many are inside.
        d = look / np.linalg.norm(look)
        spread = min(0.6 * np.tan(fov_y / 2) * max(aspect, 1.0), 0.8)
        pts = (
            position
            + d * rng.uniform(-2, far * 1.2, (4000, 1))
            + rng.normal(scale=far * spread, size=(4000, 3))
        )
        ref, margin = _clip_space_inside(pts, position, look, up, fov_y, aspect, near, far)
        got = fr.contains_points(pts)
        clear = np.abs(margin) > 1e-6  # skip points within rounding of a plane
        assert clear.mean() > 0.99
        np.testing.assert_array_equal(got[clear], ref[clear])
        assert 50 < ref.sum() < 3950  # the comparison saw both answers


def test_normals_point_inward_and_are_unit():
    rng = np.random.default_rng(7)
    for _ in range(50):
        position, look, up = _random_camera(rng)
        fr = Frustum.from_camera(
            position, look, up, rng.uniform(0.1, 3.0), rng.uniform(0.2, 5), 0.1, 50.0
        )
        np.testing.assert_allclose(np.linalg.norm(fr.normals, axis=1), 1.0)
        centre = fr.corners.mean(axis=0)
        assert np.all(fr.signed_distances(centre) > 0)
        # every corner lies on (or in front of) every plane
        assert np.all(fr.signed_distances(fr.corners) > -1e-9)


def test_blender_camera_basis_axis_aligned():
    # Camera at origin looking along +Y with Z up (Blender's default front view).
    fr = Frustum.from_camera([0, 0, 0], [0, 1, 0], [0, 0, 1], np.radians(90), 2.0, 1.0, 10.0)
    np.testing.assert_allclose(fr.right, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(fr.up, [0, 0, 1], atol=1e-12)
    names = dict(zip(PLANE_NAMES, fr.normals, strict=True))
    np.testing.assert_allclose(names["near"], [0, 1, 0])
    np.testing.assert_allclose(names["far"], [0, -1, 0])
    assert names["left"][0] > 0 and names["right"][0] < 0
    assert names["top"][2] < 0 and names["bottom"][2] > 0
    # near rectangle: half height 1 (tan 45), half width 2; top-left is (-2, 1, 1)
    np.testing.assert_allclose(fr.near_corners[0], [-2, 1, 1], atol=1e-12)
    pts = np.array(
        [
            [0, 5, 0],  # centre of view
            [0, 0.5, 0],  # before near
            [0, 11, 0],  # beyond far
            [9, 5, 0],  # right, outside (half width at y=5 is 10) -> inside
            [11, 5, 0],  # outside right
            [0, 5, 4.9],  # just under top (half height 5)
            [0, 5, -5.1],  # below bottom
            [0, -5, 0],  # behind camera
        ]
    )
    np.testing.assert_array_equal(
        fr.contains_points(pts), [True, False, False, True, False, True, False, False]
    )


def test_on_plane_is_outside_strict_eq14_and_tolerance():
    fr = Frustum.from_camera([0, 0, 0], [0, 1, 0], [0, 0, 1], np.radians(90), 1.0, 1.0, 10.0)
    on_near = np.array([0.0, 1.0, 0.0])
    on_far = np.array([0.0, 10.0, 0.0])
    assert not fr.contains_points(on_near)
    assert not fr.contains_points(on_far)
    assert fr.contains_points(on_near, tolerance=1e-9)
    assert fr.contains_points(np.array([0.0, 1.0 + 1e-9, 0.0]))
    assert fr.contains_points(np.zeros((2, 3, 3))).shape == (2, 3)


def test_spheres():
    fr = Frustum.from_camera([0, 0, 0], [0, 1, 0], [0, 0, 1], np.radians(90), 1.0, 1.0, 10.0)
    centres = np.array(
        [
            [0, 5, 0],  # inside
            [0, 0, 0],  # camera position, radius reaches past near
            [0, -3, 0],  # behind, radius too small
            [0, 12, 0],  # beyond far by 2
            [0, 12, 0],
            [8, 5, 0],  # outside the right plane by 3/sqrt2 ~ 2.12
            [8, 5, 0],
        ]
    )
    radii = np.array([0.1, 1.5, 2.0, 1.9, 2.1, 2.0, 2.2])
    np.testing.assert_array_equal(
        fr.intersects_spheres(centres, radii), [True, True, False, False, True, False, True]
    )
    # zero radius equals the (inclusive) point test
    assert fr.intersects_spheres(np.array([0, 5, 0.0]), 0.0)


def test_spheres_never_cull_intersecting_ones():
    rng = np.random.default_rng(3)
    fr = Frustum.from_fov_x([1, 2, 3], [1, 1, -0.2], [0, 0, 1], np.radians(70), 16 / 9, 0.5, 20)
    centres = rng.uniform(-25, 25, (3000, 3)) + np.array([1, 2, 3])
    radii = rng.uniform(0.1, 4, 3000)
    keep = fr.intersects_spheres(centres, radii)
    # sample points inside each sphere; any inside the frustum means intersecting
    dirs = rng.normal(size=(3000, 40, 3))
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    samples = centres[:, None] + dirs * radii[:, None, None] * rng.uniform(0, 1, (3000, 40, 1))
    touches = np.any(fr.contains_points(samples), axis=1)
    assert touches.sum() > 100
    assert np.all(keep[touches])
    assert (~keep).sum() > 1000  # it does cull


def test_aabbs():
    fr = Frustum.from_camera([0, 0, 0], [0, 1, 0], [0, 0, 1], np.radians(90), 1.0, 1.0, 10.0)
    mins = np.array([[-1, 4, -1], [-1, -5, -1], [20, 4, -1], [-100, 5, -100], [-1, 9.5, -1]])
    maxs = np.array([[1, 6, 1], [1, -2, 1], [22, 6, 1], [100, 6, 100], [1, 30, 1]])
    np.testing.assert_array_equal(
        fr.intersects_aabbs(mins, maxs), [True, False, False, True, True]
    )
    # a box containing the whole frustum is kept
    assert fr.intersects_aabbs(np.full(3, -100.0), np.full(3, 100.0))


def test_aabbs_conservative_random():
    rng = np.random.default_rng(11)
    fr = Frustum.from_camera([0, 0, 2], [0.3, 1, -0.4], [0, 0, 1], np.radians(40), 1.5, 0.3, 15)
    mins = rng.uniform(-20, 20, (3000, 3))
    maxs = mins + rng.uniform(0.1, 5, (3000, 3))
    keep = fr.intersects_aabbs(mins, maxs)
    samples = mins[:, None] + (maxs - mins)[:, None] * rng.uniform(0, 1, (3000, 60, 3))
    touches = np.any(fr.contains_points(samples), axis=1)
    assert touches.sum() > 50
    assert np.all(keep[touches])
    assert (~keep).sum() > 1500


def test_fov_x_variant_and_blender_fov():
    fov_x = np.radians(60)
    aspect = 16 / 9
    fy = fov_y_from_fov_x(fov_x, aspect)
    assert np.tan(fy / 2) * aspect == pytest.approx(np.tan(fov_x / 2))
    a = Frustum.from_fov_x([0, 0, 0], [0, 1, 0], [0, 0, 1], fov_x, aspect, 0.1, 100)
    b = Frustum.from_camera([0, 0, 0], [0, 1, 0], [0, 0, 1], fy, aspect, 0.1, 100)
    np.testing.assert_allclose(a.normals, b.normals)
    # the horizontal half-angle of the side planes is fov_x / 2
    left = a.normals[PLANE_NAMES.index("left")]
    assert np.arctan2(left[1], left[0]) == pytest.approx(fov_x / 2)
    assert blender_fov_y(fov_x, aspect, "AUTO") == pytest.approx(fy)
    assert blender_fov_y(fov_x, 0.5, "AUTO") == pytest.approx(fov_x)  # portrait
    assert blender_fov_y(fov_x, aspect, "VERTICAL") == pytest.approx(fov_x)
    assert blender_fov_y(fov_x, 0.5, "HORIZONTAL") == pytest.approx(fov_y_from_fov_x(fov_x, 0.5))
    with pytest.raises(ValueError, match="sensor_fit"):
        blender_fov_y(1.0, 1.0, "DIAGONAL")


def test_from_matrix_blender_camera():
    # Camera at (0, -10, 0) rotated 90 degrees about X: looks along +Y, up +Z.
    m = np.array([[1, 0, 0, 0], [0, 0, -1, -10], [0, 1, 0, 0], [0, 0, 0, 1.0]])
    a = Frustum.from_matrix(m, 0.8, 1.5, 0.1, 100)
    b = Frustum.from_camera([0, -10, 0], [0, 1, 0], [0, 0, 1], 0.8, 1.5, 0.1, 100)
    np.testing.assert_allclose(a.normals, b.normals, atol=1e-12)
    np.testing.assert_allclose(a.points, b.points, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"look_direction": [0, 0, 0]},
        {"up": [0, 2, 0]},  # parallel to look
        {"fov_y": 0.0},
        {"fov_y": np.pi},
        {"aspect": 0.0},
        {"near": 0.0},
        {"near": 5.0, "far": 5.0},
    ],
)
def test_validation(kwargs):
    args = dict(
        position=[0, 0, 0],
        look_direction=[0, 1, 0],
        up=[0, 0, 1],
        fov_y=1.0,
        aspect=1.0,
        near=0.1,
        far=10.0,
    )
    args.update(kwargs)
    with pytest.raises(ValueError):
        Frustum.from_camera(**args)
