"""Procedural, tileable tangent-space normal maps (seed section 4.2).

Every visible surface but the sky is normal mapped; the water mixes two scrolling
maps 70 % / 30 %. The maps are made here, pure numpy, and packed into the .blend by
the scene builders (``image.pixels.foreach_set(encode_normal_rgba(n).ravel())``).

Conventions
-----------
- Arrays are indexed ``[row, col]`` with **row 0 at the bottom**, Blender's pixel
  order: ``col`` grows along the texture's U (tangent, +X) and ``row`` along V
  (bitangent, +Y).
- Normals are tangent space, OpenGL style (+Y = green = up in the image), which is what
  Blender's Normal Map node expects. A map built top-down would need its green flipped.
- Everything is periodic: the row after the last is the first, and so on, so the
  textures tile with no seam (gradients use wrap-around differences).
- All randomness comes from the ``numpy.random.Generator`` passed in, consumed in a
  fixed order: the same generator state always gives the same map.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "tileable_noise",
    "height_to_normal",
    "encode_normal_rgba",
    "decode_normal",
    "mix_normals",
    "normal_map_rgba",
]


def _fade(t: np.ndarray) -> np.ndarray:
    """Perlin's quintic ``6t^5 - 15t^4 + 10t^3``: C2-smooth across lattice cells."""
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def _gradient_octave(size: int, freq: int, rng: np.random.Generator) -> np.ndarray:
    """One octave of periodic 2-D gradient (Perlin) noise, values roughly in [-0.7, 0.7].

    The lattice has ``freq x freq`` random unit gradients and its indices wrap modulo
    ``freq``, so the noise repeats exactly every ``size`` pixels.
    """
    angles = rng.uniform(0.0, 2.0 * np.pi, (freq, freq))
    gx, gy = np.cos(angles), np.sin(angles)
    # Lattice coordinates of pixel centres along one axis (same for rows and cols).
    t = (np.arange(size) + 0.5) * (freq / size)
    i0 = np.floor(t).astype(np.intp)
    f = t - i0
    i0 %= freq
    i1 = (i0 + 1) % freq
    fy, fx = f[:, None], f[None, :]  # broadcast to (size, size) lazily

    def corner(iy: np.ndarray, ix: np.ndarray, dy: np.ndarray, dx: np.ndarray) -> np.ndarray:
        # dot(gradient at the corner, offset from the corner to the pixel)
        return gx[iy[:, None], ix[None, :]] * dx + gy[iy[:, None], ix[None, :]] * dy

    n00 = corner(i0, i0, fy, fx)
    n01 = corner(i0, i1, fy, fx - 1.0)
    n10 = corner(i1, i0, fy - 1.0, fx)
    n11 = corner(i1, i1, fy - 1.0, fx - 1.0)
    u, v = _fade(fx), _fade(fy)
    bottom = n00 + u * (n01 - n00)
    top = n10 + u * (n11 - n10)
    return bottom + v * (top - bottom)


def tileable_noise(
    size: int,
    octaves: int,
    rng: np.random.Generator,
    base_frequency: int = 4,
    persistence: float = 0.5,
) -> np.ndarray:
    """Periodic fractal gradient noise, normalised to [0, 1].

    Octave ``k`` has ``base_frequency * 2**k`` lattice cells across the image (whole
    numbers, so every octave tiles) and amplitude ``persistence**k``. Octaves after the
    first whose frequency is above ``size / 2`` add nothing visible and are skipped, so
    asking for too many octaves is harmless.

    Parameters
    ----------
    size:
        Pixels per side (>= 4).
    octaves:
        Number of octaves (>= 1).
    rng:
        Random source; consumed in a fixed order (one draw per octave).
    base_frequency:
        Lattice cells across the image in the first octave (>= 1).
    persistence:
        Amplitude ratio between successive octaves, in (0, 1].

    Returns
    -------
    numpy.ndarray
        float32 ``(size, size)`` in [0, 1] (min 0 and max 1 unless the noise is flat).
    """
    if int(size) != size or size < 4:
        raise ValueError(f"size = {size!r}: must be a whole number >= 4")
    if int(octaves) != octaves or octaves < 1:
        raise ValueError(f"octaves = {octaves!r}: must be a whole number >= 1")
    if int(base_frequency) != base_frequency or base_frequency < 1:
        raise ValueError(f"base_frequency = {base_frequency!r}: must be a whole number >= 1")
    if not 0.0 < persistence <= 1.0:
        raise ValueError(f"persistence = {persistence!r}: allowed range is (0, 1]")
    size, octaves = int(size), int(octaves)
    total = np.zeros((size, size))
    amplitude = 1.0
    for k in range(octaves):
        freq = int(base_frequency) * 2**k
        if k > 0 and freq > size // 2:
            break
        total += amplitude * _gradient_octave(size, freq, rng)
        amplitude *= persistence
    lo, hi = total.min(), total.max()
    if hi - lo < 1e-12:
        return np.zeros((size, size), np.float32)
    return ((total - lo) / (hi - lo)).astype(np.float32)


def height_to_normal(height: np.ndarray, strength: float = 1.0) -> np.ndarray:
    """Tangent-space unit normals from a height field, wrap-around central differences.

    ``n = normalize(-strength * dh/dx, -strength * dh/dy, 1)`` with
    ``dh/dx = (h[r, c+1] - h[r, c-1]) / 2`` (columns wrap) and
    ``dh/dy = (h[r+1, c] - h[r-1, c]) / 2`` (rows wrap; row 0 is the bottom).

    Parameters
    ----------
    height:
        ``(H, W)`` heights; a height step of 1 per pixel times ``strength`` is a 45
        degree slope.
    strength:
        Bump strength (>= 0); 0 gives flat ``(0, 0, 1)`` everywhere.

    Returns
    -------
    numpy.ndarray
        float32 ``(H, W, 3)``, unit length, z > 0.
    """
    h = np.asarray(height, dtype=np.float64)
    if h.ndim != 2:
        raise ValueError(f"height shape {h.shape}: expected (H, W)")
    if not strength >= 0:
        raise ValueError(f"strength = {strength!r}: must be >= 0")
    dx = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) * 0.5
    dy = (np.roll(h, -1, axis=0) - np.roll(h, 1, axis=0)) * 0.5
    n = np.stack([-strength * dx, -strength * dy, np.ones_like(h)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return n.astype(np.float32)


def encode_normal_rgba(normals: np.ndarray) -> np.ndarray:
    """Pack unit normals into RGBA in [0, 1]: ``rgb = n * 0.5 + 0.5``, ``a = 1``.

    Parameters
    ----------
    normals:
        ``(H, W, 3)`` with components in [-1, 1].

    Returns
    -------
    numpy.ndarray
        float32 ``(H, W, 4)``, C-contiguous, ready for
        ``image.pixels.foreach_set(rgba.ravel())`` (row 0 is the image's bottom row).
        The Blender image must be non-colour data so the values are not gamma mapped.
    """
    n = np.asarray(normals, dtype=np.float32)
    if n.ndim != 3 or n.shape[2] != 3:
        raise ValueError(f"normals shape {n.shape}: expected (H, W, 3)")
    out = np.empty(n.shape[:2] + (4,), np.float32)
    out[..., :3] = np.clip(n * 0.5 + 0.5, 0.0, 1.0)
    out[..., 3] = 1.0
    return out


def decode_normal(rgba: np.ndarray) -> np.ndarray:
    """Inverse of :func:`encode_normal_rgba`: ``normalize(rgb * 2 - 1)``.

    Parameters
    ----------
    rgba:
        ``(..., 3)`` or ``(..., 4)`` in [0, 1].

    Returns
    -------
    numpy.ndarray
        float32 ``(..., 3)`` unit normals.
    """
    a = np.asarray(rgba, dtype=np.float64)
    if a.shape[-1] not in (3, 4):
        raise ValueError(f"rgba shape {a.shape}: expected (..., 3) or (..., 4)")
    n = a[..., :3] * 2.0 - 1.0
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    return n.astype(np.float32)


def mix_normals(first: np.ndarray, second: np.ndarray, weight: float = 0.7) -> np.ndarray:
    """The water's mix of two normal maps: ``normalize(w * first + (1 - w) * second)``.

    Seed 4.2 uses 70 % of the first and 30 % of the second normal.

    Parameters
    ----------
    first, second:
        ``(..., 3)`` unit normals.
    weight:
        Share of ``first``, in [0, 1].
    """
    if not 0.0 <= weight <= 1.0:
        raise ValueError(f"weight = {weight!r}: allowed range is [0, 1]")
    n = weight * np.asarray(first, np.float64) + (1.0 - weight) * np.asarray(second, np.float64)
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    return n.astype(np.float32)


def normal_map_rgba(
    size: int,
    octaves: int,
    strength: float,
    rng: np.random.Generator,
    base_frequency: int = 4,
) -> np.ndarray:
    """Convenience: tileable noise -> normals -> RGBA pixels, in one call.

    ``strength`` is the bump strength of a noise that spans [0, 1] across the image;
    it is scaled by ``size / 64`` so the look does not change with the resolution.

    Returns
    -------
    numpy.ndarray
        float32 ``(size, size, 4)``, see :func:`encode_normal_rgba`.
    """
    h = tileable_noise(size, octaves, rng, base_frequency=base_frequency)
    return encode_normal_rgba(height_to_normal(h, strength * size / 64.0))
