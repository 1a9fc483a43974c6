"""Rule files: one name-or-path rule, one parse per file version, clear errors."""

from __future__ import annotations

import hashlib
import os

import pytest

from landsight.core.errors import InputError
from landsight.core.rulefiles import _parse
from landsight.fusion.certainty import CERTAINTY_RULES
from landsight.hazard.lander import LANDER_PRESETS
from landsight.hazard.rulebases import TERRAIN_RULES


def test_shipped_folders_and_names():
    assert TERRAIN_RULES.path.parts[-2:] == ("hazard", "rules")
    assert CERTAINTY_RULES.path.parts[-2:] == ("fusion", "rules")
    assert LANDER_PRESETS.path.parts[-2:] == ("hazard", "landers")
    assert {"table1", "table1-paper", "camera", "camera-paper", "slope"} <= set(
        TERRAIN_RULES.names())
    assert {"camera", "camera_sun", "lidar", "radar"} <= set(CERTAINTY_RULES.names())
    assert TERRAIN_RULES.names() == sorted(TERRAIN_RULES.names())


def test_the_two_camera_files_are_told_apart():
    terrain, certainty = TERRAIN_RULES.load("camera"), CERTAINTY_RULES.load("camera")
    assert terrain.path.parent.name == "rules" and terrain.path.parent.parent.name == "hazard"
    assert certainty.path.parent.parent.name == "fusion"
    assert terrain.digest != certainty.digest
    assert "intensity_std" in terrain.data["inputs"]
    assert "altitude_m" in certainty.data["inputs"]
    assert TERRAIN_RULES.label("camera") == "terrain rule base 'camera'"
    assert CERTAINTY_RULES.label("camera") == "certainty rules 'camera'"


def test_load_parses_once_and_hands_out_copies():
    _parse.cache_clear()
    a = TERRAIN_RULES.load("table1")
    a.data["inputs"].clear()  # the caller's own copy
    b = TERRAIN_RULES.load("table1")
    assert b.data["inputs"] and b.name == "table1" and b.path == a.path
    assert _parse.cache_info().misses == 1 and _parse.cache_info().hits == 1
    assert b.digest == hashlib.sha256(b.path.read_bytes()).hexdigest()


def test_a_changed_file_is_read_again(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('name = "one"\n')
    first = TERRAIN_RULES.load(f)
    f.write_text('name = "two, longer"\n')
    os.utime(f, ns=(first.path.stat().st_atime_ns, first.path.stat().st_mtime_ns + 10**9))
    second = TERRAIN_RULES.load(f)
    assert (first.data["name"], second.data["name"]) == ("one", "two, longer")
    assert first.digest != second.digest and second.name == "mine"


def test_name_or_path(tmp_path, monkeypatch):
    shipped = TERRAIN_RULES.path / "table1.toml"
    assert TERRAIN_RULES.resolve("table1") == shipped
    assert TERRAIN_RULES.resolve(shipped) == shipped
    # an existing file without the suffix is a path; a folder named like a shipped file is not
    plain = tmp_path / "rules.txt"
    plain.write_text('name = "plain"\n')
    assert TERRAIN_RULES.resolve(plain) == plain
    monkeypatch.chdir(tmp_path)
    (tmp_path / "table1").mkdir()
    assert TERRAIN_RULES.resolve("table1") == shipped


def test_errors_name_the_field_and_the_allowed_names(tmp_path):
    with pytest.raises(InputError) as err:
        CERTAINTY_RULES.load("sonar")
    assert err.value.field == "certainty_rules"
    assert err.value.message == ("no certainty rules 'sonar' (shipped: camera, camera_sun, "
                                 "lidar, radar; or give a .toml path)")
    with pytest.raises(InputError, match="rule base: terrain rule base file .*none.toml does "
                                         "not exist"):
        TERRAIN_RULES.load(tmp_path / "none.toml")
    with pytest.raises(InputError, match="lander: preset file"):
        LANDER_PRESETS.load(tmp_path / "sub" / "x")  # a folder part: a path, not a name
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(InputError, match="certainty_rules: certainty rules file .* is not "
                                         "valid TOML"):
        CERTAINTY_RULES.load(bad)
    bad.write_bytes(b'name = "\xff"\n')
    with pytest.raises(InputError, match="is not valid TOML"):
        CERTAINTY_RULES.load(bad)

