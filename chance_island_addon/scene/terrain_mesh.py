"""The terrain mesh: an N×N quad grid written through Blender's fast attribute paths.

BLENDER5.md §10: in Blender 5.0 the legacy per-element collections
(``vertices.foreach_set("co")``, ``loops.foreach_set``) are 100× slower than writing
the underlying attributes, and ``update(calc_edges=True)`` costs more than computing
the grid's edges analytically. Regenerating at the same size rewrites only positions
and per-point attributes of the existing mesh: topology and UVs stay as they are.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import bpy
import numpy as np

GRID_KEY = "ci_grid_size"
# Mesh attribute name → TerrainMaps field.
POINT_ATTRIBUTES = {
    "height": "heights",
    "slope": "slope",
    "land": "land",
    "mountain": "mountain",
    "coast_distance": "coast_distance",
    "flow": "flow",
    "sediment": "sediment",
}


def grid_topology(n: int) -> dict[str, np.ndarray]:
    """Index arrays of an ``n × n`` vertex grid of quads, row-major with x fastest.

    Parameters
    ----------
    n:
        Vertices per side (``n >= 2``).

    Returns
    -------
    dict
        ``corner_vert`` (int32, 4 per face, counter-clockwise seen from +Z),
        ``corner_edge`` (int32, the edge from each corner to the next),
        ``edge_verts`` (int32, 2 per edge) and ``loop_start`` (int32, one per face).
    """
    return {name: array.copy() for name, array in iter_grid_topology(n)}


def iter_grid_topology(n: int, out: np.ndarray | None = None) -> Iterator[tuple[str, np.ndarray]]:
    """The arrays of :func:`grid_topology` one at a time, all written into one buffer.

    Parameters
    ----------
    n:
        Vertices per side (``n >= 2``).
    out:
        int32 buffer of at least ``4 n (n-1)`` items (made when None). ``corner_vert``,
        ``corner_edge`` and ``edge_verts`` are views of it, each overwriting the one
        before: use (or copy) each before asking for the next.

    Yields
    ------
    tuple of (str, numpy.ndarray)
        ``("corner_vert", ...)``, ``("corner_edge", ...)``, ``("edge_verts", ...)``,
        ``("loop_start", ...)``.
    """
    # One buffer reused for every array: on a cold 1024² build each new megabyte of
    # memory costs more than the arithmetic written into it.
    m = n - 1
    n_faces = m * m
    n_h = n * m  # horizontal edges (r, c)-(r, c+1) come first, then vertical (r, c)-(r+1, c)
    if out is None:
        out = np.empty(4 * n * m, dtype=np.int32)
    row = np.arange(m, dtype=np.int32)
    v0 = (row[:, None] * n + row).ravel()  # first corner of each face

    corner_vert = out[: 4 * n_faces].reshape(n_faces, 4)
    corner_vert[:, 0] = v0
    np.add(v0, 1, out=corner_vert[:, 1])
    np.add(v0, n + 1, out=corner_vert[:, 2])
    np.add(v0, n, out=corner_vert[:, 3])
    yield "corner_vert", corner_vert.reshape(-1)

    corner_edge = out[: 4 * n_faces].reshape(n_faces, 4)
    corner_edge[:, 0] = np.arange(n_faces, dtype=np.int32)  # bottom: horizontal edge == face
    np.add(v0, n_h + 1, out=corner_edge[:, 1])  # right: vertical edge at (r, c+1)
    np.add(corner_edge[:, 0], m, out=corner_edge[:, 2])  # top: horizontal edge of row r+1
    np.add(v0, n_h, out=corner_edge[:, 3])  # left: vertical edge at (r, c)
    yield "corner_edge", corner_edge.reshape(-1)

    edge_verts = out[: 4 * n_h].reshape(2 * n_h, 2)
    horizontal = edge_verts[:n_h].reshape(n, m, 2)  # contiguous: a view, never a copy
    np.add(np.arange(n, dtype=np.int32)[:, None] * n, row, out=horizontal[:, :, 0])
    np.add(edge_verts[:n_h, 0], 1, out=edge_verts[:n_h, 1])
    edge_verts[n_h:, 0] = np.arange(m * n, dtype=np.int32)
    np.add(edge_verts[n_h:, 0], n, out=edge_verts[n_h:, 1])
    yield "edge_verts", edge_verts.reshape(-1)

    yield "loop_start", np.arange(0, n_faces * 4, 4, dtype=np.int32)


def grid_positions(heights: np.ndarray, extent: float) -> np.ndarray:
    """Vertex positions (float32, flat ``x, y, z`` triples) of a heightmap centred on the origin.

    Parameters
    ----------
    heights:
        ``(n, n)`` heights in metres, indexed ``[iy, ix]``.
    extent:
        Width of the map in metres.
    """
    n = heights.shape[0]
    axis = np.linspace(-extent / 2.0, extent / 2.0, n, dtype=np.float32)
    co = np.empty((n, n, 3), dtype=np.float32)
    co[..., 0] = axis[None, :]
    co[..., 1] = axis[:, None]
    co[..., 2] = heights
    return co.reshape(-1)


def grid_uvs(n: int, out: np.ndarray | None = None) -> np.ndarray:
    """Per-corner UVs (float32, flat) mapping the grid onto the unit square.

    Corners follow :func:`grid_topology`: face ``(r, c)`` has corners ``(c, r)``,
    ``(c+1, r)``, ``(c+1, r+1)``, ``(c, r+1)`` in grid steps. Written a row of faces at
    a time from one template row (only its v changes), so the 8 (n-1)² floats are
    written once and in order: gathering per-vertex UVs by ``corner_vert`` (4M corners)
    and then eight strided passes over the whole array were each the slowest step of a
    cold 1024² build in turn.

    Parameters
    ----------
    n:
        Vertices per side.
    out:
        Optional float32 buffer of at least ``8 (n-1)²`` items to write into.
    """
    m = n - 1
    axis = np.linspace(0.0, 1.0, n, dtype=np.float32)
    if out is None:
        out = np.empty(8 * m * m, dtype=np.float32)
    uv = out[: 8 * m * m].reshape(m, m, 4, 2)
    row = np.empty((m, 4, 2), dtype=np.float32)
    for corner, dc in enumerate((0, 1, 1, 0)):
        row[:, corner, 0] = axis[dc : dc + m]
    for r in range(m):
        row[:, :2, 1] = axis[r]  # corners 0 and 1 lie on grid row r, 2 and 3 on r + 1
        row[:, 2:, 1] = axis[r + 1]
        uv[r] = row
    return uv.reshape(-1)


SPARE_NAME = "Chance Island grid (spare)"
"""Name of a grid made ahead by :func:`prepare_grid` (outside the island's ``CI `` names, so
a generation's transaction does not copy it before it is taken)."""
_SPARE: list[bpy.types.Mesh] = []


def prepare_grid(n: int) -> None:
    """Make the ``n × n`` grid of the next :func:`build_grid_mesh` of that size now.

    The grid does not depend on the heightmap: the command line builds it while its worker
    process is still computing the heightmap, instead of after.

    Parameters
    ----------
    n:
        Vertices per side.
    """
    if _take_spare(n, keep=True) is None:
        _SPARE[:] = [_new_grid_mesh(SPARE_NAME, n)]


def _take_spare(n: int, keep: bool = False) -> bpy.types.Mesh | None:
    """The prepared grid of size ``n`` when it is still there and unused (else None).

    A spare of another size is of no use any more: removed.
    """
    if not _SPARE:
        return None
    me = _SPARE[0]
    try:
        alive = me.name == SPARE_NAME and me.users == 0
    except ReferenceError:  # removed (a new file was loaded)
        alive = False
    usable = alive and matches_grid(me, n)
    if alive and not usable:
        bpy.data.meshes.remove(me)
    if not usable:
        _SPARE.clear()
        return None
    if not keep:
        _SPARE.clear()
    return me


def build_grid_mesh(name: str, n: int, prepared: bool = False, uv: bool = True) -> bpy.types.Mesh:
    """Create a new ``n × n`` smooth-shaded grid mesh, all heights zero.

    With ``prepared`` (the terrain's grid), a grid made ahead by :func:`prepare_grid` is
    taken (and named ``name``) when there; other grids (the sea's) never take it. With
    ``uv`` it has a ``UVMap`` (the terrain's materials use it; the sea's do not: its
    normal maps follow coordinates its modifier writes).
    """
    me = _take_spare(n) if prepared and uv else None
    if me is not None:
        me.name = name
        return me
    return _new_grid_mesh(name, n, uv)


def _new_grid_mesh(name: str, n: int, uv: bool = True) -> bpy.types.Mesh:
    m = n - 1
    n_verts, n_faces = n * n, m * m
    me = bpy.data.meshes.new(name)
    me.vertices.add(n_verts)
    me.edges.add(2 * n * m)
    me.loops.add(n_faces * 4)
    me.polygons.add(n_faces)
    attrs = me.attributes
    # One scratch buffer for all of it: the UVs need 8 floats a face, the most of any
    # array, and each index array is handed to Blender before the next overwrites it.
    scratch = np.empty(max(8 * n_faces if uv else 0, 4 * n * m), dtype=np.float32)
    for key, values in iter_grid_topology(n, out=scratch.view(np.int32)):
        if key == "loop_start":
            me.polygons.foreach_set("loop_start", values)
        else:
            attrs[f".{key}"].data.foreach_set("value", values)
    if uv:
        layer = attrs.new("UVMap", "FLOAT2", "CORNER")
        layer.data.foreach_set("vector", grid_uvs(n, out=scratch))
    # A mesh built with polygons.add() has no sharp_face attribute: it is smooth already.
    # The selection layers the adds made (all False: 4 MB at 1024²) say nothing that no
    # layer does not, and cost their share of every compressed save.
    for layer in (".select_vert", ".select_edge", ".select_poly"):
        attr = attrs.get(layer)
        if attr is not None:
            attrs.remove(attr)
    me[GRID_KEY] = n
    me.update()
    return me


def write_heights(
    me: bpy.types.Mesh,
    heights: np.ndarray,
    extent: float,
    point_data: dict[str, np.ndarray] | None = None,
    more: dict[str, np.ndarray] | Callable[[], dict[str, np.ndarray]] | None = None,
) -> None:
    """Write positions and per-point float attributes into a grid mesh of matching size.

    Parameters
    ----------
    me:
        A mesh made by :func:`build_grid_mesh` with the same ``n``.
    heights:
        ``(n, n)`` heights in metres.
    extent:
        Width of the map in metres.
    point_data:
        Name → ``(n, n)`` array, stored as FLOAT point attributes (created when missing).
    more:
        Further attributes like ``point_data``, written after it; or a function giving
        them, called only then (they may still be being computed elsewhere meanwhile).
    """
    me.attributes["position"].data.foreach_set("vector", grid_positions(heights, extent))
    _write_point_data(me, point_data or {})
    _write_point_data(me, (more() if callable(more) else more) or {})
    me.update()


def _write_point_data(me: bpy.types.Mesh, point_data: dict[str, np.ndarray]) -> None:
    for attr_name, values in point_data.items():
        attr = me.attributes.get(attr_name)
        if attr is None or attr.domain != "POINT" or attr.data_type != "FLOAT":
            if attr is not None:
                me.attributes.remove(attr)
            attr = me.attributes.new(attr_name, "FLOAT", "POINT")
        attr.data.foreach_set("value", np.ascontiguousarray(values, dtype=np.float32).reshape(-1))


def matches_grid(me: bpy.types.Mesh | None, n: int) -> bool:
    """True when ``me`` is one of our grids of size ``n`` whose topology is intact."""
    return (
        me is not None
        and me.get(GRID_KEY) == n
        and len(me.vertices) == n * n
        and len(me.polygons) == (n - 1) * (n - 1)
    )
