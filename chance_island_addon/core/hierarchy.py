"""Transform hierarchies: local TRS matrices, world matrices, normal matrices.

Seed section 4.5, equations 10-13, as the numpy reference for the gimbal and the
orbiting light that the scene builders make with real Blender parenting.

Conventions
-----------
- Matrices are 4x4 ``numpy`` arrays acting on **column vectors** (``p' = M @ p``), the
  same layout as ``numpy.array(obj.matrix_world)`` in Blender; translation is the last
  column.
- Euler angles are radians in Blender's ``'XYZ'`` order: X is applied first, then Y,
  then Z, i.e. ``R = Rz @ Ry @ Rx`` (what ``mathutils.Euler((x, y, z), 'XYZ').to_matrix()``
  gives).
- Local matrix order. The seed's equations 11 and 12 are
  ``transform = translation x scale x rotation`` (``order="TSR"``: rotate first, then
  scale along the *parent's* axes, then translate). **Blender's** ``matrix_basis`` from
  ``location``, ``rotation_euler`` and ``scale`` is ``T @ R @ S`` (``order="TRS"``: scale
  along the object's own axes, then rotate, then translate). The two agree whenever
  the scale is uniform, which is what the gimbal's scaling spheres use; with
  non-uniform scale *and* rotation, ``TSR`` has no exact loc/rot/scale equivalent in
  Blender (it shears), so compare Blender objects against ``order="TRS"``.
- Equation 10, ``world = (prod of parents' transforms) x local``, is evaluated as
  ``world[i] = world[parent[i]] @ local[i]``: the product runs from the root down.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

__all__ = [
    "euler_xyz_matrix",
    "trs_matrix",
    "world_matrices",
    "normal_matrix",
    "world_normal_matrices",
    "transform_points",
    "transform_normals",
]

Order = Literal["TSR", "TRS"]


def euler_xyz_matrix(rotation_euler_xyz: np.ndarray) -> np.ndarray:
    """Rotation matrix of Blender XYZ Euler angles: ``Rz @ Ry @ Rx``.

    Parameters
    ----------
    rotation_euler_xyz:
        ``(..., 3)`` angles ``(x, y, z)`` in radians.

    Returns
    -------
    numpy.ndarray
        ``(..., 3, 3)`` rotation matrices (column-vector convention).
    """
    e = np.asarray(rotation_euler_xyz, dtype=float)
    if e.shape[-1:] != (3,):
        raise ValueError(f"rotation shape {e.shape}: expected (..., 3)")
    cx, cy, cz = np.cos(e[..., 0]), np.cos(e[..., 1]), np.cos(e[..., 2])
    sx, sy, sz = np.sin(e[..., 0]), np.sin(e[..., 1]), np.sin(e[..., 2])
    # Rz @ Ry @ Rx multiplied out, so a batch needs no Python loop.
    m = np.empty(e.shape[:-1] + (3, 3))
    m[..., 0, 0] = cy * cz
    m[..., 0, 1] = sx * sy * cz - cx * sz
    m[..., 0, 2] = cx * sy * cz + sx * sz
    m[..., 1, 0] = cy * sz
    m[..., 1, 1] = sx * sy * sz + cx * cz
    m[..., 1, 2] = cx * sy * sz - sx * cz
    m[..., 2, 0] = -sy
    m[..., 2, 1] = sx * cy
    m[..., 2, 2] = cx * cy
    return m


def trs_matrix(
    translation: np.ndarray,
    rotation_euler_xyz: np.ndarray,
    scale: np.ndarray | float,
    order: Order = "TSR",
) -> np.ndarray:
    """Local 4x4 transform from translation, XYZ Euler rotation and scale.

    Parameters
    ----------
    translation:
        ``(..., 3)``.
    rotation_euler_xyz:
        ``(..., 3)`` radians, Blender ``'XYZ'`` order (see :func:`euler_xyz_matrix`).
    scale:
        ``(..., 3)`` or a scalar for uniform scale.
    order:
        ``"TSR"`` (default): the seed's equation 11, ``T @ S @ R``.
        ``"TRS"``: Blender's ``matrix_basis``, ``T @ R @ S``.

    Returns
    -------
    numpy.ndarray
        ``(..., 4, 4)``.
    """
    t = np.asarray(translation, dtype=float)
    r = euler_xyz_matrix(rotation_euler_xyz)
    s = np.asarray(scale, dtype=float)
    if s.ndim == 0:
        s = np.full(3, float(s))
    shape = np.broadcast_shapes(t.shape[:-1], r.shape[:-2], s.shape[:-1])
    if order == "TSR":
        # S @ R scales the rows of R: row i of R times s_i.
        lin = s[..., :, None] * r
    elif order == "TRS":
        # R @ S scales the columns of R.
        lin = r * s[..., None, :]
    else:
        raise ValueError(f"order = {order!r}: allowed values are TSR, TRS")
    m = np.zeros(shape + (4, 4))
    m[..., :3, :3] = lin
    m[..., :3, 3] = t
    m[..., 3, 3] = 1.0
    return m


def _topological_order(parents: Sequence[int | None]) -> list[int]:
    """Indices ordered so every parent comes before its children; rejects cycles."""
    n = len(parents)
    state = [0] * n  # 0 unvisited, 1 on the current path, 2 done
    order: list[int] = []
    for start in range(n):
        path = []
        i: int | None = start
        # Walk up to the first finished ancestor (or the root), then finish the path
        # top-down. Iterative, so deep hierarchies cannot hit the recursion limit.
        while i is not None and state[i] == 0:
            state[i] = 1
            path.append(i)
            p = parents[i]
            if p is not None and not 0 <= p < n:
                raise ValueError(f"parents[{i}] = {p!r}: not an index into the list")
            i = p
        if i is not None and state[i] == 1:
            raise ValueError(f"parents form a cycle through node {i}")
        for j in reversed(path):
            state[j] = 2
            order.append(j)
    return order


def world_matrices(
    parents: Sequence[int | None], locals: Sequence[np.ndarray] | np.ndarray
) -> np.ndarray:
    """Equation 10: each node's world matrix = its parents' transforms x its local one.

    Parameters
    ----------
    parents:
        ``parents[i]`` is the index of node ``i``'s parent, or ``None`` for a root.
        Parents may come after their children in the list.
    locals:
        ``(N, 4, 4)`` local matrices (e.g. from :func:`trs_matrix`).

    Returns
    -------
    numpy.ndarray
        ``(N, 4, 4)`` world matrices, ``world[i] = world[parents[i]] @ locals[i]``.

    Raises
    ------
    ValueError
        On a cycle, a bad parent index, or a length mismatch.
    """
    loc = np.asarray(locals, dtype=float)
    if loc.shape != (len(parents), 4, 4):
        raise ValueError(f"locals shape {loc.shape}: expected ({len(parents)}, 4, 4)")
    world = np.empty_like(loc)
    for i in _topological_order(parents):
        p = parents[i]
        world[i] = loc[i] if p is None else world[p] @ loc[i]
    return world


def normal_matrix(m: np.ndarray) -> np.ndarray:
    """Matrix that transforms normals: inverse-transpose of the upper-left 3x3.

    Parameters
    ----------
    m:
        ``(..., 4, 4)`` or ``(..., 3, 3)``, invertible.

    Returns
    -------
    numpy.ndarray
        ``(..., 3, 3)``. Normals transformed with it stay perpendicular to transformed
        surfaces; renormalise them afterwards (:func:`transform_normals`) when the
        matrix scales.
    """
    a = np.asarray(m, dtype=float)[..., :3, :3]
    return np.swapaxes(np.linalg.inv(a), -1, -2)


def world_normal_matrices(
    parents: Sequence[int | None], locals: Sequence[np.ndarray] | np.ndarray
) -> np.ndarray:
    """Equation 13: product of the parents' normal matrices x the local normal matrix.

    Because ``(A B)^-T = A^-T B^-T``, this equals ``normal_matrix(world)``; it is
    computed the seed's way (down the hierarchy) so tests can check both agree.

    Parameters
    ----------
    parents, locals:
        As for :func:`world_matrices`.

    Returns
    -------
    numpy.ndarray
        ``(N, 3, 3)``.
    """
    loc = np.asarray(locals, dtype=float)
    if loc.shape != (len(parents), 4, 4):
        raise ValueError(f"locals shape {loc.shape}: expected ({len(parents)}, 4, 4)")
    local_n = normal_matrix(loc)
    world = np.empty_like(local_n)
    for i in _topological_order(parents):
        p = parents[i]
        world[i] = local_n[i] if p is None else world[p] @ local_n[i]
    return world


def transform_points(m: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 affine matrix to points ``(..., 3)`` (w = 1).

    This is also how the seed binds a light to a parent: its position times the
    parent's world matrix.
    """
    m = np.asarray(m, dtype=float)
    p = np.asarray(points, dtype=float)
    return p @ m[:3, :3].T + m[:3, 3]


def transform_normals(normal_m: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Apply a 3x3 normal matrix to normals ``(..., 3)`` and renormalise them."""
    n = np.asarray(normals, dtype=float) @ np.asarray(normal_m, dtype=float).T
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
