"""``landsight render`` and ``landsight demo``: outputs, and bad input (exit 2, nothing written)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from landsight.studies.cli import main

SMALL = ["--terrain-size", "64", "--resolution", "24", "--spp", "1"]


def write_dem(path: Path, z: np.ndarray, nodata: float | None = None, cell: float = 0.5) -> Path:
    import rasterio
    from affine import Affine

    with rasterio.open(path, "w", driver="GTiff", width=z.shape[1], height=z.shape[0], count=1,
                       dtype="float32", transform=Affine(cell, 0.0, 1000.0, 0.0, -cell, 2000.0),
                       nodata=nodata) as ds:
        ds.write(z.astype(np.float32), 1)
    return path


def test_render_writes_exactly_exr_and_png(variant, tmp_path, capsys):
    from landsight.renderers.frame import read_frame

    out = tmp_path / "out"
    rc = main(["render", "--terrain", "rockfield", *SMALL, "--sun-elevation", "25",
               "--sun-azimuth", "300", "--seed", "4", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    # the camera's products in a study sample (studies.sensors.camera)
    assert sorted(p.name for p in out.iterdir()) == ["camera.exr", "camera.json", "camera.png",
                                                     "camera_hazard.exr"]
    frame = read_frame(out / "camera.exr")
    assert frame.shape == (24, 24) and frame.valid.all()  # the study's 200 m: all terrain
    meta = frame.metadata
    from landsight.core.rng import derived_seed
    from landsight.studies.experiment.pipeline import sample_seed

    assert meta["seed"] == derived_seed(sample_seed(4, {}), "sensor", "camera")
    # over the terrain's centre (a procedural terrain's is the world origin)
    assert (meta["pose"]["x_m"], meta["pose"]["y_m"]) == (0.0, 0.0)
    assert meta["spp"] == 1 and meta["sun"]["azimuth_deg"] == 300.0
    assert meta["terrain"].startswith("procedural:rockfield")


def test_render_dem_range_at_nadir_equals_altitude(variant, tmp_path, capsys):
    from landsight.renderers.frame import read_frame

    dem = write_dem(tmp_path / "plane.tif", np.full((40, 40), 5.0))
    out = tmp_path / "o"
    rc = main(["render", "--dem", str(dem), "--altitude", "12.5", "--resolution", "33",
               "--fov-deg", "30", "--spp", "1", "--albedo", "0.4", "--sun-elevation", "90",
               "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    frame = read_frame(out / "camera.exr")
    assert frame.range_m[16, 16] == pytest.approx(12.5, abs=1e-3)
    # world position of the nadir point: grid centre (1010, 1990), plane height 5 m
    assert tuple(frame.position_world_m[16, 16]) == pytest.approx((1010.0, 1990.0, 5.0),
                                                                  abs=1e-3)
    np.testing.assert_allclose(frame.radiance, 0.4 * 586.2 / np.pi, rtol=1e-5)


def test_render_accepts_variant_and_threads_after_the_subcommand(variant, tmp_path, capsys):
    import drjit as dr

    before = dr.thread_count()
    try:
        rc = main(["render", "--terrain", "flat", *SMALL, "--variant", variant, "--threads", "1",
                   "--roll", "5", "--yaw", "30", "--integrator", "path", "--out",
                   str(tmp_path / "v")])
    finally:
        dr.set_thread_count(before)
    assert rc == 0, capsys.readouterr().err


def test_demo_names_its_folder_on_the_last_line(variant, tmp_path, capsys, monkeypatch):
    import cv2

    monkeypatch.chdir(tmp_path)
    rc = main(["demo", *SMALL, "--no-progress"])
    assert rc == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    folder = Path(last)
    assert folder.is_dir() and folder.parent == tmp_path.resolve()
    names = sorted(p.name for p in folder.iterdir())
    assert names == [f"camera_sun{e}.{x}" for e in ("10", "30", "60")
                     for x in ("exr", "json", "png")] + ["contact_sheet.png"]
    sheet = cv2.imread(str(folder / "contact_sheet.png"))
    assert sheet is not None and sheet.shape[0] > 300


def test_demo_shadow_shrinks_as_the_sun_rises(variant, tmp_path, capsys):
    from landsight.renderers.frame import read_frame

    out = tmp_path / "d"
    assert main(["demo", "--terrain-size", "96", "--resolution", "48", "--spp", "1",
                 "--no-progress", "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1] == str(out.resolve())
    frac = [read_frame(out / f"camera_sun{e}.exr").shadow.mean() for e in ("10", "30", "60")]
    assert frac[0] > frac[1] >= frac[2]


BAD = [
    (["--sun-elevation", "0"], "--sun-elevation", "(0, 90]"),
    (["--sun-elevation", "90.5"], "--sun-elevation", "(0, 90]"),
    (["--sun-elevation", "-3"], "--sun-elevation", "(0, 90]"),
    (["--sun-elevation", "abc"], "--sun-elevation", "(0, 90]"),
    (["--altitude", "0"], "--altitude", "(0, 20000]"),
    (["--altitude", "-100"], "--altitude", "(0, 20000]"),
    (["--terrain", "moon"], "--terrain", "default, rockfield, craters, cliff, flat"),
    (["--resolution", "0"], "--resolution", "[1, 16384]"),
    (["--spp", "0"], "--spp", "[1, 65536]"),
    (["--albedo", "1.5"], "--albedo", "[0, 1]"),
    (["--fov-deg", "180"], "--fov-deg", "(0, 180)"),
    (["--integrator", "mc"], "--integrator", "direct, path"),
]


@pytest.mark.parametrize(("extra", "option", "allowed"), BAD)
def test_bad_option_is_one_line_exit_2_nothing_written(tmp_path, capsys, extra, option,
                                                      allowed):
    out = tmp_path / "never"
    rc = main(["render", "--terrain", "flat", *SMALL, *extra, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and option in err and allowed in err
    assert not out.exists()


def bad_dems(tmp_path: Path) -> list[tuple[Path, str]]:
    tiny = write_dem(tmp_path / "tiny.tif", np.zeros((1, 1)))
    hollow = write_dem(tmp_path / "hollow.tif", np.full((8, 8), -9999.0), nodata=-9999.0)
    junk = tmp_path / "junk.tif"
    junk.write_text("this is not a raster\n")
    return [(tiny, "2 x 2"), (hollow, "nodata"), (junk, "junk.tif"),
            (tmp_path / "missing.tif", "missing.tif")]


def test_bad_dem_is_one_line_exit_2_nothing_written(tmp_path, capsys):
    for path, words in bad_dems(tmp_path):
        out = tmp_path / f"out_{path.stem}"
        rc = main(["render", "--dem", str(path), "--resolution", "8", "--out", str(out)])
        err = capsys.readouterr().err.strip()
        assert rc == 2, path
        assert len(err.splitlines()) == 1 and "--dem" in err and words in err, err
        assert not out.exists()


def test_demo_bad_input_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["demo", "--altitude", "-1"]) == 2
    assert "--altitude" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_out_that_is_a_file_is_rejected(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["render", "--terrain", "flat", *SMALL, "--out", str(f)]) == 2
    assert "--out" in capsys.readouterr().err
    assert f.read_text() == "x"
