"""Where things go on an island of any size: bounds, camera framing and paths, loops.

Pure numpy (no bpy): the scene builders for the camera (``scene/camera.py``), the
hierarchy (``scene/hierarchy.py``) and the scatter read their placement from here, so
every size, distance and speed is derived from the terrain, never hard-coded.

Conventions: world Z up, metres, the map centred on the origin, arrays ``[iy, ix]``
with cell ``(iy, ix)`` at ``(ix * cell - extent/2, iy * cell - extent/2)``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .params import param, validate_fields
from .terrain import TerrainMaps

__all__ = [
    "CameraParams",
    "IslandBounds",
    "island_bounds",
    "cell_positions",
    "look_rotation",
    "frame_island",
    "coast_radii",
    "coast_path",
    "loop_phase",
    "LOOP_EXPRESSION",
    "DEFAULT_FRAME_RANGE",
]

DEFAULT_FRAME_RANGE = (1, 240)
"""Frame range a scene gets when its island is first created (10 s at 24 fps)."""

LOOP_EXPRESSION = "(frame - fs) / (fe - fs + 1)"
"""Phase 0..1 over the scene's frame range, as a Blender simple expression.

``fs`` and ``fe`` are driver variables reading the scene's ``frame_start`` and
``frame_end``, so the loop follows the frame range when the user changes it: the
frame after the last has phase 1, which is phase 0 of the next loop.
"""


@dataclasses.dataclass(frozen=True)
class CameraParams:
    """The scene camera: how it frames the island, how it moves, and culling."""

    move: str = param(
        "still",
        "Camera Move",
        "Camera animation over the frame range",
        choices=(
            ("still", "Still", "An elevated view that frames the whole island"),
            ("orbit", "Orbit", "Circle the island once per loop, always framing it"),
            ("coast", "Coast Flight", "Fly around the island along its coast, out at sea"),
        ),
        cli="camera",
    )
    elevation: float = param(
        30.0, "Elevation", "Angle above the horizon in degrees", minimum=5.0, maximum=85.0
    )
    azimuth: float = param(
        0.0,
        "Azimuth",
        "Direction the camera looks from, degrees counter-clockwise; 0 = from the south",
        minimum=-360.0,
        maximum=360.0,
    )
    lens: float = param(35.0, "Focal Length", "Lens in millimetres", minimum=8.0, maximum=300.0)
    orbit_turns: int = param(
        1,
        "Orbit Turns",
        "Orbits (or coast laps) per loop of the frame range",
        minimum=1,
        maximum=8,
    )
    coast_offset: float = param(
        0.25,
        "Coast Offset",
        "How far out at sea the coast flight stays, as a fraction of the island radius",
        minimum=0.02,
        maximum=2.0,
    )
    coast_altitude: float = param(
        0.12,
        "Coast Altitude",
        "Flight height above the sea as a fraction of the island radius",
        minimum=0.005,
        maximum=1.0,
    )
    culling: bool = param(
        True,
        "Frustum Culling",
        "Skip scattered props and objects the camera never sees over the rendered frames",
        cli="culling",
    )
    cull_margin: float = param(
        0.05,
        "Cull Margin",
        "Frustum widened by this fraction of the map width, so shadows and reflections of "
        "nearby unseen things survive",
        minimum=0.0,
        maximum=1.0,
    )

    def __post_init__(self) -> None:
        validate_fields(self)


@dataclasses.dataclass(frozen=True)
class IslandBounds:
    """The land's extent in the world.

    Attributes
    ----------
    centre:
        ``(3,)``: middle of the land's bounding box at sea level (z = 0).
    radius:
        Half the diagonal of the land's bounding box in the map plane (metres).
    top:
        Height of the highest point (metres above sea level, >= 0).
    extent:
        Width of the whole map (metres).
    half:
        ``(2,)``: half the width and depth of the land's bounding box.
    """

    centre: np.ndarray
    radius: float
    top: float
    extent: float
    half: np.ndarray

    @property
    def sphere_radius(self) -> float:
        """Radius of a sphere about ``centre + (0, 0, top/3)`` holding all the land."""
        return float(math.hypot(self.radius, self.top * 2.0 / 3.0))

    @property
    def sphere_centre(self) -> np.ndarray:
        """Centre of :attr:`sphere_radius`'s sphere (a third of the way up the peaks)."""
        return self.centre + np.array([0.0, 0.0, self.top / 3.0])


def cell_positions(maps: TerrainMaps, iy: np.ndarray, ix: np.ndarray) -> np.ndarray:
    """World ``(x, y)`` of cells (or fractional cell coordinates), shape ``(..., 2)``."""
    extent = maps.params.extent
    cell = maps.cell_size
    return np.stack([ix * cell - extent / 2.0, iy * cell - extent / 2.0], axis=-1)


def island_bounds(maps: TerrainMaps) -> IslandBounds:
    """Bounds of the land of ``maps``; the whole map when there is no land.

    Parameters
    ----------
    maps:
        A generated terrain.
    """
    extent = maps.params.extent
    iy, ix = np.nonzero(maps.heights > 0.0)
    top = max(float(maps.heights.max()), 0.0)
    if iy.size == 0:
        return IslandBounds(np.zeros(3), extent / 2.0, top, extent, np.full(2, extent / 2.0))
    lo = cell_positions(maps, np.array(iy.min()), np.array(ix.min()))
    hi = cell_positions(maps, np.array(iy.max()), np.array(ix.max()))
    centre = np.array([(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, 0.0])
    radius = 0.5 * float(np.hypot(hi[0] - lo[0], hi[1] - lo[1]))
    half = np.maximum((hi - lo) / 2.0, maps.cell_size)
    return IslandBounds(centre, max(radius, maps.cell_size), top, extent, half)


def look_rotation(position: np.ndarray, target: np.ndarray) -> np.ndarray:
    """3x3 rotation of a Blender camera at ``position`` looking at ``target``, Z up.

    A Blender camera looks along its local -Z with local +Y up, so the columns are
    ``(right, up, -look)``. The view must not be vertical.
    """
    look = np.asarray(target, float) - np.asarray(position, float)
    look /= np.linalg.norm(look)
    right = np.cross(look, [0.0, 0.0, 1.0])
    n = np.linalg.norm(right)
    if n < 1e-9:
        raise ValueError("look_rotation: the view direction is vertical")
    right /= n
    up = np.cross(right, look)
    return np.stack([right, up, -look], axis=1)


def frame_island(
    bounds: IslandBounds,
    fov_x: float,
    fov_y: float,
    elevation_deg: float,
    azimuth_deg: float,
    fill: float = 0.92,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Camera position and target that frame the whole island.

    The camera looks at the middle of the land's bounding box from ``elevation``
    above the horizon; its distance is the smallest at which all eight corners of
    the box (sea level to the highest peak) project inside ``fill`` of the picture.

    Parameters
    ----------
    bounds:
        From :func:`island_bounds`.
    fov_x, fov_y:
        Horizontal and vertical fields of view (radians).
    elevation_deg:
        Angle above the horizon.
    azimuth_deg:
        0 = camera south of the island looking north; counter-clockwise seen from above.
    fill:
        Fraction of the half-width and half-height the box may use (a border of sea).

    Returns
    -------
    (position, target, distance)
    """
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    # Azimuth 0 puts the camera at -Y (south); it turns counter-clockwise about +Z.
    direction = np.array([math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el), math.sin(el)])
    target = bounds.centre + np.array([0.0, 0.0, bounds.top / 3.0])
    rot = look_rotation(target + direction, target)
    right, up, look = rot[:, 0], rot[:, 1], -rot[:, 2]
    hx, hy = bounds.half
    corners = np.array(
        [[sx * hx, sy * hy, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, bounds.top)]
    ) + np.array([bounds.centre[0], bounds.centre[1], 0.0])
    rel = corners - target
    # A corner at camera coordinates (x, y) and depth D + look.rel is inside when
    # |x| <= tan(fov_x/2) * fill * depth (and likewise y): solve for the distance D.
    tx, ty = math.tan(fov_x / 2.0) * fill, math.tan(fov_y / 2.0) * fill
    need = np.maximum(np.abs(rel @ right) / tx, np.abs(rel @ up) / ty) - rel @ look
    distance = float(need.max())
    return target + direction * distance, target, distance


def coast_radii(maps: TerrainMaps, bounds: IslandBounds, bins: int = 72) -> np.ndarray:
    """Farthest land from the island centre in each of ``bins`` directions (metres).

    Bin ``k`` covers angles around ``2 pi k / bins`` (counter-clockwise from +X). The
    radii are smoothed circularly so a path built on them has no kinks; directions
    without land take their neighbours' value.
    """
    iy, ix = np.nonzero(maps.land > 0.5)
    if iy.size == 0:
        return np.full(bins, bounds.radius)
    xy = cell_positions(maps, iy, ix) - bounds.centre[:2]
    angle = np.mod(np.arctan2(xy[:, 1], xy[:, 0]), 2 * np.pi)
    k = np.round(angle / (2 * np.pi) * bins).astype(int) % bins
    r = np.zeros(bins)
    np.maximum.at(r, k, np.hypot(xy[:, 0], xy[:, 1]))
    if not r.any():
        r[:] = bounds.radius
    # Empty bins: take the largest neighbour within a few bins (a dent is not a gap).
    for _ in range(bins):
        empty = r == 0
        if not empty.any():
            break
        r = np.where(empty, np.maximum(np.roll(r, 1), np.roll(r, -1)), r)
    # A circular max filter, then an average over no wider a window: every smoothed
    # value averages maxima that each cover the bin itself, so the smooth curve is
    # never inside the coast, and has no kinks.
    half = max(1, bins // 16)
    maxed = np.max([np.roll(r, s) for s in range(-half, half + 1)], axis=0)
    kernel = np.hanning(2 * half + 3)[1:-1]
    kernel /= kernel.sum()
    padded = np.concatenate([maxed[-half:], maxed, maxed[:half]])
    return np.convolve(padded, kernel, mode="valid")


def coast_path(
    maps: TerrainMaps,
    bounds: IslandBounds,
    samples: int,
    offset: float,
    altitude: float,
    lead: float = 0.06,
) -> tuple[np.ndarray, np.ndarray]:
    """A closed flight along the coast, out at sea: positions and look-at targets.

    Parameters
    ----------
    maps, bounds:
        The terrain and its bounds.
    samples:
        Points on the loop (the first is not repeated at the end).
    offset:
        Distance out from the coast as a fraction of the island radius.
    altitude:
        Height above the sea as a fraction of the island radius (never below the
        highest land within reach is not guaranteed: the path stays out at sea).
    lead:
        How far ahead (fraction of a lap) the camera looks; the target is pulled
        half-way towards the island centre, so the island stays in view.

    Returns
    -------
    (positions, targets)
        Both ``(samples, 3)``, counter-clockwise seen from above.
    """
    radii = coast_radii(maps, bounds)
    bins = radii.size

    def at(t: np.ndarray) -> np.ndarray:
        # Periodic linear interpolation of the radius at lap fraction t.
        u = np.mod(t, 1.0) * bins
        i0 = np.floor(u).astype(int) % bins
        w = u - np.floor(u)
        r = radii[i0] * (1 - w) + radii[(i0 + 1) % bins] * w + offset * bounds.radius
        a = 2 * np.pi * t
        return np.stack([r * np.cos(a), r * np.sin(a)], axis=-1) + bounds.centre[:2]

    t = np.arange(samples) / samples
    z = altitude * bounds.radius + 0.0 * t
    pos = np.column_stack([at(t), z])
    ahead = at(t + lead)
    target_xy = 0.5 * (ahead + bounds.centre[:2])
    targets = np.column_stack([target_xy, np.full(samples, bounds.top / 4.0)])
    return pos, targets


def loop_phase(frame: float | np.ndarray, frame_start: int, frame_end: int) -> np.ndarray:
    """:data:`LOOP_EXPRESSION` in numpy: 0 at ``frame_start``, 1 one frame after the end."""
    return (np.asarray(frame, float) - frame_start) / (frame_end - frame_start + 1)
