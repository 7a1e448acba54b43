"""Reference kernels of the post effects (seed sections 4.7-4.13) on float images.

The compositor node groups are tested against these functions pixel by pixel, so
each follows the seed's equation and documents what the seed leaves open.

Conventions
-----------
- Images are float arrays ``(H, W, 3)`` or ``(H, W, 4)`` (RGB or RGBA, scene-linear).
  Kernels work on RGB and pass alpha through unchanged unless the docstring says
  otherwise. Results are float64 unless the input is float32 (dtype is kept).
- Row order is **Blender's**: row 0 is the *bottom* of the picture (as in
  ``image.pixels`` and the compositor's Viewer/Render Result buffers), so "up" is
  increasing row index. Only :func:`rain_displace` depends on it.
- Neighbourhood operations clamp at the image edge (the border pixel repeats), like
  the compositor and like a GPU sampler with clamp-to-edge.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "GREY_WEIGHTS",
    "SEPIA_OFFSET",
    "greyscale",
    "sepia",
    "line_blur_weights",
    "gaussian_weights",
    "convolve_1d",
    "separable_blur",
    "bright_pass",
    "bloom",
    "intensity_mean",
    "edge_detect",
    "cel_shade",
    "trail_weights",
    "trail_blend",
    "rain_displace",
]

GREY_WEIGHTS = {
    "BT601": (0.299, 0.587, 0.114),  # ITU-R BT.601 (the seed's 0.184 blue is a typo)
    "BT709": (0.2126, 0.7152, 0.0722),  # ITU-R BT.709
}
"""Luma weights of equation 20, by name."""

SEPIA_OFFSET = (0.314, 0.169, -0.090)
"""The seed's sepia colour, added to the greyscale value (section 4.10)."""


def _check_image(img: np.ndarray, name: str = "img") -> np.ndarray:
    a = np.asarray(img)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise ValueError(f"{name} shape {a.shape}: expected (H, W, 3) or (H, W, 4)")
    if not np.issubdtype(a.dtype, np.floating):
        a = a.astype(float)
    return a


def _with_rgb(img: np.ndarray, rgb: np.ndarray) -> np.ndarray:
    """Copy of ``img`` with its RGB replaced (alpha, if any, kept)."""
    out = np.array(img, copy=True)
    out[..., :3] = rgb
    return out


# ------------------------------------------------------------- greyscale, sepia


def greyscale(img: np.ndarray, weights: str | Sequence[float] = "BT601") -> np.ndarray:
    """Equation 20: every channel set to ``dot(rgb, weights)``.

    Parameters
    ----------
    img:
        ``(H, W, 3|4)``.
    weights:
        ``"BT601"`` (0.299, 0.587, 0.114), ``"BT709"`` (0.2126, 0.7152, 0.0722), or
        three custom weights.

    Returns
    -------
    numpy.ndarray
        Same shape, R = G = B.
    """
    a = _check_image(img)
    if isinstance(weights, str) and weights not in GREY_WEIGHTS:
        raise ValueError(f"weights = {weights!r}: allowed values are BT601, BT709")
    w = GREY_WEIGHTS[weights] if isinstance(weights, str) else tuple(weights)
    if len(w) != 3:
        raise ValueError(f"weights = {weights!r}: expected 3 numbers")
    y = a[..., :3] @ np.asarray(w, dtype=a.dtype)
    return _with_rgb(a, y[..., None])


def sepia(
    img: np.ndarray, weights: str | Sequence[float] = "BT601", gamma: float = 1.0
) -> np.ndarray:
    """Sepia: greyscale plus (0.314, 0.169, -0.090), clamped to [0, 1].

    The seed adds its offset to display values; in linear light (``gamma`` 1, the
    literal form) the same offset lifts every shadow to a milky brown. With ``gamma``
    g the offset is added to ``grey ** (1 / g)`` and the sum raised back to ``g``:
    ``rgb = clip(max(grey, 0) ** (1 / g) + offset, 0, 1) ** g``.

    Parameters
    ----------
    img:
        ``(H, W, 3|4)``.
    weights:
        Greyscale weights, see :func:`greyscale`.
    gamma:
        The gamma the offset is added in (> 0); 1 is linear light.

    Returns
    -------
    numpy.ndarray
        Same shape; RGB in [0, 1], alpha unchanged.
    """
    if not gamma > 0:
        raise ValueError(f"gamma = {gamma!r}: must be > 0")
    g = greyscale(img, weights)
    grey = np.maximum(g[..., :3], 0.0) ** (1.0 / gamma)
    rgb = np.clip(grey + np.asarray(SEPIA_OFFSET, dtype=g.dtype), 0.0, 1.0) ** gamma
    return _with_rgb(g, rgb)


# ------------------------------------------------------------------------ blur


def line_blur_weights(range_: int) -> np.ndarray:
    """Equation 17's tent weights ``1 - |n| / range`` for n = -range..range, sum 1.

    The seed's equation is not normalised (its weights sum to ``range``, which would
    brighten the image); the weights here are divided by their sum so a flat image
    stays flat. The end taps ``n = +-range`` have weight 0, so ``range = 1`` is the
    identity.

    Parameters
    ----------
    range_:
        Blur range in pixels, >= 1.

    Returns
    -------
    numpy.ndarray
        ``(2 * range + 1,)``.
    """
    if int(range_) != range_ or range_ < 1:
        raise ValueError(f"range = {range_!r}: must be a whole number >= 1")
    n = np.arange(-range_, range_ + 1)
    w = 1.0 - np.abs(n) / range_
    return w / w.sum()


def gaussian_weights(radius: int, sigma: float | None = None) -> np.ndarray:
    """Normalised Gaussian taps ``exp(-n^2 / (2 sigma^2))`` for n = -radius..radius.

    Parameters
    ----------
    radius:
        Half width in pixels, >= 0 (0 gives the identity ``[1.0]``).
    sigma:
        Standard deviation in pixels. Default ``radius / 3``: the kernel reaches
        three sigma at its ends, the same shape as Blender's Gaussian filter
        (``RE_filter_value(R_FILTER_GAUSS)``) over a blur of size ``radius``.

    Returns
    -------
    numpy.ndarray
        ``(2 * radius + 1,)``, sum 1.
    """
    if int(radius) != radius or radius < 0:
        raise ValueError(f"radius = {radius!r}: must be a whole number >= 0")
    if radius == 0:
        return np.ones(1)
    if sigma is None:
        sigma = radius / 3.0
    if not sigma > 0:
        raise ValueError(f"sigma = {sigma!r}: must be positive")
    n = np.arange(-radius, radius + 1)
    w = np.exp(-(n * n) / (2.0 * sigma * sigma))
    return w / w.sum()


def convolve_1d(img: np.ndarray, weights: np.ndarray, axis: int) -> np.ndarray:
    """Correlate every channel with a centred 1-D kernel along ``axis``, edge clamped.

    ``out[i] = sum_n weights[n + r] * img[clamp(i + n)]`` for n = -r..r, which is the
    seed's equation 17 with arbitrary weights (the kernels here are symmetric, so
    correlation and convolution coincide).

    Parameters
    ----------
    img:
        ``(H, W, C)``.
    weights:
        Odd length ``2r + 1``.
    axis:
        0 for vertical (rows), 1 for horizontal (columns).
    """
    w = np.asarray(weights, dtype=float)
    if w.ndim != 1 or len(w) % 2 != 1:
        raise ValueError(f"weights length {w.shape}: must be 1-D with odd length")
    r = len(w) // 2
    pad = [(0, 0)] * img.ndim
    pad[axis] = (r, r)
    padded = np.pad(img, pad, mode="edge")
    size = img.shape[axis]
    out = np.zeros_like(img)
    # One shifted slice per tap: 2r+1 vectorised multiply-adds, no per-pixel loop.
    for k, wk in enumerate(w):
        if wk == 0.0:
            continue
        out += wk * np.take(padded, np.arange(k, k + size), axis=axis)
    return out


def separable_blur(
    img: np.ndarray, weights: np.ndarray, weights_y: np.ndarray | None = None
) -> np.ndarray:
    """Two-pass blur (seed 4.8): horizontal pass, then vertical pass, edge clamped.

    Parameters
    ----------
    img:
        ``(H, W, 3|4)``; every channel, alpha included, is blurred.
    weights:
        Horizontal taps (e.g. :func:`gaussian_weights` or :func:`line_blur_weights`).
    weights_y:
        Vertical taps; default the same as ``weights``.

    Returns
    -------
    numpy.ndarray
        Same shape.
    """
    a = _check_image(img)
    out = convolve_1d(a, weights, axis=1)
    return convolve_1d(out, weights if weights_y is None else weights_y, axis=0)


# ----------------------------------------------------------------------- bloom


def bright_pass(img: np.ndarray, cutoff: float) -> np.ndarray:
    """Equations 18-19: ``(i, i, i, 1)`` where ``i = max(r, g, b) > cutoff``, else 0.

    Parameters
    ----------
    img:
        ``(H, W, 3|4)``.
    cutoff:
        Brightness threshold (strict: ``i == cutoff`` is dark).

    Returns
    -------
    numpy.ndarray
        Same shape. RGB is grey ``i`` on bright pixels; alpha (if present) is 1 there
        and 0 elsewhere, as the seed's ``vec4(i, i, i, 1.0) : 0.0``.
    """
    a = _check_image(img)
    i = a[..., :3].max(axis=-1)
    bright = i > cutoff
    out = np.zeros_like(a)
    out[..., :3] = np.where(bright, i, 0.0)[..., None]
    if a.shape[2] == 4:
        out[..., 3] = bright
    return out


def bloom(
    img: np.ndarray, cutoff: float, radius: int, strength: float = 1.0, passes: int = 1
) -> np.ndarray:
    """Bloom (seed 4.9): bright pass, Gaussian blur ``passes`` times, added on top.

    ``out.rgb = img.rgb + strength * blur^passes(bright_pass(img, cutoff)).rgb``;
    alpha is kept from ``img``.

    Parameters
    ----------
    img:
        ``(H, W, 3|4)``.
    cutoff:
        See :func:`bright_pass`.
    radius:
        Gaussian radius in pixels (sigma = radius / 3).
    strength:
        Multiplier of the added glow (>= 0).
    passes:
        Number of blur passes (the seed blurs "a few times").
    """
    a = _check_image(img)
    glow = bright_pass(a, cutoff)
    w = gaussian_weights(radius)
    for _ in range(passes):
        glow = separable_blur(glow, w)
    return _with_rgb(a, a[..., :3] + strength * glow[..., :3])


# ----------------------------------------------------------- edges, cel shading


def intensity_mean(img: np.ndarray) -> np.ndarray:
    """Intensity ``(r + g + b) / 3`` of section 4.11, shape ``(H, W)``."""
    a = _check_image(img)
    return a[..., :3].mean(axis=-1)


def edge_detect(img: np.ndarray, range_: int = 1, threshold: float = 0.1) -> np.ndarray:
    """Edge detection (seed 4.11) on the intensity ``(r + g + b) / 3``.

    The difference at a pixel is the largest ``|I(neighbour) - I(centre)|`` over the
    eight pixels ``range`` away (left, right, down, up and the four diagonals, edge
    clamped). It is kept where it is above ``threshold`` (strict), else 0.

    Parameters
    ----------
    img:
        ``(H, W, 3|4)``.
    range_:
        Distance in pixels to the compared neighbours, >= 1.
    threshold:
        Minimum difference to count as an edge.

    Returns
    -------
    numpy.ndarray
        Same shape as ``img``: RGB = the edge value (grey), alpha kept.
    """
    if int(range_) != range_ or range_ < 1:
        raise ValueError(f"range = {range_!r}: must be a whole number >= 1")
    a = _check_image(img)
    i = intensity_mean(a)
    r = int(range_)
    h, w = i.shape
    p = np.pad(i, r, mode="edge")
    diff = np.zeros_like(i)
    for dy in (-r, 0, r):
        for dx in (-r, 0, r):
            if dy == 0 and dx == 0:
                continue
            shifted = p[r + dy : r + dy + h, r + dx : r + dx + w]
            diff = np.maximum(diff, np.abs(shifted - i))
    edges = np.where(diff > threshold, diff, 0.0)
    return _with_rgb(a, edges[..., None])


def cel_shade(img: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Cel shading (seed 4.12): black where ``edges`` is not black, else the image.

    Parameters
    ----------
    img:
        ``(H, W, 3|4)`` screen image.
    edges:
        ``(H, W)`` or ``(H, W, 3|4)`` from :func:`edge_detect`; a pixel counts as
        an edge when any of its RGB channels is non-zero.

    Returns
    -------
    numpy.ndarray
        Same shape as ``img``; alpha kept.
    """
    a = _check_image(img)
    e = np.asarray(edges)
    mask = (e != 0) if e.ndim == 2 else np.any(e[..., :3] != 0, axis=-1)
    if mask.shape != a.shape[:2]:
        raise ValueError(f"edges shape {e.shape} does not match image {a.shape}")
    return _with_rgb(a, np.where(mask[..., None], 0.0, a[..., :3]))


# ------------------------------------------------------------------ motion trail


def trail_weights(n: int) -> np.ndarray:
    """Weights of the frame trail (seed 4.13), newest first: 1, 1/2, 1/4 ... normalised.

    The seed's nested ``f0 + 0.5 * (f1 + 0.5 * (f2 + ...))`` gives frame ``k`` the
    weight ``0.5 ** k``; those sum to almost 2, which brightens the picture, so they
    are divided by their sum here. (The seed's worked example also visits its ring
    buffer in the wrong direction; here ``k`` is simply the age in frames.)

    Parameters
    ----------
    n:
        Number of frames, >= 1.

    Returns
    -------
    numpy.ndarray
        ``(n,)``, sum 1, each weight half the previous one.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n = {n!r}: must be a whole number >= 1")
    w = 0.5 ** np.arange(int(n), dtype=float)
    return w / w.sum()


def trail_blend(frames_newest_first: Sequence[np.ndarray] | np.ndarray) -> np.ndarray:
    """Blend frames with :func:`trail_weights` (all channels, alpha included).

    Parameters
    ----------
    frames_newest_first:
        ``(N, H, W, C)`` or a sequence of N images, the current frame first.

    Returns
    -------
    numpy.ndarray
        ``(H, W, C)``.
    """
    f = np.asarray(frames_newest_first)
    if f.ndim != 4:
        raise ValueError(f"frames shape {f.shape}: expected (N, H, W, C)")
    w = trail_weights(len(f)).astype(f.dtype if np.issubdtype(f.dtype, np.floating) else float)
    return np.tensordot(w, f, axes=1)


# ------------------------------------------------------------------------ rain


def rain_displace(
    scene_img: np.ndarray,
    rain_intensity: np.ndarray,
    shift: float = 0.03,
    darken: float = 0.3,
) -> np.ndarray:
    """Rain post-process (seed 4.7): the scene moved up where rain is, and darkened.

    With ``r`` the rain intensity at a pixel and ``v`` its vertical UV coordinate
    (0 at the bottom, 1 at the top; pixel centres at ``(row + 0.5) / H``)::

        out(u, v) = scene(u, v - shift * r) * (1 - darken * r)

    i.e. the scene image is moved **upward** by ``shift * r`` in UV units (0.03 of the
    image height at full intensity), sampled with linear interpolation between rows
    and clamp-to-edge, then darkened. The seed gives no darkening amount; ``darken``
    is ours. A negative ``shift`` moves the image down.

    Parameters
    ----------
    scene_img:
        ``(H, W, 3|4)``, row 0 at the bottom (Blender order). Alpha is displaced but
        not darkened.
    rain_intensity:
        ``(H, W)``, or an image ``(H, W, 3|4)`` whose RGB mean is used; 0 = no rain.
    shift:
        Displacement at intensity 1, in UV units.
    darken:
        Fraction of brightness removed at intensity 1, in [0, 1].

    Returns
    -------
    numpy.ndarray
        Same shape as ``scene_img``.
    """
    a = _check_image(scene_img, "scene_img")
    r = np.asarray(rain_intensity, dtype=float)
    if r.ndim == 3:
        r = intensity_mean(r)
    if r.shape != a.shape[:2]:
        raise ValueError(f"rain_intensity shape {r.shape} does not match {a.shape[:2]}")
    h, w = r.shape
    # v - shift*r in pixel units: source row = row - shift * r * H.
    src = np.arange(h, dtype=float)[:, None] - shift * r * h
    src = np.clip(src, 0.0, h - 1.0)
    r0 = np.floor(src).astype(int)
    r1 = np.minimum(r0 + 1, h - 1)
    t = (src - r0)[..., None]
    cols = np.arange(w)[None, :]
    out = (1.0 - t) * a[r0, cols] + t * a[r1, cols]
    out[..., :3] *= (1.0 - darken * r)[..., None]
    return out.astype(a.dtype, copy=False)
