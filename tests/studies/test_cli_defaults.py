"""The commands' defaults are the study's: every option that fills a config field says
that field's range and default, and a command given nothing builds what a study with an
empty section builds (one pipeline, one set of defaults).

The options come from the parser itself (:func:`landsight.studies.cli.build_parser`): an
option declared through the model (:func:`landsight.studies.cli.sections.add_config_option`)
carries ``config_field``; any option a command passes to a model
(:func:`landsight.studies.cli.sections.fill`) must be one of them, so a new option that
fills a field by hand, or states a default of its own, fails here.
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

import pytest

from landsight.studies.cli import build_parser, main
from landsight.studies.cli.fields import model_default_text
from landsight.studies.config.study import (
    CameraConfig,
    LidarConfig,
    RadarConfig,
    SpacecraftConfig,
    SunConfig,
    TerrainConfig,
)
from landsight.studies.config.validation import allowed_interval

CLI = Path(__file__).resolve().parents[2] / "studies" / "cli"

#: ``(command, option)`` whose default is not the model field's, and why: each is a value
#: the command works out from its input where a study has it in its config.
COMMAND_OWN = {
    ("render", "--terrain-seed"): "--seed's value (itself the model's 0)",
    ("demo", "--terrain-seed"): "--seed's value (itself the model's 0)",
    ("truth", "--terrain"): "one of --terrain and --dem is required",
    ("hazard", "--altitude"): "recorded only when given",
    ("fuse", "--altitude"): "each map records its own",
    ("fuse", "--sun-elevation"): "a study sample's folder records its own",
    ("fuse", "--grid-cell-size"): "the coarsest map's (the paper's choice, a study's none)",
    ("select", "--target-x"): "the map's centre",
    ("select", "--target-y"): "the map's centre",
    ("scan lidar", "--terrain-seed"): "--seed's value (itself the model's 0)",
    ("scan radar", "--terrain-seed"): "--seed's value (itself the model's 0)",
}
#: Options passed to a model but not declared through it (tracked elsewhere): the surface
#: options moving to ``[surface]``, the lander's preset (a name or a file), the worker
#: threads (``SUPPRESS``ed after a command) and ``--exposure``'s
#: mode (the same option as its time, declared by ``exposure_s``).
NOT_DECLARED = {"--albedo", "--reflectance", "--reflectance-param", "--regolith-preset",
                "--lander", "--threads", "--workers", "--exposure"}


def _commands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """``(command words, parser)`` of every command that runs (``scan lidar``)."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs and path:
        yield " ".join(path), parser
    for action in subs:
        for name, sub in action.choices.items():
            yield from _commands(sub, (*path, name))


def _config_options():
    """``(command, action)`` of every option declared through a model's field."""
    for command, parser in _commands(build_parser()):
        for action in parser._actions:
            if getattr(action, "config_field", None) is not None:
                yield command, action


CONFIG_OPTIONS = list(_config_options())


def test_the_walk_finds_the_options():
    found = {(c, a.option_strings[0]) for c, a in CONFIG_OPTIONS}
    assert {("render", "--resolution"), ("scan lidar", "--beams"), ("truth", "--terrain-size"),
            ("fuse", "--grid-cell-size"), ("select", "--min-certainty")} <= found
    assert set(COMMAND_OWN) <= found, set(COMMAND_OWN) - found  # no stale exception


@pytest.mark.parametrize("command,action", CONFIG_OPTIONS,
                         ids=[f"{c} {a.option_strings[0]}" for c, a in CONFIG_OPTIONS])
def test_an_option_states_its_fields_range_and_default(command, action):
    model, key = action.config_field
    default = model.model_fields[key].get_default(call_default_factory=True)
    # None until given (the model's default then applies), or a flag off as the model is
    assert action.default is None or (action.nargs == 0 and action.default is default), \
        action.default
    interval = allowed_interval(model, [key])
    assert interval is None or interval in action.help, (interval, action.help)
    said = model_default_text(model, key)
    if (command, action.option_strings[0]) in COMMAND_OWN or said is None or action.nargs == 0:
        return
    assert f"{said})" in action.help or f"{said}," in action.help, (said, action.help)


def _filled_options() -> set[str]:
    """Every option a CLI module maps to a model's key for :func:`~landsight.studies.cli.
    sections.fill`: the ``"key": ("--option", value)`` entries of its dicts."""
    options = set()
    for path in CLI.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.Dict):
                continue
            for value in node.values:
                if (isinstance(value, ast.Tuple) and len(value.elts) == 2
                        and isinstance(value.elts[0], ast.Constant)
                        and str(value.elts[0].value).startswith("--")
                        and not isinstance(value.elts[1], ast.Constant)):
                    options.add(value.elts[0].value)
    return options


def test_every_option_a_command_fills_a_model_with_is_declared_through_it():
    declared = {a.option_strings[0] for _, a in CONFIG_OPTIONS}
    filled = _filled_options()
    assert {"--resolution", "--altitude", "--sun-elevation", "--subrays"} <= filled
    missing = filled - declared - NOT_DECLARED
    assert not missing, f"declared by hand (use add_config_option): {sorted(missing)}"


def _args(argv: list[str]) -> argparse.Namespace:
    return build_parser().parse_args(argv)


def test_render_and_demo_build_the_study_camera_sun_and_terrain(tmp_path):
    from landsight.studies.cli.render import study_config

    # demo sets its own elevations (10, 30, 60 deg): the study's is among them
    for argv, elevation in ((["render", "--out", str(tmp_path)], None),
                            (["demo"], SunConfig().elevation_deg)):
        config = study_config(_args(argv), sun_elevation_deg=elevation)
        # the study's sections as they are, the camera alone
        assert config.terrain == TerrainConfig()  # 256 cells of 0.5 m, seed 0
        assert config.sensors.camera == CameraConfig()  # 512 px, fixed exposure...
        assert config.sun == SunConfig() and config.spacecraft == SpacecraftConfig()
        assert config.suite == ["camera"] and config.seed == 0


@pytest.mark.parametrize("sensor,section", [("lidar", LidarConfig), ("radar", RadarConfig)])
def test_scan_builds_the_study_sensor_at_the_study_altitude(sensor, section, tmp_path):
    from landsight.studies.cli.scan import study_config

    config = study_config(_args(["scan", sensor, "--out", str(tmp_path / "o")]))
    assert config.spacecraft == SpacecraftConfig() and config.spacecraft.altitude_m == 200.0
    assert getattr(config.sensors, sensor) == section()
    assert config.terrain == TerrainConfig() and config.suite == [sensor]


def test_truth_builds_the_study_terrain():
    from landsight.studies.cli.options import TRUTH_BYTES_PER_CELL
    from landsight.studies.cli.sections import terrain_section

    cfg = terrain_section(_args(["truth", "--terrain", "default", "--out", "o"]),
                          TRUTH_BYTES_PER_CELL, "the truth", default_kind=None)
    assert cfg == TerrainConfig()  # was 512 cells of 0.2 m


def test_return_mode_in_a_study_file_is_one_line_naming_range_mode(tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text('[sensors.lidar]\nreturn_mode = "last"\n')
    assert main(["run", str(study), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err]
    assert err.endswith("sensors.lidar.return_mode: is no longer a key: use "
                        "sensors.lidar.range_mode"), err
    assert not (tmp_path / "out").exists()
