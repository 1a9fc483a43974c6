"""The skirt mesh: a large DEM's low-resolution far field around its full-resolution window.

Issue 17, point 5 (:mod:`landsight.scenes.dem_window`). The window is the terrain mesh of
:mod:`landsight.renderers.mesh` (one vertex per cell centre). The skirt is the whole DEM
at low resolution with a hole where the window is, and a seam that joins the two:

* hole: every skirt vertex (cell centre) within half a skirt cell of the window mesh's
  extent (its first to last cell centre) is dropped, with the skirt triangles that use
  it; what stays of the skirt ends on a ring of vertices half a cell to a cell and a
  half outside the window;
* seam: on each side, the strip between the window's edge vertices and the ring's is
  triangulated by merging the two rows of vertices in order along the side (a zipper:
  the strips meet on the segments from each window corner to the ring's corner), so
  the seam shares its vertices, bit for bit, with the window mesh and the skirt: no
  crack for a ray to slip through, no overlap for two surfaces to fight over.

Triangles with a nodata vertex are dropped (holes stay holes), and every triangle is
wound so that its normal points up, as in the terrain mesh. Where the window reaches
the raster's edge there is no ring on that side and no seam.
"""

from __future__ import annotations

import numpy as np

from landsight.renderers.mesh import MeshFrame
from landsight.scenes.terrain import Terrain


def _scene_xyz(terrain: Terrain, frame: MeshFrame, rows, cols) -> np.ndarray:
    """Scene-frame float32 vertices of cells ``(rows, cols)``, computed exactly as
    :func:`landsight.renderers.mesh.mesh_arrays` computes them (same rounding)."""
    g = terrain.grid
    xs = (g.x_centers_m - frame.offset_x_m).astype(np.float32)
    ys = (g.y_centers_m - frame.offset_y_m).astype(np.float32)
    z = (terrain.elevation_m[rows, cols].astype(np.float64)
         - frame.offset_z_m).astype(np.float32)
    return np.stack([xs[cols], ys[rows], z], axis=-1)


def _zipper(a: np.ndarray, b: np.ndarray, ta: np.ndarray, tb: np.ndarray) -> list:
    """Triangles between two rows of vertex indices ``a`` and ``b`` (ordered along a
    side, at positions ``ta`` and ``tb`` along it): each step moves one row forward."""
    tris = []
    i = j = 0
    while i < len(a) - 1 or j < len(b) - 1:
        if j == len(b) - 1 or (i < len(a) - 1 and ta[i + 1] <= tb[j + 1]):
            tris.append((a[i], b[j], a[i + 1]))
            i += 1
        else:
            tris.append((a[i], b[j], b[j + 1]))
            j += 1
    return tris


def skirt_arrays(window: Terrain, skirt: Terrain,
                 frame: MeshFrame) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices and faces of the skirt and its seam (module docstring).

    Parameters
    ----------
    window : Terrain
        The full-resolution window (the terrain mesh).
    skirt : Terrain
        The whole DEM at low resolution (same world frame).
    frame : MeshFrame
        The scene frame of the window's mesh.

    Returns
    -------
    (vertices, faces) or None
        ``vertices`` float32 (N, 3), scene frame: the skirt's cell centres, then the
        window's edge vertices; ``faces`` uint32 (F, 3), normals up. None where the
        window covers the whole skirt.
    """
    g, s = window.grid, skirt.grid
    fx, fy = g.x_centers_m, g.y_centers_m
    half = 0.5 * s.cell_size_m
    sx, sy = s.x_centers_m, s.y_centers_m
    in_x = (sx >= fx[0] - half) & (sx <= fx[-1] + half)
    in_y = (sy <= fy[0] + half) & (sy >= fy[-1] - half)
    j_in, i_in = np.flatnonzero(in_x), np.flatnonzero(in_y)
    if j_in.size == 0 or i_in.size == 0:  # the window is smaller than half a skirt cell
        j0 = j1 = int(np.clip(np.searchsorted(sx, fx[0]), 0, s.cols - 1))
        i0 = i1 = int(np.clip(np.searchsorted(-sy, -fy[0]), 0, s.rows - 1))
    else:
        j0, j1, i0, i1 = int(j_in[0]), int(j_in[-1]), int(i_in[0]), int(i_in[-1])
    if i0 == 0 and j0 == 0 and i1 == s.rows - 1 and j1 == s.cols - 1:
        return None
    rr, cc = np.meshgrid(np.arange(s.rows), np.arange(s.cols), indexing="ij")
    coarse = _scene_xyz(skirt, frame, rr, cc).reshape(-1, 3)
    keep = skirt.valid_mask.copy()
    keep[i0:i1 + 1, j0:j1 + 1] = False
    idx = np.arange(s.rows * s.cols, dtype=np.int64).reshape(s.rows, s.cols)
    quad = keep[:-1, :-1] & keep[:-1, 1:] & keep[1:, :-1] & keep[1:, 1:]
    v00, v01, v10, v11 = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    faces = [np.stack([v00, v10, v01], axis=-1)[quad], np.stack([v01, v10, v11], axis=-1)[quad]]

    # the window's edge vertices, appended after the skirt's
    rows, cols = g.rows, g.cols
    edges = {"north": (np.zeros(cols, int), np.arange(cols)),
             "south": (np.full(cols, rows - 1), np.arange(cols)),
             "west": (np.arange(rows), np.zeros(rows, int)),
             "east": (np.arange(rows), np.full(rows, cols - 1))}
    ring_rows = np.arange(max(i0 - 1, 0), min(i1 + 1, s.rows - 1) + 1)
    ring_cols = np.arange(max(j0 - 1, 0), min(j1 + 1, s.cols - 1) + 1)
    rings = {"north": (i0 - 1, None), "south": (i1 + 1, None),
             "west": (None, j0 - 1), "east": (None, j1 + 1)}
    extra, seam = [], []
    n_edge = s.rows * s.cols
    for side, (er, ec) in edges.items():
        ri, rj = rings[side]
        if (ri is not None and not 0 <= ri < s.rows) or (rj is not None and not 0 <= rj < s.cols):
            continue  # the window reaches the raster's edge here
        a = n_edge + np.arange(len(er))
        n_edge += len(er)
        extra.append((er, ec))
        if ri is not None:  # a row of the ring: along x
            b, ta, tb = idx[ri, ring_cols], fx[ec], sx[ring_cols]
        else:  # a column of the ring: along -y (rows run south)
            b, ta, tb = idx[ring_rows, rj], -fy[er], -sy[ring_rows]
        seam.append(np.array(_zipper(a, b, ta, tb), dtype=np.int64).reshape(-1, 3))
    fine = [_scene_xyz(window, frame, er, ec) for er, ec in extra]
    verts = np.concatenate([coarse, *fine])
    ok = np.concatenate([skirt.valid_mask.ravel(),
                         *(window.valid_mask[er, ec] for er, ec in extra)])
    seam = [t[ok[t].all(axis=1)] for t in seam]  # no seam triangle on a nodata vertex
    f = np.concatenate([*faces, *seam])
    # wind every triangle counter-clockwise seen from above (normal up)
    p = verts.astype(np.float64)
    e1 = p[f[:, 1], :2] - p[f[:, 0], :2]
    e2 = p[f[:, 2], :2] - p[f[:, 0], :2]
    down = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    f[down] = f[down][:, [0, 2, 1]]
    return verts.astype(np.float32), f.astype(np.uint32)


def skirt_mesh(window: Terrain, skirt: Terrain, frame: MeshFrame, bsdf=None,
               name: str = "skirt"):
    """A ``mitsuba.Mesh`` of :func:`skirt_arrays` (faceted: no vertex normals), or None
    where the window covers the whole skirt."""
    from landsight.renderers.backend import mitsuba

    arrays = skirt_arrays(window, skirt, frame)
    if arrays is None:
        return None
    verts, faces = arrays
    if faces.shape[0] == 0:
        return None
    mi = mitsuba()
    props = mi.Properties()
    if bsdf is not None:
        props["bsdf"] = bsdf
    mesh = mi.Mesh(name, verts.shape[0], faces.shape[0], props=props, has_vertex_normals=False)
    params = mi.traverse(mesh)
    params["vertex_positions"] = type(params["vertex_positions"])(verts.ravel())
    params["faces"] = type(params["faces"])(faces.ravel())
    params.update()
    return mesh
