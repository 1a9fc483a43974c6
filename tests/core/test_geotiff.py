"""GeoTIFF files: round trip, the permissions of every product, all or nothing."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest
from affine import Affine

from landsight.core.errors import InputError
from landsight.core.geotiff import read_geotiff, write_geotiff

TRANSFORM = Affine(0.5, 0.0, 100.0, 0.0, -0.5, 200.0)


def test_float_and_byte_bands_round_trip(tmp_path):
    band = np.random.default_rng(1).normal(0, 3, (5, 7)).astype(np.float32)
    band[2, 3] = np.nan
    path = write_geotiff(tmp_path / "f.tif", band, TRANSFORM, crs="EPSG:32633",
                         nodata=float("nan"))
    back, transform = read_geotiff(path)
    assert transform == TRANSFORM and back.shape == (5, 7) and back.dtype == np.float32
    assert np.ma.getmaskarray(back).sum() == 1 and back.mask[2, 3]
    np.testing.assert_array_equal(back.filled(0)[~np.isnan(band)], band[~np.isnan(band)])
    codes = np.arange(35, dtype=np.uint8).reshape(5, 7)
    back, _ = read_geotiff(write_geotiff(tmp_path / "u.tif", codes, TRANSFORM, nodata=0))
    assert back.dtype == np.uint8 and back.mask.tolist() == (codes == 0).tolist()
    np.testing.assert_array_equal(back.filled(0), codes)


def test_permissions_are_those_of_every_other_product(tmp_path):
    from landsight.core.atomic import atomic_write_bytes

    path = write_geotiff(tmp_path / "e.tif", np.zeros((2, 2), np.float32), TRANSFORM)
    other = atomic_write_bytes(tmp_path / "e.bin", b"")
    mask = os.umask(0)
    os.umask(mask)
    # a plain open()'s under the umask (0644 under 022), not mkstemp's 0600
    assert stat.S_IMODE(path.stat().st_mode) == stat.S_IMODE(other.stat().st_mode) == \
        0o666 & ~mask


def test_bad_input_writes_nothing(tmp_path):
    z = np.zeros((2, 2), np.float32)
    with pytest.raises(InputError, match="band: must be a 2-D float32 or uint8 array"):
        write_geotiff(tmp_path / "a.tif", z.astype(np.float64), TRANSFORM)
    with pytest.raises(InputError, match="band: must be a 2-D"):
        write_geotiff(tmp_path / "a.tif", np.zeros((2, 2, 2), np.float32), TRANSFORM)
    with pytest.raises(InputError, match="crs: not a valid coordinate reference system"):
        write_geotiff(tmp_path / "a.tif", z, TRANSFORM, crs="not a crs at all")
    with pytest.raises(InputError, match="path: folder .* does not exist"):
        write_geotiff(tmp_path / "no" / "a.tif", z, TRANSFORM)
    with pytest.raises(InputError, match="file does not exist"):
        read_geotiff(tmp_path / "a.tif")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    import rasterio

    path = write_geotiff(tmp_path / "e.tif", np.ones((2, 2), np.float32), TRANSFORM)
    before = path.read_bytes()

    def broken_open(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(rasterio, "open", broken_open)
    with pytest.raises(OSError, match="disk full"):
        write_geotiff(path, np.zeros((2, 2), np.float32), TRANSFORM)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["e.tif"]
