"""The study's ``surface`` section (issue 17, points 3 and 10): ``surface.normals`` and
``surface.albedo_map`` from TOML to the world's scene, its cache key and the study hash."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from affine import Affine

from landsight.core.errors import InputError
from landsight.core.geotiff import write_geotiff
from landsight.studies.config.study import parse_study
from landsight.studies.config.study_file import load_study

#: A flat 32 x 32 procedural terrain of 1 m cells: x, y in [-16, 16] m, no CRS.
STUDY = """name = "surface"
[terrain]
kind = "flat"
size_cells = 32
cell_size_m = 1.0
[surface]
normals = "faceted"
albedo_map = "maps/albedo.tif"
"""


def halves(path, west=0.1, east=0.4):
    """Albedo ``west`` for x < 0, ``east`` for x > 0, on 2 m pixels covering the terrain."""
    a = np.where(np.arange(16)[None, :] < 8, west, east).repeat(16, axis=0)
    path.parent.mkdir(exist_ok=True)
    return write_geotiff(path, a.astype(np.float32), Affine(2.0, 0, -16.0, 0, -2.0, 16.0))


def study_file(tmp_path, text=STUDY):
    halves(tmp_path / "maps" / "albedo.tif")
    path = tmp_path / "study.toml"
    path.write_text(text)
    return path


def test_defaults_and_bad_values():
    assert parse_study({}).surface.normals == "smooth"
    assert parse_study({}).surface.albedo_map is None
    with pytest.raises(InputError, match=r"surface\.normals.*smooth.*faceted"):
        parse_study({"surface": {"normals": "phong"}})
    with pytest.raises(InputError, match=r"surface\.bogus"):
        parse_study({"surface": {"bogus": 1}})


def test_relative_map_resolves_against_the_study_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path.parent)  # not the study's folder
    study = load_study(study_file(tmp_path))
    assert study.surface.albedo_map == str((tmp_path / "maps" / "albedo.tif").resolve())
    missing = tmp_path / "other" / "study.toml"
    missing.parent.mkdir()
    missing.write_text(STUDY)
    with pytest.raises(InputError, match=r"surface\.albedo_map.*does not exist"):
        load_study(missing)


def test_map_digest_is_part_of_the_study_hash(tmp_path):
    from landsight.studies.config.provenance import input_file_digests

    path = study_file(tmp_path)
    study = load_study(path)
    amap = tmp_path / "maps" / "albedo.tif"
    digests = input_file_digests(study)
    assert digests[str(amap.resolve())] == hashlib.sha256(amap.read_bytes()).hexdigest()
    before = study.hash()
    halves(amap, east=0.5)
    assert load_study(path).hash() != before


def test_world_key_and_scene_follow_the_surface_section(variant, tmp_path):
    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.scenes.pose import Pose
    from landsight.studies.experiment.world import WorldConfig, build_world

    study = load_study(study_file(tmp_path))
    smooth = study.model_copy(update={"surface": study.surface.model_copy(
        update={"normals": "smooth"})})
    assert WorldConfig.of(study) != WorldConfig.of(smooth)
    world = build_world(study)
    surface = world.scene.surface
    assert surface.normals == "faceted" and surface.albedo_map.shape == (32, 32)
    frame = render_frame(world.scene, CameraModel.from_fov(40.0, 32), Pose(0.0, 0.0, 30.0),
                         settings=RenderSettings(spp=4))
    x = frame.position_world_m[..., 0]
    band = frame.radiance.mean(axis=-1)
    # the flat kind has a gentle relief (1 deg rms slope): compare the halves' means
    ratio = band[x > 3.0].mean() / band[x < -3.0].mean()
    assert ratio == pytest.approx(4.0, rel=0.03)
    assert frame.metadata["surface"]["normals"] == "faceted"


def test_map_beyond_the_models_energy_bound_names_the_key(tmp_path):
    from landsight.studies.config import build
    from landsight.studies.config.study import SurfaceConfig

    path = halves(tmp_path / "maps" / "bright.tif", east=0.6)
    # bound: albedo <= 0.25
    sc = SurfaceConfig(reflectance="lommel-seeliger", albedo=0.2, albedo_map=str(path))
    terrain = build.terrain(parse_study({"terrain": {"kind": "flat", "size_cells": 32,
                                                     "cell_size_m": 1.0}}).terrain)
    with pytest.raises(InputError, match=r"surface\.albedo_map.*0\.25"):
        build.surface(sc, terrain)
