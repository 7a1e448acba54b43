"""View-frustum planes and culling tests (seed section 4.6, equation 14).

The scene builders use this to skip objects and instances the camera never sees; the
tests use it as the reference for what a camera should see.

Construction, as the seed describes it
--------------------------------------
1. ``look = normalize(look_direction)``; near and far plane centres are
   ``position + look * near`` and ``position + look * far``.
2. The camera x axis from ``cross(up, look)``, then the four corners of the near and
   far rectangles from the vertical field of view and the aspect ratio
   (``half_height = d * tan(fov_y / 2)``, ``half_width = half_height * aspect``).
3. Each plane is one of its points and a unit normal made from three corner points
   (cross product). Near normal = ``look``, far normal = ``-look``.

Handedness
----------
Blender's world is right-handed (Z up). There, the seed's ``cross(up, look)`` is the
camera's **left** (-x): with ``look = -Z`` and ``up = +Y``, ``cross(Y, -Z) = -X``. The
seed's OpenGL framework flips the sign elsewhere; here we take
``right = cross(look, up) = -cross(up, look)`` so that the camera's +x is screen right
(as in Blender's camera, whose local +X is right, +Y up and -Z the view direction),
re-orthogonalise ``up`` as ``cross(right, look)``, and order every cross product so
that **all six normals point into the frustum**. Being pure vector algebra, that holds
for any input basis; ``tests/core/test_frustum.py`` checks it.

A point is inside when it is in front of all six planes, equation 14::

    is_in_front = dot(object_point - plane_point, plane_normal) > 0
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = [
    "Frustum",
    "PLANE_NAMES",
    "blender_fov_y",
    "fov_y_from_fov_x",
    "spheres_in_any",
    "aabbs_in_any",
]

PLANE_NAMES = ("near", "far", "left", "right", "top", "bottom")
"""Order of the planes in :attr:`Frustum.points` and :attr:`Frustum.normals`."""

_EPS = 1e-12


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if v.shape != (3,) or not np.isfinite(n) or n < _EPS:
        raise ValueError(f"{what} = {v!r}: expected a non-zero 3-vector")
    return v / n


def fov_y_from_fov_x(fov_x: float, aspect: float) -> float:
    """Vertical field of view from a horizontal one: ``2 atan(tan(fov_x/2) / aspect)``.

    Parameters
    ----------
    fov_x:
        Horizontal field of view in radians.
    aspect:
        Width over height.
    """
    return float(2.0 * np.arctan(np.tan(fov_x / 2.0) / aspect))


def blender_fov_y(angle: float, aspect: float, sensor_fit: str = "AUTO") -> float:
    """Vertical field of view of a Blender camera.

    Blender's ``camera.angle`` (from the lens and ``sensor_width``) spans the
    horizontal for ``sensor_fit='HORIZONTAL'``, the vertical for ``'VERTICAL'``, and the
    larger image dimension for ``'AUTO'`` (so the horizontal in landscape renders).

    Parameters
    ----------
    angle:
        ``camera.data.angle`` in radians.
    aspect:
        Render width over height (including pixel aspect).
    sensor_fit:
        ``camera.data.sensor_fit``.
    """
    if sensor_fit == "VERTICAL" or (sensor_fit == "AUTO" and aspect < 1.0):
        return float(angle)
    if sensor_fit in ("HORIZONTAL", "AUTO"):
        return fov_y_from_fov_x(angle, aspect)
    raise ValueError(f"sensor_fit = {sensor_fit!r}: allowed values are AUTO, HORIZONTAL, VERTICAL")


def _plane(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Plane through three points: (p0, normalize(cross(p1 - p0, p2 - p0)))."""
    n = np.cross(p1 - p0, p2 - p0)
    return p0, n / np.linalg.norm(n)


@dataclasses.dataclass(frozen=True, eq=False)
class Frustum:
    """Six inward-facing planes of a perspective camera.

    Build with :meth:`from_camera`, :meth:`from_fov_x` or :meth:`from_matrix`.

    Attributes
    ----------
    points:
        ``(6, 3)``, a point on each plane, in :data:`PLANE_NAMES` order.
    normals:
        ``(6, 3)``, unit normals pointing into the frustum.
    near_corners, far_corners:
        ``(4, 3)`` each: top-left, top-right, bottom-right, bottom-left as the camera
        sees them.
    position, look, up, right:
        The camera position and its orthonormal basis (``right = cross(look, up)``).
    """

    points: np.ndarray
    normals: np.ndarray
    near_corners: np.ndarray
    far_corners: np.ndarray
    position: np.ndarray
    look: np.ndarray
    up: np.ndarray
    right: np.ndarray

    @classmethod
    def from_camera(
        cls,
        position: np.ndarray,
        look_direction: np.ndarray,
        up: np.ndarray,
        fov_y: float,
        aspect: float,
        near: float,
        far: float,
    ) -> Frustum:
        """Build the frustum the seed's way.

        Parameters
        ----------
        position:
            Camera position ``(3,)``.
        look_direction:
            View direction (``target - position``); need not be unit length.
        up:
            Approximate up vector; only its component perpendicular to ``look`` is used.
        fov_y:
            Vertical field of view in radians, in (0, pi).
        aspect:
            Width over height (> 0).
        near, far:
            Distances to the near and far planes, ``0 < near < far``.

        Returns
        -------
        Frustum

        Raises
        ------
        ValueError
            On a zero vector, ``up`` parallel to the look direction, or bad numbers.
        """
        pos = np.asarray(position, dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"position = {position!r}: expected 3 finite numbers")
        look = _unit(look_direction, "look_direction")
        up_in = _unit(up, "up")
        if not 0.0 < fov_y < np.pi:
            raise ValueError(f"fov_y = {fov_y!r}: allowed range is (0, pi) radians")
        if not aspect > 0.0 or not np.isfinite(aspect):
            raise ValueError(f"aspect = {aspect!r}: must be positive")
        if not (0.0 < near < far) or not np.isfinite(far):
            raise ValueError(f"near, far = {near!r}, {far!r}: need 0 < near < far")

        # Seed: camera x axis = cross(up, look). In a right-handed world that is the
        # camera's left, so right = -cross(up, look) = cross(look, up).
        seed_x = np.cross(up_in, look)
        if np.linalg.norm(seed_x) < 1e-9:
            raise ValueError("up is parallel to the look direction")
        right = -seed_x / np.linalg.norm(seed_x)
        true_up = np.cross(right, look)  # unit: right and look are orthonormal

        tan_y = np.tan(fov_y / 2.0)

        def corners(dist: float) -> np.ndarray:
            centre = pos + look * dist
            hh = dist * tan_y
            hw = hh * aspect
            u, r = true_up * hh, right * hw
            # top-left, top-right, bottom-right, bottom-left
            return np.array([centre + u - r, centre + u + r, centre - u + r, centre - u - r])

        nc, fc = corners(near), corners(far)
        ntl, ntr, nbr, nbl = nc
        ftl, ftr, fbr, fbl = fc
        # Side planes through three corners each; the argument order is what makes the
        # normal face inward (checked numerically in the tests for many cameras).
        planes = [
            (pos + look * near, look),  # near
            (pos + look * far, -look),  # far
            _plane(ntl, nbl, ftl),  # left
            _plane(ntr, ftr, nbr),  # right
            _plane(ntl, ftl, ntr),  # top
            _plane(nbl, nbr, fbl),  # bottom
        ]
        points = np.array([p for p, _ in planes])
        normals = np.array([n for _, n in planes])
        return cls(points, normals, nc, fc, pos, look, true_up, right)

    @classmethod
    def from_fov_x(
        cls,
        position: np.ndarray,
        look_direction: np.ndarray,
        up: np.ndarray,
        fov_x: float,
        aspect: float,
        near: float,
        far: float,
    ) -> Frustum:
        """Like :meth:`from_camera` but with the horizontal field of view.

        Blender cameras with ``sensor_fit`` AUTO in a landscape render give their
        ``angle`` horizontally. Parameters as for :meth:`from_camera`, with ``fov_x``
        the horizontal field of view in radians.
        """
        if not 0.0 < fov_x < np.pi:
            raise ValueError(f"fov_x = {fov_x!r}: allowed range is (0, pi) radians")
        if not aspect > 0.0:
            raise ValueError(f"aspect = {aspect!r}: must be positive")
        fov_y = fov_y_from_fov_x(fov_x, aspect)
        return cls.from_camera(position, look_direction, up, fov_y, aspect, near, far)

    @classmethod
    def from_matrix(
        cls, matrix_world: np.ndarray, fov_y: float, aspect: float, near: float, far: float
    ) -> Frustum:
        """Frustum of a Blender camera object from its world matrix.

        A Blender camera looks along its local -Z with local +Y up; the position is
        the translation column. Scale in the matrix is ignored.

        Parameters
        ----------
        matrix_world:
            ``(4, 4)`` as ``numpy.array(obj.matrix_world)`` (column vectors).
        fov_y, aspect, near, far:
            As for :meth:`from_camera` (see :func:`blender_fov_y`; near and far are
            ``clip_start`` and ``clip_end``).
        """
        m = np.asarray(matrix_world, dtype=float)
        if m.shape != (4, 4):
            raise ValueError(f"matrix_world shape {m.shape}: expected (4, 4)")
        return cls.from_camera(m[:3, 3], -m[:3, 2], m[:3, 1], fov_y, aspect, near, far)

    # ------------------------------------------------------------------- tests

    def signed_distances(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of each point to each plane, positive inside.

        Parameters
        ----------
        points:
            ``(..., 3)``.

        Returns
        -------
        numpy.ndarray
            ``(..., 6)``, in :data:`PLANE_NAMES` order.
        """
        p = np.asarray(points, dtype=float)
        # dot(p - q, n) = p.n - q.n: one matrix product instead of a (..., 6, 3) temporary.
        offsets = np.einsum("ij,ij->i", self.points, self.normals)
        return p @ self.normals.T - offsets

    def contains_points(self, points: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
        """Equation 14 against all six planes: in front of every plane.

        Parameters
        ----------
        points:
            ``(..., 3)``.
        tolerance:
            Accept points up to this distance behind a plane. 0 (default) is the
            seed's strict test: a point exactly on a plane is *outside*.

        Returns
        -------
        numpy.ndarray
            bool, shape ``(...)``.
        """
        return np.all(self.signed_distances(points) > -tolerance, axis=-1)

    def intersects_spheres(self, centres: np.ndarray, radii: np.ndarray | float) -> np.ndarray:
        """Whether each sphere may touch the frustum (keep it) or lies outside (cull).

        A sphere is culled only when it is wholly behind one plane (signed distance of
        its centre below ``-radius``), so a sphere that intersects is never culled.
        Spheres near an edge or corner, outside but not behind any single plane, are
        kept: the usual conservative test.

        Parameters
        ----------
        centres:
            ``(..., 3)``.
        radii:
            Broadcastable to ``(...)``, >= 0.

        Returns
        -------
        numpy.ndarray
            bool, shape ``(...)``; True = keep.
        """
        r = np.asarray(radii, dtype=float)[..., None]
        return np.all(self.signed_distances(centres) >= -r, axis=-1)

    def intersects_aabbs(self, mins: np.ndarray, maxs: np.ndarray) -> np.ndarray:
        """Whether each axis-aligned box may touch the frustum (keep it).

        For each plane the box corner farthest along the inward normal (the
        "positive vertex") is tested; the box is culled only if that corner is behind
        the plane, i.e. the whole box is behind it. Conservative: a box that
        intersects the frustum is never culled; a box outside near a frustum edge may
        be kept.

        Parameters
        ----------
        mins, maxs:
            ``(..., 3)`` box corners, ``mins <= maxs``.

        Returns
        -------
        numpy.ndarray
            bool, shape ``(...)``; True = keep.
        """
        lo = np.asarray(mins, dtype=float)[..., None, :]
        hi = np.asarray(maxs, dtype=float)[..., None, :]
        p_vertex = np.where(self.normals > 0.0, hi, lo)  # (..., 6, 3)
        d = np.einsum("...ij,ij->...i", p_vertex - self.points, self.normals)
        return np.all(d >= 0.0, axis=-1)

    @property
    def corners(self) -> np.ndarray:
        """All eight corners, ``(8, 3)``: the near four, then the far four."""
        return np.concatenate([self.near_corners, self.far_corners])

    def expanded(self, margin: float) -> Frustum:
        """The same frustum with every plane moved ``margin`` outwards (metres).

        Used to keep things just outside the view, whose shadows or reflections can
        still reach it. ``margin`` 0 returns an equal frustum.
        """
        if not margin >= 0.0:
            raise ValueError(f"margin = {margin!r}: must be >= 0")
        return dataclasses.replace(self, points=self.points - self.normals * margin)


def spheres_in_any(
    frusta: list[Frustum], centres: np.ndarray, radii: np.ndarray | float, chunk: int = 65536
) -> np.ndarray:
    """Whether each sphere may touch at least one of ``frusta`` (e.g. one per frame).

    Parameters
    ----------
    frusta:
        The camera's frusta over the frames that will be rendered.
    centres:
        ``(n, 3)``.
    radii:
        ``(n,)`` or a scalar.
    chunk:
        Spheres per batch, to bound the temporary ``(chunk, 6)`` arrays.

    Returns
    -------
    numpy.ndarray
        bool ``(n,)``; False = outside every frustum (safe to cull).
    """
    c = np.asarray(centres, dtype=float).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radii, dtype=float), (c.shape[0],))
    keep = np.zeros(c.shape[0], dtype=bool)
    for f in frusta:
        for s in range(0, c.shape[0], chunk):
            todo = ~keep[s : s + chunk]
            if not todo.any():
                continue
            idx = np.nonzero(todo)[0] + s
            keep[idx] = f.intersects_spheres(c[idx], r[idx])
    return keep


def aabbs_in_any(frusta: list[Frustum], mins: np.ndarray, maxs: np.ndarray) -> np.ndarray:
    """Whether each box may touch at least one frustum of the list; boxes may differ
    per frustum (``mins``/``maxs`` of shape ``(len(frusta), n, 3)``) or be shared
    (``(n, 3)``).

    Returns
    -------
    numpy.ndarray
        bool ``(n,)``.
    """
    lo = np.asarray(mins, dtype=float)
    hi = np.asarray(maxs, dtype=float)
    per_frame = lo.ndim == 3
    n = lo.shape[-2]
    keep = np.zeros(n, dtype=bool)
    for i, f in enumerate(frusta):
        keep |= f.intersects_aabbs(lo[i] if per_frame else lo, hi[i] if per_frame else hi)
    return keep
