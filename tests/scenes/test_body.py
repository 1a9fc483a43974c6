"""The body table and the body a DEM's CRS names (landsight.scenes.body).

References: the NASA planetary fact sheets state the perihelion and aphelion in AU and the
mean solar irradiance; IAU WGCCRE 2015 the mean radii. The checks below compare the table
with those published numbers (not with its own km values), and the inference with CRSs
written as PROJ strings, WKT 1, WKT 2 and authority codes.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.body import (
    BODIES,
    TSI_1AU_W_M2,
    body_of_radius,
    crs_radius_m,
    dem_body,
    get_body,
    infer_body,
    surface_choice,
)
from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.scenes.sun import Sun

#: Published perihelion and aphelion, AU (NASA fact sheets; Moon: Earth's +- 0.0027 AU).
FACT_SHEET_RANGE_AU = {"mercury": (0.307, 0.467), "earth": (0.983, 1.017),
                       "moon": (0.983 - 0.0027, 1.017 + 0.0027), "mars": (1.381, 1.666)}
#: Published mean solar irradiance, W/m^2 (NASA fact sheets).
FACT_SHEET_IRRADIANCE = {"mercury": 9082.7, "earth": 1361.0, "moon": 1361.0, "mars": 586.2}


@pytest.mark.parametrize("name", ["mercury", "earth", "moon", "mars"])
def test_table_matches_the_published_numbers(name):
    body = BODIES[name]
    lo, hi = body.distance_range_au
    assert (lo, hi) == pytest.approx(FACT_SHEET_RANGE_AU[name], abs=1.5e-3)
    assert lo < body.mean_distance_au < hi
    assert body.mean_irradiance_w_m2 == FACT_SHEET_IRRADIANCE[name]
    # the inverse-square law at the mean distance agrees with the published mean
    assert body.irradiance_at(body.mean_distance_au) == pytest.approx(
        FACT_SHEET_IRRADIANCE[name], rel=1e-3)
    assert body.irradiance_at(2.0) == pytest.approx(1361.0 / 4.0)
    assert TSI_1AU_W_M2 == 1361.0


def test_mars_keeps_the_project_defaults():
    """The Sun's defaults are the Mars entry, and they are the numbers of before."""
    mars, sun = BODIES["mars"], Sun()
    assert (sun.irradiance_w_m2, sun.distance_au, sun.body) == (586.2, 1.524, "mars")
    assert (mars.mean_irradiance_w_m2, mars.mean_distance_au) == (586.2, 1.524)
    assert (mars.reflectance, mars.regolith_preset) == ("lambert", None)
    assert sun.to_dict()["body"] == "mars"
    assert sun.angular_diameter_deg == pytest.approx(0.533 / 1.524)


@pytest.mark.parametrize("crs, name", [
    ("+proj=eqc +R=1737400 +units=m", "moon"),
    ("+proj=eqc +R=3396190 +units=m", "mars"),
    ("+proj=stere +lat_0=-90 +R=1737400 +units=m", "moon"),
    ("+proj=eqc +a=3396190 +b=3376200 +units=m", "mars"),  # the Mars 2000 ellipsoid
    ("+proj=eqc +R=2439400 +units=m", "mercury"),
    ("EPSG:32633", "earth"),  # WGS 84 / UTM 33N: a = 6378137 m
    ("ESRI:103885", "mars"),  # Mars2000 equidistant cylindrical (Gale's CRS)
    ('PROJCS["x",GEOGCS["x",DATUM["x",SPHEROID["x",1737400,0]],PRIMEM["R",0],'
     'UNIT["degree",0.0174532925199433]],PROJECTION["Equirectangular"],UNIT["metre",1]]',
     "moon"),
    ('GEOGCRS["x",DATUM["x",ELLIPSOID["x",3396.19,169.89,LENGTHUNIT["kilometre",1000]]],'
     'CS[ellipsoidal,2]]', "mars"),
    (1737400.0, "moon"),
    (3396190, "mars"),
])
def test_infer_body_from_a_crs_or_a_radius(crs, name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a known body is inferred without a warning
        assert infer_body(crs).name == name


def test_radius_tolerance_is_one_percent():
    moon = BODIES["moon"].mean_radius_m
    assert body_of_radius(moon * 1.0099).name == "moon"
    assert body_of_radius(moon * 1.0101) is None
    assert body_of_radius(0.0) is None and body_of_radius(float("nan")) is None


def test_unknown_radius_warns_one_line_and_infers_nothing():
    with pytest.warns(RuntimeWarning, match="6.0518e\\+06 m matches no known body") as rec:
        assert infer_body("+proj=eqc +R=6051800 +units=m") is None  # Venus
    (w,) = rec
    assert "\n" not in str(w.message) and "'mars'" in str(w.message)


def test_no_crs_infers_nothing_silently():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert infer_body(None) is None and infer_body("") is None
    assert crs_radius_m("+proj=eqc +units=m") is None


def test_real_dems_name_their_bodies(real_data):
    import rasterio

    gale = real_data / "mars_gale_1m" / "dem.tif"
    shoemaker = real_data / "moon_shoemaker_5m" / "dem.tif"
    assert dem_body(gale).name == "mars"
    assert dem_body(shoemaker).name == "moon"
    # the same from the CRS text alone
    for path, name in ((gale, "mars"), (shoemaker, "moon")):
        with rasterio.open(path) as ds:
            assert infer_body(ds.crs.to_wkt()).name == name


def test_dem_body_of_written_files(tmp_path):
    z = np.zeros((4, 4), np.float32)
    grid = GeoGrid.centered(4, 4, 1.0)
    save_geotiff(tmp_path / "moon.tif", z, grid, crs="+proj=eqc +R=1737400 +units=m")
    save_geotiff(tmp_path / "local.tif", z, grid)  # no CRS
    assert dem_body(tmp_path / "moon.tif").name == "moon"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert dem_body(tmp_path / "local.tif") is None
    assert dem_body(tmp_path / "missing.tif") is None  # the loader says why, later


def test_surface_choice():
    moon, mars = BODIES["moon"], BODIES["mars"]
    assert surface_choice(None, None, moon) == ("hapke", "moon")
    assert surface_choice(None, None, mars) == ("lambert", None)
    assert surface_choice(None, "moon", mars) == ("hapke", "moon")  # the preset's body
    assert surface_choice(None, "mars", moon) == ("lambert", "mars")
    assert surface_choice("lunar-lambert", None, moon) == ("lunar-lambert", None)
    assert surface_choice(None, None, None) == (None, None)


def test_distance_range_and_names_are_checked():
    mars = get_body("mars")
    assert mars.check_distance(1.5) == 1.5
    with pytest.raises(InputError, match=r"sun.distance_au: must be within mars's .*"
                                         r"\[1.3814, 1.6662\] AU"):
        mars.check_distance(1.0)
    with pytest.raises(InputError, match="--body: must be one of mercury, earth, moon, mars"):
        get_body("venus", "--body")
    with pytest.raises(InputError, match="body"):
        Sun(body="pluto")
