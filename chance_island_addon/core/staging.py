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
from .sky import SkyParams, moon_vector, sun_vector
from .terrain import TerrainMaps

__all__ = [
    "CameraParams",
    "IslandBounds",
    "island_bounds",
    "cell_positions",
    "look_rotation",
    "Framing",
    "frame_island",
    "frame_land",
    "land_points",
    "shot_azimuth",
    "parse_target",
    "target_point",
    "REFERENCE_LENS",
    "horizon_pitch",
    "sky_fraction",
    "view_rotation",
    "coast_radii",
    "coast_path",
    "loop_phase",
    "LOOP_EXPRESSION",
    "DEFAULT_FRAME_RANGE",
]

REFERENCE_LENS = 35.0
"""Lens (mm) of the standpoint an aimed camera shoots from: the default shot's. A longer
lens aimed at a target from there magnifies it, as a photographer zooms in."""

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
        14.0,
        "Elevation",
        "Height of the camera seen from the island's centre, degrees above the horizon",
        minimum=5.0,
        maximum=85.0,
    )
    sky: float = param(
        0.3,
        "Sky in Frame",
        "Fraction of the picture's height above the horizon (a landscape photo's third); "
        "a high elevation that cannot keep the horizon in view looks down at the island",
        minimum=0.0,
        maximum=0.6,
    )
    facing: str = param(
        "sun",
        "Facing",
        "How the camera's direction is chosen",
        choices=(
            (
                "sun",
                "Sun Behind",
                "The camera stands on the sun's side of the island (the moon's by night), "
                "Sun Angle round from it, so the land it sees is lit",
            ),
            ("azimuth", "Azimuth", "The camera looks from Azimuth"),
        ),
    )
    sun_angle: float = param(
        50.0,
        "Sun Angle",
        "With Facing Sun Behind: the most degrees the still camera turns round from the "
        "sun's direction, either way, to where the island fills the frame most (light "
        "over the shoulder; 0: the sun straight behind it, flat light)",
        minimum=0.0,
        maximum=120.0,
    )
    azimuth: float = param(
        0.0,
        "Azimuth",
        "Direction the camera looks from, degrees counter-clockwise; 0 = from the south "
        "(with Facing Azimuth; given on the command line it sets Facing Azimuth)",
        minimum=-360.0,
        maximum=360.0,
    )
    target: str = param(
        "centre",
        "Target",
        "What a still or orbiting camera looks at: 'centre' (the whole island framed), "
        "'peak' (the highest land) or a point 'x,y,z' in metres; aimed at a target the "
        "camera stands where the default lens frames the island, so a long lens "
        "magnifies the target",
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
        try:
            parse_target(self.target)
        except ValueError as err:
            raise ValueError(f"CameraParams.target = {self.target!r}: {err}") from None


def parse_target(text: str) -> str | tuple[float, float, float]:
    """``"centre"`` / ``"peak"`` (any case, ``"center"`` too) or a point ``"x,y,z"``.

    Raises
    ------
    ValueError
        For anything else.
    """
    word = text.strip().lower()
    if word in ("centre", "center"):
        return "centre"
    if word == "peak":
        return "peak"
    try:
        xyz = tuple(float(v) for v in word.split(","))
    except ValueError:
        xyz = ()
    if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
        raise ValueError("expected 'centre', 'peak' or a point 'x,y,z' in metres")
    return xyz


def shot_azimuth(camera: CameraParams, sky: SkyParams) -> float:
    """The camera's azimuth (degrees, :attr:`CameraParams.azimuth`'s convention).

    With ``facing == "sun"`` the camera stands on the side of the island the sun lights
    at the first frame (the moon by night), ``sun_angle`` round from it: the lit side
    faces the camera and the sky it looks into is the one away from the sun, not a
    bright band over a silhouette. Otherwise ``camera.azimuth``.
    """
    if camera.facing != "sun":
        return float(camera.azimuth)
    return sun_side_azimuth(sky) + float(camera.sun_angle) / 2.0


def sun_side_azimuth(sky: SkyParams) -> float:
    """The azimuth of a camera with the sun (the moon by night) straight behind it at
    the first frame, degrees in [-180, 180)."""
    hour = sky.time_of_day % 24.0
    light = sun_vector(hour, sky.latitude, sky.sun_heading)
    if light[2] < 0.0:
        light = moon_vector(hour, sky.latitude, sky.sun_heading)
    # Azimuth a puts the camera at (sin a, -cos a) from what it looks at.
    towards = math.degrees(math.atan2(float(light[0]), -float(light[1])))
    return float((towards + 180.0) % 360.0 - 180.0)


def frame_share(
    points: np.ndarray, framing: Framing, fov_x: float, fov_y: float, cols: int = 96
) -> float:
    """Estimated share of the picture the land covers: ``points`` (:func:`land_points`)
    projected onto a grid of ``cols`` columns (16:9 rows), the cells hit counted."""
    rows = max(1, round(cols * math.tan(fov_y / 2.0) / math.tan(fov_x / 2.0)))
    local = (np.asarray(points, float) - framing.position) @ framing.rotation
    depth = -local[:, 2]
    ok = depth > 1e-9
    x = local[ok, 0] / depth[ok] / math.tan(fov_x / 2.0)
    y = local[ok, 1] / depth[ok] / math.tan(fov_y / 2.0)
    inside = (np.abs(x) < 1.0) & (np.abs(y) < 1.0)
    ix = np.clip(((x[inside] + 1.0) / 2.0 * cols).astype(int), 0, cols - 1)
    iy = np.clip(((y[inside] + 1.0) / 2.0 * rows).astype(int), 0, rows - 1)
    return float(np.unique(iy * cols + ix).size / (rows * cols))


def frame_land_facing_sun(
    points: np.ndarray,
    bounds: IslandBounds,
    fov_x: float,
    fov_y: float,
    camera: CameraParams,
    sky: SkyParams,
    candidates: int = 4,
) -> tuple[Framing, float]:
    """:func:`frame_land` from the azimuth, within ``camera.sun_angle`` of the sun's side
    either way, where the land fills most of the frame (:func:`frame_share`).

    The candidates lie between a fifth of ``sun_angle`` and all of it on both sides:
    light over either shoulder, not straight from behind (flat, no relief). An island
    seen along its short axis filled 0.22 of the default frame, along its long one
    more.

    Returns
    -------
    (framing, azimuth)
    """
    base = sun_side_azimuth(sky)
    turns = np.linspace(0.2, 1.0, candidates) * camera.sun_angle
    best = None
    for turn in np.concatenate([turns, -turns]):
        az = float((base + turn + 180.0) % 360.0 - 180.0)
        fr = frame_land(points, bounds, fov_x, fov_y, camera.elevation, az, sky=camera.sky)
        share = frame_share(points, fr, fov_x, fov_y)
        if best is None or share > best[0] + 1e-9:
            best = (share, fr, az)
    return best[1], best[2]


def target_point(text: str, maps: TerrainMaps) -> np.ndarray | None:
    """The world point a camera's ``target`` names; None for ``"centre"`` (framed).

    ``"peak"`` is the highest land cell, at its height.
    """
    target = parse_target(text)
    if target == "centre":
        return None
    if target == "peak":
        iy, ix = np.unravel_index(int(np.argmax(maps.heights)), maps.heights.shape)
        xy = cell_positions(maps, np.array(iy), np.array(ix))
        return np.array([float(xy[0]), float(xy[1]), max(float(maps.heights[iy, ix]), 0.0)])
    return np.asarray(target, float)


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


def horizon_pitch(fov_y: float, sky: float) -> float:
    """Downward pitch (radians) that puts the horizon ``sky`` of the height from the top.

    A camera pitched down by ``p`` sees the horizon (directions at elevation 0, infinitely
    far: the sea's horizon in a flat world) at normalised height
    ``tan(p) / tan(fov_y / 2)`` above the picture's centre, so the sky above it fills
    ``(1 - tan(p) / tan(fov_y / 2)) / 2`` of the height.
    """
    return math.atan((1.0 - 2.0 * sky) * math.tan(fov_y / 2.0))


def sky_fraction(pitch: float, fov_y: float) -> float:
    """Fraction of the picture's height above the horizon for a downward ``pitch`` (0..1)."""
    return min(max((1.0 - math.tan(pitch) / math.tan(fov_y / 2.0)) / 2.0, 0.0), 1.0)


def view_rotation(azimuth_deg: float, pitch: float) -> np.ndarray:
    """Rotation of a level camera (no roll) looking away from ``azimuth``, pitched down.

    Azimuth 0 is a camera south of what it looks at, looking north (+Y).
    """
    az = math.radians(azimuth_deg)
    look = np.array(
        [-math.sin(az) * math.cos(pitch), math.cos(az) * math.cos(pitch), -math.sin(pitch)]
    )
    return look_rotation(np.zeros(3), look)


@dataclasses.dataclass(frozen=True)
class Framing:
    """Where the camera stands and how it is turned.

    Attributes
    ----------
    position:
        ``(3,)`` camera position.
    rotation:
        3x3 camera rotation (columns right, up, -look), level: no roll.
    pivot:
        ``(3,)`` the point the camera is placed from (the land's middle, a third of the
        way up the peaks): an orbit turns about it.
    distance:
        Distance from the pivot to the camera.
    pitch:
        Downward pitch of the view (radians).
    """

    position: np.ndarray
    rotation: np.ndarray
    pivot: np.ndarray
    distance: float
    pitch: float

    @property
    def look(self) -> np.ndarray:
        """Unit view direction."""
        return -self.rotation[:, 2]


def _fit_distance(
    rel: np.ndarray, u: np.ndarray, rot: np.ndarray, tx: float, ty: float
) -> float | None:
    """Smallest distance along ``u`` at which every point ``rel`` is inside the frame.

    A point at camera coordinates ``x = rel.r - D u.r`` (likewise ``y``) and depth
    ``z = rel.l - D u.l`` is inside when ``|x| <= tx z`` and ``|y| <= ty z``: four
    inequalities ``a + D b >= 0``, linear in ``D``. None when no distance satisfies all.
    """
    right, up, look = rot[:, 0], rot[:, 1], -rot[:, 2]
    lo, hi = 0.0, math.inf
    for axis, t in ((right, tx), (up, ty)):
        for sign in (1.0, -1.0):
            a = t * (rel @ look) - sign * (rel @ axis)
            b = -t * (u @ look) + sign * (u @ axis)
            if b > 1e-12:
                lo = max(lo, float((-a / b).max()))
            elif b < -1e-12:
                hi = min(hi, float((-a / b).min()))
            elif (a < 0).any():
                return None
    return lo if lo <= hi else None


def frame_island(
    bounds: IslandBounds,
    fov_x: float,
    fov_y: float,
    elevation_deg: float,
    azimuth_deg: float,
    fill: float = 0.92,
    sky: float = 0.3,
    orbit: bool = False,
) -> Framing:
    """A level camera that shows the whole island with the horizon and sky above it.

    The camera stands ``elevation`` above the horizon as seen from the pivot (the land's
    middle, a third of the way up the peaks) and is pitched so the horizon sits ``sky``
    of the picture's height from the top, like a landscape photograph; its distance is
    the smallest at which all eight corners of the land's box (sea level to the highest
    peak) project inside ``fill`` of the picture. When no distance can hold the island
    below that horizon (a high elevation), the camera pitches further down, up to looking
    straight at the pivot (where the horizon may leave the frame).

    Parameters
    ----------
    bounds:
        From :func:`island_bounds`.
    fov_x, fov_y:
        Horizontal and vertical fields of view (radians).
    elevation_deg:
        Angle of the camera above the horizon, seen from the pivot.
    azimuth_deg:
        0 = camera south of the island looking north; counter-clockwise seen from above.
    fill:
        Fraction of the half-width and half-height the box may use (a border of sea).
    sky:
        Fraction of the picture's height above the horizon (0..0.6).
    orbit:
        Fit the island from every azimuth (a camera turning about the pivot).

    Returns
    -------
    Framing
    """
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    # Azimuth 0 puts the camera at -Y (south); it turns counter-clockwise about +Z.
    u = np.array([math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el), math.sin(el)])
    pivot = bounds.centre + np.array([0.0, 0.0, bounds.top / 3.0])
    hx, hy = bounds.half
    corners = np.array(
        [[sx * hx, sy * hy, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, bounds.top)]
    ) + np.array([bounds.centre[0], bounds.centre[1], 0.0])
    rel = corners - pivot
    if orbit:
        # Turning the camera about the pivot's vertical is turning the land the other way.
        turns = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
        c, s_ = np.cos(turns)[:, None], np.sin(turns)[:, None]
        x, y = rel[:, 0][None], rel[:, 1][None]
        z = np.broadcast_to(rel[:, 2][None], (turns.size, rel.shape[0]))
        rel = np.stack([c * x - s_ * y, s_ * x + c * y, z], -1).reshape(-1, 3)
    tx, ty = math.tan(fov_x / 2.0) * fill, math.tan(fov_y / 2.0) * fill
    # Candidate pitches from the horizon's to looking straight at the pivot. Near the
    # steepest pitch that still holds the island below the horizon the distance grows
    # without bound (the island shrinks to a sliver): take the shallowest pitch whose
    # distance is within 15 % of the best one.
    pitches = np.linspace(min(horizon_pitch(fov_y, sky), el), el, 49)
    fits = []
    for pitch in pitches:
        rot = view_rotation(azimuth_deg, float(pitch))
        distance = _fit_distance(rel, u, rot, tx, ty)
        if distance is not None:
            fits.append((float(pitch), rot, distance))
    if not fits:  # looking at the pivot always fits; rounding aside
        rot = view_rotation(azimuth_deg, el)
        fits = [(el, rot, bounds.sphere_radius / ty)]
    best = min(d for _, _, d in fits)
    pitch, rot, distance = next(f for f in fits if f[2] <= 1.15 * best)
    distance = max(float(distance), 1e-6)
    return Framing(pivot + u * distance, rot, pivot, distance, float(pitch))


def land_points(maps: TerrainMaps, bounds: IslandBounds, cells: int = 160) -> np.ndarray:
    """World points of the land to frame, ``(n, 3)``: land cells on a grid of about
    ``cells`` per side, each at its height plus a tree's (2 % of the island radius)."""
    step = max(1, maps.heights.shape[0] // cells)
    h = maps.heights[::step, ::step]
    iy, ix = np.nonzero(maps.land[::step, ::step] > 0.5)
    if iy.size == 0:
        return bounds.centre[None, :].copy()
    xy = cell_positions(maps, iy * step, ix * step)
    return np.column_stack([xy, np.maximum(h[iy, ix], 0.0) + 0.02 * bounds.radius])


def _golden_min(f, lo: float, hi: float, steps: int = 48) -> float:
    """Minimum of a convex function of one variable on ``[lo, hi]`` (golden section)."""
    g = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(steps):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return (a + b) / 2.0


def frame_land(
    points: np.ndarray,
    bounds: IslandBounds,
    fov_x: float,
    fov_y: float,
    elevation_deg: float,
    azimuth_deg: float,
    fill: float = 0.96,
    sky: float = 0.3,
) -> Framing:
    """The still shot: the land as large as the frame allows under a horizon ``sky`` of
    the picture's height from the top.

    The camera's turn is fixed first (looking from ``azimuth``, pitched down so the
    horizon sits ``sky`` from the top, or more where the elevation asks to look down
    further: ``elevation - fov_y / 2``); then its position is the nearest from which
    every land point lies within ``fill`` of the frame's half-width and half-height and
    below the horizon. For a fixed turn a point's picture coordinates are linear in the
    camera's position across the view (``a`` right, ``b`` up) and its distance ``D``
    back along the view, so the distance each needs is a convex function of ``a`` alone
    (the width) and of ``b`` alone (the height): two one-dimensional minimisations.
    :func:`frame_island` fits the land's bounding box from a fixed pivot instead: its
    corners above the sea and the pitch rule gave the island 10-13 % of the frame.

    Parameters
    ----------
    points:
        World points to hold in the frame (:func:`land_points`).
    bounds:
        From :func:`island_bounds`.
    fov_x, fov_y:
        Fields of view (radians).
    elevation_deg:
        A steep elevation pitches the view down past the sky rule (high camera).
    azimuth_deg:
        As :func:`frame_island`'s.
    fill:
        Fraction of the half-width and half-height the land may use.
    sky:
        Fraction of the picture's height above the horizon.

    Returns
    -------
    Framing
        ``pivot``: the land's middle a third of the way up the peaks (an orbit's centre).
    """
    pitch = max(horizon_pitch(fov_y, sky), math.radians(elevation_deg) - fov_y / 2.0)
    rot = view_rotation(azimuth_deg, pitch)
    right, up, look = rot[:, 0], rot[:, 1], -rot[:, 2]
    origin = bounds.centre
    rel = np.asarray(points, float) - origin
    pr, pu, pl = rel @ right, rel @ up, rel @ look
    half_y = math.tan(fov_y / 2.0)
    tx, ty = math.tan(fov_x / 2.0) * fill, half_y * fill
    # The land stays a little under the horizon (tan(pitch) up the picture: level rays).
    top = max(min(ty, math.tan(pitch) - 0.04 * half_y), 0.05 * half_y)

    def need_x(a: float) -> float:
        return float(np.max(np.abs(pr - a) / tx - pl))

    def need_y(b: float) -> float:
        return float(np.max(np.maximum((pu - b) / top, (b - pu) / ty) - pl))

    a = _golden_min(need_x, float(pr.min()), float(pr.max()) + 1e-9)
    b = _golden_min(need_y, float(pu.min()), float(pu.max()) + 1e-9)
    distance = max(need_x(a), need_y(b), 1e-6)
    # Where the width binds there is room up and down: the camera rises half-way to
    # where the land would touch the frame's foot, so it looks down on more of it (a
    # bigger footprint: 0.25 -> 0.28 of the default frame; all the way, 0.31, left the
    # near shore cut by the frame and a wide empty sea under the horizon).
    lo, hi = b, b + distance
    for _ in range(40):
        mid = (lo + hi) / 2.0
        lo, hi = (mid, hi) if need_y(mid) <= distance else (lo, mid)
    b = (b + lo) / 2.0
    position = origin + a * right + b * up - distance * look
    pivot = origin + np.array([0.0, 0.0, bounds.top / 3.0])
    return Framing(position, rot, pivot, float(np.linalg.norm(position - pivot)), float(pitch))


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
    pitch: float | None = None,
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
    pitch:
        Downward pitch of the view (radians, e.g. :func:`horizon_pitch`): the targets'
        height is set so a camera tracking them keeps the horizon at the same row.
        None: targets a quarter of the way up the peaks.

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
    if pitch is None:
        target_z = np.full(samples, bounds.top / 4.0)
    else:
        reach = np.linalg.norm(target_xy - pos[:, :2], axis=1)
        target_z = pos[:, 2] - reach * math.tan(pitch)
    targets = np.column_stack([target_xy, target_z])
    return pos, targets


def loop_phase(frame: float | np.ndarray, frame_start: int, frame_end: int) -> np.ndarray:
    """:data:`LOOP_EXPRESSION` in numpy: 0 at ``frame_start``, 1 one frame after the end."""
    return (np.asarray(frame, float) - frame_start) / (frame_end - frame_start + 1)
