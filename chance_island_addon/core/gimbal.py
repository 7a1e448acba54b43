"""The hierarchy part (seed 4.5): gimbal, orbiting light and lighthouse, as numbers.

Pure numpy: the settings, where each node sits and how it moves, all scaled from the
island's bounds. ``scene/hierarchy.py`` turns this into real Blender parenting with
simple-expression drivers, and the tests compare Blender's world matrices with
:mod:`.hierarchy` evaluated on the same local transforms.

Every animated channel is ``amplitude * f(2 pi * cycles * phase + offset)`` with an
integer number of ``cycles`` per loop and ``phase`` = :data:`.staging.LOOP_EXPRESSION`,
so the frame after the last equals the first: the animation loops seamlessly.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from .params import param, validate_fields
from .staging import IslandBounds
from .terrain import TerrainMaps

__all__ = [
    "HierarchyParams",
    "Channel",
    "Node",
    "gimbal_nodes",
    "gimbal_reach",
    "gimbal_site",
    "project",
    "lighthouse_site",
    "lamp_power",
    "plinth",
    "facing_heading",
    "PLINTH",
    "AXES",
    "ORBIT_REACH",
    "BEAM_REACH",
]

AXES = "XYZ"
ORBIT_REACH = 0.2
"""The orbiting light gives ``light_power`` W/m² at this fraction of the camera distance
(its own surroundings); on the island, a camera distance away, 1/25 of that: a lamp
lights locally and the night stays moonlit (issue 11)."""
BEAM_REACH = 0.6
"""The lighthouse beam gives ``2 * light_power`` W/m² this fraction of the island radius
out: a lit patch on the sea where the 18 degree cone lands, nothing elsewhere."""


PLINTH = 0.5
"""On a site the gimbal stands on a plinth: its centre is ``1.05 + PLINTH`` reaches above the
highest land under it, a monument on the headland rather than rings hung in the air."""


def lamp_power(irradiance: float, distance: float) -> float:
    """Power (W) of a Blender point light that gives ``irradiance`` W/m² at ``distance``.

    Blender's point light of power ``P`` gives ``P / (4 pi^2 d^2)`` at ``d``.

    Parameters
    ----------
    irradiance:
        W/m² wanted at ``distance``.
    distance:
        Metres from the light.
    """
    return 4.0 * math.pi**2 * distance**2 * irradiance


@dataclasses.dataclass(frozen=True)
class HierarchyParams:
    """Gimbal with scaling spheres, a light orbiting the camera, and a lighthouse."""

    enabled: bool = param(
        True,
        "Hierarchy",
        "Build the gimbal, the orbiting light and the lighthouse",
        cli="hierarchy",
    )
    rings: int = param(
        3, "Rings", "Nested gimbal rings; each turns about a different axis", minimum=3, maximum=6
    )
    size: float = param(
        0.03,
        "Gimbal Size",
        "Outer ring radius as a fraction of the island radius",
        minimum=0.01,
        maximum=1.0,
    )
    clearance: float = param(
        1.6,
        "Clearance",
        "Height of the gimbal's centre above the highest peak, in outer ring radii",
        minimum=1.05,
        maximum=20.0,
    )
    turns: int = param(
        1,
        "Ring Turns",
        "Turns of the outer ring per loop; each inner ring adds one",
        minimum=1,
        maximum=10,
    )
    pulse: float = param(
        0.35,
        "Sphere Pulse",
        "How far the spheres scale in and out (fraction of their size)",
        minimum=0.0,
        maximum=0.9,
    )
    pulses: int = param(2, "Pulses", "Scale pulses of the spheres per loop", minimum=1, maximum=20)
    orbit_light: bool = param(
        True, "Orbiting Light", "A point light on a sphere orbiting the camera"
    )
    orbit_radius: float = param(
        0.06,
        "Orbit Radius",
        "Radius of the light's orbit round the camera, fraction of the camera distance",
        minimum=0.005,
        maximum=0.5,
    )
    orbit_turns: int = param(
        2, "Orbit Turns", "Orbits of the light per loop", minimum=1, maximum=20
    )
    light_power: float = param(
        1.0,
        "Light Power",
        "Brightness of the orbiting point light and the lighthouse at night (1: a quarter "
        "of the sun near the lamp, 1/25 of that a camera distance away; a twentieth by day)",
        minimum=0.0,
        maximum=100.0,
    )
    lighthouse: bool = param(True, "Lighthouse", "A lighthouse on the coast with a sweeping spot")
    lighthouse_turns: int = param(
        4, "Beam Turns", "Sweeps of the lighthouse beam per loop", minimum=1, maximum=40
    )

    def __post_init__(self) -> None:
        validate_fields(self)


@dataclasses.dataclass(frozen=True)
class Channel:
    """One animated value: ``base + amplitude * wave(2 pi (cycles * phase) + offset)``.

    ``wave`` is ``"linear"`` (the angle itself: a full turn per cycle, amplitude 2 pi)
    or ``"sin"``.
    """

    path: str  # "rotation_euler" or "scale"
    index: int  # -1 = all three components (uniform scale)
    wave: str
    cycles: int
    base: float = 0.0
    amplitude: float = 1.0
    offset: float = 0.0

    def expression(self) -> str:
        """The driver's simple expression (variables ``fs``, ``fe``; ``frame``, ``pi``)."""
        from .staging import LOOP_EXPRESSION

        arg = f"2 * pi * ({self.cycles} * {LOOP_EXPRESSION}) + {self.offset!r}"
        if self.wave == "linear":
            return f"{self.base!r} + {arg}"
        return f"{self.base!r} + {self.amplitude!r} * sin({arg})"

    def value(self, phase: np.ndarray | float) -> np.ndarray:
        """The same value in numpy, for a loop phase (see :func:`.staging.loop_phase`)."""
        arg = 2 * np.pi * (self.cycles * np.asarray(phase, float)) + self.offset
        if self.wave == "linear":
            return self.base + arg
        return self.base + self.amplitude * np.sin(arg)


@dataclasses.dataclass(frozen=True)
class Node:
    """One node of the gimbal: where it sits in its parent, its shape and motion."""

    name: str
    parent: str | None
    kind: str  # "empty", "ring", "sphere"
    location: tuple[float, float, float]
    rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: float = 1.0
    radius: float = 0.0  # ring radius or sphere radius (metres)
    tube: float = 0.0  # ring tube radius
    channels: tuple[Channel, ...] = ()


def gimbal_nodes(
    p: HierarchyParams,
    bounds: IslandBounds,
    maps: TerrainMaps,
    site: tuple[float, float, float] | None = None,
    heading: float = 0.0,
) -> list[Node]:
    """The gimbal's nodes, parents first, sized and placed from the island.

    The root stands at ``site`` (:func:`gimbal_site`: on the land, in front of the
    island's skyline as the camera sees it); without one it hangs above the mountains
    nearest the middle of the land. It is turned ``heading`` radians about Z (see
    :func:`facing_heading`: the outer ring's face towards the camera). Ring 0 stands
    upright and turns about Z; ring ``i`` (child of ring ``i - 1``, in its plane)
    turns about local X, Y, X ... so all three axes are used. Each ring carries two
    spheres that scale in and out, and the innermost ring a sphere at the centre.
    """
    outer = p.size * bounds.radius
    if site is None:
        cx, cy, top = _mountain_centre(maps, bounds)
        site = (cx, cy, top + p.clearance * outer)
    root_turn = (0.0, 0.0, float(heading))
    nodes = [Node("Gimbal", None, "empty", tuple(float(v) for v in site), root_turn)]
    parent = "Gimbal"
    for i in range(p.rings):
        radius = outer * 0.8**i
        axis = 2 if i == 0 else (0 if i % 2 == 1 else 1)
        # Ring 0 stands upright (90 degrees about X first, XYZ order), then turns about Z.
        base = (math.pi / 2, 0.0, 0.0) if i == 0 else (0.0, 0.0, 0.0)
        spin = Channel("rotation_euler", axis, "linear", p.turns + i, base=base[axis])
        name = f"Ring {i + 1}"
        nodes.append(
            Node(name, parent, "ring", (0.0, 0.0, 0.0), base, 1.0, radius, outer * 0.035, (spin,))
        )
        sphere = outer * 0.07
        # Two spheres on the ring, off its turning axis so they sweep out the motion.
        on_ring = (
            [(radius, 0.0, 0.0), (-radius, 0.0, 0.0)]
            if axis != 0
            else [
                (0.0, radius, 0.0),
                (0.0, -radius, 0.0),
            ]
        )
        for j, loc in enumerate(on_ring):
            # The scale is the sphere's radius (the mesh is a unit sphere), pulsing.
            offset = math.pi * (j + i / p.rings)
            pulse = Channel("scale", -1, "sin", p.pulses, sphere, sphere * p.pulse, offset)
            nodes.append(
                Node(
                    f"{name} Sphere {j + 1}",
                    name,
                    "sphere",
                    loc,
                    scale=sphere,
                    radius=sphere,
                    channels=(pulse,),
                )
            )
        parent = name
    core_r = outer * 0.16
    core = Channel("scale", -1, "sin", p.pulses, core_r, core_r * p.pulse, math.pi / 2)
    nodes.append(
        Node(
            "Gimbal Core",
            parent,
            "sphere",
            (0.0, 0.0, 0.0),
            scale=core_r,
            radius=core_r,
            channels=(core,),
        )
    )
    return nodes


def _largest_scale(node: Node) -> float:
    """The node's largest uniform scale over the loop (a pulsing channel's peak)."""
    pulses = [abs(c.base) + abs(c.amplitude) for c in node.channels if c.path == "scale"]
    return max([abs(node.scale), *pulses])


def gimbal_reach(nodes: list[Node]) -> float:
    """Radius about the root's origin that holds every node's shape at every frame.

    Rings and spheres only turn and pulse about their parents' origins, and no parent
    above a sphere is scaled (rings keep scale 1), so a node's origin stays within the
    sum of the location lengths up its chain (the triangle inequality), and its shape
    reaches at most its largest radius further. Culling uses it for a still camera
    (one frustum, no frame walk).

    Parameters
    ----------
    nodes:
        From :func:`gimbal_nodes` (parents first).
    """
    offset: dict[str, float] = {}
    reach = 0.0
    for node in nodes:
        base = offset.get(node.parent, 0.0) if node.parent else 0.0
        offset[node.name] = base + float(np.linalg.norm(node.location)) if node.parent else 0.0
        if node.kind == "ring":
            size = node.radius + node.tube
        elif node.kind == "sphere":
            # The mesh is a unit sphere: its radius is the (pulsing) scale.
            size = _largest_scale(node)
        else:
            size = 0.0
        reach = max(reach, offset[node.name] + size)
    return reach


def _mountain_centre(maps: TerrainMaps, bounds: IslandBounds) -> tuple[float, float, float]:
    """A point over the mountains near the middle of the land, and the highest land
    under the gimbal's footprint (so the rings never cut into a peak)."""
    h = maps.heights
    n = h.shape[0]
    extent = maps.params.extent
    cell = maps.cell_size
    ix0 = (bounds.centre[0] + extent / 2) / cell
    iy0 = (bounds.centre[1] + extent / 2) / cell
    # Broadcast axes, not an index grid: the same values without two n×n int arrays.
    yy, xx = np.arange(n)[:, None], np.arange(n)[None, :]
    # Mountainous land, weighted towards the middle: the best spot within ~ half the radius.
    dist = np.hypot(xx - ix0, yy - iy0) * cell
    score = np.where(maps.land > 0.5, maps.mountain + 0.5 * h / max(h.max(), 1e-6), -1.0)
    score = score - dist / max(bounds.radius, cell)
    iy, ix = np.unravel_index(int(np.argmax(score)), h.shape)
    x, y = ix * cell - extent / 2, iy * cell - extent / 2
    return float(x), float(y), float(max(h.max(), 0.0))


def project(
    points: np.ndarray, cam_pos: np.ndarray, cam_rot: np.ndarray, fov_x: float, fov_y: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normalised picture coordinates of world points seen by a camera.

    Parameters
    ----------
    points:
        ``(..., 3)`` world positions.
    cam_pos, cam_rot:
        Camera position and its world rotation (3x3; the camera looks along its -Z,
        +Y up, as Blender's).
    fov_x, fov_y:
        Full fields of view, radians.

    Returns
    -------
    (x, y, depth)
        ``x``, ``y`` in [-1, 1] across the frame (+y up), and the distance in front of
        the camera (negative: behind it).
    """
    local = (np.asarray(points, float) - np.asarray(cam_pos, float)) @ np.asarray(cam_rot, float)
    depth = -local[..., 2]
    safe = np.where(depth > 1e-9, depth, 1e-9)
    x = local[..., 0] / safe / math.tan(fov_x / 2.0)
    y = local[..., 1] / safe / math.tan(fov_y / 2.0)
    return x, y, depth


def _silhouette(points, cam_pos, cam_rot, fov_x, fov_y, cols):
    """Highest picture row (normalised y) of ``points`` in each of ``cols`` columns."""
    px, py, pd = project(points, cam_pos, cam_rot, fov_x, fov_y)
    top = np.full(cols, -np.inf)
    ok = pd > 0
    bins = np.clip(((px[ok] + 1.0) / 2.0 * cols).astype(int), 0, cols - 1)
    np.maximum.at(top, bins, py[ok])
    return top


def _rise(centres, reach, top, cam_pos, cam_rot, fov_x, fov_y, inside):
    """Per candidate centre: its projection, whether it is in the frame (``inside``:
    wholly, with a margin; else: any part of it), and how far its top rises over the
    land behind it (negative: in front; 0 where it is out of the frame)."""
    cols = top.size
    cx, cy, cd = project(centres, cam_pos, cam_rot, fov_x, fov_y)
    rx = reach / np.maximum(cd, 1e-9) / math.tan(fov_x / 2.0)
    ry = reach / np.maximum(cd, 1e-9) / math.tan(fov_y / 2.0)
    if inside:
        seen = (cd > 0) & (np.abs(cx) + rx < 0.92) & (cy - ry > -0.92) & (cy + ry < 0.92)
    else:
        seen = (cd > reach) & (np.abs(cx) - rx < 1.0) & (np.abs(cy) - ry < 1.0)
    lo = np.clip(((cx - rx + 1.0) / 2.0 * cols).astype(int), 0, cols - 1)
    hi = np.clip(((cx + rx + 1.0) / 2.0 * cols).astype(int), 0, cols - 1)
    margin = 0.02
    over = np.where(seen, np.inf, 0.0)
    for j in np.nonzero(seen)[0]:
        span = top[lo[j] : hi[j] + 1]
        span = span[np.isfinite(span)]
        over[j] = cy[j] + ry[j] + margin - span.min() if span.size else -1.0
    return cx, cy, seen, over


def gimbal_site(
    maps: TerrainMaps,
    bounds: IslandBounds,
    reach: float,
    cam_pos: np.ndarray,
    cam_rot: np.ndarray,
    fov_x: float,
    fov_y: float,
    avoid: np.ndarray | None = None,
    views: Sequence[tuple[np.ndarray, np.ndarray]] = (),
) -> tuple[float, float, float] | None:
    """Where the gimbal stands in the shot: on the land, in front of the island's skyline.

    Candidates are land cells near the coast (headlands, beaches, the near shore): the
    gimbal's whole reach (``reach`` about its centre, which stands ``1.05 reach`` above
    the highest land under it) must, seen from the camera, lie in the frame and below
    the island's silhouette in every column of the picture it covers where there is
    land, so it is never seen against the sky over the island; and so in every one of
    ``views`` (a camera flight's) that sees any of it. Of those, the one nearest a
    third of the frame's width from either side (the rule of thirds) and the lower
    third of its height wins.

    Parameters
    ----------
    maps, bounds:
        The island.
    reach:
        Radius about the root that holds the gimbal at every frame (:func:`gimbal_reach`).
    cam_pos, cam_rot, fov_x, fov_y:
        The shot (:func:`project`).
    avoid:
        An xy point to keep at least ``2 reach`` away from (the lighthouse).
    views:
        More camera ``(position, rotation)`` pairs (same fields of view) the gimbal must
        not rise over the skyline in where they see it.

    Returns
    -------
    tuple or None
        The root's position. When no site hides the gimbal in front of the skyline (a
        flat island seen from low), the site in the frame where it rises least over it;
        None when no land cell is in the frame at all (the caller keeps the gimbal over
        the mountains).
    """
    h = maps.heights
    n = h.shape[0]
    step = max(1, n // 128)
    hs = h[::step, ::step]
    land = maps.land[::step, ::step] > 0.5
    cell = maps.cell_size * step
    extent = maps.params.extent
    axis = np.arange(hs.shape[0]) * cell - extent / 2.0
    xx, yy = np.meshgrid(axis, axis)
    # The silhouette: the highest land point (plus a tree's height) in each picture column.
    tree = 0.02 * bounds.radius
    skyline = np.stack([xx, yy, hs + tree], -1)[land]
    cols = 160
    top = _silhouette(skyline, cam_pos, cam_rot, fov_x, fov_y, cols)
    # Candidate sites: land within a tenth of the radius of the coast.
    coast = maps.coast_distance[::step, ::step]
    near = land & (coast <= 0.1 * bounds.radius) & (hs > 0.0)
    iy, ix = np.nonzero(near)
    if iy.size == 0:
        return None
    # The highest land under the gimbal's footprint: a max filter of the reach's width.
    k = max(1, int(math.ceil(reach / cell)))
    hp = np.pad(np.maximum(hs, 0.0), k, mode="edge")
    hmax = np.full_like(hs, -np.inf)
    for dy in range(-k, k + 1, max(1, k // 3)):
        for dx in range(-k, k + 1, max(1, k // 3)):
            sl = hp[k + dy : k + dy + hs.shape[0], k + dx : k + dx + hs.shape[1]]
            np.maximum(hmax, sl, out=hmax)
    centres = np.stack([xx[iy, ix], yy[iy, ix], hmax[iy, ix] + (1.05 + PLINTH) * reach], -1)
    # How far the gimbal's top rises over the land behind it (negative: in front).
    cx, cy, in_frame, over = _rise(centres, reach, top, cam_pos, cam_rot, fov_x, fov_y, True)
    for pos, rot in views:
        view_top = _silhouette(skyline, pos, rot, fov_x, fov_y, cols)
        seen_over = _rise(centres, reach, view_top, pos, rot, fov_x, fov_y, False)[3]
        over = np.maximum(over, seen_over)
    valid = in_frame & (over <= 0.0)
    if avoid is not None:
        far = np.hypot(centres[:, 0] - avoid[0], centres[:, 1] - avoid[1]) > 2.0 * reach
        valid &= far
        in_frame &= far
    score = np.abs(np.abs(cx) - 1.0 / 3.0) + 0.5 * np.abs(cy + 1.0 / 3.0)
    if not valid.any():
        if not in_frame.any():
            return None
        # A flat island in a low shot hides no gimbal: stand where it rises least over
        # the skyline (on the land, not hung in the sky).
        score = over + 0.1 * score
        valid = in_frame
    score = np.where(valid, score, np.inf)
    best = int(np.argmin(score))
    return tuple(float(v) for v in centres[best])


def facing_heading(site: Sequence[float], camera: Sequence[float]) -> float:
    """The root's turn about Z (radians) that shows the camera the outer ring's face at
    the first frame: the upright ring's axis (the root's local Y) points at the camera.
    Edge on, as at heading 0 from the sun's side, the rings read as a thin mast."""
    dx, dy = float(camera[0]) - float(site[0]), float(camera[1]) - float(site[1])
    return math.atan2(-dx, dy)


def plinth(
    maps: TerrainMaps, site: Sequence[float], reach: float, outer: float
) -> tuple[np.ndarray, float, float]:
    """The column the gimbal stands on at ``site``: ``(foot, height, radius)``.

    It rises from a little below the lowest land under it (so it never floats on a
    slope) to just under the gimbal's reach; its radius is a fifth of the outer ring's.
    """
    radius = 0.2 * outer
    extent, cell = maps.params.extent, maps.cell_size
    k = max(1, int(math.ceil(radius / cell)))
    ix = int(round((site[0] + extent / 2.0) / cell))
    iy = int(round((site[1] + extent / 2.0) / cell))
    window = maps.heights[max(iy - k, 0) : iy + k + 1, max(ix - k, 0) : ix + k + 1]
    ground = float(window.min()) if window.size else 0.0
    foot = np.array([site[0], site[1], ground - 0.1 * outer])
    top = site[2] - reach
    return foot, max(top - foot[2], 0.1 * outer), radius


def lighthouse_site(
    maps: TerrainMaps, bounds: IslandBounds, toward: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A coastal land point facing ``toward`` (a world xy point, e.g. the camera).

    Returns
    -------
    (position, outward)
        The foot of the lighthouse (on the land, z = terrain height) and the unit xy
        direction from the island centre out to sea there.
    """
    extent = maps.params.extent
    cell = maps.cell_size
    near_coast = (maps.land > 0.5) & (maps.coast_distance <= 3.0 * cell) & (maps.heights > 0)
    iy, ix = np.nonzero(near_coast)
    if iy.size == 0:
        iy, ix = np.nonzero(maps.heights >= maps.heights.max())
    xy = np.column_stack([ix * cell - extent / 2, iy * cell - extent / 2])
    direction = np.asarray(toward, float)[:2] - bounds.centre[:2]
    direction /= max(np.linalg.norm(direction), 1e-9)
    # The coastal cell farthest out towards the camera: on the near shore, in view.
    k = int(np.argmax((xy - bounds.centre[:2]) @ direction))
    pos = np.array([xy[k, 0], xy[k, 1], float(maps.heights[iy[k], ix[k]])])
    out = xy[k] - bounds.centre[:2]
    out /= max(np.linalg.norm(out), 1e-9)
    return pos, out
