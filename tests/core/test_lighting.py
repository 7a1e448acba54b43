"""Tests of the Blinn-Phong reference (seed equations 1-6) and Gouraud versus Phong."""

from __future__ import annotations

import numpy as np
import pytest

from chance_island_addon.core import lighting as lt

UP = np.array([0.0, 0.0, 1.0])


def test_diffuse_equation_1():
    n = np.array([[0, 0, 1.0], [0, 0, 1.0], [0, 0, 1.0]])
    l_dir = lt.normalize(np.array([[0, 0, 1.0], [1, 0, 1.0], [0, 0, -1.0]]))
    d = lt.diffuse(n, l_dir, np.array([0.5, 1.0, 0.25]), np.array([2.0, 1.0, 1.0]))
    np.testing.assert_allclose(d[0], [1.0, 1.0, 0.25])
    np.testing.assert_allclose(d[1], np.array([1.0, 1.0, 0.25]) * np.sqrt(0.5))
    np.testing.assert_allclose(d[2], 0.0)  # facing away: max(., 0)


def test_view_and_half_vectors():
    v = lt.view_direction([0, 0, 10.0], np.array([[0, 0, 0.0], [10, 0, 10.0]]))
    np.testing.assert_allclose(v, [[0, 0, 1], [-1, 0, 0]])
    h = lt.half_vector(np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    np.testing.assert_allclose(h, [np.sqrt(0.5), np.sqrt(0.5), 0])
    np.testing.assert_allclose(np.linalg.norm(h), 1.0)


def test_specular_equations_4_5():
    n = np.array([0, 0, 1.0])
    h = lt.normalize(np.array([0, 1.0, 1.0]))
    s = lt.specular(n, h, 8.0, np.array([1.0, 0.5, 0.0]), np.array([1.0, 1.0, 1.0]))
    k = np.sqrt(0.5) ** 8
    np.testing.assert_allclose(s, [k, 0.5 * k, 0.0])
    # n . h < 0 gives no highlight
    assert np.all(lt.specular(n, -h, 8.0, 1.0, 1.0) == 0.0)


def test_shade_equation_6_sun_by_hand():
    mat = lt.PhongMaterial(
        colour=(0.5, 0.5, 0.5),
        specular_colour=(1, 1, 1),
        shininess=4.0,
        emissive=(0.1, 0.0, 0.0),
    )
    sun = lt.Light(
        "SUN", colour=(1, 1, 1), intensity=2.0, direction=(0, -1, -1), ambient=(0.05, 0.05, 0.05)
    )
    p = np.zeros(3)
    n = UP
    eye = np.array([0.0, 0.0, 5.0])
    tex = np.array([1.0, 0.5, 1.0])
    c = lt.shade(p, n, eye, mat, sun, tex)
    # l = normalize(0,1,1); n.l = sqrt(.5); v = (0,0,1); h = normalize(0,1,1+sqrt2)
    nl = np.sqrt(0.5)
    h = lt.normalize(np.array([0, nl, nl + 1]))
    k = h[2] ** 4
    lit = np.array([0.1, 0, 0]) + nl * 0.5 * 2.0 + 0.05
    expected = lit * tex + k * 2.0
    np.testing.assert_allclose(c, expected)


def test_shade_vectorised_shapes_and_multiple_lights_add():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(4, 5, 3))
    nrm = lt.normalize(rng.normal(size=(4, 5, 3)))
    eye = np.array([0, 0, 10.0])
    mat = lt.PhongMaterial()
    a = lt.Light("SUN", direction=(0.3, 0.2, -1))
    b = lt.Light("POINT", position=(1, 2, 3), colour=(1, 0.5, 0.2))
    both = lt.shade(pts, nrm, eye, mat, [a, b])
    assert both.shape == (4, 5, 3)
    np.testing.assert_allclose(
        both, lt.shade(pts, nrm, eye, mat, a) + lt.shade(pts, nrm, eye, mat, b)
    )
    # Per-point result equals the vectorised one.
    one = lt.shade(pts[2, 3], nrm[2, 3], eye, mat, [a, b])
    np.testing.assert_allclose(one, both[2, 3])


def test_point_light_direction_and_attenuation():
    mat = lt.PhongMaterial(colour=(1, 1, 1), specular_colour=(0, 0, 0))
    pts = np.array([[0, 0, 0.0], [0, 0, 0.0]])
    plain = lt.Light("POINT", position=(0, 0, 2.0))
    inv_sq = lt.Light("POINT", position=(0, 0, 2.0), attenuation=(0, 0, 1))
    np.testing.assert_allclose(lt.shade(pts, UP, [0, 0, 5], mat, plain), 1.0)
    np.testing.assert_allclose(lt.shade(pts, UP, [0, 0, 5], mat, inv_sq), 0.25)
    # light off to the side at 45 degrees
    side = lt.Light("POINT", position=(3.0, 0, 3.0))
    np.testing.assert_allclose(lt.shade(pts[0], UP, [0, 0, 5], mat, side), np.sqrt(0.5))
    # below the surface: unlit
    below = lt.Light("POINT", position=(0, 0, -1.0))
    np.testing.assert_allclose(lt.shade(pts[0], UP, [0, 0, 5], mat, below), 0.0)


def test_spot_cone_and_blend():
    mat = lt.PhongMaterial(colour=(1, 1, 1), specular_colour=(0, 0, 0))
    spot = lt.Light(
        "SPOT",
        position=(0, 0, 1.0),
        direction=(0, 0, -1),
        spot_angle=np.radians(60),
        spot_blend=0.5,
    )
    x = np.linspace(0, 2, 201)
    pts = np.stack([x, np.zeros_like(x), np.zeros_like(x)], -1)
    c = lt.shade(pts, UP, [0, 0, 5], mat, spot)[:, 0]
    half = np.radians(30)
    outside = np.arctan(x) > half
    assert np.all(c[outside] == 0.0)
    assert c[0] == pytest.approx(1.0)
    # Spot factor is monotone decreasing away from the axis and smooth in [0, 1].
    f = lt.spot_factor(np.cos(np.arctan(x)), np.radians(60), 0.5)
    assert np.all(np.diff(f) <= 1e-12)
    assert np.all((f >= 0) & (f <= 1))
    assert 0 < f[np.argmin(np.abs(np.arctan(x) - half * 0.98))] < 1  # inside the blend ramp
    # hard edge
    hard = lt.spot_factor(np.cos(np.array([0.1, 0.5, 0.6])), 1.0 * 2 * 0.55, 0.0)
    np.testing.assert_array_equal(hard, [1.0, 1.0, 0.0])


def test_validation():
    with pytest.raises(ValueError, match="Light.kind"):
        lt.Light("AREA")
    with pytest.raises(ValueError, match="spot_blend"):
        lt.Light("SPOT", spot_blend=2.0)
    with pytest.raises(ValueError, match="direction"):
        lt.Light("SUN", direction=(0, 0, 0))
    with pytest.raises(ValueError, match="shininess"):
        lt.PhongMaterial(shininess=-1.0)
    with pytest.raises(ValueError, match="colour"):
        lt.PhongMaterial(colour=(1, 1))


def test_zero_normal_is_finite():
    c = lt.shade(np.zeros(3), np.zeros(3), [0, 0, 1], lt.PhongMaterial(), lt.Light())
    assert np.all(np.isfinite(c))


def _coarse_quad():
    """A 2 m quad split into two triangles, vertex normals flat (0, 0, 1)."""
    verts = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0.0]])
    normals = np.tile(UP, (4, 1))
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    bary = lt.triangle_barycentrics(16)
    face_ids = np.repeat([0, 1], len(bary))
    return verts, normals, faces, face_ids, np.concatenate([bary, bary])


def test_gouraud_misses_a_highlight_in_the_middle_of_a_face():
    verts, normals, faces, face_ids, bary = _coarse_quad()
    mat = lt.PhongMaterial(colour=(0.2, 0.2, 0.2), specular_colour=(1, 1, 1), shininess=64)
    # Point light and eye straight above the centre: the highlight sits mid-quad,
    # far from every vertex.
    light = lt.Light("POINT", position=(0, 0, 1.0))
    eye = np.array([0, 0, 1.0])
    phong = lt.shade_phong(verts, normals, faces, face_ids, bary, eye, mat, light)
    gouraud = lt.shade_gouraud(verts, normals, faces, face_ids, bary, eye, mat, light)
    assert phong.shape == gouraud.shape == (len(bary), 3)
    # At the vertices the two models agree exactly.
    at_corner = np.isclose(bary.max(axis=1), 1.0)
    np.testing.assert_allclose(phong[at_corner], gouraud[at_corner])
    # Per pixel there is a bright highlight; per vertex it is lost.
    assert phong.max() > 1.0
    assert gouraud.max() < 0.3
    assert np.abs(phong - gouraud).max() > 0.7


def test_gouraud_equals_phong_when_shading_is_linear():
    # Flat sun light with no specular: colour is constant, both models agree.
    verts, normals, faces, face_ids, bary = _coarse_quad()
    mat = lt.PhongMaterial(specular_colour=(0, 0, 0))
    sun = lt.Light("SUN", direction=(0.2, 0.1, -1))
    tex = np.random.default_rng(0).uniform(size=(len(bary), 3))
    a = lt.shade_phong(verts, normals, faces, face_ids, bary, [0, 0, 3], mat, sun, tex)
    b = lt.shade_gouraud(verts, normals, faces, face_ids, bary, [0, 0, 3], mat, sun, tex)
    np.testing.assert_allclose(a, b)


def test_triangle_barycentrics():
    b = lt.triangle_barycentrics(4)
    assert b.shape == (15, 3)
    np.testing.assert_allclose(b.sum(axis=1), 1.0)
    assert np.all(b >= -1e-12)
    with pytest.raises(ValueError):
        lt.triangle_barycentrics(0)
