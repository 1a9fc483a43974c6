"""Map products as files: the EXR channels and headers, PNG previews and GeoTIFFs."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.core.exr import read_exr, write_exr
from landsight.fusion.fuse import fuse_maps
from landsight.hazard.elevation_map import ElevationMap
from landsight.hazard.maps import UNKNOWN_BGR, HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.studies.products.colour_bar import BAR_HEIGHT_PX, enlargement
from landsight.studies.products.mapfiles import (
    read_elevation_map,
    read_fused_map,
    read_hazard_map,
    write_elevation_map,
    write_fused_geotiff,
    write_fused_map,
    write_fused_png,
    write_hazard_geotiff,
    write_hazard_map,
    write_hazard_png,
)

GRID = GeoGrid(10.0, 20.0, 0.5, 3, 4)


def _hazard(sensor="lidar", seed=0):
    rng = np.random.default_rng(seed)
    unknown = np.zeros(GRID.shape, bool)
    unknown[0, 1] = True
    return HazardMap(rng.uniform(0, 255, GRID.shape), unknown, GRID, sensor,
                     layers={"slope_deg": rng.uniform(0, 30, GRID.shape)},
                     metadata={"altitude_m": 100.0, "pose": [1.0, 2.0]})


def test_hazard_map_channels_header_and_round_trip(tmp_path):
    hm = _hazard()
    path = write_hazard_map(tmp_path / "lidar_hazard.exr", hm)
    ch, meta = read_exr(path)
    assert set(ch) == {"T", "unknown", "landable", "slope_deg"}
    assert ch["unknown"].dtype == np.float32 and ch["unknown"][0, 1] == 1.0
    # no decision recorded: the default one, the SAFE class (H >= 212.25); UNKNOWN never
    np.testing.assert_array_equal(ch["landable"] == 1.0, (hm.value >= 212.25) & ~hm.unknown)
    assert meta == {"grid": GRID.to_dict(), "sensor": "lidar", "value_channel": "T",
                    "metadata": {"altitude_m": 100.0, "pose": [1.0, 2.0]}}
    back = read_hazard_map(path)
    assert back.grid == GRID and back.sensor == "lidar" and back.metadata == hm.metadata
    np.testing.assert_array_equal(back.value, hm.value)
    np.testing.assert_array_equal(back.unknown, hm.unknown)
    np.testing.assert_array_equal(back.layers["slope_deg"], hm.layers["slope_deg"].astype(
        np.float32))
    # another value channel and compression: recorded, and read back by default
    other = write_hazard_map(tmp_path / "t2.exr", hm, value_channel="T2", compression="zstd")
    assert set(read_exr(other)[0]) == {"T2", "unknown", "landable", "slope_deg"}
    np.testing.assert_array_equal(read_hazard_map(other).value, hm.value)
    with pytest.raises(InputError, match="has no channel 'X'"):
        read_hazard_map(path, value_channel="X")


def test_fused_map_channels_and_round_trip(tmp_path):
    fm = fuse_maps([_hazard("camera", 1), _hazard("lidar", 2)], [1.0, 0.5],
                   metadata={"altitude_m": 100.0})
    path = write_fused_map(tmp_path / "fused.exr", fm)
    ch, meta = read_exr(path)
    # each sensor's certainty beside the fused one, named exactly B.<sensor>
    assert set(ch) == {"H", "B", "unknown", "landable", "B.camera", "B.lidar"}
    np.testing.assert_array_equal(ch["landable"] == 1.0, fm.landable())
    assert meta["sensor"] == "fused" and meta["value_channel"] == "H"
    assert meta["sensors"] == ["camera", "lidar"] and meta["grid"] == GRID.to_dict()
    back = read_fused_map(path)
    np.testing.assert_array_equal(back.hazard.value, fm.hazard.value)
    np.testing.assert_array_equal(back.certainty, fm.certainty)
    np.testing.assert_array_equal(back.unknown, fm.unknown)
    assert back.sensors == ("camera", "lidar") and back.metadata == fm.metadata
    assert back.aligned == () and len(back.betas) == 2
    for got, want in zip(back.betas, fm.betas, strict=True):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(ch["B.lidar"], np.where(fm.aligned[1].unknown, 0.0, 0.5))
    # a file of an earlier version, without the B.<sensor> channels, still reads
    old = write_exr(tmp_path / "old.exr", {k: ch[k] for k in ("H", "B", "unknown")}, meta)
    assert read_fused_map(old).betas == ()
    np.testing.assert_array_equal(read_fused_map(old).certainty, fm.certainty)
    # a fused map reads as a hazard map too, its value channel H, its certainties layers
    as_hazard = read_hazard_map(path)
    np.testing.assert_array_equal(as_hazard.value, fm.hazard.value)
    assert as_hazard.sensor == "fused"
    assert set(as_hazard.layers) == {"B", "B.camera", "B.lidar"}
    with pytest.raises(InputError, match="not a fused map \\(missing \\['B', 'H'\\]\\)"):
        read_fused_map(write_hazard_map(tmp_path / "h.exr", _hazard()))


def test_pngs_are_the_previews(tmp_path):
    import cv2

    hm = _hazard()
    img = cv2.imread(str(write_hazard_png(tmp_path / "hazard.png", hm)))
    k = enlargement(hm.grid.shape)
    rows, cols = hm.grid.shape
    assert k > 1 and img.shape[0] == k * rows + BAR_HEIGHT_PX
    # the map part is the preview, every cell a k x k square
    np.testing.assert_array_equal(img[:k * rows:k, :k * cols:k], hm.preview())
    np.testing.assert_array_equal(img[k - 1:k * rows:k, k - 1:k * cols:k], hm.preview())
    assert img[0, k].tolist() == list(UNKNOWN_BGR)
    # the bar below: a left-to-right ramp from black to white, and the UNKNOWN swatch
    ramp = img[k * rows + 8, :, 0].astype(int)
    lit = np.flatnonzero((img[k * rows + 8] == img[k * rows + 8, :, :1]).all(axis=1))
    assert ramp[6] <= 2 and ramp[lit[lit < img.shape[1] - 60].max()] >= 250
    assert (np.diff(ramp[6:lit[lit < img.shape[1] - 60].max()]) >= 0).all()
    assert tuple(img[k * rows + 8, -20]) == UNKNOWN_BGR
    fm = fuse_maps([hm], [1.0])
    np.testing.assert_array_equal(cv2.imread(str(write_fused_png(tmp_path / "f.png", fm))),
                                  fm.preview())


def test_elevation_geotiff_round_trip(tmp_path):
    import rasterio

    grid = GeoGrid(1000.0, 2000.0, 2.0, 6, 7)
    rng = np.random.default_rng(0)
    elev = rng.normal(100, 5, grid.shape).astype(np.float32)
    unknown = rng.random(grid.shape) < 0.3
    emap = ElevationMap(elevation_m=elev, unknown=unknown,
                        filled=np.zeros(grid.shape, bool),
                        count=(~unknown).astype(np.int32), grid=grid)
    path = write_elevation_map(tmp_path / "elevation.tif", emap)
    z, unk, g = read_elevation_map(path)
    assert g == grid and z.dtype == np.float32
    np.testing.assert_array_equal(unk, unknown)
    np.testing.assert_array_equal(z[~unknown], elev[~unknown])
    assert (z[unknown] == 0).all()
    with rasterio.open(path) as src:
        assert src.transform.c == 1000.0 and src.transform.f == 2000.0
        assert src.transform.a == 2.0 and src.transform.e == -2.0
        assert np.isnan(src.read(1)[unknown]).all() and src.crs is None
    utm = write_elevation_map(tmp_path / "utm.tif", emap, crs="EPSG:32633")
    with rasterio.open(utm) as src:
        assert src.crs.to_epsg() == 32633
    with pytest.raises(InputError, match="file does not exist"):
        read_elevation_map(tmp_path / "none.tif")


#: A Mars equirectangular CRS, as a DEM's ``metadata["crs_wkt"]`` would carry it.
MARS_EQC = ("+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=180 +x_0=0 +y_0=0 +R=3396190 +units=m "
            "+no_defs")


def _crs_wkt():
    from rasterio.crs import CRS

    return CRS.from_user_input(MARS_EQC).to_wkt()


def test_hazard_geotiff_round_trip_with_crs(tmp_path):
    import rasterio

    hm = _hazard()
    wkt = _crs_wkt()
    path = write_hazard_geotiff(tmp_path / "hazard.tif", hm, crs=wkt)
    with rasterio.open(path) as ds:
        assert ds.count == 1 and ds.dtypes == ("float32",)
        assert ds.crs.to_wkt() == wkt and ds.transform == GRID.to_affine()
        assert ds.descriptions == ("lidar",)
        band = ds.read(1, masked=True)
    assert (np.ma.getmaskarray(band) == hm.unknown).all()
    np.testing.assert_array_equal(band[hm.known], hm.value[hm.known].astype(np.float32))


def test_fused_geotiff_round_trip_with_crs(tmp_path):
    import rasterio

    fm = fuse_maps([_hazard("camera", 1), _hazard("lidar", 2)], [1.0, 0.5],
                   names=["camera", "lidar"])
    wkt = _crs_wkt()
    path = write_fused_geotiff(tmp_path / "fused.tif", fm, crs=wkt)
    with rasterio.open(path) as ds:
        assert ds.count == 2 and ds.descriptions == ("H", "B")
        assert ds.crs.to_wkt() == wkt and ds.transform == fm.grid.to_affine()
        h, b = ds.read(masked=True)
    known = fm.hazard.known
    assert (np.ma.getmaskarray(h) == fm.unknown).all()
    assert (np.ma.getmaskarray(b) == fm.unknown).all()
    np.testing.assert_array_equal(h[known], fm.hazard.value[known].astype(np.float32))
    np.testing.assert_array_equal(b[known], fm.certainty[known].astype(np.float32))


def test_geotiff_of_a_local_frame_has_no_crs(tmp_path):
    import rasterio

    with rasterio.open(write_hazard_geotiff(tmp_path / "hazard.tif", _hazard())) as ds:
        assert ds.crs is None


def test_geotiff_of_an_image_space_map_is_refused(tmp_path):
    from landsight.scenes.image_grid import ImageGrid, SensorIntrinsics
    from landsight.scenes.pose import Pose

    grid = ImageGrid(3, 4, SensorIntrinsics(40.0, 3, 4), Pose(0.0, 0.0, 100.0))
    hm = HazardMap(np.full((3, 4), 100.0), np.zeros((3, 4), bool), grid, "camera")
    with pytest.raises(InputError, match="image space"):
        write_hazard_geotiff(tmp_path / "hazard.tif", hm)
    assert not (tmp_path / "hazard.tif").exists()
