"""Tests of the procedural tileable normal maps (seed 4.2)."""

from __future__ import annotations

import numpy as np
import pytest

from chance_island_addon.core import normalmap as nm


def _noise(seed=1, size=128, octaves=5, **kw):
    return nm.tileable_noise(size, octaves, np.random.default_rng(seed), **kw)


def test_noise_range_dtype_and_determinism():
    a = _noise(7)
    assert a.shape == (128, 128) and a.dtype == np.float32
    assert a.min() == 0.0 and a.max() == 1.0
    np.testing.assert_array_equal(a, _noise(7))
    assert not np.array_equal(a, _noise(8))
    assert a.std() > 0.05  # not flat


def _seam_ratio(h, axis):
    """Largest jump across the wrap seam over the largest jump inside the image."""
    inner = np.abs(np.diff(h, axis=axis)).max()
    first = np.take(h, 0, axis=axis)
    last = np.take(h, -1, axis=axis)
    return np.abs(first - last).max() / inner


@pytest.mark.parametrize("size", [64, 100, 256])
def test_noise_is_tileable(size):
    h = _noise(3, size=size, octaves=6).astype(np.float64)
    # left/right and top/bottom edges continue into each other like any two
    # neighbouring columns/rows do
    assert _seam_ratio(h, axis=1) <= 1.0
    assert _seam_ratio(h, axis=0) <= 1.0
    # and the seam is statistically like an interior step (no hidden discontinuity)
    interior = np.abs(np.diff(h, axis=1)).mean()
    seam = np.abs(h[:, 0] - h[:, -1]).mean()
    assert seam < 2.0 * interior


def test_non_tileable_noise_would_fail_the_seam_check():
    # Guard that the tileability test can fail: a smooth ramp has a big seam.
    ramp = np.tile(np.linspace(0, 1, 64), (64, 1))
    assert _seam_ratio(ramp, axis=1) > 10


def test_noise_fast_at_512():
    # Not a timing assertion: just that 512^2 with many octaves works and is sane.
    h = nm.tileable_noise(512, 8, np.random.default_rng(0))
    assert h.shape == (512, 512)
    assert np.isfinite(h).all()


def test_noise_validation():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="size"):
        nm.tileable_noise(2, 3, rng)
    with pytest.raises(ValueError, match="octaves"):
        nm.tileable_noise(64, 0, rng)
    with pytest.raises(ValueError, match="persistence"):
        nm.tileable_noise(64, 2, rng, persistence=0.0)


def test_flat_height_gives_up_normals():
    n = nm.height_to_normal(np.full((16, 20), 3.5), strength=4.0)
    assert n.shape == (16, 20, 3) and n.dtype == np.float32
    np.testing.assert_array_equal(n, np.broadcast_to([0, 0, 1], n.shape))
    np.testing.assert_array_equal(nm.height_to_normal(_noise(), 0.0)[..., 2], 1.0)


def test_normals_unit_length_and_tileable():
    n = nm.height_to_normal(_noise(5), strength=20.0)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-6)
    assert np.all(n[..., 2] > 0)
    assert n[..., :2].std() > 0.05
    for c in range(3):
        assert _seam_ratio(n[..., c].astype(np.float64), axis=1) <= 1.0
        assert _seam_ratio(n[..., c].astype(np.float64), axis=0) <= 1.0
    # wrap-around: normals of a rolled height map are the rolled normals
    h = _noise(5)
    rolled = nm.height_to_normal(np.roll(h, (7, -3), axis=(0, 1)), 20.0)
    np.testing.assert_allclose(rolled, np.roll(n, (7, -3), axis=(0, 1)), atol=1e-6)


def test_slope_direction_convention():
    # height rising along +x (columns) and +y (rows, bottom-up): normal leans to -x, -y
    cols = np.arange(8.0)
    h = np.add.outer(cols * 0.0, cols)  # h = col
    n = nm.height_to_normal(h, 1.0)
    inner = n[:, 3]  # away from the wrap
    np.testing.assert_allclose(
        inner, np.broadcast_to([-1, 0, 1] / np.sqrt(2), inner.shape), atol=1e-6
    )
    n = nm.height_to_normal(h.T, 1.0)
    np.testing.assert_allclose(n[3, 2], [0, -1 / np.sqrt(2), 1 / np.sqrt(2)], atol=1e-6)


def test_encode_decode_round_trip():
    n = nm.height_to_normal(_noise(9, size=32), strength=10.0)
    rgba = nm.encode_normal_rgba(n)
    assert rgba.shape == (32, 32, 4) and rgba.dtype == np.float32
    assert rgba.flags.c_contiguous and rgba.ravel().size == 32 * 32 * 4
    assert rgba.min() >= 0 and rgba.max() <= 1
    np.testing.assert_array_equal(rgba[..., 3], 1.0)
    np.testing.assert_allclose(nm.decode_normal(rgba), n, atol=1e-6)
    # flat normal is the familiar (0.5, 0.5, 1) lilac
    flat = nm.encode_normal_rgba(np.broadcast_to([0.0, 0, 1], (1, 1, 3)))
    np.testing.assert_allclose(flat[0, 0], [0.5, 0.5, 1, 1])
    np.testing.assert_allclose(nm.decode_normal(flat[0, 0]), [0, 0, 1])


def test_mix_normals_70_30():
    a = np.array([1.0, 0, 0])
    b = np.array([0, 0, 1.0])
    m = nm.mix_normals(a, b)
    np.testing.assert_allclose(m, np.array([0.7, 0, 0.3]) / np.hypot(0.7, 0.3), atol=1e-6)
    np.testing.assert_allclose(nm.mix_normals(a, b, 1.0), a)
    with pytest.raises(ValueError):
        nm.mix_normals(a, b, 1.5)


def test_normal_map_rgba_deterministic():
    a = nm.normal_map_rgba(64, 4, 1.0, np.random.default_rng(11))
    b = nm.normal_map_rgba(64, 4, 1.0, np.random.default_rng(11))
    np.testing.assert_array_equal(a, b)
    assert a.shape == (64, 64, 4) and a.dtype == np.float32


@pytest.mark.parametrize(("size", "strength"), [(64, 1.0), (64, 2.5), (128, 1.0)])
def test_normal_map_rgba_is_the_height_to_normal_maths(size, strength):
    """The pixels are the normals of the same noise at ``strength * size / 64``."""
    rgba = nm.normal_map_rgba(size, 4, strength, np.random.default_rng(11))
    h = nm.tileable_noise(size, 4, np.random.default_rng(11)).astype(np.float64)
    # Central differences with wrap-around, written out (x along columns, y along rows).
    p = np.pad(h, 1, mode="wrap")
    dhdx = (p[1:-1, 2:] - p[1:-1, :-2]) / 2.0
    dhdy = (p[2:, 1:-1] - p[:-2, 1:-1]) / 2.0
    s = strength * size / 64.0
    n = np.stack([-s * dhdx, -s * dhdy, np.ones_like(h)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    np.testing.assert_allclose(rgba[..., :3], n * 0.5 + 0.5, atol=1e-6)
    np.testing.assert_array_equal(rgba[..., 3], 1.0)
    # Not a flat map: the normals tilt, by the amount the strength asks for.
    decoded = nm.decode_normal(rgba)
    slope = np.hypot(decoded[..., 0], decoded[..., 1]) / decoded[..., 2]
    np.testing.assert_allclose(slope, s * np.hypot(dhdx, dhdy), rtol=1e-4, atol=1e-5)
    assert slope.max() > 0.02 * strength
