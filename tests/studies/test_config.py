"""Study config validation and sweep expansion."""

import itertools

import pytest

from landsight.core.errors import InputError
from landsight.studies.config.study import parse_study
from landsight.studies.config.study_file import load_study
from landsight.studies.experiment.sweep import expand_sweep


def test_sweep_is_cartesian_product_in_key_order():
    elev = [5, 10, 30]
    study = parse_study({"sweep": {"sun.elevation_deg": elev,
                                   "spacecraft.altitude_m": {"start": 100, "stop": 400, "num": 4},
                                   "suite": [["camera", "lidar", "radar"], ["lidar", "radar"]]}})
    samples = expand_sweep(study)
    expected = list(itertools.product(elev, [100.0, 200.0, 300.0, 400.0],
                                      [["camera", "lidar", "radar"], ["lidar", "radar"]]))
    assert len(samples) == 24
    for s, (e, a, suite) in zip(samples, expected, strict=True):
        assert s.config.sun.elevation_deg == e
        assert s.config.spacecraft.altitude_m == a
        assert s.config.suite == suite
    ids = [s.sample_id for s in samples]
    assert len(set(ids)) == len(ids)
    assert all(i.replace("-", "").isalnum() for i in ids)  # safe file names
    # stable: the same config gives the same ids
    assert ids == [s.sample_id for s in expand_sweep(parse_study(study.model_dump()))]


def test_step_range_values():
    study = parse_study({"sweep": {"sun.elevation_deg": {"start": 10, "stop": 25, "step": 5}}})
    assert [s.config.sun.elevation_deg for s in expand_sweep(study)] == [10, 15, 20, 25]


@pytest.mark.parametrize("doc, key", [
    ({"bogus": 1}, "bogus"),
    ({"sun": {"elevation_deg": 0}}, "sun.elevation_deg"),
    ({"sun": {"elevation_deg": "high"}}, "sun.elevation_deg"),
    ({"sensors": {"lidar": {"beams": 0}}}, "sensors.lidar.beams"),
    ({"terrain": {"kind": "moon"}}, "terrain.kind"),
    ({"sweep": {"sun.elevation_deg": []}}, "sweep.sun.elevation_deg"),
    ({"sweep": {"sun.nope": [1]}}, "sweep.sun.nope"),
    ({"sweep": {"spacecraft.altitude_m": [100, -5]}}, "spacecraft.altitude_m"),
    # a value listed twice is two samples under two ids: replicates are said explicitly
    ({"sweep": {"sun.elevation_deg": [30.0, 30.0]}}, "sweep.sun.elevation_deg: lists 30.0"),
    ({"sweep": {"sun.elevation_deg": [30, 45.0, 30.0]}}, "sweep.sun.elevation_deg"),
    ({"sweep": {"suite": [["camera", "lidar"], ["camera", "lidar"]]}}, "sweep.suite"),
    ({"schema_version": 2}, "schema_version"),
    ({"lander": {"preset": "nope"}}, "lander.preset: no preset 'nope'"),
    ({"lander": {"pad_count": 2}}, "lander.pad_count: must be in [3, 12]"),
    ({"lander": {"pad_count": True}}, "lander.pad_count"),
    ({"lander": {"pad_diameter_m": 5.0}}, "lander.pad_diameter_m"),
    ({"truth": "exact"}, "truth"),
    # strict types: a string or a boolean is not a number, NaN is not a position
    ({"sensors": {"camera": {"spp": True}}}, "sensors.camera.spp"),
    ({"spacecraft": {"altitude_m": "80"}}, "spacecraft.altitude_m"),
    ({"spacecraft": {"x_m": float("nan")}}, "spacecraft.x_m"),
    ({"site": {"target_y_m": float("inf")}}, "site.target_y_m"),
    ({"surface": {"reflectance_params": {"bogus": 1.0}}},
     "surface.reflectance_params: unknown lambert parameter(s) ['bogus']"),
    # the surface is the world's: the camera's old keys name their new home
    ({"sensors": {"camera": {"albedo": 0.3}}},
     "sensors.camera.albedo: is no longer a camera key: use surface.albedo"),
    ({"sensors": {"camera": {"regolith_preset": "moon"}}},
     "sensors.camera.regolith_preset: is no longer a camera key: use surface.regolith_preset"),
    ({"surface": {"reflectance": "hapke", "reflectance_params": {"b": 2.0}}},
     "surface.reflectance_params"),
])
def test_bad_input_names_the_key(doc, key):
    with pytest.raises(InputError) as err:
        expand_sweep(parse_study(doc))
    assert key in str(err.value)
    assert "\n" not in str(err.value)


def test_distinct_values_and_replicates_still_expand():
    study = parse_study({"sweep": {"sun.elevation_deg": [30.0, 30.5], "terrain.seed": [1, 2],
                                   "replicates": 2}})
    assert len(expand_sweep(study)) == 8


@pytest.mark.parametrize("text", ["", "# only a comment\n", "\n\n"])
def test_an_empty_study_file_is_refused(tmp_path, text):
    f = tmp_path / "empty.toml"
    f.write_text(text)
    with pytest.raises(InputError, match="study file is empty"):
        load_study(f)


def test_missing_dem_path(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[terrain]\ndem = "nowhere.tif"\n')
    with pytest.raises(InputError, match="terrain.dem"):
        load_study(f)


def test_lander_preset_with_overrides_and_truth_model():
    study = parse_study({"lander": {"preset": "hda-reference", "slope_limit_deg": 12.0}})
    spec = study.lander.spec()
    assert (spec.footprint_m, spec.obstacle_limit_m, spec.slope_limit_deg) == (3.4, 0.39, 12.0)
    assert study.truth == "contact"  # lander-contact truth by default
    plain = parse_study({"truth": "plane-fit"}).lander.spec()
    assert (plain.footprint_m, plain.pad_count, plain.yaw_deg) == (4.0, 4, None)
    swept = expand_sweep(parse_study({"sweep": {"lander.preset": ["apollo-lm",
                                                                  "hda-reference"]}}))
    assert [s.config.lander.spec().name for s in swept] == ["apollo-lm", "hda-reference"]


def test_lander_file_relative_to_the_study(tmp_path):
    (tmp_path / "landers").mkdir()
    (tmp_path / "landers" / "mine.toml").write_text("footprint_m = 2.5\npad_count = 3\n")
    f = tmp_path / "s.toml"
    f.write_text('[lander]\npreset = "landers/mine.toml"\n')
    spec = load_study(f).lander.spec()
    assert (spec.name, spec.footprint_m, spec.pad_count) == ("mine", 2.5, 3)


def test_hash_follows_the_rule_files(tmp_path):
    """A changed rule file is a different study: it never resumes into the old results."""
    from landsight.hazard.rulebases import rule_base_path
    from landsight.studies.config.provenance import input_file_digests

    mine = tmp_path / "mine.toml"
    mine.write_text(rule_base_path("table1").read_text())
    study = parse_study({"rules": {"lidar": str(mine)}})
    before = study.hash()
    assert before == parse_study({"rules": {"lidar": str(mine)}}).hash()
    mine.write_text(rule_base_path("table1-paper").read_text())
    assert study.hash() != before
    digests = input_file_digests(study)
    assert "hazard/rules/camera.toml" in digests and "fusion/rules/camera.toml" in digests
    assert str(mine) in digests


def test_kind_and_dem_together_and_sweep_dem_paths(tmp_path):
    with pytest.raises(InputError, match="terrain.dem: give a procedural 'kind' or a 'dem', not"):
        parse_study({"terrain": {"kind": "craters", "dem": "x.tif"}})
    (tmp_path / "dems").mkdir()
    import numpy as np

    from landsight.scenes.dem import save_geotiff
    from landsight.scenes.grid import GeoGrid

    for name in ("a.tif", "b.tif"):  # readable rasters: a study reads each DEM's header
        save_geotiff(tmp_path / "dems" / name, np.zeros((4, 4)), GeoGrid(0.0, 0.0, 1.0, 4, 4))
    f = tmp_path / "s.toml"
    f.write_text('[sweep]\n"terrain.dem" = ["dems/a.tif", "dems/b.tif"]\n')
    dems = [s.config.terrain.dem for s in expand_sweep(load_study(f))]
    assert dems == [str((tmp_path / "dems" / n).resolve()) for n in ("a.tif", "b.tif")]


def test_huge_sweeps_are_refused_at_once():
    # refused from the counts alone: building the 1e15 values would never finish
    study = parse_study({"sweep": {"sun.azimuth_deg": {"start": 0, "stop": 1e12, "step": 1e-3},
                                   "spacecraft.altitude_m": [100.0, 200.0]}})
    with pytest.raises(InputError, match="sweep: expands to 2e\\+15 samples, more than "
                                         "max_samples"):
        expand_sweep(study)
    big = parse_study({"max_samples": 10, "sweep": {"sun.elevation_deg": list(range(1, 12))}})
    with pytest.raises(InputError, match="max_samples = 10"):
        expand_sweep(big)
    ok = parse_study({"max_samples": 11, "sweep": {"sun.elevation_deg": list(range(1, 12))}})
    assert len(expand_sweep(ok)) == 11


def test_large_sweeps_are_lazy_and_still_checked():
    import itertools

    from landsight.studies.experiment.sweep import EAGER_VALIDATION_SAMPLES

    elev = [float(e) for e in range(1, 61)]
    alts = [100.0 + i for i in range(60)]
    study = parse_study({"sweep": {"sun.elevation_deg": elev, "spacecraft.altitude_m": alts}})
    sweep = expand_sweep(study)
    assert len(sweep) == 3600 > EAGER_VALIDATION_SAMPLES
    combos = list(itertools.product(elev, alts))
    for i in (0, 1, 59, 60, 1234, 3599):
        s = sweep[i]
        assert (s.config.sun.elevation_deg, s.config.spacecraft.altitude_m) == combos[i]
        assert s.sample_id == sweep.sample_id(i) and s.index == i
    assert sweep[-1].index == 3599
    assert len({sweep.sample_id(i) for i in range(len(sweep))}) == 3600
    bad = parse_study({"sweep": {"sun.elevation_deg": elev,
                                 "spacecraft.altitude_m": alts[:-1] + [-5.0]}})
    with pytest.raises(InputError, match=r"sweep: spacecraft.altitude_m: must be in "
                                         r"\(0, 20000\], got -5.0"):
        expand_sweep(bad)
    typo = parse_study({"sweep": {"sun.elevation_deg": elev, "spacecraft.altitude_m": alts,
                                  "sun.nope": [1]}})
    with pytest.raises(InputError, match="sweep.sun.nope"):
        expand_sweep(typo)


def test_large_sweeps_check_across_fields_too():
    """A value that only fails with the rest of its sample (descent end above start) is
    refused when the sweep expands, even past the eager limit."""
    ends = [50.0 + i for i in range(60)] + [700.0]  # start is 600 m
    study = parse_study({"descent": {}, "sweep": {"descent.end_altitude_m": ends,
                                                  "sun.elevation_deg": list(range(1, 61))}})
    with pytest.raises(InputError, match="sweep: descent: .*end_altitude_m must be below"):
        expand_sweep(study)


def test_lidar_return_mode_is_refused_naming_range_mode():
    """``sensors.lidar.return_mode``, the former name of ``range_mode``, is one line naming
    the key that replaces it (alone or beside ``range_mode``), not read as it."""
    assert parse_study({"sensors": {"lidar": {"range_mode": "last"}}}
                       ).sensors.lidar.range_mode == "last"
    assert parse_study({}).sensors.radar.range_mode == "leading-edge"
    for lidar in ({"return_mode": "last"}, {"range_mode": "last", "return_mode": "first"}):
        with pytest.raises(InputError) as exc:
            parse_study({"sensors": {"lidar": lidar}})
        assert str(exc.value) == ("sensors.lidar.return_mode: is no longer a key: use "
                                  "sensors.lidar.range_mode")
    with pytest.raises(InputError, match="sensors.lidar.range_mode"):
        parse_study({"sensors": {"lidar": {"range_mode": "median"}}})


@pytest.mark.parametrize(("key", "new"), [("sensors.lidar.return_mode",
                                           "sensors.lidar.range_mode"),
                                          ("sensors.camera.albedo", "surface.albedo")])
def test_a_sweep_over_a_renamed_key_names_the_new_one(key, new):
    with pytest.raises(InputError, match=f"^sweep.{key}: is no longer a key: use {new}$"):
        list(expand_sweep(parse_study({"sweep": {key: ["a", "b"]}})))
