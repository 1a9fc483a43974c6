"""``landsight scan lidar|radar``: outputs, validation before writing, exit codes."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.studies.cli import main

SMALL = ["--terrain-size", "64", "--terrain-cell-size", "0.5"]


def test_lidar_scan_writes_exr_and_geotiff(variant, tmp_path, capsys):
    from landsight.core.exr import read_exr
    from landsight.renderers.scan import CHANNELS, read_scan
    from landsight.scenes.procedural import generate
    from landsight.studies.products.mapfiles import read_elevation_map

    out = tmp_path / "run"
    rc = main(["scan", "lidar", "--terrain", "flat", *SMALL, "--altitude", "30", "--beams",
               "24x32", "--subrays", "4", "--noise-m", "0", "--map-cell-size", "0.25",
               "--seed", "3", "--out", str(out)])
    assert rc == 0
    # the study's products of a lidar (studies.sensors.beam), under its file names
    assert sorted(p.name for p in out.iterdir()) == ["lidar.exr", "lidar_elevation.tif",
                                                     "lidar_hazard.exr"]
    channels, meta = read_exr(out / "lidar.exr")
    assert set(channels) == set(CHANNELS) and channels["range"].shape == (24, 32)
    scan = read_scan(out / "lidar.exr")
    # the sensor's stream of a one-sample study of seed 3 (common random numbers)
    from landsight.core.rng import derived_seed
    from landsight.studies.experiment.pipeline import sample_seed

    assert scan.seed == derived_seed(sample_seed(3, {}), "sensor", "lidar")
    assert scan.valid.all() and scan.model["subrays"] == 4
    terrain = generate("flat", seed=3, size_cells=64, cell_size_m=0.5)
    z_ref = float(np.median(terrain.elevation_m))
    assert scan.pose.z_m == pytest.approx(z_ref + 30.0)
    elev, unknown, grid = read_elevation_map(out / "lidar_elevation.tif")
    assert grid.cell_size_m == 0.25 and (~unknown).sum() > 0.5 * unknown.size
    zmin, zmax = terrain.elevation_range_m()
    known = elev[~unknown]
    # range quantisation is 1 cm: points stay within the terrain's span
    assert known.min() >= zmin - 0.02 and known.max() <= zmax + 0.02
    assert "wrote" in capsys.readouterr().out


def test_radar_scan_defaults(variant, tmp_path):
    from landsight.renderers.scan import read_scan

    out = tmp_path / "r"
    rc = main(["scan", "radar", "--terrain", "rockfield", "--terrain-size", "256",
               "--terrain-cell-size", "4", "--subrays", "64", "--range-mode", "centroid",
               "--out", str(out)])
    assert rc == 0
    scan = read_scan(out / "radar.exr")
    assert scan.shape == (8, 8) and scan.valid.all()
    assert scan.model["range_mode"] == "centroid" and scan.model["beamwidth_deg"] == 4.4
    assert (out / "radar_elevation.tif").is_file() and (out / "radar_hazard.exr").is_file()


@pytest.mark.parametrize(("argv", "option"), [
    (["lidar", "--divergence-mrad", "0"], "--divergence-mrad"),
    (["lidar", "--divergence-mrad", "-1"], "--divergence-mrad"),
    (["lidar", "--beams", "0"], "--beams"),
    (["radar", "--beams", "0x8"], "--beams"),
    (["lidar", "--altitude", "-5"], "--altitude"),
    (["lidar", "--altitude", "nan"], "--altitude"),
    (["lidar", "--subrays", "0"], "--subrays"),
    (["lidar", "--map-cell-size", "-1"], "--map-cell-size"),
    (["radar", "--fov-deg", "175"], "--fov-deg"),
    (["lidar", "--x", "nan"], "--x"),
    (["radar", "--beamwidth-deg", "0"], "--beamwidth-deg"),
    (["lidar", "--fov-deg", "200"], "--fov-deg"),
    (["lidar", "--terrain", "moon"], "--terrain"),
    (["lidar", "--seed", "-1"], "--seed"),
    (["lidar", "--jitter-deg", "-1"], "--jitter-deg"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, option):
    out = tmp_path / "never"
    rc = main(["scan", *argv, *SMALL, "--out", str(out)])
    assert rc == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and option in err


def test_missing_dem_exits_2(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["scan", "lidar", "--dem", str(tmp_path / "none.tif"), "--out", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none.tif" in err


def test_altitude_outside_range_window_gives_unknown_map(variant, tmp_path, capsys):
    from landsight.renderers.scan import read_scan
    from landsight.studies.products.mapfiles import read_elevation_map

    out = tmp_path / "high"
    rc = main(["scan", "lidar", "--terrain", "flat", *SMALL, "--altitude", "2000",
               "--beams", "8", "--subrays", "2", "--out", str(out)])
    assert rc == 0
    assert not read_scan(out / "lidar.exr").valid.any()
    _, unknown, _ = read_elevation_map(out / "lidar_elevation.tif")
    assert unknown.all()
    assert "saw no ground" in capsys.readouterr().err


def test_attitude_seeing_no_ground_is_refused_as_in_a_study(tmp_path, capsys):
    """A sensor looking above the horizon is refused by the sample's footprint check
    (one line naming the pose options, nothing written), as a study sample is."""
    out = tmp_path / "sky"
    rc = main(["scan", "radar", "--terrain", "flat", *SMALL, "--pitch", "150",
               "--subrays", "16", "--out", str(out)])
    assert rc == 2 and not out.exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--pitch" in err and "horizon" in err


@pytest.mark.parametrize("option", ["--range-mode"])
def test_range_mode_option(variant, tmp_path, option):
    from landsight.renderers.scan import read_scan

    out = tmp_path / "m"
    rc = main(["scan", "lidar", "--terrain", "flat", *SMALL, "--altitude", "30", "--beams",
               "4", "--subrays", "2", option, "last", "--out", str(out)])
    assert rc == 0
    assert read_scan(out / "lidar.exr").model["range_mode"] == "last"


def test_range_mode_choices_are_the_models_and_hyphenated(tmp_path, capsys):
    from landsight.renderers import lidar, radar
    from landsight.studies.cli import build_parser

    scan = next(a for a in build_parser()._actions if hasattr(a, "choices")
                and isinstance(a.choices, dict) and "scan" in a.choices).choices["scan"]
    sensors = next(a for a in scan._actions if isinstance(a.choices, dict)).choices
    for name, model in (("lidar", lidar), ("radar", radar)):
        (mode,) = [a for a in sensors[name]._actions if "--range-mode" in a.option_strings]
        assert tuple(mode.choices) == model.RANGE_MODES
    out = tmp_path / "never"
    with pytest.raises(SystemExit) as exc:
        main(["scan", "radar", "--range-mode", "leading_edge", *SMALL, "--out", str(out)])
    assert exc.value.code == 2 and not out.exists()
    assert "leading-edge" in capsys.readouterr().err


def test_albedo_scales_the_return_power_not_the_range(tmp_path, capsys):
    """Lambertian returns: power proportional to albedo (closed form), a map of a constant
    value the same as that number, and the ranges untouched."""
    import rasterio
    from affine import Affine

    from landsight.core.exr import read_exr

    base = ["scan", "lidar", "--terrain", "flat", "--terrain-size", "64", "--altitude", "60"]
    for name, albedo in (("a", "0.25"), ("b", "0.5")):
        assert main([*base, "--albedo", albedo, "--out", str(tmp_path / name)]) == 0
    # the flat terrain's 64 x 64 cells of 0.5 m, centred on the world origin, at 0.5 albedo
    with rasterio.open(tmp_path / "albedo.tif", "w", driver="GTiff", width=64, height=64,
                       count=1, dtype="float32",
                       transform=Affine(0.5, 0, -16.0, 0, -0.5, 16.0)) as ds:
        ds.write(np.full((64, 64), 0.5, np.float32), 1)
    assert main([*base, "--albedo", str(tmp_path / "albedo.tif"), "--out",
                 str(tmp_path / "m")]) == 0
    (a, _), (b, _), (m, _) = (read_exr(tmp_path / n / "lidar.exr") for n in "abm")
    v = (a["valid"] > 0) & (b["valid"] > 0)
    assert v.mean() > 0.9
    np.testing.assert_allclose(b["intensity"][v], 2.0 * a["intensity"][v], rtol=1e-5)
    np.testing.assert_array_equal(a["range"], b["range"])
    np.testing.assert_allclose(m["intensity"][v], b["intensity"][v], rtol=1e-5)
    capsys.readouterr()
    assert main([*base, "--albedo", "3", "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "landsight scan: error: --albedo: must be in [0, 1], got 3"
    assert not (tmp_path / "bad").exists()
