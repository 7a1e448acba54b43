"""Tests of the post-effect reference kernels (seed 4.7-4.13)."""

from __future__ import annotations

import numpy as np
import pytest

from chance_island_addon.core import effects as fx


@pytest.fixture
def img():
    """A random RGBA image (rows bottom-up) with a varied alpha."""
    rng = np.random.default_rng(42)
    a = rng.uniform(0, 1, (24, 32, 4))
    return a


def test_greyscale_bt601_and_bt709(img):
    g = fx.greyscale(img)
    assert g.shape == img.shape
    np.testing.assert_array_equal(g[..., 0], g[..., 1])
    np.testing.assert_array_equal(g[..., 1], g[..., 2])
    r, gr, b = img[..., 0], img[..., 1], img[..., 2]
    np.testing.assert_allclose(g[..., 0], 0.299 * r + 0.587 * gr + 0.114 * b)
    np.testing.assert_array_equal(g[..., 3], img[..., 3])  # alpha kept
    g709 = fx.greyscale(img[..., :3], "BT709")
    np.testing.assert_allclose(g709[..., 2], 0.2126 * r + 0.7152 * gr + 0.0722 * b)
    # white stays white with both weight sets (they sum to 1)
    for w in ("BT601", "BT709"):
        np.testing.assert_allclose(fx.greyscale(np.ones((2, 2, 3)), w), 1.0)
    with pytest.raises(ValueError, match="BT601"):
        fx.greyscale(img, "BT2020")


def test_greyscale_keeps_float32():
    a = np.ones((3, 3, 4), np.float32)
    assert fx.greyscale(a).dtype == np.float32
    with pytest.raises(ValueError, match="shape"):
        fx.greyscale(np.ones((3, 3)))


def test_sepia_is_grey_plus_offset_clamped(img):
    s = fx.sepia(img)
    g = fx.greyscale(img)[..., 0]
    for c, off in enumerate((0.314, 0.169, -0.090)):
        np.testing.assert_allclose(s[..., c], np.clip(g + off, 0, 1))
    np.testing.assert_array_equal(s[..., 3], img[..., 3])
    assert s[..., :3].min() >= 0 and s[..., :3].max() <= 1
    # mid grey by hand
    mid = fx.sepia(np.full((1, 1, 3), 0.5))[0, 0]
    np.testing.assert_allclose(mid, [0.814, 0.669, 0.41])
    # white clamps red and green to 1; black clamps blue to 0
    np.testing.assert_allclose(fx.sepia(np.ones((1, 1, 3)))[0, 0], [1, 1, 0.91])
    np.testing.assert_allclose(fx.sepia(np.zeros((1, 1, 3)))[0, 0], [0.314, 0.169, 0])


def test_line_blur_weights_equation_17():
    w = fx.line_blur_weights(4)
    raw = 1 - np.abs(np.arange(-4, 5)) / 4
    np.testing.assert_allclose(w, raw / raw.sum())
    assert w.sum() == pytest.approx(1.0)
    assert w[0] == 0 and w[-1] == 0 and np.argmax(w) == 4
    np.testing.assert_allclose(fx.line_blur_weights(1), [0, 1, 0])
    with pytest.raises(ValueError):
        fx.line_blur_weights(0)


def test_gaussian_weights():
    w = fx.gaussian_weights(6)
    assert len(w) == 13 and w.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(w, w[::-1])
    # sigma = radius / 3: the end tap is exp(-4.5) of the centre
    assert w[0] / w[6] == pytest.approx(np.exp(-4.5))
    np.testing.assert_allclose(fx.gaussian_weights(0), [1.0])
    assert fx.gaussian_weights(3, sigma=100)[0] == pytest.approx(1 / 7, rel=1e-3)
    with pytest.raises(ValueError):
        fx.gaussian_weights(-1)


def test_separable_blur_keeps_mean_lowers_variance():
    rng = np.random.default_rng(0)
    # With edge clamping the mean is kept only approximately (border pixels weigh a
    # little more); see the impulse test below for the exact case.
    a = rng.uniform(0, 1, (40, 50, 3))
    b = fx.separable_blur(a, fx.gaussian_weights(4))
    assert b.shape == a.shape
    assert abs(b.mean() - a.mean()) < 0.01
    assert b.var() < 0.3 * a.var()
    # flat stays flat (weights sum to 1, edges clamped)
    flat = np.full((10, 12, 4), 0.37)
    np.testing.assert_allclose(fx.separable_blur(flat, fx.line_blur_weights(3)), 0.37)


def test_separable_blur_impulse_response_is_outer_product():
    a = np.zeros((21, 21, 3))
    a[10, 10] = 1.0
    wx = fx.gaussian_weights(3)
    wy = fx.line_blur_weights(4)
    b = fx.separable_blur(a, wx, wy)
    expected = np.zeros((21, 21))
    expected[6:15, 7:14] = np.outer(wy, wx)
    np.testing.assert_allclose(b[..., 0], expected, atol=1e-15)
    # mean kept exactly when nothing reaches the edge
    assert b.sum() == pytest.approx(a.sum())


def test_edge_clamp():
    a = np.zeros((1, 5, 3))
    a[0, 0] = 1.0  # bright left border
    b = fx.convolve_1d(a, np.array([0.25, 0.5, 0.25]), axis=1)
    # the left neighbour of column 0 is column 0 itself
    np.testing.assert_allclose(b[0, :, 0], [0.75, 0.25, 0, 0, 0])


def test_bright_pass_equations_18_19():
    a = np.array([[[0.9, 0.1, 0.1, 0.5], [0.3, 0.4, 0.2, 1.0], [0.5, 0.5, 0.5, 1.0]]])
    b = fx.bright_pass(a, 0.5)
    # max component: a pure-ish red 0.9 passes, though its mean is only 0.37
    np.testing.assert_allclose(b[0, 0], [0.9, 0.9, 0.9, 1.0])
    np.testing.assert_allclose(b[0, 1], [0, 0, 0, 0])
    np.testing.assert_allclose(b[0, 2], [0, 0, 0, 0])  # i == cutoff is not bright


def test_bloom_adds_glow_around_bright_spots_only():
    a = np.full((31, 31, 4), 0.2)
    a[15, 15, :3] = 5.0
    out = fx.bloom(a, cutoff=1.0, radius=5, strength=0.5, passes=2)
    np.testing.assert_array_equal(out[..., 3], a[..., 3])
    assert out[15, 18, 0] > 0.2 + 1e-3  # glow spreads to neighbours
    np.testing.assert_allclose(out[0, 0, :3], 0.2)  # far corner untouched
    assert np.all(out[..., :3] >= a[..., :3])
    # energy added = strength * bright energy (blur keeps the sum here)
    added = (out - a)[..., 0].sum()
    assert added == pytest.approx(0.5 * 5.0)
    # nothing above the cutoff: no change
    np.testing.assert_allclose(fx.bloom(np.full((8, 8, 3), 0.4), 0.5, 3), 0.4)


def test_edge_detect_zero_on_flat_and_finds_a_step():
    flat = np.full((16, 16, 3), 0.6)
    np.testing.assert_array_equal(fx.edge_detect(flat, 1, 0.01)[..., :3], 0.0)
    # a gentle ramp below the threshold is not an edge
    ramp = np.repeat(np.linspace(0, 0.3, 16)[None, :, None], 16, 0).repeat(3, 2)
    assert np.all(fx.edge_detect(ramp, 1, 0.05) == 0)
    # ... but a wider range adds the steps up and finds it (seed: range finds more)
    assert np.any(fx.edge_detect(ramp, 3, 0.05) > 0)
    step = np.zeros((8, 8, 4))
    step[:, 4:, :3] = 0.9
    step[..., 3] = 1
    e = fx.edge_detect(step, 1, 0.1)
    np.testing.assert_allclose(e[:, 3, 0], 0.9)  # both sides of the step are marked
    np.testing.assert_allclose(e[:, 4, 0], 0.9)
    np.testing.assert_array_equal(e[:, [0, 1, 2, 5, 6, 7], :3], 0)
    np.testing.assert_array_equal(e[..., 3], 1)
    # intensity is the plain mean: a pure red step of 0.9 differs by 0.3
    red = np.zeros((4, 4, 3))
    red[:, 2:, 0] = 0.9
    np.testing.assert_allclose(fx.edge_detect(red, 1, 0.1)[0, 1, 0], 0.3)


def test_cel_shade_black_outlines():
    rng = np.random.default_rng(1)
    a = rng.uniform(0.2, 1, (8, 8, 4))
    step = np.zeros((8, 8, 3))
    step[:, 4:] = 1.0
    edges = fx.edge_detect(step, 1, 0.1)
    out = fx.cel_shade(a, edges)
    np.testing.assert_array_equal(out[:, 3:5, :3], 0)  # outline black
    np.testing.assert_array_equal(out[:, :3], a[:, :3])  # elsewhere the image
    np.testing.assert_array_equal(out[..., 3], a[..., 3])
    # 2-D edge masks work too
    np.testing.assert_array_equal(fx.cel_shade(a, edges[..., 0]), out)
    with pytest.raises(ValueError, match="match"):
        fx.cel_shade(a, np.zeros((4, 4)))


def test_trail_weights_sum_one_and_halve():
    for n in (1, 2, 5, 12):
        w = fx.trail_weights(n)
        assert w.sum() == pytest.approx(1.0)
        np.testing.assert_allclose(w[1:] / w[:-1], 0.5)
    np.testing.assert_allclose(fx.trail_weights(3), [4 / 7, 2 / 7, 1 / 7])
    with pytest.raises(ValueError):
        fx.trail_weights(0)


def test_trail_blend_matches_seed_nesting_normalised():
    rng = np.random.default_rng(3)
    frames = rng.uniform(0, 1, (5, 6, 7, 4))
    f0, f1, f2, f3, f4 = frames
    nested = f0 + 0.5 * (f1 + 0.5 * (f2 + 0.5 * (f3 + 0.5 * f4)))
    np.testing.assert_allclose(fx.trail_blend(frames), nested / (31 / 16))
    np.testing.assert_allclose(fx.trail_blend(list(frames)), fx.trail_blend(frames))
    # a static scene is unchanged: brightness kept
    still = np.repeat(f0[None], 4, 0)
    np.testing.assert_allclose(fx.trail_blend(still), f0)


def test_rain_displace_moves_the_scene_up_and_darkens():
    h, w = 100, 6
    scene = np.zeros((h, w, 4))
    scene[..., 3] = 1.0
    scene[:, :, :3] = np.arange(h)[:, None, None] / h  # brighter upward (row 0 = bottom)
    scene[40, :, :3] = 5.0  # a marker line
    rain = np.zeros((h, w))
    out = fx.rain_displace(scene, rain)
    np.testing.assert_allclose(out, scene)  # no rain, no change
    rain[:, 3:] = 1.0  # full rain on the right half
    out = fx.rain_displace(scene, rain, shift=0.03, darken=0.0)
    # 0.03 of 100 rows = 3 rows up: the marker appears at row 43 under the rain
    assert out[43, 4, 0] == pytest.approx(5.0)
    assert out[40, 4, 0] == pytest.approx(37 / 100)
    np.testing.assert_allclose(out[:, :3], scene[:, :3])
    # darkening
    dark = fx.rain_displace(scene, rain * 0.5, shift=0.0, darken=0.4)
    np.testing.assert_allclose(dark[:, 4, :3], scene[:, 4, :3] * 0.8)
    np.testing.assert_array_equal(dark[..., 3], 1.0)  # alpha not darkened
    # fractional shift interpolates between rows
    half = fx.rain_displace(scene, np.full((h, w), 0.5), shift=0.03, darken=0.0)
    assert half[60, 0, 0] == pytest.approx((60 - 1.5) / 100)
    # bottom rows clamp to the edge
    assert out[0, 4, 0] == pytest.approx(0.0)
    # an RGB rain image uses its mean
    rgb_rain = np.repeat(rain[..., None], 3, 2)
    np.testing.assert_allclose(fx.rain_displace(scene, rgb_rain, darken=0.0), out)


def test_sepia_offset_in_gamma_keeps_black_dark_and_white_warm():
    img = np.array([[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.18, 0.18, 0.18]]])
    lin = fx.sepia(img, gamma=1.0)
    np.testing.assert_allclose(lin[0, 0], [0.314, 0.169, 0.0], atol=1e-6)  # the seed's form
    out = fx.sepia(img, gamma=2.2)
    np.testing.assert_allclose(out[0, 0], [0.314**2.2, 0.169**2.2, 0.0], atol=1e-6)
    np.testing.assert_allclose(out[0, 1], [1.0, 1.0, 0.91**2.2], atol=1e-6)
    mid = 0.18 ** (1 / 2.2)
    np.testing.assert_allclose(out[0, 2], (mid + np.array(fx.SEPIA_OFFSET)) ** 2.2, atol=1e-6)
    with pytest.raises(ValueError, match="gamma"):
        fx.sepia(img, gamma=0.0)
