"""Prototype meshes of the scattered plants and rocks, made by code (no assets).

Pure numpy. Each builder returns a :class:`Prototype`: triangles with a material slot per
face (0 = wood or stone, 1 = foliage), standing on the origin with +Z up and scaled to
fit the unit sphere about the origin, so an instance's bounding radius is its scale.
Every kind has a few variants (different seeds of the same recipe) and a low-poly
stand-in drawn far from the camera.
"""

from __future__ import annotations

import dataclasses
import functools
import zlib
from collections.abc import Callable

import numpy as np

__all__ = [
    "Prototype",
    "icosphere",
    "tube",
    "tubes",
    "cone",
    "rock",
    "bush",
    "palm",
    "broadleaf",
    "conifer",
    "grass",
    "BUILDERS",
    "prototype",
]

WOOD, FOLIAGE = 0, 1
"""Material slots: bark (or stone, for rocks) and leaves."""


@dataclasses.dataclass(frozen=True)
class Prototype:
    """A triangle mesh with one material slot per face.

    Attributes
    ----------
    verts:
        ``(n, 3)`` float vertex positions.
    faces:
        ``(m, 3)`` int triangles.
    slots:
        ``(m,)`` int material slot of each face (:data:`WOOD` or :data:`FOLIAGE`).
    shade:
        ``(n,)`` float32 0..1 per vertex, the same over one leaf cluster (the
        ``ci_leaf`` attribute: the foliage material shades each cluster on its own,
        so a crown reads as clumps of leaves, not one mass); 0.5 where not a leaf.
    """

    verts: np.ndarray
    faces: np.ndarray
    slots: np.ndarray
    shade: np.ndarray

    def __len__(self) -> int:
        return int(self.faces.shape[0])


def _join(parts: list[tuple]) -> Prototype:
    """Concatenate ``(verts, faces, slot[, shade])`` parts and fit them into the unit sphere.

    ``shade`` is one value per vertex of the part (:attr:`Prototype.shade`; 0.5 without).
    """
    verts, faces, slots, shades = [], [], [], []
    offset = 0
    for v, f, slot, *shade in parts:
        verts.append(np.asarray(v, float))
        faces.append(np.asarray(f, int) + offset)
        slots.append(np.full(len(f), slot, dtype=np.int32))
        shades.append(np.asarray(shade[0], np.float32) if shade else np.full(len(v), 0.5))
        offset += len(v)
    v = np.concatenate(verts)
    v /= np.linalg.norm(v, axis=1).max()
    return Prototype(
        v,
        np.concatenate(faces).astype(np.int32),
        np.concatenate(slots),
        np.concatenate(shades).astype(np.float32),
    )


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: ``(verts (n, 3), triangles (m, 3))``, ``subdivisions`` times split."""
    # Every prototype build asks for a few spheres: split each once per process.
    verts, faces = _icosphere(subdivisions)
    return verts.copy(), faces.copy()


@functools.lru_cache(maxsize=8)
def _icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    t = (1 + 5**0.5) / 2
    verts = np.array(
        [
            [-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0],
            [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
            [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1],
        ],
        dtype=float,
    )  # fmt: skip
    faces = np.array(
        [
            [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
            [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
            [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
            [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
        ]
    )  # fmt: skip
    verts = list(verts / np.linalg.norm(verts, axis=1, keepdims=True))
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def mid(a: int, b: int, cache: dict = cache) -> int:
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        faces = np.array(new)
    return np.array(verts), faces


def tube(path: np.ndarray, radii: np.ndarray, sides: int) -> tuple[np.ndarray, np.ndarray]:
    """A tube of ``sides`` along ``path`` ``(m, 3)`` with a radius per point; open ends."""
    return tubes(np.asarray(path, float)[None], np.asarray(radii, float)[None], sides)


def cone(z0: float, z1: float, radius: float, sides: int, phase: float = 0.0):
    """A closed cone: a disc of ``radius`` at height ``z0`` and the apex at ``z1``."""
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False) + phase
    rim = np.column_stack([radius * np.cos(a), radius * np.sin(a), np.full(sides, z0)])
    verts = np.vstack([rim, [[0.0, 0.0, z1]], [[0.0, 0.0, z0]]])
    j = np.arange(sides)
    k = (j + 1) % sides
    side = np.column_stack([j, k, np.full(sides, sides)])
    base = np.column_stack([k, j, np.full(sides, sides + 1)])
    return verts, np.vstack([side, base])


def _lumpy(sub: int, rng: np.random.Generator, lump: float) -> tuple[np.ndarray, np.ndarray]:
    v, f = icosphere(sub)
    return v * (1 - lump + lump * rng.random((len(v), 1))), f


def rock(
    variant: int = 0, standin: bool = False, rng: np.random.Generator | None = None
) -> Prototype:
    """A lumpy, flattened boulder."""
    rng = rng or np.random.default_rng([variant, 0x20C4])
    v, f = _lumpy(0 if standin else 2, rng, 0.3)
    v[:, 2] *= 0.55 + 0.15 * rng.random()
    v[:, 0] *= 1.0 + 0.3 * rng.random()
    return _join([(v, f, WOOD)])


def bush(
    variant: int = 0, standin: bool = False, rng: np.random.Generator | None = None
) -> Prototype:
    """A low shrub: a few squashed leafy lobes sitting on the ground."""
    rng = rng or np.random.default_rng([variant, 0xB054])
    if standin:
        v, f = icosphere(0)
        v = v * [0.9, 0.9, 0.55] + [0, 0, 0.5]
        return _join([(v, f, FOLIAGE)])
    parts = []
    lobes = 3 + variant % 3
    for k in range(lobes):
        ang = 2 * np.pi * (k / lobes + 0.2 * rng.random())
        d = 0.35 + 0.15 * rng.random()
        r = 0.4 + 0.15 * rng.random()
        v, f = _lumpy(1, rng, 0.25)
        v = v * [r, r, 0.8 * r] + [d * np.cos(ang), d * np.sin(ang), 0.75 * r]
        parts.append((v, f, FOLIAGE))
    v, f = _lumpy(1, rng, 0.2)
    parts.append((v * [0.45, 0.45, 0.45] + [0, 0, 0.65], f, FOLIAGE))
    return _join(parts)


def _unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to unit length along its last axis."""
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _perpendicular(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``(n, b)`` completing unit directions ``d`` ``(..., 3)`` to a frame."""
    ref = np.where(np.abs(d[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    n = _unit(np.cross(d, ref))
    return n, np.cross(d, n)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues: each ``v`` ``(..., 3)`` turned by ``angle`` about unit ``axis``."""
    a = np.asarray(angle)[..., None]
    return (
        v * np.cos(a)
        + np.cross(axis, v) * np.sin(a)
        + axis * np.sum(axis * v, axis=-1, keepdims=True) * (1 - np.cos(a))
    )


def _grow(
    rng: np.random.Generator,
    start: np.ndarray,
    direction: np.ndarray,
    length: np.ndarray,
    segments: int,
    curve: np.ndarray | float,
    curve_v: float,
    attract_up: float = 0.0,
) -> np.ndarray:
    """Stems of Weber & Penn (1995): ``(B, segments + 1, 3)`` polylines, one per stem.

    Each stem starts at ``start`` heading ``direction`` and is ``length`` long; segment
    by segment its heading turns by ``curve / segments`` radians towards +Z (negative:
    away from it, drooping) plus a random ``curve_v / segments`` (Weber & Penn's
    ``nCurve`` and ``nCurveV``), and is pulled towards +Z by ``attract_up``
    (their ``AttractionUp``: tips of real branches turn to the light).
    """
    b = len(start)
    d = _unit(np.asarray(direction, float))
    p = np.asarray(start, float)
    step = (np.asarray(length, float) / segments)[:, None]
    curve = np.broadcast_to(np.asarray(curve, float), (b,))
    out = [p]
    for _ in range(segments):
        axis = np.cross(d, [0.0, 0.0, 1.0])
        flat = np.linalg.norm(axis, axis=1) < 1e-6  # heading straight up: any axis
        axis[flat] = [1.0, 0.0, 0.0]
        axis = _unit(axis)
        turn = curve / segments + curve_v / segments * rng.normal(size=b)
        d = _rotate(d, axis, turn)
        # A random sideways wander too, so sibling stems never run parallel.
        side = _unit(np.cross(d, axis))
        d = _unit(_rotate(d, side, curve_v / segments * rng.normal(size=b)))
        if attract_up:
            d = _unit(d + [0.0, 0.0, attract_up / segments])
        p = p + d * step
        out.append(p)
    return np.stack(out, axis=1)


def _along(paths: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit tangents of polylines ``paths`` ``(B, m, 3)`` at fractions ``t``
    ``(B, k)``."""
    m = paths.shape[1]
    u = np.clip(t, 0.0, 1.0) * (m - 1)
    i = np.minimum(np.floor(u).astype(int), m - 2)
    f = (u - i)[..., None]
    rows = np.arange(len(paths))[:, None]
    a, b = paths[rows, i], paths[rows, i + 1]
    return a + f * (b - a), _unit(b - a)


def _children(
    rng: np.random.Generator,
    paths: np.ndarray,
    t: np.ndarray,
    down: np.ndarray,
    rotate: float = np.radians(137.5),
    rotate_v: float = np.radians(20.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Where and which way child stems leave their parents (Weber & Penn's ``nDownAngle``
    and ``nRotate``): at fractions ``t`` ``(B, k)``, ``down`` radians off the parent's
    axis, each one turned ``rotate`` (the golden angle) about it from the one before."""
    pos, tangent = _along(paths, t)
    k = t.shape[1]
    phi = rng.random((len(paths), 1)) * 2 * np.pi + rotate * np.arange(k)[None, :]
    phi = phi + rotate_v * rng.normal(size=phi.shape)
    n, b = _perpendicular(tangent)
    radial = np.cos(phi)[..., None] * n + np.sin(phi)[..., None] * b
    down = np.asarray(down)[..., None]
    return pos.reshape(-1, 3), (np.cos(down) * tangent + np.sin(down) * radial).reshape(-1, 3)


def tubes(paths: np.ndarray, radii: np.ndarray, sides: int) -> tuple[np.ndarray, np.ndarray]:
    """Open tubes of ``sides`` along polylines ``paths`` ``(B, m, 3)``, radii ``(B, m)``.

    Each tube's cross-sections share one reference direction (the axis least aligned
    with its mean heading), so a bending stem never twists its faces.
    """
    paths = np.asarray(paths, float)
    nb, m = paths.shape[:2]
    tangent = _unit(np.gradient(paths, axis=1))
    mean = _unit(tangent.sum(axis=1))
    ref = np.eye(3)[np.argmin(np.abs(mean), axis=1)][:, None, :]
    n = _unit(np.cross(tangent, ref))
    b = np.cross(tangent, n)
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.cos(a)[:, None] * n[:, :, None] + np.sin(a)[:, None] * b[:, :, None]
    verts = paths[:, :, None] + np.asarray(radii, float)[:, :, None, None] * ring
    i = np.arange(m - 1)[:, None] * sides
    j = np.arange(sides)[None, :]
    p00, p01 = i + j, i + (j + 1) % sides
    p10, p11 = p00 + sides, p01 + sides
    one = np.concatenate(
        [
            np.stack([p00, p01, p11], -1).reshape(-1, 3),
            np.stack([p00, p11, p10], -1).reshape(-1, 3),
        ]
    )
    tris = (one[None] + (np.arange(nb) * m * sides)[:, None, None]).reshape(-1, 3)
    return verts.reshape(-1, 3), tris


def _blobs(
    rng: np.random.Generator,
    centres: np.ndarray,
    radii: np.ndarray,
    squash: np.ndarray | float = 0.65,
    lump: float = 0.3,
    axes: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Lumpy low-poly blobs (20 triangles each): the leaf clusters of the crowns.

    ``centres`` ``(c, 3)``, ``radii`` ``(c,)`` or ``(c, 3)`` semi-axes; flattened in z
    by ``squash`` (leaves spread to the light), each vertex pushed in or out by up to
    ``lump``; with ``axes`` ``(c, 3, 3)`` the blob's x, y, z are those rows.
    """
    v0, f0 = icosphere(0)
    c = len(centres)
    r = np.asarray(radii, float)
    r = r[:, None] * [1.0, 1.0, 1.0] if r.ndim == 1 else r
    r = r * np.column_stack([np.ones(c), np.ones(c), np.broadcast_to(squash, (c,))])
    v = v0[None] * (1 - lump + lump * rng.random((c, len(v0), 1)))
    v = v * r[:, None, :]
    if axes is None:
        # A random turn about z, so no two clusters show the same facets.
        a = rng.random(c) * 2 * np.pi
        x = np.column_stack([np.cos(a), np.sin(a), np.zeros(c)])
        y = np.column_stack([-np.sin(a), np.cos(a), np.zeros(c)])
        axes = np.stack([x, y, np.tile([0.0, 0.0, 1.0], (c, 1))], axis=1)
    v = np.einsum("cvk,ckj->cvj", v, axes) + np.asarray(centres, float)[:, None, :]
    faces = (f0[None] + (np.arange(c) * len(v0))[:, None, None]).reshape(-1, 3)
    return v.reshape(-1, 3), faces


def _cluster_shade(
    rng: np.random.Generator, centres: np.ndarray, per: int, light: float = 0.55
) -> np.ndarray:
    """One shade 0..1 per leaf cluster, repeated on its ``per`` vertices (``ci_leaf``).

    A random part, and a ``light`` part from where the cluster sits in the crown: high
    and outer clusters (that the sun and sky reach) lighter, low inner ones darker, as
    the leaves inside a real crown are shaded by those around them. Sampling rays cannot
    give that at a few samples, and without it a crown seen against the light is one
    dark blot.
    """
    c = np.asarray(centres, float)
    z = c[:, 2]
    r = np.linalg.norm(c[:, :2] - c[:, :2].mean(axis=0), axis=1)
    height = (z - z.min()) / max(np.ptp(z), 1e-9)
    outer = r / max(r.max(), 1e-9)
    place = 0.65 * height + 0.35 * outer
    shade = (1 - light) * rng.random(len(c)) + light * place
    return np.repeat(shade, per)


def _shape_ratio(shape: str, r: np.ndarray) -> np.ndarray:
    """Weber & Penn's crown envelopes: relative branch length at ``r`` (1 = crown base,
    0 = the top of the trunk)."""
    if shape == "spherical":
        return 0.2 + 0.8 * np.sin(np.pi * r)
    if shape == "hemispherical":
        return 0.2 + 0.8 * np.sin(np.pi * r / 2)
    if shape == "tend_flame":
        return np.where(r <= 0.7, 0.5 + 0.5 * r / 0.7, 0.5 + 0.5 * (1 - r) / 0.3)
    if shape == "conical":
        return 0.2 + 0.8 * r
    raise ValueError(f"unknown crown shape {shape!r}")


BROADLEAF_FORMS = (
    # (crown shape, crown base, branches, down angle deg, branch length, curve deg, spread)
    ("spherical", 0.38, 8, 60.0, 0.7, 30.0, 1.0),
    ("hemispherical", 0.45, 9, 70.0, 0.9, 40.0, 1.25),  # a wide umbrella (rain tree)
    ("tend_flame", 0.3, 10, 45.0, 0.55, 20.0, 0.85),  # a tall oval crown
    ("spherical", 0.5, 7, 72.0, 0.8, 55.0, 1.1),  # a low, irregular, leaning crown
)
"""The four broadleaf variants (cycled by ``variant``), Weber & Penn parameters."""


def broadleaf(
    variant: int = 0, standin: bool = False, rng: np.random.Generator | None = None
) -> Prototype:
    """A broadleaf tree after Weber & Penn (1995): a trunk, two orders of branches and
    clusters of leaves on the twigs.

    The trunk (a curved stem) carries first-order branches from the crown base up,
    spaced by the golden angle, their length following a crown envelope
    (:func:`_shape_ratio`), each curving up; each carries second-order twigs and the
    twigs and branch tips carry leaf clusters (lumpy blobs, each with its own shade in
    the ``ci_leaf`` vertex attribute). Four forms: round, umbrella, oval, irregular.
    """
    rng = rng or np.random.default_rng([variant, 0xB1EA])
    shape, base, n1, down1, len1, curve1, spread = BROADLEAF_FORMS[variant % 4]
    lean = rng.normal(0, 0.06, 2)
    if variant % 4 == 3:
        lean = lean + [0.12, 0.0]
    trunk = _grow(
        rng,
        np.zeros((1, 3)),
        np.array([[lean[0], lean[1], 1.0]]),
        np.array([1.0]),
        2 if standin else 6,
        np.radians(10.0),
        np.radians(25.0),
    )
    r0 = 0.03
    parts = []
    if standin:
        parts.append((*tubes(trunk, r0 * np.linspace(1.2, 0.6, 3)[None], 3), WOOD))
        top = trunk[0, -1]
        c = top + np.array([[0.0, 0.0, -0.12], [0.16, 0.05, -0.22], [-0.12, -0.12, -0.2]])
        c[:, :2] *= spread
        v, f = _blobs(rng, c, np.array([0.3, 0.24, 0.24]) * spread, squash=0.7, lump=0.2)
        parts.append((v, f, FOLIAGE, _cluster_shade(rng, c, 12)))
        return _join(parts)
    m0 = trunk.shape[1]
    radius0 = r0 * (1.25 - 0.75 * np.linspace(0, 1, m0))[None]
    parts.append((*tubes(trunk, radius0, 6), WOOD))
    # First-order branches from the crown base to near the top of the trunk.
    n1 = n1 + int(rng.integers(0, 3))
    t1 = base + (0.97 - base) * (np.arange(n1) + 0.5 * rng.random(n1)) / n1
    down = np.radians(down1 + 15.0 * (1 - (t1 - base) / (1 - base)) + 8.0 * rng.normal(size=n1))
    start, heading = _children(rng, trunk, t1[None], down[None])
    ratio = _shape_ratio(shape, (1 - t1) / (1 - base))
    length1 = len1 * ratio * (0.85 + 0.3 * rng.random(n1))
    branches = _grow(rng, start, heading, length1, 4, np.radians(curve1), np.radians(30.0), 0.3)
    radius1 = (r0 * 0.75 * (1.1 - 0.6 * t1) * np.sqrt(ratio))[:, None] * np.linspace(1.0, 0.35, 5)[
        None
    ]
    parts.append((*tubes(branches, radius1, 4), WOOD))
    # Second-order twigs along the outer two thirds of every branch.
    n2 = 4 + int(rng.integers(0, 2))
    t2 = 0.3 + 0.7 * (np.arange(n2)[None] + 0.6 * rng.random((n1, n2))) / n2
    start2, heading2 = _children(
        rng, branches, t2, np.radians(45.0 + 12.0 * rng.normal(size=t2.shape))
    )
    length2 = (length1[:, None] * (0.55 - 0.3 * t2)).ravel() * (0.8 + 0.4 * rng.random(n1 * n2))
    twigs = _grow(rng, start2, heading2, length2, 2, np.radians(20.0), np.radians(40.0), 0.5)
    radius2 = (radius1[:, 2:3] * 0.6 * np.ones((1, n2))).reshape(-1, 1) * [[1.0, 0.7, 0.4]]
    parts.append((*tubes(twigs, radius2, 3), WOOD))
    # Leaf clusters: on the middle and the tip of every twig, and the tips of the
    # branches and the trunk; bigger out at the rim than inside the crown.
    mid, _ = _along(twigs, np.full((len(twigs), 1), 0.55))
    centres = np.concatenate([mid[:, 0], twigs[:, -1], branches[:, -1], trunk[:, -1]])
    size = np.concatenate(
        [
            0.6 * np.sqrt(length2),
            0.8 * np.sqrt(length2),
            0.5 * np.sqrt(length1),
            [0.14],
        ]
    )
    size = np.clip(size, 0.05, 0.14) * (0.8 + 0.4 * rng.random(len(centres)))
    centres = centres + rng.normal(0, 0.02, centres.shape)
    v, f = _blobs(rng, centres, size, squash=0.55 + 0.25 * rng.random(len(centres)))
    parts.append((v, f, FOLIAGE, _cluster_shade(rng, centres, 12)))
    return _join(parts)


CONIFER_FORMS = (
    # (tiers, width, crown base, droop deg, branch-length noise, gaps)
    (9, 0.3, 0.12, 12.0, 0.25, 0.1),  # a spruce
    (7, 0.38, 0.3, -4.0, 0.35, 0.2),  # a broad pine, high and open
    (12, 0.2, 0.08, 20.0, 0.2, 0.05),  # a narrow, dense column
    (8, 0.33, 0.16, 28.0, 0.4, 0.25),  # sparse, drooping, ragged tiers
)
"""The four conifer variants (cycled by ``variant``)."""


def conifer(
    variant: int = 0, standin: bool = False, rng: np.random.Generator | None = None
) -> Prototype:
    """A conifer: a straight trunk and irregular whorls of drooping branch sprays.

    Tiers stand at uneven heights (random gaps), each a whorl of 4–7 branches at
    jittered angles (some missing), their length following a cone with noise; each
    branch carries a flat, elongated spray (a lumpy blob along it, with its own shade
    in ``ci_leaf``), so the silhouette is ragged and layered, not a stack of cones.
    """
    rng = rng or np.random.default_rng([variant, 0xC0F1])
    tiers, width, base, droop, noise, gaps = CONIFER_FORMS[variant % 4]
    t = np.linspace(0, 1, 2 if standin else 4)
    # The stand-in's trunk only shows below its cones.
    tall = 0.4 if standin else 0.97
    trunk = np.column_stack([0.01 * rng.normal() * t, 0.01 * rng.normal() * t, tall * t])
    parts = [(*tubes(trunk[None], (0.032 * (1.1 - 0.9 * t))[None], 3 if standin else 5), WOOD)]
    if standin:
        for z0, z1, r in ((0.14, 0.7, width * 0.85), (0.45, 1.0, width * 0.55)):
            v, f = cone(z0, z1, r, 5, phase=rng.random())
            parts.append((v, f, FOLIAGE))
        return _join(parts)
    tiers = tiers + int(rng.integers(-1, 2))
    gap = 0.6 + 0.8 * rng.random(tiers)
    z = base + (0.9 - base) * np.cumsum(gap) / gap.sum()
    z = np.concatenate([[base], z[:-1]])
    heights, dirs, lengths = [], [], []
    for zk in z:
        n = int(rng.integers(5, 9))
        phi = rng.random() * 2 * np.pi + 2 * np.pi * (np.arange(n) + 0.35 * rng.normal(size=n)) / n
        keep = rng.random(n) > gaps
        keep[int(rng.integers(0, n))] = True
        phi = phi[keep]
        rel = (zk - base) / (1 - base)
        # Lower branches droop more (weighed down); the top ones point up.
        dip = np.radians(droop * (1 - rel) - 25.0 * rel + 8.0 * rng.normal(size=len(phi)))
        d = np.column_stack([np.cos(phi) * np.cos(dip), np.sin(phi) * np.cos(dip), -np.sin(dip)])
        env = width * (1 - rel) ** 0.85 + 0.03
        ln = env * (1 + noise * rng.normal(size=len(phi))).clip(0.45, 1.6)
        # No spray reaches down to the ground: the lowest branches droop less.
        dip = np.minimum(dip, np.arcsin(np.clip((zk - 0.08) / ln, 0.0, 1.0)))
        heights.append(np.full(len(phi), zk))
        dirs.append(d)
        lengths.append(ln)
    h, d, ln = np.concatenate(heights), np.concatenate(dirs), np.concatenate(lengths)
    start = np.column_stack([np.zeros_like(h), np.zeros_like(h), h])
    branches = _grow(rng, start, d, ln, 2, np.radians(-10.0), np.radians(15.0))
    parts.append(
        (*tubes(branches, (0.012 * np.sqrt(ln / width))[:, None] * [[1.0, 0.6, 0.3]], 3), WOOD)
    )
    # A spray along each branch: long, flat, tilted with it.
    along = _unit(branches[:, -1] - branches[:, 0])
    side = _unit(np.cross([0.0, 0.0, 1.0], along))
    up = np.cross(along, side)
    axes = np.stack([along, side, up], axis=1)
    centres = branches[:, 0] + 0.55 * (branches[:, -1] - branches[:, 0])
    semi = np.column_stack([0.55 * ln, 0.36 * ln + 0.03, 0.16 * ln + 0.025])
    v, f = _blobs(rng, centres, semi, squash=1.0, lump=0.35, axes=axes)
    shade = [_cluster_shade(rng, centres, 12)]
    # The leader: a narrow spire at the top.
    sv, sf = _blobs(rng, np.array([[0.0, 0.0, 0.9]]), np.array([[0.05, 0.05, 0.11]]), 1.0, 0.2)
    parts.append(
        (
            np.vstack([v, sv]),
            np.vstack([f, sf + len(v)]),
            FOLIAGE,
            np.concatenate([*shade, np.full(12, 0.5)]),
        )
    )
    return _join(parts)


PALM_FORMS = (
    # (fronds, lean, frond length, arch deg, dead fronds)
    (11, 0.22, 0.5, 95.0, 0),
    (13, 0.32, 0.46, 110.0, 2),  # a leaning coconut palm with dead fronds hanging
    (9, 0.16, 0.55, 80.0, 1),  # nearly upright, long stiff fronds
    (12, 0.4, 0.42, 120.0, 0),  # strongly bowed over the beach, drooping crown
)
"""The four palm variants (cycled by ``variant``)."""


def _frond(
    top: np.ndarray,
    azimuth: float,
    rise: float,
    length: float,
    arch: float,
    steps: int,
    leaflets: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """One pinnate frond: a rachis arching out and down, leaflets in a V on both sides.

    The rachis leaves the crown ``rise`` radians above the horizontal and its heading
    falls by ``arch`` radians to its tip (steeper towards the tip, as a loaded cantilever
    bends); ``leaflets`` pairs of narrow leaflets, longest mid-frond, hang below it.
    """
    s = np.linspace(0, 1, steps + 1)
    angle = rise - arch * s**1.4
    heading = np.column_stack(
        [np.cos(angle) * np.cos(azimuth), np.cos(angle) * np.sin(azimuth), np.sin(angle)]
    )
    ds = length / steps
    spine = top + np.vstack([[0.0, 0.0, 0.0], np.cumsum(heading[:-1] * ds, axis=0)])
    side = np.array([-np.sin(azimuth), np.cos(azimuth), 0.0])
    # The rachis: a narrow ribbon (a stand-in's frond is the ribbon alone, leaf-wide).
    w = 0.06 * np.sin(np.pi * np.clip(s, 0.05, 1)) if not leaflets else 0.008 * (1 - 0.7 * s)
    w = w[:, None]
    rv = np.vstack([spine + w * side, spine - w * side])
    i = np.arange(steps)
    m = steps + 1
    rf = np.vstack(
        [np.column_stack([i, i + 1, i + m]), np.column_stack([i + 1, i + 1 + m, i + m])]
    )
    # Leaflets: pairs along the outer 85 % of the rachis.
    u = 0.12 + 0.86 * (np.arange(leaflets) + 0.3 * rng.random(leaflets)) / leaflets
    k = np.minimum((u * steps).astype(int), steps - 1)
    f = (u * steps - k)[:, None]
    base = spine[k] + f * (spine[k + 1] - spine[k])
    tang = _unit(spine[k + 1] - spine[k])
    ln = length * (0.12 + 0.26 * np.sin(np.pi * np.clip(u * 1.05, 0, 1)) ** 0.8)
    ln = ln * (0.85 + 0.3 * rng.random(leaflets))
    verts, faces = [rv], [rf]
    if not leaflets:
        return rv, rf
    off = len(rv)
    for sign in (1.0, -1.0):
        out = _unit(sign * side[None] * 0.8 + tang * 0.55 + [0.0, 0.0, -0.45])
        tip = base + ln[:, None] * out
        wid = 0.024 * (ln / ln.max())[:, None]
        mid = base + 0.45 * (tip - base)
        a, b = mid + wid * tang, mid - wid * tang
        v = np.stack([base, a, tip, b], axis=1).reshape(-1, 3)
        q = off + 4 * np.arange(leaflets)[:, None]
        faces.append(np.vstack([q + [0, 1, 2], q + [0, 2, 3]]))
        verts.append(v)
        off += len(v)
    return np.vstack(verts), np.vstack(faces)


def palm(
    variant: int = 0, standin: bool = False, rng: np.random.Generator | None = None
) -> Prototype:
    """A palm: a slim trunk bowed out and curving back up, a crown of arching pinnate
    fronds (a rachis with pairs of leaflets), sometimes dead fronds hanging below."""
    rng = rng or np.random.default_rng([variant, 0x9A11])
    fronds, lean, flen, arch, dead = PALM_FORMS[variant % 4]
    lean = lean * (0.8 + 0.4 * rng.random())
    segs = 2 if standin else 10
    t = np.linspace(0, 1, segs + 1)
    # The trunk leans out and curves back to vertical near the top (a bow).
    wobble = 0.02 * np.sin(np.pi * t * (1.5 + rng.random()))
    path = np.column_stack([lean * (2 * t - t**2), wobble, 0.85 * t])
    radii = 0.024 * (1.0 - 0.3 * t + 0.5 * np.exp(-t / 0.06))  # a swollen foot
    tv, tf = tubes(path[None], radii[None], 3 if standin else 6)
    parts = [(tv, tf, WOOD)]
    top = path[-1] + [0.0, 0.0, 0.01]
    if standin:
        for k in range(5):
            ang = 2 * np.pi * (k + 0.4 * rng.random()) / 5
            v, f = _frond(top, ang, 0.5, flen, np.radians(arch), 2, 0, rng)
            parts.append((v, f, FOLIAGE))
        return _join(parts)
    fronds = fronds + int(rng.integers(0, 3))
    verts, faces = [], []
    off = 0
    for k in range(fronds):
        age = k / max(fronds - 1, 1)  # 0: the youngest, upright; 1: the oldest, low
        ang = np.radians(137.5) * k + 0.2 * rng.normal()
        rise = np.radians(70.0 - 75.0 * age + 8.0 * rng.normal())
        ln = flen * (0.75 + 0.35 * np.sqrt(age)) * (0.9 + 0.2 * rng.random())
        v, f = _frond(top, ang, rise, ln, np.radians(arch * (0.6 + 0.6 * age)), 6, 14, rng)
        verts.append(v)
        faces.append(f + off)
        off += len(v)
    shade = np.concatenate([np.full(len(v), rng.random()) for v in verts])
    parts.append((np.vstack(verts), np.vstack(faces), FOLIAGE, shade))
    for _ in range(dead):  # dead fronds hang against the trunk, the colour of bark
        ang = rng.random() * 2 * np.pi
        v, f = _frond(top, ang, np.radians(-55.0), 0.8 * flen, np.radians(25.0), 3, 8, rng)
        parts.append((v, f, WOOD))
    return _join(parts)


def grass(
    variant: int = 0, standin: bool = False, rng: np.random.Generator | None = None
) -> Prototype:
    """A grass tuft: thin blades fanning out from one root, bending over."""
    rng = rng or np.random.default_rng([variant, 0x6A55])
    blades = 4 if standin else 9 + 2 * (variant % 3)
    parts = []
    for k in range(blades):
        ang = 2 * np.pi * (k + 0.5 * rng.random()) / blades
        d = np.array([np.cos(ang), np.sin(ang), 0.0])
        side = np.array([-np.sin(ang), np.cos(ang), 0.0])
        h = 0.7 + 0.3 * rng.random()
        out = 0.25 + 0.3 * rng.random()
        w = 0.045
        if standin:
            v = np.array([w * side, -w * side, out * d + [0, 0, h]])
            parts.append((v, np.array([[0, 1, 2]]), FOLIAGE))
            continue
        mid = 0.35 * out * d + [0, 0, 0.6 * h]
        v = np.array(
            [w * side, -w * side, mid + 0.6 * w * side, mid - 0.6 * w * side, out * d + [0, 0, h]]
        )
        parts.append((v, np.array([[0, 1, 3], [0, 3, 2], [2, 3, 4]]), FOLIAGE))
    return _join(parts)


BUILDERS: dict[str, Callable[..., Prototype]] = {
    "rock": rock,
    "bush": bush,
    "palm": palm,
    "broadleaf": broadleaf,
    "conifer": conifer,
    "grass": grass,
}
"""Prototype builder of every scatter kind (see ``core.scatter.KINDS``)."""


@functools.lru_cache(maxsize=64)
def prototype(kind: str, variant: int = 0, standin: bool = False, seed: int = 0) -> Prototype:
    """The prototype mesh of ``kind`` (one of :data:`BUILDERS`); cached, do not modify.

    ``variant`` picks the kind's form (four per tree kind); ``seed`` (the island's) the
    random draw within it: the builders take a Generator derived from both, so the same
    seed always gives the same plants and another seed other plants of the same forms.
    """
    salt = zlib.crc32(kind.encode())
    rng = np.random.default_rng([int(seed), int(variant), int(standin), salt])
    return BUILDERS[kind](variant, standin, rng)
