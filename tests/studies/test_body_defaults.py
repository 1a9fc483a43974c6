"""Body-aware defaults (landsight.studies.config.body_defaults): the sun's distance and irradiance
and the surface's reflectance left to the body, in a study and on the command line.

References: the irradiance is checked against ``TSI / d^2`` and the published means; a
Lambertian plane's radiance against its closed form ``L = rho E sin(el) / pi`` (a sun of
irradiance E at elevation el, direct light only), so a Moon render of a scene is brighter
than the Mars render of the same scene by exactly 1361 / 586.2.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.renderers.regolith import MOON_HAPKE
from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main
from landsight.studies.config.body_defaults import resolve_study
from landsight.studies.config.study import parse_study
from landsight.studies.config.study_file import load_study
from landsight.studies.experiment.sweep import expand_sweep
from landsight.studies.experiment.world import WorldConfig

MOON_CRS = "+proj=eqc +R=1737400 +units=m"


def _resolved(doc: dict):
    return resolve_study(parse_study(doc))


def test_mars_is_the_default_and_changes_nothing():
    cfg = _resolved({})
    assert cfg.body == "mars"
    assert (cfg.sun.irradiance_w_m2, cfg.sun.distance_au) == (586.2, 1.524)
    cc = cfg.surface
    assert (cc.reflectance, cc.regolith_preset, cc.albedo) == ("lambert", None, 0.25)
    assert resolve_study(cfg) == cfg  # resolving twice changes nothing


def test_moon_sun_and_surface():
    cfg = _resolved({"body": "moon"})
    assert (cfg.sun.irradiance_w_m2, cfg.sun.distance_au) == (1361.0, 1.0)
    assert (cfg.surface.reflectance, cfg.surface.regolith_preset) == (
        "hapke", "moon")


@pytest.mark.parametrize("body, d", [("mars", 1.40), ("mars", 1.66), ("moon", 0.99),
                                     ("mercury", 0.31)])
def test_a_given_distance_sets_the_irradiance_by_the_inverse_square_law(body, d):
    cfg = _resolved({"body": body, "sun": {"distance_au": d}})
    assert cfg.sun.distance_au == d
    assert cfg.sun.irradiance_w_m2 == pytest.approx(1361.0 / (d * d), rel=1e-12)


def test_a_given_irradiance_and_reflectance_win():
    cfg = _resolved({"body": "moon", "sun": {"irradiance_w_m2": 100.0, "distance_au": 1.01},
                     "surface": {"reflectance": "lunar-lambert"}})
    assert (cfg.sun.irradiance_w_m2, cfg.sun.distance_au) == (100.0, 1.01)
    assert (cfg.surface.reflectance, cfg.surface.regolith_preset) == (
        "lunar-lambert", None)


def test_a_preset_alone_brings_its_bodys_model():
    cc = _resolved({"surface": {"regolith_preset": "moon"}}).surface
    assert (cc.reflectance, cc.regolith_preset) == ("hapke", "moon")


@pytest.mark.parametrize("doc, field, text", [
    ({"sun": {"distance_au": 1.0}}, "sun.distance_au", "mars's heliocentric distance range"),
    ({"body": "moon", "sun": {"distance_au": 1.5}}, "sun.distance_au", "[0.9806, 1.0194]"),
    ({"body": "moon", "surface": {"albedo": 0.3}}, "surface.albedo",
     "preset_albedo = false"),
    ({"surface": {"reflectance_params": {"b": 0.3}}},
     "surface.reflectance_params", "lambert"),
])
def test_body_errors_name_the_key(doc, field, text):
    with pytest.raises(InputError) as exc:
        expand_sweep(parse_study(doc))
    assert exc.value.field == field and text in exc.value.message


def test_an_albedo_with_preset_albedo_false_is_used_on_the_moon():
    cc = _resolved({"body": "moon", "surface": {"albedo": 0.3, "preset_albedo": False}})
    assert (cc.surface.reflectance, cc.surface.albedo) == ("hapke", 0.3)


def test_bad_body_key():
    with pytest.raises(InputError, match="body"):
        parse_study({"body": "venus"})


def test_a_sweep_resolves_every_sample_and_names_the_swept_key():
    samples = expand_sweep(parse_study({"sweep": {"body": ["mars", "moon"]}}))
    got = [(s.config.body, s.config.sun.irradiance_w_m2, s.config.surface.reflectance)
           for s in samples]
    assert got == [("mars", 586.2, "lambert"), ("moon", 1361.0, "hapke")]
    # the body's surface and sun are part of the world key
    assert WorldConfig.of(samples[0].config) != WorldConfig.of(samples[1].config)
    assert WorldConfig.of(parse_study({})) == WorldConfig.of(samples[0].config)
    with pytest.raises(InputError) as exc:
        expand_sweep(parse_study({"sweep": {"sun.distance_au": [1.5, 1.0]}}))
    assert exc.value.field == "sweep: sun.distance_au"


def test_run_refuses_a_distance_outside_the_bodys_range(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text('body = "moon"\n[sun]\ndistance_au = 1.524\n')
    out = tmp_path / "out"
    assert main(["run", str(study), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sun.distance_au: must be within moon's" in err[0]
    assert not out.exists()


# --- the command line -----------------------------------------------------------------
def _flat_dem(path, crs=MOON_CRS):
    save_geotiff(path, np.full((40, 40), 3.0, np.float32), GeoGrid.centered(40, 40, 0.5),
                 crs=crs)
    return path


def _render(tmp_path, name, *args):
    from landsight.renderers.frame import read_frame

    out = tmp_path / name
    rc = main(["render", "--resolution", "16", "--spp", "1", *args, "--out", str(out)])
    assert rc == 0
    return read_frame(out / "camera.exr")


def test_moon_render_is_brighter_than_mars_by_the_irradiance_ratio(variant, tmp_path):
    dem = str(_flat_dem(tmp_path / "moon.tif"))
    common = ["--dem", dem, "--reflectance", "lambert", "--albedo", "0.3",
              "--sun-elevation", "40"]
    moon = _render(tmp_path, "moon", *common)  # the body from the DEM's CRS
    mars = _render(tmp_path, "mars", *common, "--body", "mars")
    assert (moon.metadata["body"], mars.metadata["body"]) == ("moon", "mars")
    s = math.sin(math.radians(40.0))
    np.testing.assert_allclose(moon.radiance, 0.3 * 1361.0 * s / math.pi, rtol=1e-5)
    np.testing.assert_allclose(mars.radiance, 0.3 * 586.2 * s / math.pi, rtol=1e-5)
    np.testing.assert_allclose(moon.radiance / mars.radiance, 1361.0 / 586.2, rtol=1e-5)
    assert moon.metadata["sun"]["distance_au"] == 1.0


def test_a_lunar_dem_renders_hapke_with_the_moon_preset(variant, tmp_path):
    frame = _render(tmp_path, "o", "--dem", str(_flat_dem(tmp_path / "moon.tif")))
    surface = frame.metadata["surface"]
    assert frame.metadata["body"] == "moon" and surface["reflectance"] == "hapke"
    assert surface["params"] == MOON_HAPKE["params"]
    assert surface["albedo"] == MOON_HAPKE["albedo"]


def test_regolith_preset_moon_alone_renders_hapke(variant, tmp_path):
    frame = _render(tmp_path, "o", "--terrain", "flat", "--terrain-size", "32",
                    "--regolith-preset", "moon")
    surface = frame.metadata["surface"]
    assert surface["reflectance"] == "hapke" and surface["params"] == MOON_HAPKE["params"]
    # the preset picks the model, not the body: still the Mars sun
    assert frame.metadata["body"] == "mars"
    assert frame.metadata["sun"]["irradiance_w_m2"] == 586.2


@pytest.mark.parametrize("command", [["render"], ["demo"], ["scan", "lidar"]])
def test_bad_body_is_one_line_exit_2(tmp_path, capsys, command):
    out = tmp_path / "o"
    rc = main([*command, "--terrain", "flat", "--body", "venus-or-bad", "--out", str(out)])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--body: must be one of mercury, earth, moon, mars" in err[0]
    assert not out.exists()


def test_cli_distance_outside_the_range_names_the_option(tmp_path, capsys):
    rc = main(["render", "--terrain", "flat", "--body", "moon", "--sun-distance-au", "1.524",
               "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "--sun-distance-au: must be within moon's" in capsys.readouterr().err


def test_scan_and_demo_record_the_body(variant, tmp_path):
    from landsight.renderers.frame import read_frame
    from landsight.renderers.scan import read_scan

    dem = str(_flat_dem(tmp_path / "moon.tif"))
    assert main(["scan", "lidar", "--dem", dem, "--altitude", "20", "--beams", "8",
                 "--subrays", "1", "--out", str(tmp_path / "scan")]) == 0
    assert read_scan(tmp_path / "scan" / "lidar.exr").metadata["body"] == "moon"
    assert main(["demo", "--terrain", "flat", "--terrain-size", "32", "--resolution", "8",
                 "--spp", "1", "--body", "mercury", "--no-progress",
                 "--out", str(tmp_path / "demo")]) == 0
    meta = read_frame(tmp_path / "demo" / "camera_sun30.exr").metadata
    assert meta["body"] == "mercury" and meta["sun"]["irradiance_w_m2"] == 9082.7


# --- a study on the Shoemaker DEM -----------------------------------------------------------
SHOEMAKER_STUDY = """name = "shoemaker"
seed = 1
suite = ["camera", "lidar"]
[terrain]
dem = "{dem}"
[lander]
footprint_m = 25.0
[spacecraft]
altitude_m = 400.0
[sensors.camera]
resolution_px = 32
spp = 1
fov_deg = 40.0
[sensors.lidar]
beams = 16
subrays = 1
fov_deg = 30.0
"""


def test_a_study_on_shoemaker_records_body_moon(real_data, variant, tmp_path):
    from landsight.renderers.frame import read_frame
    from landsight.studies.experiment.runner import run_study_inline

    dem = real_data / "moon_shoemaker_5m" / "dem.tif"
    (tmp_path / "s.toml").write_text(SHOEMAKER_STUDY.format(dem=dem))
    summary = run_study_inline(load_study(tmp_path / "s.toml"), tmp_path / "out", threads=2)
    assert summary.done == 1, summary.failures
    (record,) = (tmp_path / "out" / "samples").glob("*/record.json")
    config = json.loads(record.read_text())["config"]
    assert config["body"] == "moon"
    assert (config["sun"]["irradiance_w_m2"], config["sun"]["distance_au"]) == (1361.0, 1.0)
    surface = config["surface"]
    assert (surface["reflectance"], surface["regolith_preset"]) == ("hapke", "moon")
    with open(tmp_path / "out" / "manifest.csv", newline="") as f:
        (row,) = list(csv.DictReader(f))
    assert row["param.body"] == "moon" and float(row["param.sun.irradiance_w_m2"]) == 1361.0
    assert row["param.surface.reflectance"] == "hapke"
    assert read_frame(record.parent / "camera.exr").metadata["body"] == "moon"
