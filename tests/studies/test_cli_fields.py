"""An option that fills a model's field states that field's range and default in its help
(studies/cli/fields.py), and is refused by the model with the same range."""

from __future__ import annotations

import argparse

import pytest

from landsight.studies.cli import build_parser, main
from landsight.studies.cli.fields import field_help, field_kwargs
from landsight.studies.config.options import (
    HazardOptions,
    ReportOptions,
    SelectOptions,
    ThreadsOptions,
)
from landsight.studies.config.study import (
    SiteConfig,
    SpacecraftConfig,
    StudyConfig,
    SunConfig,
    TerrainConfig,
)
from landsight.studies.config.validation import allowed_interval

#: (command, option, model, field) of options whose range once was written in the CLI.
FROM_MODELS = [
    ("select", "--plate-diameter", SelectOptions, "plate_diameter_m"),
    ("select", "--safe-threshold", SelectOptions, "safe_threshold"),
    ("select", "--margin", SelectOptions, "margin_m"),
    ("select", "--certainty-step", SelectOptions, "certainty_step"),
    ("select", "--alternatives", SelectOptions, "alternatives"),
    ("select", "--min-certainty", SiteConfig, "min_certainty"),
    ("hazard", "--window", HazardOptions, "window_m"),
    ("report", "--max-panels", ReportOptions, "max_panels"),
    ("run", "--workers", ThreadsOptions, "workers"),
    ("scan lidar", "--seed", StudyConfig, "seed"),
    ("render", "--seed", StudyConfig, "seed"),
    ("fuse", "--sun-elevation", SunConfig, "elevation_deg"),
    ("fuse", "--sun-azimuth", SunConfig, "azimuth_deg"),
    ("render", "--roll", SpacecraftConfig, "roll_deg"),
    ("truth", "--seed", TerrainConfig, "seed"),
]


def _option(command: str, option: str) -> argparse.Action:
    sub = build_parser()
    for word in command.split():
        sub = next(a for a in sub._actions
                   if isinstance(a, argparse._SubParsersAction)).choices[word]
    return next(a for a in sub._actions if option in a.option_strings)


@pytest.mark.parametrize("command,option,model,key", FROM_MODELS,
                         ids=[f"{c} {o}" for c, o, _, _ in FROM_MODELS])
def test_help_states_the_models_range(command, option, model, key):
    interval = allowed_interval(model, [key])
    assert interval is not None
    assert interval in _option(command, option).help


def test_field_kwargs_say_range_and_default():
    kw = field_kwargs(SelectOptions, "alternatives", "next best sites", "N")
    assert kw == {"default": None, "metavar": "N",
                  "help": "next best sites ([0, 1000], default 3)"}
    assert field_help(SelectOptions, "margin_m", "margin, metres", "default: the map's") == \
        "margin, metres ([0, 50], default: the map's)"
    assert field_help(SelectOptions, "margin_m", "margin", None) == "margin ([0, 50])"


@pytest.mark.parametrize("argv,text", [
    (["--alternatives", "1001"], "--alternatives: must be in [0, 1000]"),
    (["--alternatives", "2.5"], "--alternatives: must be an integer in [0, 1000]"),
    (["--certainty-step", "1"], "--certainty-step: must be in [0, 1)"),
    (["--margin", "51"], "--margin: must be in [0, 50]"),
    (["--plate-diameter", "-1"], "--plate-diameter: must be in [0, 10000]"),
])
def test_select_values_are_refused_by_the_model(tmp_path, capsys, argv, text):
    assert main(["select", "--hazard", str(tmp_path / "none.exr"), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and text in err[0], err
