"""The terrain mesh: an N×N quad grid written through Blender's fast attribute paths.

BLENDER5.md §10: in Blender 5.0 the legacy per-element collections
(``vertices.foreach_set("co")``, ``loops.foreach_set``) are 100× slower than writing
the underlying attributes, and ``update(calc_edges=True)`` costs more than computing
the grid's edges analytically. Regenerating at the same size rewrites only positions
and per-point attributes of the existing mesh: topology and UVs stay as they are.
"""

from __future__ import annotations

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
    m = n - 1
    n_faces = m * m
    n_h = n * m  # horizontal edges (r, c)-(r, c+1) come first, then vertical (r, c)-(r+1, c)
    # Written into preallocated int32 buffers: this runs on every cold build (1M faces).
    v0 = (np.arange(m, dtype=np.int32)[:, None] * n + np.arange(m, dtype=np.int32)).ravel()
    corner_vert = np.empty((n_faces, 4), dtype=np.int32)
    corner_vert[:, 0] = v0
    np.add(v0, 1, out=corner_vert[:, 1])
    np.add(v0, n + 1, out=corner_vert[:, 2])
    np.add(v0, n, out=corner_vert[:, 3])

    face = np.arange(n_faces, dtype=np.int32)
    corner_edge = np.empty((n_faces, 4), dtype=np.int32)
    corner_edge[:, 0] = face  # bottom edge: horizontal edge index r*(n-1)+c == face index
    np.add(v0, n_h + 1, out=corner_edge[:, 1])  # right: vertical edge at (r, c+1)
    np.add(face, m, out=corner_edge[:, 2])  # top: horizontal edge of row r+1
    np.add(v0, n_h, out=corner_edge[:, 3])  # left: vertical edge at (r, c)

    edge_verts = np.empty((n_h * 2, 2), dtype=np.int32)
    h_start = (np.arange(n, dtype=np.int32)[:, None] * n + np.arange(m, dtype=np.int32)).ravel()
    edge_verts[:n_h, 0] = h_start
    np.add(h_start, 1, out=edge_verts[:n_h, 1])
    v_start = np.arange(m * n, dtype=np.int32)
    edge_verts[n_h:, 0] = v_start
    np.add(v_start, n, out=edge_verts[n_h:, 1])

    loop_start = np.arange(0, n_faces * 4, 4, dtype=np.int32)
    return {
        "corner_vert": corner_vert.reshape(-1),
        "corner_edge": corner_edge.reshape(-1),
        "edge_verts": edge_verts.reshape(-1),
        "loop_start": loop_start,
    }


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


def grid_uvs(n: int) -> np.ndarray:
    """Per-corner UVs (float32, flat) mapping the grid onto the unit square.

    Corners follow :func:`grid_topology`: face ``(r, c)`` has corners ``(c, r)``,
    ``(c+1, r)``, ``(c+1, r+1)``, ``(c, r+1)`` in grid steps. Written with eight
    broadcast slices instead of gathering per-vertex UVs by ``corner_vert``: the gather
    over 4M corners was the slowest step of a cold 1024² build.
    """
    m = n - 1
    axis = np.linspace(0.0, 1.0, n, dtype=np.float32)
    uv = np.empty((m, m, 4, 2), dtype=np.float32)
    for corner, (dc, dr) in enumerate(((0, 0), (1, 0), (1, 1), (0, 1))):
        uv[:, :, corner, 0] = axis[dc : dc + m][None, :]
        uv[:, :, corner, 1] = axis[dr : dr + m][:, None]
    return uv.reshape(-1)


def build_grid_mesh(name: str, n: int) -> bpy.types.Mesh:
    """Create a new ``n × n`` smooth-shaded grid mesh with a ``UVMap``, all heights zero."""
    topo = grid_topology(n)
    n_verts, n_faces = n * n, (n - 1) * (n - 1)
    me = bpy.data.meshes.new(name)
    me.vertices.add(n_verts)
    me.edges.add(len(topo["edge_verts"]) // 2)
    me.loops.add(n_faces * 4)
    me.polygons.add(n_faces)
    attrs = me.attributes
    attrs[".corner_vert"].data.foreach_set("value", topo["corner_vert"])
    attrs[".corner_edge"].data.foreach_set("value", topo["corner_edge"])
    attrs[".edge_verts"].data.foreach_set("value", topo["edge_verts"])
    me.polygons.foreach_set("loop_start", topo["loop_start"])
    uv = attrs.new("UVMap", "FLOAT2", "CORNER")
    uv.data.foreach_set("vector", grid_uvs(n))
    # A mesh built with polygons.add() has no sharp_face attribute: it is smooth already.
    me[GRID_KEY] = n
    me.update()
    return me


def write_heights(
    me: bpy.types.Mesh,
    heights: np.ndarray,
    extent: float,
    point_data: dict[str, np.ndarray] | None = None,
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
    """
    me.attributes["position"].data.foreach_set("vector", grid_positions(heights, extent))
    for attr_name, values in (point_data or {}).items():
        attr = me.attributes.get(attr_name)
        if attr is None or attr.domain != "POINT" or attr.data_type != "FLOAT":
            if attr is not None:
                me.attributes.remove(attr)
            attr = me.attributes.new(attr_name, "FLOAT", "POINT")
        attr.data.foreach_set("value", np.ascontiguousarray(values, dtype=np.float32).reshape(-1))
    me.update()


def matches_grid(me: bpy.types.Mesh | None, n: int) -> bool:
    """True when ``me`` is one of our grids of size ``n`` whose topology is intact."""
    return (
        me is not None
        and me.get(GRID_KEY) == n
        and len(me.vertices) == n * n
        and len(me.polygons) == (n - 1) * (n - 1)
    )
