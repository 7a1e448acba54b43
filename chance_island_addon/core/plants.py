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
from collections.abc import Callable

import numpy as np

__all__ = [
    "Prototype",
    "icosphere",
    "tube",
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
    """

    verts: np.ndarray
    faces: np.ndarray
    slots: np.ndarray

    def __len__(self) -> int:
        return int(self.faces.shape[0])


def _join(parts: list[tuple[np.ndarray, np.ndarray, int]]) -> Prototype:
    """Concatenate ``(verts, faces, slot)`` parts and fit them into the unit sphere."""
    verts, faces, slots = [], [], []
    offset = 0
    for v, f, slot in parts:
        verts.append(np.asarray(v, float))
        faces.append(np.asarray(f, int) + offset)
        slots.append(np.full(len(f), slot, dtype=np.int32))
        offset += len(v)
    v = np.concatenate(verts)
    v /= np.linalg.norm(v, axis=1).max()
    return Prototype(v, np.concatenate(faces).astype(np.int32), np.concatenate(slots))


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: ``(verts (n, 3), triangles (m, 3))``, ``subdivisions`` times split."""
    # The 24 prototypes ask for a few spheres 42 times: split each once per process.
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
    path = np.asarray(path, float)
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ref = np.where(np.abs(tangent[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    n = np.cross(tangent, ref)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    b = np.cross(tangent, n)
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.cos(a)[None, :, None] * n[:, None] + np.sin(a)[None, :, None] * b[:, None]
    verts = (path[:, None] + np.asarray(radii, float)[:, None, None] * ring).reshape(-1, 3)
    i = np.arange(len(path) - 1)[:, None] * sides
    j = np.arange(sides)[None, :]
    p00, p01 = i + j, i + (j + 1) % sides
    p10, p11 = p00 + sides, p01 + sides
    tris = np.concatenate(
        [
            np.stack([p00, p01, p11], -1).reshape(-1, 3),
            np.stack([p00, p11, p10], -1).reshape(-1, 3),
        ]
    )
    return verts, tris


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


def rock(variant: int = 0, standin: bool = False) -> Prototype:
    """A lumpy, flattened boulder."""
    rng = np.random.default_rng([variant, 0x20C4])
    v, f = _lumpy(0 if standin else 2, rng, 0.3)
    v[:, 2] *= 0.55 + 0.15 * rng.random()
    v[:, 0] *= 1.0 + 0.3 * rng.random()
    return _join([(v, f, WOOD)])


def bush(variant: int = 0, standin: bool = False) -> Prototype:
    """A low shrub: a few squashed leafy lobes sitting on the ground."""
    rng = np.random.default_rng([variant, 0xB054])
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


def palm(variant: int = 0, standin: bool = False) -> Prototype:
    """A palm: a slim trunk leaning and curving up, a crown of drooping fronds."""
    rng = np.random.default_rng([variant, 0x9A11])
    lean = 0.18 + 0.14 * rng.random()
    segs = 2 if standin else 8
    t = np.linspace(0, 1, segs + 1)
    # The trunk leans out and curves back to vertical near the top (a bow).
    path = np.column_stack([lean * (2 * t - t**2), np.zeros_like(t), t])
    radii = 0.028 * (1.25 - 0.45 * t)
    tv, tf = tube(path, radii, 3 if standin else 7)
    parts = [(tv, tf, WOOD)]
    top = path[-1]
    fronds = 5 if standin else 8 + variant % 3
    steps = 2 if standin else 7
    for k in range(fronds):
        ang = 2 * np.pi * (k + 0.4 * rng.random()) / fronds
        length = 0.38 + 0.1 * rng.random()
        rise = 0.12 + 0.1 * rng.random()
        s = np.linspace(0, 1, steps + 1)
        d = np.array([np.cos(ang), np.sin(ang), 0.0])
        side = np.array([-np.sin(ang), np.cos(ang), 0.0])
        spine = (
            top
            + length * (s[:, None] * d)
            + (rise * s - (rise + 0.35) * s**2)[:, None] * [0, 0, 1]
        )
        width = 0.09 * np.sin(np.pi * np.clip(s, 0.05, 1.0)) ** 0.7
        fold = 0.03 * width / 0.09
        left = spine + width[:, None] * side - fold[:, None] * [0, 0, 1]
        right = spine - width[:, None] * side - fold[:, None] * [0, 0, 1]
        v = np.vstack([spine, left, right])
        m = steps + 1
        i = np.arange(steps)
        f = np.vstack(
            [
                np.column_stack([i, i + m, i + 1 + m]),
                np.column_stack([i, i + 1 + m, i + 1]),
                np.column_stack([i, i + 1, i + 1 + 2 * m]),
                np.column_stack([i, i + 1 + 2 * m, i + 2 * m]),
            ]
        )
        parts.append((v, f, FOLIAGE))
    return _join(parts)


def broadleaf(variant: int = 0, standin: bool = False) -> Prototype:
    """A broadleaf tree: a short trunk under a rounded canopy of clustered blobs."""
    rng = np.random.default_rng([variant, 0xB1EA])
    t = np.linspace(0, 1, 2 if standin else 4)
    trunk_h = 0.45
    path = np.column_stack([0.03 * rng.normal() * t, 0.03 * rng.normal() * t, trunk_h * t])
    tv, tf = tube(path, 0.045 * (1.2 - 0.4 * t), 3 if standin else 6)
    parts = [(tv, tf, WOOD)]
    if standin:
        v, f = icosphere(0)
        parts.append((v * [0.36, 0.36, 0.3] + [0, 0, 0.68], f, FOLIAGE))
        return _join(parts)
    blobs = 5 + variant % 3
    for k in range(blobs):
        ang = 2 * np.pi * (k / blobs + 0.15 * rng.random())
        d = 0.16 + 0.08 * rng.random()
        z = 0.6 + 0.12 * rng.random()
        r = 0.15 + 0.06 * rng.random()
        v, f = _lumpy(1, rng, 0.22)
        parts.append((v * r + [d * np.cos(ang), d * np.sin(ang), z], f, FOLIAGE))
    v, f = _lumpy(1, rng, 0.2)
    parts.append((v * [0.22, 0.22, 0.2] + [0, 0, 0.78], f, FOLIAGE))
    return _join(parts)


def conifer(variant: int = 0, standin: bool = False) -> Prototype:
    """A conifer: a straight trunk and stacked cones tapering to a point."""
    rng = np.random.default_rng([variant, 0xC0F1])
    t = np.linspace(0, 1, 2)
    tv, tf = tube(
        np.column_stack([0 * t, 0 * t, 0.3 * t]), 0.03 * (1.1 - 0.3 * t), 3 if standin else 6
    )
    parts = [(tv, tf, WOOD)]
    if standin:
        v, f = cone(0.12, 1.0, 0.24, 5)
        parts.append((v, f, FOLIAGE))
        return _join(parts)
    tiers = 3 + variant % 3
    width = 0.27 + 0.04 * rng.random()
    for k in range(tiers):
        z0 = 0.12 + 0.78 * k / tiers
        z1 = min(z0 + 0.42, 1.0) if k < tiers - 1 else 1.0
        r = width * (1 - 0.7 * k / tiers)
        v, f = cone(z0, z1, r, 9, phase=rng.random())
        parts.append((v, f, FOLIAGE))
    return _join(parts)


def grass(variant: int = 0, standin: bool = False) -> Prototype:
    """A grass tuft: thin blades fanning out from one root, bending over."""
    rng = np.random.default_rng([variant, 0x6A55])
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
def prototype(kind: str, variant: int = 0, standin: bool = False) -> Prototype:
    """The prototype mesh of ``kind`` (one of :data:`BUILDERS`); cached, do not modify."""
    return BUILDERS[kind](variant, standin)
