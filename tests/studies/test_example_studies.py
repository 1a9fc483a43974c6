"""The real-DEM example studies of the README load as written and resolve their bodies
from the DEMs' CRS radii (Gale: Mars, Shoemaker: the Moon)."""

from __future__ import annotations

from pathlib import Path

import pytest

from landsight.studies.config.study_file import load_study
from landsight.studies.experiment.sweep import expand_sweep

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name, body, irradiance, reflectance", [
    ("gale_study", "mars", 586.2, "lambert"),
    ("shoemaker_study", "moon", 1361.0, "hapke"),
])
def test_example_study_resolves_its_body(real_data, name, body, irradiance, reflectance):
    study = load_study(EXAMPLES / f"{name}.toml")
    assert Path(study.terrain.dem).resolve().parent.parent == real_data.resolve()
    samples = list(expand_sweep(study))
    assert len(samples) == 12  # two suites x three suns x two replicates
    for s in samples:
        assert s.config.body == body
        assert s.config.sun.irradiance_w_m2 == pytest.approx(irradiance)
        assert s.config.surface.reflectance == reflectance
