"""RangeScan product and its EXR file: bit-exact round trips."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.core.exr import read_exr, write_exr
from landsight.renderers.scan import CHANNELS, RangeScan, read_scan, write_scan
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Attitude, Pose
from landsight.scenes.terrain import Terrain

FIELDS = ("range_m", "valid", "x_m", "y_m", "z_m", "intensity", "tan_right", "tan_up")


def _scene(origin_x=0.0, origin_y=0.0, n=48, cell=0.5):
    from landsight.renderers.scene import build_scene

    g = GeoGrid.centered(n, n, cell, origin_x, origin_y)
    x, y = g.meshgrid()
    z = 0.2 * np.sin((x - origin_x) / 3.0) + 0.1 * (y - origin_y)
    return build_scene(Terrain(z.astype(np.float32), g))


def _assert_same(a: RangeScan, b: RangeScan) -> None:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype, name
        np.testing.assert_array_equal(x, y, err_msg=name)
    np.testing.assert_array_equal(a.directions, b.directions)
    assert a.pose == b.pose and a.sensor == b.sensor and a.seed == b.seed
    assert a.model == b.model and a.metadata == b.metadata
    assert a.points_offset_m == b.points_offset_m


def test_lidar_exr_round_trip_is_bit_exact(variant, tmp_path):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _scene()
    # wide enough that the outer beams leave the terrain: some invalid beams
    m = LidarModel(rows=24, cols=32, fov_x_deg=40.0, fov_y_deg=30.0, jitter_deg=0.2)
    scan = scan_lidar(ts, Pose(0.5, -0.5, 40.0, Attitude(2.0, 1.0, 15.0)), m, seed=9)
    assert 0 < scan.valid.sum() < scan.valid.size
    path = write_scan(tmp_path / "lidar.exr", scan)
    channels, meta = read_exr(path)
    assert set(channels) == set(CHANNELS)
    assert channels["range"].shape == (24, 32)
    np.testing.assert_array_equal(channels["valid"], scan.valid.astype(np.float32))
    assert meta["product"] == "range_scan" and meta["sensor"] == "lidar"
    assert meta["pose"] == scan.pose.to_dict() and meta["seed"] == 9
    assert meta["model"]["divergence_mrad"] == 1.0
    assert meta["beam_pattern"]["kind"] == "flash"
    assert {"variant", "versions", "nominal_pose"} <= set(meta["metadata"])
    _assert_same(read_scan(path), scan)


def test_radar_custom_pattern_at_planetary_coordinates(variant, tmp_path):
    from landsight.renderers.radar import RadarModel, scan_radar

    x0, y0 = 3.2e6, -1.1e6  # float32 would lose ~0.25 m here without the offset
    ts = _scene(x0, y0, n=64, cell=40.0)
    tr = np.array([[-0.05, 0.0, 0.05]])
    tangents = (tr, np.array([[0.02, 0.0, -0.02]]))
    scan = scan_radar(ts, Pose(x0, y0, 1000.0), RadarModel(subrays=128, **{
        "noise_m": 0.0, "range_resolution_m": 0.0}), beam_tangents=tangents)
    assert scan.valid.all() and scan.points_offset_m[0] != 0.0
    # points on the beam centres, to float32 precision of the offset-relative value
    want = scan.pose.position + scan.range_m[..., None].astype(np.float64) * scan.directions
    np.testing.assert_allclose(scan.points, want, atol=1e-3)
    path = write_scan(tmp_path / "radar.exr", scan)
    assert read_exr(path)[1]["beam_pattern"]["kind"] == "custom"
    _assert_same(read_scan(path), scan)


def test_all_invalid_scan_round_trips(variant, tmp_path):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _scene()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        scan = scan_lidar(ts, Pose(0, 0, 5000.0), LidarModel(rows=4, cols=4))
    assert not scan.valid.any()
    _assert_same(read_scan(write_scan(tmp_path / "none.exr", scan)), scan)


def test_read_rejects_other_exr(tmp_path):
    path = write_exr(tmp_path / "other.exr", {"T": np.zeros((2, 2), np.float32)}, {"a": 1})
    with pytest.raises(InputError, match="range scan"):
        read_scan(path)
    with pytest.raises(InputError):
        read_scan(tmp_path / "missing.exr")


def test_range_scan_checks_shapes():
    z = np.zeros((2, 3))
    with pytest.raises(InputError, match="range_m"):
        RangeScan(range_m=np.zeros((3, 2)), valid=z > 0, x_m=z, y_m=z, z_m=z, intensity=z,
                  tan_right=z, tan_up=z, pose=Pose())
    s = RangeScan(range_m=z + 5, valid=np.array([[1, 0, 1], [0, 0, 0]], bool), x_m=z + 1,
                  y_m=z, z_m=z, intensity=z + 2, tan_right=z, tan_up=z, pose=Pose())
    # values under invalid beams are zeroed (the mask is the truth)
    np.testing.assert_array_equal(s.range_m, [[5, 0, 5], [0, 0, 0]])
    np.testing.assert_array_equal(s.x_m, [[1, 0, 1], [0, 0, 0]])
    assert s.valid_points()[0].tolist() == [1.0, 1.0]


@pytest.mark.parametrize("origin", [(0.0, 0.0), (3.4e6, -1.2e6)])
def test_scan_frame_products_are_already_canonical(variant, origin):
    """scan_frame builds its RangeScan without the normalising __post_init__: the arrays
    must be exactly what that normalisation makes of them (zeros and the offset where not
    valid, float32-snapped points), here with beams that miss the terrain too."""
    import dataclasses

    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _scene(*origin)
    scan = scan_lidar(ts, Pose(origin[0] + 6.0, origin[1], 30.0, Attitude(0.0, 25.0, 0.0)),
                      LidarModel(rows=24, cols=24, fov_x_deg=50.0, fov_y_deg=50.0), seed=4)
    assert 0 < scan.valid.sum() < scan.valid.size  # some beams miss
    rebuilt = RangeScan(**{f.name: getattr(scan, f.name) for f in dataclasses.fields(scan)})
    _assert_same(scan, rebuilt)
    off = np.asarray(scan.points_offset_m)
    assert np.all(scan.points[~scan.valid] == off)
    assert np.all(scan.range_m[~scan.valid] == 0) and np.all(scan.intensity[~scan.valid] == 0)
