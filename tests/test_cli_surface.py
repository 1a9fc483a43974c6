"""``--albedo A|PATH`` and ``--normals`` of ``render``, ``demo`` and ``scan`` (issue 17,
points 3 and 10): an albedo raster on a flat DEM renders the closed-form radiance ratio,
and bad values are one line with exit code 2."""

from __future__ import annotations

import numpy as np
import pytest
from affine import Affine

from landsight.core.geotiff import write_geotiff
from landsight.studies.cli import main

#: The flat DEM: 40 x 40 cells of 0.5 m, north-west corner at (1000, 2000), no CRS.
DEM_TRANSFORM = Affine(0.5, 0.0, 1000.0, 0.0, -0.5, 2000.0)


def flat_dem(tmp_path):
    return write_geotiff(tmp_path / "flat.tif", np.full((40, 40), 5.0, np.float32),
                         DEM_TRANSFORM)


def halves_map(tmp_path):
    """Albedo 0.1 west of x = 1010 m, 0.4 east, on 1 m pixels (coarser than the DEM)."""
    a = np.where(np.arange(20)[None, :] < 10, 0.1, 0.4).repeat(20, axis=0)
    return write_geotiff(tmp_path / "albedo.tif", a.astype(np.float32),
                         Affine(1.0, 0.0, 1000.0, 0.0, -1.0, 2000.0))


def test_render_albedo_map_halves_radiance_ratio_is_four(variant, tmp_path, capsys):
    from landsight.renderers.frame import read_frame

    out = tmp_path / "o"
    rc = main(["render", "--dem", str(flat_dem(tmp_path)), "--albedo",
               str(halves_map(tmp_path)), "--altitude", "30", "--fov-deg", "30",
               "--resolution", "48", "--spp", "4", "--sun-elevation", "50", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    frame = read_frame(out / "camera.exr")
    x = frame.position_world_m[..., 0]
    band = frame.radiance.mean(axis=-1)
    west, east = band[frame.valid & (x < 1008.0)], band[frame.valid & (x > 1012.0)]
    assert west.size > 100 and east.size > 100
    e = 586.2 * np.sin(np.radians(50.0)) / np.pi
    np.testing.assert_allclose(west, 0.1 * e, rtol=1e-4)
    assert east.mean() / west.mean() == pytest.approx(4.0, rel=1e-4)
    assert frame.metadata["surface"]["albedo_map"] is True
    assert frame.metadata["surface"]["normals"] == "smooth"


def test_render_records_faceted_normals(variant, tmp_path, capsys):
    from landsight.renderers.frame import read_frame

    out = tmp_path / "f"
    rc = main(["render", "--terrain", "rockfield", "--terrain-size", "64", "--resolution", "16",
               "--spp", "1", "--normals", "faceted", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    assert read_frame(out / "camera.exr").metadata["surface"]["normals"] == "faceted"


def test_map_that_misses_part_of_the_terrain_warns_in_one_line(variant, tmp_path, capsys):
    west = np.full((20, 10), 0.3, np.float32)  # covers x 1000..1010 of 1000..1020
    path = write_geotiff(tmp_path / "west.tif", west, Affine(1.0, 0, 1000.0, 0, -1.0, 2000.0))
    rc = main(["render", "--dem", str(flat_dem(tmp_path)), "--albedo", str(path),
               "--resolution", "8", "--spp", "1", "--out", str(tmp_path / "w")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 0
    assert len(err) == 1 and "warning" in err[0] and "50.0%" in err[0] and "0.25" in err[0]


@pytest.mark.parametrize(("value", "words"), [
    ("2", "[0, 1]"), ("-0.1", "[0, 1]"), ("missing.tif", "no such file")])
def test_bad_albedo_is_one_line_exit_2_nothing_written(tmp_path, capsys, value, words):
    out = tmp_path / "never"
    rc = main(["render", "--terrain", "flat", "--terrain-size", "32", "--resolution", "8",
               "--albedo", value, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "--albedo" in err and words in err and not out.exists()


def test_map_with_bad_values_or_crs_is_one_line_exit_2(variant, tmp_path, capsys):
    bright = write_geotiff(tmp_path / "dn.tif", np.full((20, 20), 180.0, np.float32),
                           Affine(1.0, 0, 1000.0, 0, -1.0, 2000.0))
    utm = write_geotiff(tmp_path / "utm.tif", np.full((20, 20), 0.2, np.float32),
                        Affine(1.0, 0, 1000.0, 0, -1.0, 2000.0), crs="EPSG:32611")
    dem = flat_dem(tmp_path)
    for path, words in ((bright, "[0, 1]"), (utm, "EPSG:32611")):
        out = tmp_path / f"never_{path.stem}"
        rc = main(["render", "--dem", str(dem), "--albedo", str(path), "--resolution", "8",
                   "--out", str(out)])
        err = capsys.readouterr().err.strip()
        assert rc == 2 and len(err.splitlines()) == 1, err
        assert "--albedo" in err and words in err and not out.exists()


@pytest.mark.parametrize("command", [["render"], ["demo", "--no-progress"],
                                     ["scan", "lidar"]])
def test_bad_normals_is_one_line_exit_2(tmp_path, capsys, command):
    out = tmp_path / "never"
    rc = main([*command, "--terrain", "flat", "--terrain-size", "32", "--normals", "phong",
               "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "--normals" in err and "smooth" in err and "faceted" in err and not out.exists()


def test_scan_range_is_the_same_with_either_normals(variant, tmp_path):
    from landsight.renderers.scan import read_scan

    scans = []
    for normals in ("smooth", "faceted"):
        out = tmp_path / normals
        assert main(["scan", "lidar", "--terrain", "craters", "--terrain-size", "64",
                     "--altitude", "30", "--beams", "16", "--subrays", "4", "--normals",
                     normals, "--out", str(out)]) == 0
        scans.append(read_scan(out / "lidar.exr"))
    assert scans[0].valid.mean() > 0.9
    np.testing.assert_array_equal(scans[0].range_m, scans[1].range_m)
