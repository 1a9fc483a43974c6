"""DEM to mesh: counts, holes, winding, frame, and trimesh export read back by trimesh."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.renderers.mesh import MeshFrame, export_mesh, mesh_arrays
from landsight.scenes.grid import GeoGrid
from landsight.scenes.terrain import Terrain


def terrain(rows=6, cols=5, cell=2.0, nodata=None, z=None):
    z = np.arange(rows * cols, dtype=np.float32).reshape(rows, cols) * 0.1 if z is None else z
    return Terrain(z, GeoGrid(100.0, 200.0, cell, rows, cols), nodata_mask=nodata)


def test_counts_and_vertices_at_cell_centres():
    t = terrain()
    v, f = mesh_arrays(t, MeshFrame())
    assert v.shape == (30, 3) and f.shape == (2 * 5 * 4, 3)
    # cell (row 2, col 3) centre: x = 100 + 3.5 * 2, y = 200 - 2.5 * 2
    assert tuple(v[2 * 5 + 3]) == pytest.approx((107.0, 195.0, (2 * 5 + 3) * 0.1))


def test_faces_point_up_and_cover_the_grid():
    rng = np.random.default_rng(0)
    t = terrain(8, 9, z=rng.normal(0, 0.2, (8, 9)).astype(np.float32))
    v, f = mesh_arrays(t, MeshFrame())
    a, b, c = (v[f[:, i]].astype(np.float64) for i in range(3))
    cross = np.cross(b - a, c - a)
    assert (cross[:, 2] > 0).all()
    # projected area = the area spanned by the cell centres
    assert 0.5 * cross[:, 2].sum() == pytest.approx(7 * 2.0 * 8 * 2.0)


def test_nodata_cell_leaves_a_hole_of_four_quads():
    nodata = np.zeros((6, 5), bool)
    nodata[3, 2] = True
    v, f = mesh_arrays(terrain(nodata=nodata), MeshFrame())
    assert f.shape[0] == 40 - 8
    assert not np.isin(3 * 5 + 2, f)


def test_frame_offsets_large_coordinates():
    t = Terrain(np.full((4, 4), 2500.0, np.float32), GeoGrid(4_500_250.0, 800_900.0, 1.0, 4, 4))
    fr = MeshFrame.for_terrain(t)
    assert (fr.offset_x_m, fr.offset_y_m, fr.offset_z_m) == (4_500_000.0, 801_000.0, 2500.0)
    v, _ = mesh_arrays(t, fr)
    np.testing.assert_allclose(fr.to_world(v.astype(np.float64))[0], (4_500_250.5, 800_899.5,
                                                                       2500.0))
    assert MeshFrame.for_terrain(terrain()) == MeshFrame()


@pytest.mark.parametrize("suffix", [".ply", ".obj"])
def test_export_loads_back_in_trimesh(tmp_path, suffix):
    import trimesh

    nodata = np.zeros((6, 5), bool)
    nodata[0, 0] = True  # corner vertex unused after the hole
    t = terrain(nodata=nodata)
    path = export_mesh(t, str(tmp_path / f"dem{suffix}"), MeshFrame())
    m = trimesh.load(path, process=False, force="mesh")
    assert len(m.faces) == 40 - 2
    assert len(m.vertices) == 30 - 1
    assert m.bounds[0] == pytest.approx((101.0, 189.0, 0.1), abs=1e-4)
    assert m.bounds[1] == pytest.approx((109.0, 199.0, 2.9), abs=1e-4)


def test_mitsuba_mesh_bbox_and_albedo_attribute(variant):
    from landsight.renderers.albedo import ALBEDO_ATTRIBUTE
    from landsight.renderers.mesh import terrain_mesh

    t = terrain()
    mesh = terrain_mesh(t, MeshFrame(), vertex_albedo=np.full((6, 5), 0.5, np.float32))
    bb = mesh.bbox()
    assert tuple(bb.min) == pytest.approx((101.0, 189.0, 0.0))
    assert tuple(bb.max) == pytest.approx((109.0, 199.0, 2.9), abs=1e-5)
    assert mesh.face_count() == 40 and mesh.has_attribute(ALBEDO_ATTRIBUTE)
